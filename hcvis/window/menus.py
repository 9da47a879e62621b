"""The window's menus, toolbar and shortcuts, made from the actions table, with their
check marks and enabled states following a :class:`hcvis.window.actions.WindowState`.

:class:`Menus` is a part the main window owns: one ``QAction`` per row of
:data:`hcvis.window.actions.ACTIONS`, whose slot calls the row's callback on the part
of the window the row names (its ``target``), behind the ``guarded`` it is handed;
placed in the menus of :data:`hcvis.window.actions.MENUS` and on the toolbar.
:meth:`Menus.sync` sets every check mark and enabled state from a window state (not a
user's choice: no slot runs). It knows nothing else of the window.
"""

from __future__ import annotations

import os
from typing import Any, Callable, Mapping

os.environ.setdefault("QT_API", "pyqt6")

from qtpy import QtCore, QtGui, QtWidgets  # noqa: E402

from .actions import ACTIONS, GROUPS, MENUS, TARGETS, Action, WindowState  # noqa: E402

__all__ = ["Menus"]


class Menus:
    """The QActions, menus and toolbar of a main window, made from the actions table.

    Parameters
    ----------
    window : QtWidgets.QMainWindow
        Where the menu bar, the toolbar and the window-wide shortcuts go.
    targets : mapping of str to object
        The object each :data:`hcvis.window.actions.TARGETS` name stands for; a row's
        callback is looked up on its target when the action runs (a method replaced
        later counts).
    guarded : callable, keyword-only
        ``guarded(slot)`` wraps every slot (an exception becomes a dialog).
    actions : tuple of Action, keyword-only

    Attributes
    ----------
    actions : dict of str to QtGui.QAction
        By row id.
    groups : dict of str to QtGui.QActionGroup
        The exclusive groups, by name.
    """

    def __init__(
        self,
        window: QtWidgets.QMainWindow,
        targets: Mapping[str, Any],
        *,
        guarded: Callable[[Callable[..., Any]], Callable[..., Any]],
        actions: tuple[Action, ...] = ACTIONS,
    ) -> None:
        unknown = sorted({spec.target for spec in actions} - set(targets))
        if unknown or set(targets) - set(TARGETS):
            raise ValueError(f"the actions' targets are {', '.join(TARGETS)}; got {unknown or sorted(targets)}")
        self.window = window
        self.targets = dict(targets)
        self.guarded = guarded
        self.specs = actions
        self.actions: dict[str, QtGui.QAction] = {}
        self.groups: dict[str, QtGui.QActionGroup] = {}
        self._syncing = False
        for spec in actions:
            action = self._make_action(spec)
            if spec.group is not None:
                if spec.group not in self.groups:
                    self.groups[spec.group] = QtGui.QActionGroup(window)
                self.groups[spec.group].addAction(action)
            self.actions[spec.id] = action
        self._build_menus()
        self._build_toolbar()

    # -- building -------------------------------------------------------------------
    def _make_action(self, spec: Action) -> QtGui.QAction:
        """The QAction of one row of the actions table."""
        action = QtGui.QAction(spec.title, self.window)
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
        slot = self.guarded(self._slot(spec))
        if spec.checkable:
            # sync sets check marks to follow the window's state: not a user's choice
            action.toggled.connect(lambda checked, slot=slot: None if self._syncing else slot(checked))
        else:
            action.triggered.connect(slot)
        self.window.addAction(action)  # shortcuts work whatever has the focus
        return action

    def _slot(self, spec: Action) -> Callable[..., None]:
        """What the row does when it is triggered (or checked)."""
        target = spec.target

        def call(*args: Any) -> Any:
            # looked up when called: a method replaced later counts
            return getattr(self.targets[target], spec.callback)(*args)  # type: ignore[arg-type]

        if spec.group is not None:
            def choose(checked: bool) -> None:
                if checked:
                    call(*spec.args)
            return choose
        if spec.toggles is not None:
            if spec.callback is not None:
                return call
            toggles = spec.toggles

            def toggle(checked: bool) -> None:
                self.targets[target].set_view_choice(toggles, bool(checked))
            return toggle

        def run(_checked: bool = False) -> None:
            call(*spec.args)
        return run

    def _build_menus(self) -> None:
        """The menu bar from :data:`hcvis.window.actions.MENUS` and the actions' places."""
        entries: dict[str, list[tuple[int, int, str, str]]] = {path: [] for path, _, _ in MENUS}
        for index, spec in enumerate(self.specs):
            for place in spec.menus:
                entries[place.menu].append((place.section, index, "action", spec.id))
        for path, _, section in MENUS:
            parent = path.rpartition("/")[0]
            if parent:
                first = min(i for p, entry in entries.items() if p == path or p.startswith(path + "/")
                            for _, i, _, _ in entry)
                entries[parent].append((section, first, "menu", path))
        menus: dict[str, Any] = {}
        bar = self.window.menuBar()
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
                    menu.addAction(self.actions[name])
                else:  # a submenu: move it to its place
                    menu.addMenu(menus[name])

    def _build_toolbar(self) -> None:
        bar = self.window.addToolBar("Tools")
        bar.setObjectName("tools")
        bar.setMovable(False)
        placed = sorted((spec.toolbar[0], index, spec.id)
                        for index, spec in enumerate(self.specs) if spec.toolbar is not None)
        last = None
        for section, _, name in placed:
            if last is not None and section != last:
                bar.addSeparator()
            last = section
            bar.addAction(self.actions[name])
        bar.setToolButtonStyle(QtCore.Qt.ToolButtonStyle.ToolButtonTextOnly)

    # -- following the window's state ---------------------------------------------------
    def sync(self, state: WindowState) -> None:
        """Set every action's enabled state and check mark from ``state``."""
        self._syncing = True
        try:
            for spec in self.specs:
                action = self.actions[spec.id]
                if spec.enabled is not None:
                    action.setEnabled(bool(getattr(state, spec.enabled)))
                if spec.toggles is not None:
                    _set_checked(action, bool(getattr(state.view, spec.toggles)))
                elif spec.group is not None:
                    # a value no row lists (a colour map of a scene file): none checked
                    _set_checked(action, state.value(GROUPS[spec.group]) == spec.args[-1])
        finally:
            self._syncing = False


def _set_checked(action: QtGui.QAction, checked: bool) -> None:
    # Not blockSignals: an exclusive QActionGroup learns of the change through them.
    if action.isChecked() != checked:
        action.setChecked(checked)
