"""The trame application of ``hcvis serve``: one model, one scene, on a page.

Server-side rendering
---------------------
The page shows images rendered on the server (trame-vtk's ``VtkRemoteView``), not a
scene re-created in the browser by vtk.js (``VtkLocalView``). The handles are VTK
widgets (:class:`hcvis.handles.HandleSet`) that act on the server's interactor, and
the scene's painters (textured field, isolines clipped to the cage, handle layer drawn
over the scene) use VTK features that vtk.js does not reproduce; the browser's mouse
events go to that interactor (``viewport.mouse.interaction``), so a drag runs exactly
the window's code: ``model.move_vertex`` on every move, the mesh following through the
model's :class:`hcvis.Deformer`, one undo step per drag. The cost is one image per
frame over the connection (JPEG while dragging, PNG-quality when still), which the
browser test measures (``tests/test_web.py``).

Threads
-------
The model is changed on the server's event loop only. A compute runs the field and the
binding in a worker thread (:func:`hcvis.model.compute_and_bind`), reports progress through the
loop, and hands the result to :meth:`hcvis.model.Model.set_field` on the loop.
"""

from __future__ import annotations

import asyncio
import os
import tempfile
import threading
import time
from typing import TYPE_CHECKING, Any, Callable

from ..errors import Cancelled, HcvisInputError
from ..model import MESH_COLOURINGS, Model, compute_and_bind
from ..scene import Scene
from ..widgets import Tools, block_vtk_keys

if TYPE_CHECKING:  # pragma: no cover
    import pyvista as pv

__all__ = ["WebApp", "export_name", "trame_arguments"]

#: Mesh colourings as the page lists them.
COLOURING_TITLES = {
    "none": "plain",
    "displacement": "displacement",
    "area_ratio": "area ratio",
    "angle_distortion": "angle distortion",
}


def trame_arguments(token: str) -> list[str]:
    """trame's command-line options for a server whose WebSocket secret is ``token``.

    ``--authKey=TOKEN`` in one piece: a token may begin with ``-`` (one start in 64 of
    ``secrets.token_urlsafe``), which argparse would read as an option after a separate
    ``--authKey``.
    """
    return [f"--authKey={token}", "--hide-secret", "--server"]


def export_name(mesh_path: str | None) -> str:
    """The file name the posed mesh is downloaded as: ``NAME_posed.EXT`` in the mesh
    file's own format (``.vtp`` for a mesh that came from no file)."""
    if not mesh_path:
        return "posed_mesh.vtp"
    stem, ext = os.path.splitext(os.path.basename(mesh_path))
    return f"{stem}_posed{ext.lower() or '.vtp'}"


class WebApp:
    """A trame page showing ``model`` through :class:`hcvis.scene.Scene`.

    Parameters
    ----------
    model : hcvis.model.Model
        Computed or not (the page's Compute button computes it at the chosen level).
    server : trame server or str, keyword-only, optional
        The trame server (or its name); a new one by default.
    window_size : (width, height) int, keyword-only
        The render window's first size (the page resizes it to its canvas).

    Attributes
    ----------
    model, plotter, scene, tools, server
    """

    def __init__(
        self,
        model: Model,
        *,
        server: Any = None,
        window_size: tuple[int, int] = (1000, 760),
    ) -> None:
        import pyvista as pv
        from trame.app import get_server

        self.model = model
        self.server = server if server is not None and not isinstance(server, str) else get_server(
            server or "hcvis", client_type="vue3"
        )
        self.state = self.server.state
        self.ctrl = self.server.controller
        self.plotter = pv.Plotter(off_screen=True, window_size=[int(v) for v in window_size])
        self.scene = Scene(self.plotter, model)
        self.tools = Tools(self.plotter, model, on_message=self._message)
        assert self.plotter.iren is not None  # an off-screen plotter has an interactor
        block_vtk_keys(self.plotter.iren.interactor)
        self.scene.reset_camera()
        self._cancel = threading.Event()
        self._compute_task: asyncio.Future | None = None
        self._syncing = False
        self._init_state()
        model.on("view", self._on_model_view)
        model.on("field", self._on_model_field)
        model.on("cage", self._on_model_field)
        model.on("moved", self._on_model_history)
        model.on("cage", self._on_model_history)
        self.tools.handles.on_drag_end = self._sync_history  # a drag is one undo step
        self._build_ui()

    # -- state ------------------------------------------------------------------------
    def _init_state(self) -> None:
        model = self.model
        state = self.state
        n_vertices = model.cage.n_vertices if model.cage is not None else 0
        state.update({
            "vertex_items": list(range(n_vertices)),
            "selected_vertex": int(model.view.selected_vertex) if n_vertices else None,
            "level": int(model.level),
            "mesh_colouring": model.view.mesh_colouring,
            "colouring_items": [{"title": COLOURING_TITLES[name], "value": name}
                                for name in MESH_COLOURINGS],
            "computing": False,
            "progress": 0.0,
            "progress_stage": "",
            "message": "",
            "field_summary": self._field_summary(),
            "has_mesh": model.mesh is not None,
            "export_name": export_name(model.mesh_path),
            "can_undo": model.can_undo,
            "can_redo": model.can_redo,
        })
        state.change("selected_vertex")(self._on_selected_vertex)
        state.change("mesh_colouring")(self._on_mesh_colouring)
        state.change("level")(self._on_level)

    def _field_summary(self) -> str:
        model = self.model
        field = model.field
        if model.cage is None:
            return "no cage"
        if field is None or model.field_stale:
            return f"{model.cage.n_vertices} vertices, not computed (level {model.level})"
        text = f"{field.family} coordinates of {field.n_vertices} vertices, level {field.level}"
        deformer = model.deformer
        if deformer is not None:
            text += f"; mesh {deformer.n_points} points, {deformer.outside.size} outside"
        return text

    def _message(self, text: str) -> None:
        self.state.message = text

    def _update_view(self) -> None:
        """Send a new frame to the page (after a change the mouse did not make)."""
        self.ctrl.view_update()

    # -- from the page to the model ----------------------------------------------------
    def _on_selected_vertex(self, selected_vertex: Any = None, **_: Any) -> None:
        if self._syncing or selected_vertex is None:
            return
        try:
            index = int(selected_vertex)
            if index != self.model.view.selected_vertex:
                self.model.select_vertex(index)
                self._update_view()
        except (HcvisInputError, ValueError, TypeError) as exc:
            self.state.message = str(exc)

    def _on_mesh_colouring(self, mesh_colouring: Any = None, **_: Any) -> None:
        if self._syncing or mesh_colouring is None:
            return
        try:
            self.model.set_view(mesh_colouring=str(mesh_colouring))
            self._update_view()
        except HcvisInputError as exc:
            self.state.message = str(exc)

    def _on_level(self, level: Any = None, **_: Any) -> None:
        if self._syncing or level is None:
            return
        try:
            self.model.level = int(level)
        except (HcvisInputError, ValueError, TypeError) as exc:
            self.state.message = str(exc)

    # -- from the model to the page ----------------------------------------------------
    def _sync(self, **values: Any) -> None:
        self._syncing = True
        try:
            with self.state:
                self.state.update(values)
        finally:
            self._syncing = False

    def _on_model_view(self, event: Any) -> None:
        if "selected_vertex" in event.changed:
            self._sync(selected_vertex=int(self.model.view.selected_vertex))
        if "mesh_colouring" in event.changed:
            self._sync(mesh_colouring=self.model.view.mesh_colouring)

    def _on_model_field(self, event: Any) -> None:
        n_vertices = self.model.cage.n_vertices if self.model.cage is not None else 0
        self._sync(field_summary=self._field_summary(), vertex_items=list(range(n_vertices)),
                   level=int(self.model.level))

    def _on_model_history(self, event: Any) -> None:
        if not self.model.dragging:  # during a drag its end counts (on_drag_end)
            self._sync_history()

    def _sync_history(self) -> None:
        self._sync(can_undo=self.model.can_undo, can_redo=self.model.can_redo)

    # -- actions ----------------------------------------------------------------------
    def undo(self) -> None:
        """Undo the last drag (or reset): the model's history, as the window's Ctrl+Z."""
        if self.model.can_undo:
            self.model.undo()
            self._sync_history()
            self._update_view()

    def redo(self) -> None:
        if self.model.can_redo:
            self.model.redo()
            self._sync_history()
            self._update_view()

    def reset_cage(self) -> None:
        """Put the cage back at rest."""
        self.model.reset_moved()
        self._update_view()

    def reset_camera(self) -> None:
        self.scene.reset_camera()
        self._update_view()

    def export_mesh(self) -> bytes:
        """The posed mesh as the bytes of a file (the page downloads them).

        Written by :func:`hcvis.io.write_mesh` (as the window's File > Export and
        ``hcvis deform`` write it) in the mesh file's format (:func:`export_name`).

        Raises
        ------
        hcvis.HcvisInputError
            Without a mesh.
        """
        from .. import io

        mesh = self.model.deformed_mesh()
        if mesh is None:
            raise HcvisInputError("there is no mesh to export")
        return _file_bytes(export_name(self.model.mesh_path), lambda path: io.write_mesh(mesh, path))

    def export_scene(self) -> bytes:
        """The scene (cage, moved cage, mesh inline, level, view settings) as the bytes
        of an hcvis scene file, which ``hcvis serve``, ``hcvis render`` and the window
        open."""
        import dataclasses

        from .. import io

        # the mesh goes inline: its path is on the server, not beside the download
        scene = dataclasses.replace(self.model.to_scene_file(), mesh_path=None)
        return _file_bytes("scene.json", lambda path: io.write_scene(path, scene))

    def _download(self, make: Callable[[], bytes], what: str) -> bytes | None:
        try:
            return make()
        except (HcvisInputError, OSError) as exc:
            self._sync(message=f"{what}: {exc}")
            return None

    def compute(self) -> None:
        """Compute the field at the chosen level in a worker thread (the page stays live)."""
        if self.state.computing or self.model.cage is None:
            return
        self._cancel.clear()
        loop = asyncio.get_event_loop()
        self._compute_task = asyncio.ensure_future(self._compute(loop))

    def cancel(self) -> None:
        self._cancel.set()

    async def _compute(self, loop: asyncio.AbstractEventLoop) -> None:
        model = self.model
        cage, family, level, mesh = model.cage, model.family, model.level, model.mesh
        if cage is None:
            return

        def progress(fraction: float, stage: str) -> None:
            if self._cancel.is_set():
                raise Cancelled()
            loop.call_soon_threadsafe(self._show_progress, float(fraction), str(stage))

        self._sync(computing=True, progress=0.0, progress_stage="starting",
                   message=f"computing level {level}")
        started = time.perf_counter()
        try:
            field, deformer = await loop.run_in_executor(
                None, lambda: compute_and_bind(cage, family=family, level=level, mesh=mesh,
                                               progress=progress)
            )
        except Cancelled:
            self._sync(computing=False, message="compute cancelled")
            return
        except HcvisInputError as exc:
            self._sync(computing=False, message=str(exc))
            return
        except MemoryError:
            self._sync(computing=False,
                       message=f"not enough memory for level {level}: try a lower level")
            return
        if model.cage is cage:
            model.set_field(field, deformer=deformer)
        self._sync(computing=False, progress=100.0, progress_stage="done",
                   message=f"computed in {time.perf_counter() - started:.1f} s")
        self._update_view()

    def _show_progress(self, fraction: float, stage: str) -> None:
        self._sync(progress=round(100.0 * fraction, 1), progress_stage=stage)

    # -- the page ----------------------------------------------------------------------
    def _build_ui(self) -> None:
        from trame.ui.vuetify3 import SinglePageLayout
        from trame.widgets import vtk as vtk_widgets
        from trame.widgets import vuetify3 as v3

        # the page's downloads: trigger(NAME) returns the file's bytes to the page
        self.server.trigger("export_mesh")(lambda: self._download(self.export_mesh, "export"))
        self.server.trigger("export_scene")(
            lambda: self._download(self.export_scene, "save scene")
        )
        with SinglePageLayout(self.server, full_height=True) as layout:
            self.layout = layout
            layout.title.set_text("hcvis")
            layout.icon.hide()
            with layout.toolbar as toolbar:
                toolbar.density = "compact"
                v3.VSpacer()
                v3.VSelect(
                    label="vertex", v_model=("selected_vertex",), items=("vertex_items",),
                    density="compact", hide_details=True, style="max-width: 110px",
                    classes="mx-1", id="vertex-select",
                )
                v3.VTextField(
                    label="level", v_model_number=("level",), type="number",
                    density="compact", hide_details=True, style="max-width: 80px",
                    classes="mx-1", id="level-field",
                )
                v3.VBtn("compute", click=self.compute, disabled=("computing",),
                        id="compute-button", classes="mx-1", variant="tonal")
                v3.VBtn("cancel", click=self.cancel, v_show=("computing",),
                        id="cancel-button", classes="mx-1", variant="text")
                v3.VSelect(
                    label="mesh colour", v_model=("mesh_colouring",),
                    items=("colouring_items",), density="compact", hide_details=True,
                    style="max-width: 170px", classes="mx-1", v_show=("has_mesh",),
                    id="colouring-select",
                )
                v3.VBtn("undo", click=self.undo, disabled=("!can_undo",), id="undo-button",
                        classes="mx-1", variant="text")
                v3.VBtn("redo", click=self.redo, disabled=("!can_redo",), id="redo-button",
                        classes="mx-1", variant="text")
                v3.VBtn("rest", click=self.reset_cage, id="rest-button", classes="mx-1",
                        variant="text")
                v3.VBtn("frame", click=self.reset_camera, id="frame-button", classes="mx-1",
                        variant="text")
                v3.VBtn(
                    "export", v_show=("has_mesh",), id="export-button", classes="mx-1",
                    variant="tonal",
                    click="utils.download(export_name, trigger('export_mesh'), "
                          "'application/octet-stream')",
                )
                v3.VBtn(
                    "save scene", id="scene-button", classes="mx-1", variant="text",
                    click="utils.download('scene.json', trigger('export_scene'), "
                          "'application/json')",
                )
            with layout.content:
                with v3.VContainer(fluid=True, classes="pa-0 fill-height"):
                    view = vtk_widgets.VtkRemoteView(
                        self.plotter.render_window, ref="view", interactive_ratio=1,
                        interactive_quality=70, still_quality=95,
                    )
                    self.view = view
                    self.ctrl.view_update = view.update
                    self.ctrl.view_reset_camera = view.reset_camera
            with layout.footer as footer:
                footer.clear()
                v3.VProgressLinear(
                    model_value=("progress",), v_show=("computing",), height=6,
                    color="primary", style="max-width: 240px", classes="mr-2",
                    id="compute-progress",
                )
                footer.add_child("<span id='field-summary' class='text-caption mr-4'>"
                                 "{{ field_summary }}</span>")
                footer.add_child("<span id='message' class='text-caption'>"
                                 "{{ computing ? progress_stage + ' ' + progress + '%' : message }}"
                                 "</span>")

    def start(self, *, host: str, port: int, token: str) -> None:
        """Serve the page until the process is interrupted (blocks).

        Parameters
        ----------
        host : str, keyword-only
            The address to listen on.
        port : int, keyword-only
            The TCP port (0: a free one; :attr:`server.port <trame.app.Server.port>`
            tells which once ``on_server_ready`` runs).
        token : str, keyword-only
            The WebSocket's secret: the page connects only when its address carries
            ``?secret=TOKEN`` (or the cookie trame sets on such a visit).
        """
        import functools

        # trame reads its options from sys.argv (the hcvis command line) unless it is
        # given a list: give it ours, so that neither the token nor hcvis's own options
        # go through the process's arguments
        self.server.cli.parse_known_args = functools.partial(
            type(self.server.cli).parse_known_args, self.server.cli, trame_arguments(token)
        )
        self.server.start(
            port=port, host=host, open_browser=False, show_connection_info=False,
            disable_logging=True, timeout=0,
        )

    def close(self) -> None:
        """Stop following the model; close the plotter."""
        self.model.disconnect(self)
        self.tools.close()
        self.scene.detach()
        self.plotter.close()


def _file_bytes(name: str, write: Callable[[str], None]) -> bytes:
    """What ``write(path)`` writes to a file called ``name``, as bytes (written in a
    temporary folder, which is removed)."""
    with tempfile.TemporaryDirectory(prefix="hcvis-download-") as folder:
        path = os.path.join(folder, name)
        write(path)
        with open(path, "rb") as file:
            return file.read()
