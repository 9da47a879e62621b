"""Cage handles: one sphere widget per cage vertex, dragged under the cursor (no Qt).

Pressing a :class:`HandleSet` handle selects that vertex (its coordinate is shown) and
starts a drag; every mouse move calls ``model.move_vertex`` (the mesh follows through
the model's :class:`hcvis.Deformer`); releasing ends the drag, one undo step. Handles
are sized in screen pixels and drawn on a layer above the scene (:class:`_HandleLayer`).
"""

from __future__ import annotations

import contextlib
import logging
from typing import TYPE_CHECKING, Any, Callable, Iterator

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .picking import interactor_of, ray_plane, viewport_height

if TYPE_CHECKING:  # pragma: no cover
    import pyvista as pv

    from ..model import Model, ModelEvent

__all__ = ["DRAGGED_HANDLE_COLOR", "HANDLE_COLOR", "HandleSet", "SELECTED_HANDLE_COLOR"]

log = logging.getLogger(__name__)

HANDLE_COLOR = "#9ec3ec"  # light blue: seen on the white background and on the field
SELECTED_HANDLE_COLOR = "gold"
DRAGGED_HANDLE_COLOR = "hotpink"


class HandleSet:
    """Sphere widgets on the cage's current vertices.

    Pressing a handle selects that vertex (its coordinate field is shown) and starts a
    drag; every mouse move calls ``model.move_vertex`` (the mesh follows through the
    model's :class:`hcvis.Deformer`); releasing ends the drag, which is one undo step
    (none when the handle was let go where it was). The handles follow the model: new
    cage, undo/redo, reset, selection.

    A dragged handle stays under the cursor: its centre is where the ray through the
    cursor meets the plane through the handle parallel to the screen (the handle's own
    depth; in 2D the z = 0 plane). Handles are sized in screen pixels, whatever the
    zoom and the cage's size, and drawn on a layer above the scene (:class:`_HandleLayer`)
    so that no marker, mesh or cage hides them; the selected handle is larger and gold.

    Parameters
    ----------
    plotter : pyvista.BasePlotter
    model : hcvis.model.Model
    radius_pixels : float, keyword-only
        Handle radius on screen, in pixels (the selected one is
        ``SELECTED_SCALE`` times larger).
    """

    #: How much larger the selected handle is than the others.
    SELECTED_SCALE = 1.45

    def __init__(
        self, plotter: "pv.BasePlotter", model: "Model", *, radius_pixels: float = 8.0
    ) -> None:
        self.plotter = plotter
        self.model = model
        self.radius_pixels = float(radius_pixels)
        self.widgets: list[Any] = []
        self.enabled = False
        self.dragged: int | None = None
        self.errors: list[BaseException] = []
        # while dragging: (centre at the press, plane normal, centre - cursor point, press xy)
        self._grab: tuple[Any, ...] | None = None
        #: Called with no arguments after each drag ends (the window updates Undo).
        self.on_drag_end: Callable[[], None] | None = None
        self.layer = _HandleLayer(plotter, on_render=self._size_handles)
        model.on("cage", self._on_cage)
        model.on("moved", self._on_moved)
        model.on("view", self._on_view)
        self.rebuild()

    def close(self) -> None:
        """Remove the widgets and stop following the model."""
        self.model.disconnect(self)
        self._clear()
        self.layer.close()

    def centers(self) -> NDArray[np.float64]:
        """(N, 3) float: where the handles are now."""
        return np.array([w.GetCenter() for w in self.widgets], dtype=np.float64).reshape(-1, 3)

    # -- building -------------------------------------------------------------------
    def _clear(self) -> None:
        with self._no_renders():
            for widget in self.widgets:
                widget.Off()
                widget.SetInteractor(None)
        self.widgets = []

    @contextlib.contextmanager
    def _no_renders(self) -> Iterator[None]:
        """Switching a sphere widget on or off renders the whole view: with a 110-vertex
        cage and a 26k-point mesh, 110 renders of 0.37 s each froze the window for 40 s
        on every cage change (open, undo, redo) and on closing. One render after all."""
        interactor = getattr(getattr(self.plotter, "iren", None), "interactor", None)
        if interactor is None:
            yield
            return
        was = interactor.GetEnableRender()
        interactor.EnableRenderOff()
        try:
            yield
        finally:
            interactor.SetEnableRender(was)

    def rebuild(self) -> None:
        """Make one widget per vertex of the model's current cage."""
        import vtkmodules.vtkInteractionWidgets as vtk_widgets

        self._clear()
        vertices = self.model.current_vertices
        if vertices is None:
            return
        interactor = interactor_of(self.plotter)
        self.layer.sync_camera()
        for index, vertex in enumerate(vertices):
            widget = vtk_widgets.vtkSphereWidget()
            widget.SetInteractor(interactor)
            widget.SetCurrentRenderer(self.layer.renderer)
            widget.SetRepresentationToSurface()
            widget.SetThetaResolution(16)
            widget.SetPhiResolution(8)
            widget.ScaleOff()  # the right button zooms, it does not resize handles
            widget.SetCenter(*_xyz(vertex))
            widget.GetSelectedSphereProperty().SetColor(_rgb(DRAGGED_HANDLE_COLOR))
            # (VTK takes event names; its stubs know only the event numbers)
            widget.AddObserver("StartInteractionEvent", self._callback(index, self._start))  # type: ignore[arg-type]
            widget.AddObserver("InteractionEvent", self._callback(index, self._move))  # type: ignore[arg-type]
            widget.AddObserver("EndInteractionEvent", self._callback(index, self._end))  # type: ignore[arg-type]
            self.widgets.append(widget)
        self._color()
        self._size_handles()
        self.set_enabled(self.enabled)

    def set_enabled(self, enabled: bool) -> None:
        """Show the handles and let them take mouse presses (or hide them)."""
        self.enabled = bool(enabled)
        with self._no_renders():
            for widget in self.widgets:
                if self.enabled:
                    # a widget forgets its renderer when switched off, and would take the
                    # scene's renderer (under the vertex markers) when switched on again
                    widget.SetCurrentRenderer(self.layer.renderer)
                widget.SetEnabled(int(self.enabled))

    def _color(self) -> None:
        selected = self.model.view.selected_vertex
        for index, widget in enumerate(self.widgets):
            color = SELECTED_HANDLE_COLOR if index == selected else HANDLE_COLOR
            widget.GetSphereProperty().SetColor(_rgb(color))
        self._size_handles()

    def _size_handles(self) -> None:
        """Give every handle its radius in pixels at its depth (before each render)."""
        selected = self.model.view.selected_vertex
        for index, widget in enumerate(self.widgets):
            scale = self.SELECTED_SCALE if index == selected else 1.0
            radius = scale * self.radius_pixels * self.layer.world_per_pixel(widget.GetCenter())
            if radius > 0 and np.isfinite(radius) and abs(widget.GetRadius() - radius) > 1e-9 * radius:
                widget.SetRadius(radius)

    # -- widget callbacks -----------------------------------------------------------
    def _callback(self, index: int, method: Callable[[int, Any], None]) -> Callable[[Any, str], None]:
        def callback(widget: Any, _event: str) -> None:
            try:
                method(index, widget)
            except Exception as exc:  # an observer must not throw into VTK
                log.exception("handle %d: %s failed", index, method.__name__)
                self.errors.append(exc)

        return callback

    def _start(self, index: int, widget: Any) -> None:
        self.dragged = index
        self.layer.sync_camera()
        renderer = self.layer.renderer
        camera = renderer.GetActiveCamera()
        center = np.array(widget.GetCenter(), dtype=np.float64)
        dim = self.model.cage.dim if self.model.cage is not None else 3
        normal = np.array([0.0, 0.0, 1.0]) if dim == 2 else np.array(camera.GetDirectionOfProjection())
        x, y = interactor_of(self.plotter).GetEventPosition()
        hit = ray_plane(renderer, x, y, center, normal)
        offset = np.zeros(3) if hit is None else center - hit
        self._grab = (center, normal, offset, (x, y))
        self.model.begin_drag()
        if self.model.view.selected_vertex != index:
            self.model.select_vertex(index)

    def _move(self, index: int, widget: Any) -> None:
        dim = self.model.cage.dim if self.model.cage is not None else 3
        center = np.array(widget.GetCenter(), dtype=np.float64)
        if self._grab is not None:
            # the widget moves itself at the depth of the point picked on its surface,
            # which runs ahead of the cursor in perspective: put it under the cursor
            plane_point, normal, offset, pressed_at = self._grab
            x, y = interactor_of(self.plotter).GetEventPosition()
            hit = ray_plane(self.layer.renderer, x, y, plane_point, normal)
            if (x, y) == pressed_at:
                center = plane_point.copy()  # back where it was pressed: exactly there
            elif hit is not None:
                center = hit + offset
        if dim == 2:
            center[2] = 0.0
        if not np.array_equal(center, widget.GetCenter()):
            widget.SetCenter(*center)
        self.model.move_vertex(index, center[:dim])

    def _end(self, index: int, widget: Any) -> None:
        try:
            self._move(index, widget)
        finally:
            self._grab = None
            self.dragged = None
            self.model.end_drag()
        if self.on_drag_end is not None:
            self.on_drag_end()

    # -- model events ---------------------------------------------------------------
    def _on_cage(self, event: "ModelEvent") -> None:
        self.rebuild()

    def _on_moved(self, event: "ModelEvent") -> None:
        vertices = self.model.current_vertices
        if vertices is None or len(vertices) != len(self.widgets):
            self.rebuild()
            return
        if event.index is not None:
            if event.index != self.dragged:
                self.widgets[event.index].SetCenter(*_xyz(vertices[event.index]))
            return
        for widget, vertex in zip(self.widgets, vertices):
            widget.SetCenter(*_xyz(vertex))
        self._size_handles()

    def _on_view(self, event: "ModelEvent") -> None:
        if "selected_vertex" in event.changed:
            self._color()


class _HandleLayer:
    """A renderer over the plotter's own, for the handles, with a copy of its camera.

    Drawn after the scene with its own depth buffer, so the handles stay visible over
    every marker, mesh and cage of the scene; it takes no camera interaction (the
    plotter's renderer does). Before each of its renders it copies the plotter's
    camera and calls ``on_render()`` (the handles resize themselves to pixels there).
    """

    def __init__(self, plotter: "pv.BasePlotter", *, on_render: Callable[[], None]) -> None:
        from vtkmodules.vtkRenderingCore import vtkCamera, vtkRenderer

        self.plotter = plotter
        self.source = plotter.renderer
        self.on_render = on_render
        self.renderer = vtkRenderer()
        self.renderer.SetActiveCamera(vtkCamera())
        self.renderer.InteractiveOff()
        self.renderer.SetViewport(self.source.GetViewport())
        self.renderer.SetUseDepthPeeling(False)
        self.window = plotter.render_window
        self._tag: int | None = None
        if self.window is not None:
            layers = self.window.GetNumberOfLayers()
            self.window.SetNumberOfLayers(layers + 1)
            self.renderer.SetLayer(layers)
            self.window.AddRenderer(self.renderer)
        self._tag = self.renderer.AddObserver("StartEvent", self._before_render)  # type: ignore[arg-type]
        self.sync_camera()

    def close(self) -> None:
        if self._tag is not None:
            self.renderer.RemoveObserver(self._tag)
            self._tag = None
        if self.window is not None:
            self.window.RemoveRenderer(self.renderer)
            self.window = None

    def sync_camera(self) -> None:
        """Copy the plotter's camera (and viewport) to the handle layer."""
        self.renderer.GetActiveCamera().DeepCopy(self.source.GetActiveCamera())
        self.renderer.SetViewport(self.source.GetViewport())

    def _before_render(self, *_args: Any) -> None:
        try:
            self.sync_camera()
            self.on_render()
            self.renderer.ResetCameraClippingRange()
        except Exception:  # an observer must not throw into VTK
            log.exception("sizing the handles failed")

    def world_per_pixel(self, point: ArrayLike) -> float:
        """World length of one screen pixel at ``point`` ((3,) float), on the screen plane."""
        camera = self.source.GetActiveCamera()
        height = viewport_height(self.source)
        if camera.GetParallelProjection():
            return 2.0 * camera.GetParallelScale() / height
        position = np.array(camera.GetPosition())
        direction = np.array(camera.GetDirectionOfProjection())
        depth = float(np.dot(np.asarray(point, dtype=np.float64) - position, direction))
        depth = max(depth, 1e-6 * float(np.linalg.norm(position - np.array(camera.GetFocalPoint()))))
        return 2.0 * depth * np.tan(np.radians(camera.GetViewAngle()) / 2.0) / height



def _xyz(vertex: ArrayLike) -> tuple[float, float, float]:
    v = np.asarray(vertex, dtype=np.float64).reshape(-1)
    return (float(v[0]), float(v[1]), float(v[2]) if v.size > 2 else 0.0)


def _rgb(color: str) -> tuple[float, float, float]:
    import pyvista as pv

    return pv.Color(color).float_rgb
