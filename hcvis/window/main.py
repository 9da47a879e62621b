"""The interactive window: draw a cage and a mesh, compute, drag handles.

:class:`MainWindow` is a Qt main window around a pyvistaqt ``QtInteractor``. It owns
one :class:`hcvis.model.Model` (the source of truth), draws it with
:class:`hcvis.scene.Scene` and edits it with the tools of :mod:`hcvis.widgets`
(drawing, picking and handles, which know nothing of Qt). Fields are computed off the
interface thread by a :class:`ComputeWorker` in a ``QThread``; progress shows in the
status bar and the computation can be cancelled.

Keys, menus and toolbar come from one table, :data:`hcvis.window.actions.ACTIONS` (the seed's
keys keep their meaning: 1-3 modes, 4 edges, 5 compute, 6 grid nodes; F1 lists them all).

The window's stateful parts are objects it owns, one idea a file, each handed what it
needs when it is made (napari's composition, not mixins that reach into each other):
:class:`hcvis.window.status.StatusBar` (the message line, the field summary, progress),
:class:`hcvis.window.compute.Computation` (worker, thread and their signals; level and
family), :class:`hcvis.window.files.FileCommands` (File menu and drops) and
:class:`hcvis.window.menus.Menus` (actions, menus, toolbar, check marks). What stays
here is the wiring: the plotter, scene and tools, the model's events (the menus, the
summary and the title follow them: :meth:`MainWindow.refresh`), the modes, view and
edit commands, the guard of every slot, closing, and :func:`run`.

:func:`run` opens the window (``hcvis``, ``hcvis gui``, ``hcvis demo``).
"""

from __future__ import annotations

import functools
import logging
import os
import sys
import warnings
from typing import Any, Callable

os.environ.setdefault("QT_API", "pyqt6")

from qtpy import QtCore, QtGui, QtWidgets  # noqa: E402
from qtpy.QtCore import Signal  # noqa: E402

from ..errors import HcvisInputError  # noqa: E402
from ..grid import INTERACTIVE_LEVEL  # noqa: E402
from ..model import EVENTS, Model  # noqa: E402
from ..view import parse_levels  # noqa: E402
from ..widgets import MODES, Tools, block_vtk_keys, plain_message, warnings_to_messages  # noqa: E402
from .actions import key_help, window_state  # noqa: E402
from .comparison import ComparisonWindow  # noqa: E402
from .compute import Computation  # noqa: E402
from .display import display_problem  # noqa: E402
from .poses import PosePanel  # noqa: E402
from .files import FileCommands  # noqa: E402
from .menus import Menus  # noqa: E402
from .status import StatusBar, field_summary  # noqa: E402
from .worker import ComputeWorker  # noqa: E402

log = logging.getLogger(__name__)

__all__ = ["ComparisonWindow", "ComputeWorker", "MainWindow", "SHORTCUTS", "display_problem", "run"]

#: Help > Keys: (keys, what they do), made from the actions table.
SHORTCUTS = key_help()


# -- the window ----------------------------------------------------------------------------
class MainWindow(QtWidgets.QMainWindow):
    """The hcvis window around one :class:`hcvis.model.Model`.

    Parameters
    ----------
    model : hcvis.model.Model, optional
        What to show and edit (an empty model when omitted).
    scene_path : str, keyword-only, optional
        The scene file the model came from (File > Save writes there).

    Attributes
    ----------
    model, plotter, scene, tools
        The source of truth, the view, its painter and the interaction tools.
    status : hcvis.window.status.StatusBar
    computation : hcvis.window.compute.Computation
    files : hcvis.window.files.FileCommands
    menus : hcvis.window.menus.Menus
    actions_by_name : dict of str to QAction
        The menus' actions, by row id of :data:`hcvis.window.actions.ACTIONS`.

    Signals
    -------
    compute_finished(outcome)
        After each computation: ``"ok"``, ``"cancelled"``, ``"failed"`` or
        ``"discarded"`` (the cage changed while it ran).
    """

    compute_finished = Signal(str)

    def __init__(self, model: Model | None = None, *, scene_path: str | None = None) -> None:
        super().__init__()
        from pyvistaqt import QtInteractor

        from ..scene import Scene

        self.model = model if model is not None else Model()
        self.confirm_close = True
        self.last_error: str | None = None
        #: Exceptions that reached a slot and were shown in a dialog (see guarded).
        self.slot_errors: list[BaseException] = []
        self.comparison_window: ComparisonWindow | None = None
        self.cage_dialog: Any = None
        self._camera_dim: int | None = None
        self._shut_down = False
        self._framed_on_show = False

        self.setWindowTitle("hcvis")
        # off_screen=False whatever pyvista.OFF_SCREEN says: an off-screen QtInteractor
        # has no interactor, so no handles and no picking
        self.plotter = QtInteractor(self, auto_update=False, off_screen=False)
        self.setCentralWidget(self.plotter)
        # pyvistaqt adds a dropped file as a raw actor behind the model's back: the
        # window takes drops instead (open_files).
        self.plotter.setAcceptDrops(False)
        self.setAcceptDrops(True)
        block_vtk_keys(self.plotter.iren.interactor)  # every key of the window is a Qt action
        # the parts, each handed what it needs (the status bar first: the tools talk)
        status_bar = self.statusBar()
        assert status_bar is not None  # (a QMainWindow makes its status bar when asked)
        self.status = StatusBar(status_bar, on_cancel=self.guarded(self.cancel_compute))
        self.scene = Scene(self.plotter, self.model)
        self.tools = Tools(self.plotter, self.model, on_message=self.status.show_message)
        self.tools.handles.on_drag_end = self._after_drag  # undo is possible now
        self.computation = Computation(self.model, self.tools, dialog_parent=self,
                                       say=self.status.show_message, guarded=self.guarded)
        # the window's own commands are looked up when called (a method replaced later,
        # as tests do, counts)
        self.files = FileCommands(
            self.model, self.tools, parent=self, say=self.status.show_message,
            error_dialog=lambda title, text: self.error_dialog(title, text),
            use_cage=lambda cage, **options: self.use_cage(cage, **options),
            cancel_compute=self.computation.cancel, compute_soon=self.computation.start_soon,
            reset_view=lambda: self.reset_view(), changed=lambda: self._after_edit(),
            may_leave=lambda: self.may_leave_the_scene(),
            scene_path=scene_path,
        )
        self.poses = PosePanel(self.model, guarded=self.guarded, parent=self,
                               error_dialog=lambda title, text: self.error_dialog(title, text))
        self.addDockWidget(QtCore.Qt.DockWidgetArea.RightDockWidgetArea, self.poses)
        self.menus = Menus(self, {"window": self, "files": self.files, "compute": self.computation,
                                  "poses": self.poses}, guarded=self.guarded)
        self.actions_by_name = self.menus.actions
        # the wiring: the status bar shows the computation, everything follows the model
        computation = self.computation
        computation.started.connect(self.status.start_progress)
        computation.progressed.connect(self.status.show_progress)
        computation.cancelling.connect(self.status.show_cancelling)
        computation.finished.connect(self._on_compute_finished)
        computation.started.connect(lambda _level: self.refresh())
        self.status.message_shown.connect(lambda _text: self._show_summary())
        for name in EVENTS:
            self.model.on(name, self._on_model_event)
        self.reset_view()
        self.refresh()
        self.plotter.setFocus()

    # -- following the model and the parts ---------------------------------------------
    def refresh(self) -> None:
        """Make the menus' check marks and enabled states, the field summary and the
        title follow the model, the tools and the computation."""
        model = self.model
        self.menus.sync(window_state(model, mode=self.tools.mode,
                                     computing=self.computation.running))
        self._show_summary()
        title = "hcvis"
        if self.files.scene_path:
            title += f" - {os.path.basename(self.files.scene_path)}"
        self.setWindowTitle(title + (" *" if model.dirty else ""))

    def _show_summary(self) -> None:
        self.status.set_summary(field_summary(
            self.model, drawing_problem=self.tools.drawing.problem,
            computing_level=self.computation.level,
        ))

    def _on_model_event(self, event: Any) -> None:
        if event.type == "moved" and self.model.dragging:
            return  # nothing in the menus changes during a drag: updated when it ends
        if event.type == "cage" and self._camera_dim != self.model.dim:
            self.reset_view()
        self.refresh()

    def _on_compute_finished(self, outcome: str) -> None:
        self.status.end_progress()
        self.refresh()
        self.plotter.render()
        self.compute_finished.emit(outcome)

    # -- the window's commands, for scripts and tests (the parts do the work) -----------
    @property
    def scene_path(self) -> str | None:
        """The scene file File > Save writes to."""
        return self.files.scene_path

    def show_message(self, text: str) -> None:
        """Show one line in the status bar (cut with "..." if the window is too narrow)."""
        self.status.show_message(text)

    def status_message(self) -> str:
        """The status bar's message, whole (what :meth:`show_message` was given last)."""
        return self.status.message()

    @property
    def computing(self) -> bool:
        return self.computation.running

    def compute(self) -> bool:
        """Start computing the field (key 5): :meth:`Computation.start`."""
        return self.computation.start()

    def cancel_compute(self) -> None:
        self.computation.cancel()

    def wait_for_compute(self, timeout_ms: int = 120_000) -> bool:
        return self.computation.wait(timeout_ms)

    def set_level(self, level: int) -> None:
        self.computation.set_level(level)

    def open_cage(self, path: str, *, compute: bool = True) -> bool:
        return self.files.open_cage(path, compute=compute)

    def open_mesh(self, path: str) -> bool:
        return self.files.open_mesh(path)

    def open_scene(self, path: str, *, compute: bool = True) -> bool:
        return self.files.open_scene(path, compute=compute)

    def open_files(self, paths: list[str]) -> bool:
        return self.files.open_files(paths)

    def save_scene(self) -> bool:
        return self.files.save_scene()

    def write_scene(self, path: str) -> bool:
        return self.files.write_scene(path)

    def export_field(self, path: str) -> bool:
        return self.files.export_field(path)

    def export_deformed_mesh(self, path: str) -> bool:
        return self.files.export_deformed_mesh(path)

    def save_screenshot(self, path: str) -> None:
        self.files.save_screenshot(path)

    def dragEnterEvent(self, event: QtGui.QDragEnterEvent) -> None:  # noqa: N802
        if event.mimeData().hasUrls():
            event.acceptProposedAction()

    def dropEvent(self, event: QtGui.QDropEvent) -> None:  # noqa: N802
        paths = [url.toLocalFile() for url in event.mimeData().urls() if url.isLocalFile()]
        if paths:
            event.acceptProposedAction()
            self.guarded(self.files.open_files)(paths)

    # -- the one guard of every slot --------------------------------------------------
    def guarded(self, slot: Callable[..., Any]) -> Callable[..., Any]:
        """``slot`` wrapped so that an exception becomes an error dialog.

        PyQt aborts the whole process (exit 134) on an exception that leaves a slot;
        every slot the window connects (actions, buttons, the worker's signals, drops)
        goes through this one guard instead.
        """

        @functools.wraps(slot)
        def run_guarded(*args: Any) -> Any:
            try:
                with warnings.catch_warnings(record=True) as caught:
                    warnings.simplefilter("always")
                    result = slot(*args)
            except Exception as exc:  # noqa: BLE001 - the guard's whole point
                self.slot_failed(exc)
                return None
            self._tell_warnings(caught)
            return result

        return run_guarded

    def _tell_warnings(self, caught: list[warnings.WarningMessage]) -> None:
        """No warning reaches the terminal: hcvis's own (a mesh partly outside the cage)
        are status messages, other packages' are logged."""
        for warning in caught:
            if issubclass(warning.category, UserWarning):
                self.show_message(plain_message(str(warning.message)))
            else:
                log.info("%s: %s", warning.category.__name__, warning.message)

    def slot_failed(self, exc: BaseException) -> None:
        """Show an exception that reached a slot (logged with its traceback, kept in
        :attr:`slot_errors`) in a message box that does not block the event loop."""
        log.error("a window command failed", exc_info=exc)
        self.slot_errors.append(exc)
        if isinstance(exc, OSError) and exc.strerror:
            where = exc.filename
            text = f"{where}: {exc.strerror}" if where else exc.strerror
        elif isinstance(exc, HcvisInputError):
            text = str(exc)
        else:
            text = f"{type(exc).__name__}: {exc} (a bug in hcvis: the window goes on)"
        try:
            self.last_error = text = plain_message(text)
            box = QtWidgets.QMessageBox(
                QtWidgets.QMessageBox.Icon.Critical, "Something went wrong", text,
                QtWidgets.QMessageBox.StandardButton.Ok, self,
            )
            box.setAttribute(QtCore.Qt.WidgetAttribute.WA_DeleteOnClose)
            box.open()  # window-modal, and the event loop goes on
        except Exception:  # noqa: BLE001 - never throw from the guard itself
            log.exception("could not show the error dialog")

    # -- modes and view -------------------------------------------------------------
    def set_mode(self, mode: str) -> None:
        """Switch to one of :data:`hcvis.widgets.MODES` (keys 1, 2, 3)."""
        if mode not in MODES:
            raise ValueError(f"unknown mode {mode!r}")
        self.tools.set_mode(mode)
        self.refresh()

    def _set_view(self, **changes: Any) -> None:
        try:
            self.model.set_view(**changes)
        except HcvisInputError as exc:
            self.show_message(str(exc))
        self.refresh()
        self.plotter.render()

    def toggle_edges(self, on: bool) -> None:
        self._set_view(show_edges=bool(on))
        self.show_message(f"edges {'shown' if on else 'hidden'} (4)")

    def toggle_labels(self, on: bool) -> None:
        self._set_view(show_labels=bool(on))
        self.show_message(
            "grid nodes by label: grey outside, orange next to the cage, blue inside (6)"
            if on else "grid nodes hidden (6)"
        )

    def set_view_choice(self, name: str, value: Any) -> None:
        """Set one view setting from a menu choice (colour map, colour by)."""
        self._set_view(**{name: value})

    def step_vertex(self, step: int) -> None:
        """Show the next (+1) or previous (-1) vertex's coordinate."""
        if self.model.cage is None:
            self.show_message("no cage yet: [ and ] step through its vertices")
            return
        n = self.model.cage.n_vertices
        self._set_view(selected_vertex=(self.model.view.selected_vertex + step) % n)
        self.show_message(f"showing vertex {self.model.view.selected_vertex} of 0 to {n - 1} "
                          "([ and ] step)")

    def frame_view(self) -> None:
        """View > Reset view (R): frame the whole cage and mesh, and say so."""
        self.reset_view()
        self.show_message("view reset: the whole cage and mesh (R)")

    def set_viewpoint(self, viewpoint: str) -> None:
        """Look from ``viewpoint`` (View > Viewpoint, the keypad's keys as Blender's): the
        view's azimuth and elevation back to 0; the same viewpoint again frames it anew."""
        if self.model.dim != 3:
            self.show_message("viewpoints are for 3D cages")
            return
        view = self.model.view
        if (view.viewpoint, view.azimuth, view.elevation) == (viewpoint, 0.0, 0.0):
            self.reset_view()
        else:
            self._set_view(viewpoint=viewpoint, azimuth=0.0, elevation=0.0)
        self.show_message(f"seen from the {viewpoint} (R frames it again)")

    def ask_vertex_number(self) -> None:
        """Select a cage vertex by its number (View > Select vertex by number...)."""
        cage = self.model.cage
        if cage is None:
            self.show_message("draw or open a cage first (key 2, or File > Open cage)")
            return
        index, ok = QtWidgets.QInputDialog.getInt(
            self, "Select vertex", f"Cage vertex (0 to {cage.n_vertices - 1}):",
            self.model.view.selected_vertex, 0, cage.n_vertices - 1,
        )
        if ok:
            self._set_view(selected_vertex=int(index))
            self.show_message(f"vertex {index} selected (N shows the vertex numbers)")

    def reset_view(self) -> None:
        """Look at the whole cage and mesh (key R): the scene's framing, as off screen."""
        self._camera_dim = self.model.dim
        self.scene.reset_camera()
        self.plotter.render()

    # -- editing --------------------------------------------------------------------
    def model_undo(self) -> None:
        if self.model.can_undo:
            self.model.undo()
            self.show_message("undone (Ctrl+Shift+Z redoes it)")
        self._after_edit()

    def model_redo(self) -> None:
        if self.model.can_redo:
            self.model.redo()
            self.show_message("redone")
        self._after_edit()

    def reset_cage(self) -> None:
        if self.model.cage is not None:
            self.model.reset_moved()
        self._after_edit()

    def tools_remove_last(self) -> None:
        drawing = self.tools.drawing
        if drawing.kind is None or not len(drawing.points):
            self.show_message("nothing drawn to remove: Backspace removes the last vertex "
                              "placed with 1 or 2")
        else:
            drawing.remove_last()
            left = len(drawing.points)
            self.show_message(f"removed the last vertex drawn ({left} left)")
        self._after_edit()

    def escape(self) -> None:
        """Esc: cancel the computation, or the drawing (back to before it), or say so."""
        if self.computation.running:
            self.computation.cancel()
        elif self.tools.drawing.cancel():
            self.tools.set_mode("handles")
            self.show_message("drawing cancelled (Esc): the cage and the mesh are as before it")
        else:
            self.show_message("nothing to cancel: Esc stops a computation or a drawing")
        self._after_edit()

    def _after_drag(self) -> None:
        self.refresh()
        if self.model.can_undo:
            self.show_message(f"moved vertex {self.model.view.selected_vertex} "
                              "(Ctrl+Z undoes the drag, Reset cage puts every handle back)")

    def discard_drawing(self) -> None:
        self.tools.drawing.discard()
        if self.tools.mode != "handles":
            self.tools.set_mode(self.tools.mode)
        self._after_edit()

    def _after_edit(self) -> None:
        self.refresh()
        self.plotter.render()

    # -- view dialogs ---------------------------------------------------------------
    def ask_isosurfaces(self) -> None:
        """View > Isosurfaces: a count or values of the selected coordinate (3D)."""
        current = self.model.view.isosurfaces
        text, ok = QtWidgets.QInputDialog.getText(
            self, "Isosurfaces",
            "Isosurfaces instead of the slices: a count (spread over the colour range),\n"
            "values between 0 and 1 (0.05, 0.1, 0.2), or 0 for the slices:",
            text=str(current) if isinstance(current, int) else ", ".join(f"{v:g}" for v in current),
        )
        if not ok:
            return
        try:
            setting = parse_levels(text, what="isosurfaces")
            self.model.set_view(isosurfaces=setting)
        except HcvisInputError as exc:
            self.error_dialog("Isosurfaces", str(exc))
            return
        self.show_message("slices" if not setting else f"isosurfaces: {text.strip()}")
        self.refresh()
        self.plotter.render()

    def ask_isolines(self) -> None:
        current = self.model.view.isolines
        count, ok = QtWidgets.QInputDialog.getInt(
            self, "Isolines", "Number of isolines (0 for none):",
            current if isinstance(current, int) else len(current), 0, 100,
        )
        if ok:
            self._set_view(isolines=count)

    # -- other windows and dialogs ------------------------------------------------
    def open_comparison(self, families: "tuple[str, ...] | None" = None) -> "ComparisonWindow | None":
        """Open (or raise) the side-by-side window: two or three coordinate families
        (default harmonic beside mean value; ``families`` names them, left to right),
        for a 2D or a 3D cage.

        It follows this window's model: drag a handle here and every side moves.
        """
        from ..compare import check_families

        model = self.model
        if model.cage is None:
            self.show_message("draw or open a cage first (key 2, or File > Open cage)")
            return None
        try:
            families = check_families(families)
        except HcvisInputError as exc:
            self.error_dialog("Cannot compare families", str(exc))
            return None
        window = self.comparison_window
        if window is not None and not window.closed and window.families != families:
            window.close()  # another choice of families: a new window
        if window is None or window.closed or window.families != families:
            try:
                window = ComparisonWindow(model, parent=self, families=families)
            except HcvisInputError as exc:
                self.error_dialog("Cannot compare families", str(exc))
                return None
            self.comparison_window = window
        window.show()
        window.raise_()
        window.refresh()
        return window

    def error_dialog(self, title: str, text: str) -> None:
        """Tell the user what went wrong (a modal message box)."""
        self.last_error = text
        QtWidgets.QMessageBox.critical(self, title, text)

    def ask_make_cage(self) -> None:
        """Cage > Make cage around mesh...: the dialog (hcvis/cage_dialog.py)."""
        from .cage_dialog import MakeCageDialog

        if self.model.mesh is None:
            self.error_dialog("No mesh", "Open a mesh first (File > Open mesh...)")
            return
        try:
            self.cage_dialog = MakeCageDialog(self, self.model.mesh)
        except HcvisInputError as exc:
            self.error_dialog("Cannot make a cage", str(exc))
            return
        self.cage_dialog.accepted.connect(lambda: self.use_cage(self.cage_dialog.cage))
        self.cage_dialog.open()

    def use_cage(self, cage, *, compute: bool = True, message: str | None = None) -> None:
        """Make ``cage`` the rest cage (one undo step), show vertex 0 and compute."""
        if cage is None:
            return
        self.computation.cancel()
        self.tools.drawing.discard()
        self.tools.set_mode("handles")
        if self.model.cage is not None:
            self.model.select_vertex(0)
        note = ""
        self.model.begin_step()  # one undo step, the mesh it removes included
        try:
            with warnings_to_messages(self.show_message):
                if not self.model.mesh_fits(cage.dim):
                    self.model.set_mesh(None)
                    note = f"; the mesh was removed: it does not fit a {cage.dim}D cage (Ctrl+Z)"
                self.model.set_cage(cage)
        finally:
            self.model.end_step()
        self.reset_view()
        if compute:
            self.computation.start_soon()
        self.show_message(
            (message or f"made a cage of {cage.n_vertices} vertices around the mesh") + note
        )

    # -- help -----------------------------------------------------------------------
    def show_keys(self) -> None:
        rows = "".join(f"<tr><td><b>{k}</b>&nbsp;&nbsp;</td><td>{v}</td></tr>" for k, v in key_help())
        QtWidgets.QMessageBox.information(self, "hcvis keys", f"<table>{rows}</table>")

    def show_about(self) -> None:
        from .. import __version__

        QtWidgets.QMessageBox.about(
            self, "About hcvis",
            f"hcvis {__version__}: harmonic coordinates for cage-based deformation "
            "(DeRose & Meyer 2006; Joshi et al. 2007).",
        )

    # -- showing and closing ---------------------------------------------------------
    def showEvent(self, event: QtGui.QShowEvent) -> None:  # noqa: N802 (Qt's name)
        """Frame the view again once the window first shows at its real size.

        The framing made in ``__init__`` used the plotter's size before the window was
        laid out (the 3D camera then stood too far, the 2D picture sat off centre)."""
        super().showEvent(event)
        if not self._framed_on_show:
            self._framed_on_show = True
            QtCore.QTimer.singleShot(0, self.guarded(self._frame_first_view))

    def _frame_first_view(self) -> None:
        if not self._shut_down:
            self.reset_view()

    def may_leave_the_scene(self) -> bool:
        """Ask to save unsaved changes first (Quit, File > New); False: the user cancelled,
        or saving failed."""
        if not (self.confirm_close and self.model.dirty):
            return True
        answer = QtWidgets.QMessageBox.question(
            self, "Unsaved changes", "The scene has unsaved changes. Save it first?",
            QtWidgets.QMessageBox.StandardButton.Save
            | QtWidgets.QMessageBox.StandardButton.Discard
            | QtWidgets.QMessageBox.StandardButton.Cancel,
            QtWidgets.QMessageBox.StandardButton.Save,
        )
        return not (answer == QtWidgets.QMessageBox.StandardButton.Cancel or (
            answer == QtWidgets.QMessageBox.StandardButton.Save and not self.save_scene()
        ))

    def closeEvent(self, event: QtGui.QCloseEvent) -> None:  # noqa: N802 (Qt's name)
        if not self.may_leave_the_scene():
            event.ignore()
            return
        self.shutdown()
        event.accept()

    def shutdown(self) -> None:
        """Stop the computation, let go of the model and close the plotter."""
        if self._shut_down:
            return
        self._shut_down = True
        self.computation.stop()
        self.poses.close_panel()
        self.model.disconnect(self)
        window = self.comparison_window
        if window is not None and not window.closed:
            window.close()
        self.tools.close()
        self.scene.detach()  # the model stops calling the painter of a closed plotter
        self.plotter.close()


def _route_uncaught_exceptions_to(window: MainWindow) -> None:
    """Last resort behind :meth:`MainWindow.guarded`: an exception that still reaches
    Qt's event loop (a callback the window did not connect itself) becomes the window's
    error dialog. PyQt aborts the process (exit 134) only while ``sys.excepthook`` is
    Python's own."""
    previous = sys.excepthook

    def hook(kind: type[BaseException], value: BaseException, traceback: Any) -> None:
        if issubclass(kind, Exception) and not window._shut_down:
            window.slot_failed(value)
        else:
            previous(kind, value, traceback)

    sys.excepthook = hook


# -- entry point -----------------------------------------------------------------------------
def example_model(name: str = "figure", *, level: int | None = None) -> Model:
    """A model of a built-in example (``hcvis.examples``): cage and mesh, not computed."""
    from .. import examples

    example = examples.load(name)
    model = Model(example.cage, example.mesh, level=level or INTERACTIVE_LEVEL)
    model.dirty = False
    return model


def run(
    model: Model | None = None,
    *,
    screenshot: str | os.PathLike[str] | None = None,
    scene_path: str | None = None,
    size: tuple[int, int] = (1200, 800),
    make_cage: bool = False,
) -> int:
    """Open the window on ``model`` (the built-in "figure" example when ``None``).

    A model with a cage and no current field is computed straight away.

    Parameters
    ----------
    model : hcvis.model.Model, optional
    screenshot : path, keyword-only, optional
        Render once (after computing), save a PNG picture of the window there, exit.
    scene_path : str, keyword-only, optional
        The scene file ``model`` was read from (File > Save writes there).
    size : (width, height), keyword-only
        Window size in pixels.
    make_cage : bool, keyword-only
        Open Cage > Make cage around mesh... as soon as the window shows.

    Returns
    -------
    int: the exit status (0, or 1 when the screenshot's computation failed).

    Raises
    ------
    hcvis.HcvisInputError
        When there is no display to open the window on.
    """
    problem = display_problem()
    if problem is not None:
        raise HcvisInputError(problem)
    if model is None:
        model = example_model()
    app = QtWidgets.QApplication.instance() or QtWidgets.QApplication([sys.argv[0] or "hcvis"])
    app.setApplicationName("hcvis")
    window = MainWindow(model, scene_path=scene_path)
    _route_uncaught_exceptions_to(window)
    window.resize(*size)
    window.show()
    if model.cage is not None and model.field_stale:
        window.compute()
    if make_cage:
        QtCore.QTimer.singleShot(0, window.ask_make_cage)
    if screenshot is None:
        return int(app.exec())
    status: dict[str, Any] = {"code": 0, "error": None}

    def finish(outcome: str = "ok") -> None:
        try:
            if outcome != "ok":
                print(f"hcvis gui: computing failed: {window.computation.last_error or outcome}",
                      file=sys.stderr)
                status["code"] = 1
            window.save_screenshot(os.fspath(screenshot))
        except BaseException as exc:  # re-raised after the event loop
            status["error"] = exc
        window.confirm_close = False
        window.close()
        app.quit()

    if window.computing:
        window.compute_finished.connect(finish)
    else:
        QtCore.QTimer.singleShot(0, finish)
    app.exec()
    if status["error"] is not None:
        raise status["error"]
    return int(status["code"])
