"""The window's menus, toolbar and shortcuts, made from the actions table, with their
check marks and enabled states kept in step with the model.

:class:`MenuBuilder` is a part of :class:`hcvis.window.main.MainWindow` (a mixin): one
``QAction`` per row of :data:`hcvis.window.actions.ACTIONS` (each slot behind the window's
``guarded``), placed in the menus of :data:`hcvis.window.actions.MENUS` and on the toolbar;
:meth:`MenuBuilder._sync_actions` sets their check marks from the model's view settings
(not a user's choice: no slot runs) and the window title. It uses the window's
``model``, ``tools``, ``scene_path``, ``computing``, ``field_label``, ``field_status``,
``guarded`` and ``_set_view``.
"""

from __future__ import annotations

import os
from typing import Any

os.environ.setdefault("QT_API", "pyqt6")

from qtpy import QtCore, QtGui  # noqa: E402

from .actions import ACTIONS, MENUS, Action  # noqa: E402

__all__ = ["MenuBuilder"]


class MenuBuilder:
    """The QActions, menus and toolbar of :class:`hcvis.window.main.MainWindow`."""

    def _make_action(self, spec: Action) -> QtGui.QAction:
        """The QAction of one row of :data:`hcvis.window.actions.ACTIONS`."""
        action = QtGui.QAction(spec.title, self)
        if spec.shortcut is not None:
            action.setShortcut(QtGui.QKeySequence(spec.shortcut))
            action.setShortcutContext(QtCore.Qt.ShortcutContext.WindowShortcut)
        action.setCheckable(spec.checkable)
        if spec.tip:
            action.setStatusTip(spec.tip)
            action.setToolTip(f"{spec.tip} ({action.shortcut().toString()})"
                              if spec.shortcut else spec.tip)
        if spec.toolbar is not None:
            action.setIconText(spec.toolbar[1])
        method = None
        if spec.callback is not None:  # looked up when called (a method replaced later counts)
            def method(*args: Any, name: str = spec.callback) -> Any:
                return getattr(self, name)(*args)
        if spec.group is not None:
            def slot(checked: bool, method=method, args=spec.args) -> None:
                if checked:
                    method(*args)
        elif spec.toggles is not None:
            if method is None:
                def slot(checked: bool, name=spec.toggles) -> None:
                    self._set_view(**{name: bool(checked)})
            else:
                slot = method
        else:
            def slot(_checked: bool = False, method=method, args=spec.args) -> None:
                method(*args)
        slot = self.guarded(slot)
        if spec.checkable:
            # _sync_actions sets check marks to follow the model: not a user's choice
            action.toggled.connect(lambda checked, slot=slot: None if self._syncing else slot(checked))
        else:
            action.triggered.connect(slot)
        self.addAction(action)  # shortcuts work whatever has the focus
        return action

    def _build_actions(self) -> None:
        self.actions_by_name: dict[str, QtGui.QAction] = {}
        self.action_groups: dict[str, QtGui.QActionGroup] = {}
        for spec in ACTIONS:
            action = self._make_action(spec)
            if spec.group is not None:
                if spec.group not in self.action_groups:
                    self.action_groups[spec.group] = QtGui.QActionGroup(self)
                self.action_groups[spec.group].addAction(action)
            self.actions_by_name[spec.id] = action

    def _build_menus(self) -> None:
        """The menu bar from :data:`hcvis.window.actions.MENUS` and the actions' places."""
        named = self.actions_by_name
        entries: dict[str, list[tuple[int, int, str, str]]] = {path: [] for path, _, _ in MENUS}
        for index, spec in enumerate(ACTIONS):
            for place in spec.menus:
                entries[place.menu].append((place.section, index, "action", spec.id))
        for path, _, section in MENUS:
            parent = path.rpartition("/")[0]
            if parent:
                first = min(i for p, entry in entries.items() if p == path or p.startswith(path + "/")
                            for _, i, _, _ in entry)
                entries[parent].append((section, first, "menu", path))
        menus: dict[str, Any] = {}
        bar = self.menuBar()
        for path, title, _ in MENUS:
            parent = path.rpartition("/")[0]
            menus[path] = (menus[parent] if parent else bar).addMenu(title)
        for path, _, _ in MENUS:
            menu, last = menus[path], None
            for section, _, kind, name in sorted(entries[path]):
                if last is not None and section != last:
                    menu.addSeparator()
                last = section
                if kind == "action":
                    menu.addAction(named[name])
                else:  # a submenu: move it to its place
                    menu.addMenu(menus[name])

    def _build_toolbar(self) -> None:
        bar = self.addToolBar("Tools")
        bar.setObjectName("tools")
        bar.setMovable(False)
        placed = sorted((spec.toolbar[0], index, spec.id)
                        for index, spec in enumerate(ACTIONS) if spec.toolbar is not None)
        last = None
        for section, _, name in placed:
            if last is not None and section != last:
                bar.addSeparator()
            last = section
            bar.addAction(self.actions_by_name[name])
        bar.setToolButtonStyle(QtCore.Qt.ToolButtonStyle.ToolButtonTextOnly)

    def _sync_actions(self) -> None:
        self._syncing = True
        try:
            self._sync_actions_now()
        finally:
            self._syncing = False

    def _sync_actions_now(self) -> None:
        model, named = self.model, self.actions_by_name
        self.field_label.setText(self.field_status())
        named["undo"].setEnabled(model.can_undo)
        named["redo"].setEnabled(model.can_redo)
        named["reset_cage"].setEnabled(model.moved_vertices is not None)
        named["cancel"].setEnabled(self.computing)
        named["export_field"].setEnabled(model.field is not None and not model.field_stale)
        named["export_mesh"].setEnabled(model.mesh is not None)
        named["save_scene"].setEnabled(model.cage is not None)
        named["save_scene_as"].setEnabled(model.cage is not None)
        view = model.view
        for spec in ACTIONS:
            if spec.toggles is not None:
                _set_checked(named[spec.id], getattr(view, spec.toggles))
        if f"cmap_{view.cmap}" in named:
            _set_checked(named[f"cmap_{view.cmap}"], True)
        else:  # a colour map the menu does not list
            for action in self.action_groups["cmap"].actions():
                _set_checked(action, False)
        _set_checked(named[f"view_{view.mode}"], True)
        _set_checked(named[f"mesh_colouring_{view.mesh_colouring}"], True)
        _set_checked(named[f"up_{view.up}"], True)
        for name in ("isosurfaces", "up_x", "up_y", "up_z"):
            named[name].setEnabled(model.dim == 3)
        _set_checked(named[f"family_{model.family}"], True)
        _set_checked(named[f"mode_{self.tools.mode}"], True)
        title = "hcvis"
        if self.scene_path:
            title += f" - {os.path.basename(self.scene_path)}"
        self.setWindowTitle(title + (" *" if model.dirty else ""))


def _set_checked(action: QtGui.QAction, checked: bool) -> None:
    # Not blockSignals: an exclusive QActionGroup learns of the change through them.
    if action.isChecked() != checked:
        action.setChecked(checked)
