"""The window's File menu: open, save and export, each with its file dialog and its
error dialog.

:class:`FileCommands` is a part the main window owns: it reads files into the model and
writes the model out, and keeps the scene file's path. A file that cannot be read or
written shows a dialog saying why and changes nothing. It is handed the model, the tools,
the widget its dialogs belong to (and whose picture a screenshot is), and the window's
commands it needs (message line, error dialog, taking a new cage, stopping and starting
the computation, framing the view, following a change).
"""

from __future__ import annotations

import os
import warnings

os.environ.setdefault("QT_API", "pyqt6")

from typing import TYPE_CHECKING, Any, Callable  # noqa: E402

from qtpy import QtCore, QtGui, QtWidgets  # noqa: E402

from ..errors import HcvisInputError  # noqa: E402
from ..widgets import plain_message, warnings_to_messages  # noqa: E402

if TYPE_CHECKING:  # pragma: no cover
    from ..model import Model
    from ..widgets import Tools

__all__ = ["FILE_FILTERS", "FileCommands"]

FILE_FILTERS = {
    "cage": "Cages (*.csv *.txt *.json *.vtp *.vtk *.obj *.ply *.stl);;All files (*)",
    "mesh": "Meshes (*.vtp *.vtk *.vtu *.obj *.ply *.stl *.csv *.txt *.json);;All files (*)",
    "scene": "hcvis scenes (*.json);;All files (*)",
    "field": "VTK image (*.vti)",
    "deformed": "Meshes (*.vtp *.vtk *.vtu *.obj *.ply *.stl *.csv *.txt *.json)",
    "png": "PNG pictures (*.png)",
}


class FileCommands:
    """File > Open, Save, Export of the main window; files dropped on it.

    Parameters
    ----------
    model : hcvis.model.Model
    tools : hcvis.widgets.Tools
    parent : QtWidgets.QWidget, keyword-only
        The widget the file dialogs belong to, and the one a screenshot shows.
    say : callable, keyword-only
        ``say(text)``: one status line.
    error_dialog : callable, keyword-only
        ``error_dialog(title, text)``: tell the user what went wrong.
    use_cage : callable, keyword-only
        ``use_cage(cage, compute=..., message=...)``: make a cage the rest cage.
    cancel_compute, compute_soon : callable, keyword-only
        Stop the running computation (before a scene is opened); compute the current
        cage's field, now or after the running one (after).
    reset_view : callable, keyword-only
        Frame the view (after a scene is opened).
    may_leave : callable, keyword-only
        ``may_leave()``: False when the user keeps the scene (unsaved changes, File > New).
    changed : callable, keyword-only
        The window follows a change the model's events do not tell (the scene was
        saved: the title loses its star) and redraws.
    scene_path : str, keyword-only, optional
        The scene file the model came from (Save writes there).
    """

    def __init__(
        self,
        model: "Model",
        tools: "Tools",
        *,
        parent: QtWidgets.QWidget,
        say: Callable[[str], None],
        error_dialog: Callable[[str, str], None],
        use_cage: Callable[..., None],
        cancel_compute: Callable[[], None],
        compute_soon: Callable[[], None],
        reset_view: Callable[[], None],
        changed: Callable[[], None],
        may_leave: Callable[[], bool],
        scene_path: str | None = None,
    ) -> None:
        self.model = model
        self.tools = tools
        self.parent = parent
        self.say = say
        self.error_dialog = error_dialog
        self.use_cage = use_cage
        self.cancel_compute = cancel_compute
        self.compute_soon = compute_soon
        self.reset_view = reset_view
        self.changed = changed
        self.may_leave = may_leave
        self.scene_path = scene_path

    def _ask_path(self, title: str, kind: str, *, save: bool = False) -> str | None:
        folder = os.path.dirname(self.scene_path) if self.scene_path else os.getcwd()
        ask = QtWidgets.QFileDialog.getSaveFileName if save else QtWidgets.QFileDialog.getOpenFileName
        path, _ = ask(self.parent, title, folder, FILE_FILTERS[kind])
        return path or None

    def new_scene(self) -> bool:
        """File > New: an empty scene (unsaved changes asked about first; one undo step,
        Ctrl+Z brings the old scene back)."""
        if not self.may_leave():
            return False
        self.cancel_compute()
        self.tools.drawing.discard()
        self.tools.set_mode("handles")
        self.model.clear()
        self.scene_path = None
        self.say("new scene: press 2 and click to draw a cage, or open files (File menu); "
                 "Ctrl+Z brings the old scene back")
        self.changed()
        return True

    def ask_open_posed(self) -> None:
        path = self._ask_path("Open a posed cage (the same vertices, in the same order)", "cage")
        if path:
            self.open_posed(path)

    def open_posed(self, path: str) -> bool:
        """File > Open posed cage...: pose the current cage as the file's vertices, matched
        by vertex order (one undo step); a file that does not match changes nothing."""
        from ..io import read_moved_cage

        if self.model.cage is None:
            self.say("no cage to pose: open or draw a cage first")
            return False
        try:
            moved = read_moved_cage(path, self.model.cage)
        except (HcvisInputError, OSError) as exc:
            self.error_dialog("Cannot open the posed cage", _reason(exc, path))
            return False
        self.model.set_moved(moved)
        self.say(f"posed the cage as {os.path.basename(path)} (Ctrl+Z undoes it)")
        self.changed()
        return True

    def ask_open_cage(self) -> None:
        path = self._ask_path("Open a cage", "cage")
        if path:
            self.open_cage(path)

    def ask_open_mesh(self) -> None:
        path = self._ask_path("Open a mesh", "mesh")
        if path:
            self.open_mesh(path)

    def ask_open_scene(self) -> None:
        path = self._ask_path("Open a scene", "scene")
        if path:
            self.open_scene(path)

    def open_cage(self, path: str, *, compute: bool = True) -> bool:
        """Read a cage file and use it; a bad file shows a dialog and changes nothing."""
        from ..io import read_cage

        try:
            cage = read_cage(path)
        except (HcvisInputError, OSError) as exc:
            self.error_dialog("Cannot open the cage", _reason(exc, path))
            return False
        self.use_cage(cage, compute=compute,
                      message=f"opened cage {os.path.basename(path)} ({cage.n_vertices} vertices)")
        return True

    def open_mesh(self, path: str) -> bool:
        """Read a mesh file and deform it; a bad file shows a dialog and changes nothing."""
        from ..io import read_mesh

        try:
            mesh = read_mesh(path)
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always", UserWarning)
                self.model.set_mesh(mesh, path=os.path.abspath(path))  # checks that it fits
            # said once it is open (when it is not, the dialog says why, and only that)
            self.say(f"opened mesh {os.path.basename(path)} ({mesh.n_points} points)")
            for warning in caught:  # points outside the cage
                self.say(plain_message(str(warning.message)))
        except (HcvisInputError, OSError) as exc:
            self.error_dialog("Cannot open the mesh", _reason(exc, path))
            return False
        self.changed()
        return True

    def open_scene(self, path: str, *, compute: bool = True) -> bool:
        """Read a scene file and show it; a bad file shows a dialog and changes nothing."""
        from ..io import read_scene

        try:
            scene_file = read_scene(path)
        except (HcvisInputError, OSError) as exc:
            self.error_dialog("Cannot open the scene", _reason(exc, path))
            return False
        self.cancel_compute()
        self.tools.drawing.discard()
        self.tools.set_mode("handles")
        try:
            with warnings_to_messages(self.say):
                self.model.load_scene_file(scene_file)
        except HcvisInputError as exc:  # a bad view setting: the model is unchanged
            self.error_dialog("Cannot open the scene", _reason(exc, path))
            return False
        self.scene_path = os.path.abspath(path)
        self.reset_view()
        self.say(f"opened scene {os.path.basename(path)}")
        self.changed()
        if compute:
            self.compute_soon()
        return True

    def open_files(self, paths: list[str]) -> bool:
        """Open dropped files: a scene, or a cage, or a cage and then a mesh."""
        from ..io import is_scene_file

        paths = [os.fspath(p) for p in paths]
        if len(paths) == 1 and is_scene_file(paths[0]):
            return self.open_scene(paths[0])
        if len(paths) not in (1, 2):
            self.error_dialog(
                "Cannot open these files", "drop a scene, a cage, or a cage and a mesh"
            )
            return False
        if not self.open_cage(paths[0], compute=len(paths) == 1):
            return False
        if len(paths) == 2:
            if not self.open_mesh(paths[1]):
                return False
            self.compute_soon()
        return True

    def save_scene(self) -> bool:
        """Save to the current scene file (ask for one the first time)."""
        if self.scene_path is None:
            return self.ask_save_scene_as()
        return self.write_scene(self.scene_path)

    def ask_save_scene_as(self) -> bool:
        path = self._ask_path("Save the scene", "scene", save=True)
        if not path:
            return False
        if not os.path.splitext(path)[1]:
            path += ".json"
        return self.write_scene(path)

    def write_scene(self, path: str) -> bool:
        """Write the model to the scene file ``path`` (JSON, atomic)."""
        from ..io import write_scene

        if self.model.cage is None:
            self.say("nothing to save: there is no cage")
            return False
        try:
            write_scene(path, self.model.to_scene_file())
        except (HcvisInputError, OSError) as exc:
            self.error_dialog("Cannot save the scene", _reason(exc, path))
            return False
        self.model.mark_saved()
        self.scene_path = os.path.abspath(path)
        self.say(f"saved {path}")
        self.changed()
        return True

    def ask_export_field(self) -> None:
        path = self._ask_path("Export the field", "field", save=True)
        if path:
            self.export_field(path if path.lower().endswith(".vti") else path + ".vti")

    def export_field(self, path: str) -> bool:
        field = self.model.field
        if field is None or self.model.field_stale:
            self.say("no current field to export: press 5 first")
            return False
        try:
            field.save(path)
        except (HcvisInputError, OSError) as exc:
            self.error_dialog("Cannot export the field", _reason(exc, path))
            return False
        self.say(f"saved the field to {path}")
        return True

    def ask_export_mesh(self) -> None:
        path = self._ask_path("Export the deformed mesh", "deformed", save=True)
        if path:
            self.export_deformed_mesh(path if os.path.splitext(path)[1] else path + ".vtp")

    def export_deformed_mesh(self, path: str) -> bool:
        from ..io import write_mesh

        if self.model.mesh is None:
            self.say("there is no mesh to export")
            return False
        try:
            deformed = self.model.deformed_mesh()
            assert deformed is not None  # (the model has a mesh)
            write_mesh(deformed, path)
        except (HcvisInputError, OSError) as exc:
            self.error_dialog("Cannot export the mesh", _reason(exc, path))
            return False
        self.say(f"saved the deformed mesh to {path}")
        return True

    def ask_screenshot(self) -> None:
        path = self._ask_path("Save a screenshot of the window", "png", save=True)
        if not path:
            return
        path = path if path.lower().endswith(".png") else path + ".png"
        try:
            self.save_screenshot(path)
        except OSError as exc:
            reason = exc.strerror or str(exc)
            self.error_dialog("Cannot save the screenshot", f"{path}: {reason}")

    def grab_window(self) -> QtGui.QImage:
        """Render the view and return a picture of the whole window."""
        self.changed()
        QtWidgets.QApplication.processEvents()
        return self.parent.grab().toImage()

    def save_screenshot(self, path: str) -> None:
        """Save a PNG picture of the whole window (atomically).

        Raises
        ------
        OSError
            If the picture cannot be written.
        """
        from .._files.atomic import atomic_write_bytes

        image = self.grab_window()
        # encoded in memory, then written and checked by _atomic (full disk: no half file)
        data = QtCore.QByteArray()
        buffer = QtCore.QBuffer(data)
        buffer.open(QtCore.QIODevice.OpenModeFlag.WriteOnly)
        if not image.save(buffer, "PNG"):
            raise OSError(f"{path}: could not encode the picture")
        buffer.close()
        atomic_write_bytes(path, bytes(data))
        self.say(f"saved a screenshot to {path}")


def _reason(exc: BaseException, path: str) -> str:
    if isinstance(exc, OSError) and exc.strerror:
        return f"{exc.filename or path}: {exc.strerror}"
    text = str(exc)
    return text if path in text or os.path.basename(path) in text else f"{path}: {text}"
