"""Interaction on a plotter: picking, drawing cages and meshes, cage handles.

Everything here works on any :class:`pyvista.BasePlotter` that has an interactor
(the window's ``QtInteractor`` or an off-screen ``pv.Plotter``), so the window and the
tests drive the same code. Nothing here imports Qt. The tools change the
:class:`hcvis.model.Model` through its methods; the scene follows the model's events.

Picking
-------
:func:`display_to_world` turns a display position (VTK pixels, y up) into a world
point on the plane ``z = plane_z`` by casting the ray through that pixel (near and far
clipping planes, through the renderer's current camera) and intersecting it with the
plane. It is exact at any zoom, pan and projection, which the seed's picking was not.

Tools
-----
* :class:`DrawingTool` -- left clicks add vertices to a polygon being drawn (a cage or
  a mesh). The polygon closes between its last and first vertex; edges that cross
  another edge are drawn red and the reason is kept in :attr:`DrawingTool.problem`.
* :class:`HandleSet` -- one sphere widget per cage vertex; dragging one moves the
  model's vertex on every mouse move (one undo step per drag) and selects it.
* :class:`Tools` -- switches between the three modes of the window (keys 1, 2, 3).
"""

from __future__ import annotations

import logging
import re
import warnings
from typing import TYPE_CHECKING, Any, Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._polygon_checks import crossing_edges
from .cage import Cage
from .errors import CageError, HcvisInputError

if TYPE_CHECKING:  # pragma: no cover
    import pyvista as pv

    from .model import Model, ModelEvent

__all__ = [
    "MODES",
    "DrawingTool",
    "HandleSet",
    "Tools",
    "crossing_edges",
    "display_to_world",
    "world_to_display",
]

log = logging.getLogger(__name__)

#: The window's interaction modes, in the order of keys 1, 2, 3.
MODES = ("mesh", "cage", "handles")
#: Priority of the drawing tool's mouse observer: above every widget and style.
_CLICK_PRIORITY = 10.0

DRAFT_COLOR = "darkorange"
CROSSING_COLOR = "red"
HANDLE_COLOR = "#9ec3ec"  # light blue: seen on the white background and on the field
SELECTED_HANDLE_COLOR = "gold"
DRAGGED_HANDLE_COLOR = "hotpink"

MessageCallback = Callable[[str], None]


# -- picking -----------------------------------------------------------------------------
def display_to_world(
    renderer: Any, x: float, y: float, *, plane_z: float = 0.0
) -> NDArray[np.float64] | None:
    """The world point on the plane ``z = plane_z`` seen at display position (x, y).

    Parameters
    ----------
    renderer : vtkRenderer (a ``pyvista.Renderer``)
    x, y : float
        Display coordinates in VTK pixels (origin at the bottom left, y up), as given
        by ``interactor.GetEventPosition()``.
    plane_z : float, keyword-only

    Returns
    -------
    (3,) float, or ``None`` when the view ray is parallel to the plane.
    """
    near = _display_to_world_point(renderer, x, y, 0.0)
    far = _display_to_world_point(renderer, x, y, 1.0)
    direction = far - near
    if abs(direction[2]) <= 1e-12 * max(1.0, float(np.abs(direction).max())):
        return None
    t = (plane_z - near[2]) / direction[2]
    point = near + t * direction
    point[2] = plane_z
    return point


def _display_to_world_point(renderer: Any, x: float, y: float, depth: float) -> NDArray[np.float64]:
    renderer.SetDisplayPoint(float(x), float(y), float(depth))
    renderer.DisplayToWorld()
    hx, hy, hz, hw = renderer.GetWorldPoint()
    return np.array([hx, hy, hz], dtype=np.float64) / hw


def world_to_display(renderer: Any, point: ArrayLike) -> NDArray[np.float64]:
    """(2,) float: display position (VTK pixels, y up) of a world point.

    Parameters
    ----------
    renderer : vtkRenderer
    point : (2,) or (3,) float
        A 2D point is taken at z = 0.
    """
    p = np.zeros(3)
    q = np.asarray(point, dtype=np.float64).reshape(-1)
    p[: q.size] = q
    renderer.SetWorldPoint(p[0], p[1], p[2], 1.0)
    renderer.WorldToDisplay()
    dx, dy, _ = renderer.GetDisplayPoint()
    return np.array([dx, dy], dtype=np.float64)


# -- polygon checks ----------------------------------------------------------------------
def polygon_problem(points: ArrayLike) -> str | None:
    """Why the polygon ``points`` (K, 2) is not a valid cage, or ``None`` if it is."""
    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    if len(p) < 3:
        return f"a cage needs at least 3 vertices, {len(p)} placed so far"
    try:
        Cage(p)
    except CageError as exc:
        return str(exc)
    return None


def _closed_polyline(points: NDArray[np.float64], *, z: float = 0.0) -> "pv.PolyData":
    """A PolyData of (K, 2) points at height ``z`` joined in a closed loop (open for K = 2)."""
    import pyvista as pv

    k = len(points)
    xyz = np.full((k, 3), float(z))
    xyz[:, :2] = points[:, :2]
    poly = pv.PolyData(xyz)
    if k >= 2:
        ids = list(range(k)) + ([0] if k >= 3 else [])
        poly.lines = np.array([len(ids), *ids], dtype=np.int64)
    poly.verts = np.column_stack([np.ones(k, dtype=np.int64), np.arange(k)]).ravel()
    return poly


def subdivided_polygon(points: ArrayLike, subdivisions: int) -> "pv.PolyData":
    """A closed polyline through ``points`` with ``subdivisions`` segments per edge.

    Parameters
    ----------
    points : (K, 2) float
    subdivisions : int
        1 keeps the polygon as drawn; more points make the edges bend when the cage
        deforms the mesh. Vertex ``k`` of ``points`` is point ``k * subdivisions``.

    Returns
    -------
    pyvista.PolyData with z = 0 and one closed line cell (one vertex cell for K = 1).
    """
    import pyvista as pv

    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    k = len(p)
    if k < 2 or subdivisions <= 1:
        dense = p
    else:
        ends = np.roll(p, -1, axis=0) if k >= 3 else p[1:]
        starts = p if k >= 3 else p[:1]
        t = np.arange(subdivisions)[None, :, None] / subdivisions
        dense = (starts[:, None, :] * (1 - t) + ends[:, None, :] * t).reshape(-1, 2)
        if k == 2:
            dense = np.vstack([dense, p[1:]])
    xyz = np.column_stack([dense, np.zeros(len(dense))])
    poly = pv.PolyData(xyz)
    n = len(dense)
    if n >= 2:
        ids = list(range(n)) + ([0] if k >= 3 else [])
        poly.lines = np.array([len(ids), *ids], dtype=np.int64)
    else:
        poly.verts = np.array([1, 0], dtype=np.int64)
    return poly


# -- drawing -----------------------------------------------------------------------------
class DrawingTool:
    """Draw a cage or a mesh polygon by left clicks on the z = 0 plane.

    While active, a left click adds a vertex where the click meets the z = 0 plane
    (other buttons still pan and zoom). The polygon being drawn (the *draft*) is shown
    in orange, closed between its last and first vertex; edges that cross another
    edge are shown red. A cage draft is handed to the model (``model.set_cage``) as soon
    as it is a valid polygon, which marks the field stale; a mesh draft is handed over
    (``model.set_mesh``) after every click.

    Parameters
    ----------
    plotter : pyvista.BasePlotter
    model : hcvis.model.Model
    on_message : callable, keyword-only, optional
        ``on_message(text)`` receives one-line status messages.
    mesh_subdivisions : int, keyword-only
        Segments per drawn mesh edge (so the mesh bends with the cage).

    Attributes
    ----------
    kind : str or None
        ``"cage"`` or ``"mesh"`` while drawing, ``None`` when stopped.
    points : (K, 2) float
        The draft's vertices (kept after :meth:`stop` until the next :meth:`start`).
    """

    def __init__(
        self,
        plotter: "pv.BasePlotter",
        model: "Model",
        *,
        on_message: MessageCallback | None = None,
        mesh_subdivisions: int = 8,
    ) -> None:
        self.plotter = plotter
        self.model = model
        self.on_message = on_message or (lambda text: None)
        self.mesh_subdivisions = int(mesh_subdivisions)
        self.kind: str | None = None
        self._points: list[NDArray[np.float64]] = []
        self._draft_kind: str | None = None
        self._observer_tag: int | None = None
        self._draft_actor: Any = None
        self._draft_poly: "pv.PolyData | None" = None
        self._crossing_actor: Any = None
        self._crossing_poly: "pv.PolyData | None" = None
        self._crossing = np.zeros(0, dtype=np.int64)
        self._committing = False  # the model's events come from this tool's own change
        self._own_step = False  # this tool began the model's undo step
        self.errors: list[BaseException] = []
        model.on("cage", self._on_model_changed)
        model.on("mesh", self._on_model_changed)

    def close(self) -> None:
        """Stop drawing and stop following the model."""
        self.discard()
        self.model.disconnect(self)

    def _on_model_changed(self, event: "ModelEvent") -> None:
        """Someone else changed the cage or mesh (undo, a file): the draft is void."""
        if self._committing or not self._points:
            return
        self._points = []
        self._own_step = False
        if self.kind is None:
            self._draft_kind = None
        self._refresh()

    # -- state ----------------------------------------------------------------------
    @property
    def points(self) -> NDArray[np.float64]:
        return np.array(self._points, dtype=np.float64).reshape(-1, 2)

    @property
    def crossing(self) -> NDArray[np.int64]:
        """(E,) int: edges of the draft that cross another edge."""
        return self._crossing

    @property
    def problem(self) -> str | None:
        """Why the cage draft cannot be computed, or ``None`` (also for mesh drafts)."""
        if self._draft_kind != "cage" or not self._points:
            return None
        return polygon_problem(self.points)

    # -- activation -----------------------------------------------------------------
    def start(self, kind: str) -> None:
        """Start drawing a new ``kind`` (``"cage"`` or ``"mesh"``) polygon."""
        if kind not in ("cage", "mesh"):
            raise ValueError(f"can draw a 'cage' or a 'mesh', not {kind!r}")
        self.stop()
        self.kind = kind
        self._draft_kind = kind
        self._points = []
        self._crossing = np.zeros(0, dtype=np.int64)
        interactor = self.plotter.iren.interactor
        self._observer_tag = interactor.AddObserver(
            "LeftButtonPressEvent", self._on_left_press, _CLICK_PRIORITY
        )
        self._refresh()

    def stop(self) -> bool:
        """Stop taking clicks and forget the draft; True if an invalid draft was dropped.

        The model keeps what the drawing gave it: a cage draft that is not a valid
        polygon when drawing stops (too few vertices, crossing edges) is dropped with a
        message, and the model's cage (the last valid outline, or the cage from before)
        is what stays on screen, with its handles.
        """
        if self._observer_tag is not None:
            self.plotter.iren.interactor.RemoveObserver(self._observer_tag)
            self._observer_tag = None
        problem = self.problem
        had_draft = bool(self._points)
        given = self._own_step
        self.kind = None
        self._points = []
        self._draft_kind = None
        self._crossing = np.zeros(0, dtype=np.int64)
        if self._own_step:
            self.model.end_step()
            self._own_step = False
        if had_draft and problem is not None:
            kept = ("the last valid outline drawn is the cage" if given
                    else "the cage is as it was")
            self.on_message(f"drawing dropped ({problem}): {kept}; Ctrl+Z undoes the drawing")
        self._refresh()
        return had_draft and problem is not None

    def discard(self) -> None:
        """Forget the draft (an invalid cage included) and stop drawing."""
        self._points = []
        self._draft_kind = None
        self._crossing = np.zeros(0, dtype=np.int64)
        self.stop()

    # -- clicks ---------------------------------------------------------------------
    def _on_left_press(self, interactor: Any, _event: str) -> None:
        # Take the click away from the camera style and the widgets.
        if self._observer_tag is not None:
            command = interactor.GetCommand(self._observer_tag)
            if command is not None:
                command.SetAbortFlag(1)
        try:
            x, y = interactor.GetEventPosition()
            self.click(x, y)
        except Exception as exc:  # an observer must not throw into VTK
            log.exception("drawing click failed")
            self.errors.append(exc)
            self.on_message(f"could not add the vertex: {exc}")

    def click(self, x: float, y: float) -> NDArray[np.float64] | None:
        """Add the vertex seen at display position (x, y) (VTK pixels, y up).

        Returns
        -------
        (2,) float: the world point added, or ``None`` if the view is edge-on.
        """
        renderer = self.plotter.renderer
        point = display_to_world(renderer, x, y, plane_z=0.0)
        if point is None:
            self.on_message("the view is edge-on to the drawing plane: press R to reset the view")
            return None
        self.add_point(point[:2])
        return point[:2]

    def add_point(self, point: ArrayLike) -> None:
        """Append a vertex (world coordinates, (2,) float) to the draft."""
        if self.kind is None:
            raise RuntimeError("the drawing tool is not active: call start('cage'|'mesh')")
        p = np.asarray(point, dtype=np.float64).reshape(-1)[:2]
        self._points.append(p.copy())
        self._commit()
        self._refresh()

    def remove_last(self) -> None:
        """Remove the last vertex of the draft (Backspace)."""
        if not self._points:
            return
        self._points.pop()
        if self.kind is not None:
            self._commit()
        self._refresh()

    def _commit(self) -> None:
        pts = self.points
        k = len(pts)
        if self._draft_kind == "mesh":
            self.on_message(
                f"mesh: {k} {'vertex' if k == 1 else 'vertices'} drawn; it replaces the mesh "
                "(Ctrl+Z brings the old one back), 3 ends drawing"
            )
            self._change_model(
                lambda: self.model.set_mesh(
                    subdivided_polygon(pts, self.mesh_subdivisions) if k else None
                )
            )
            return
        problem = polygon_problem(pts)
        if problem is None:
            try:
                self._change_model(lambda: self.model.set_cage(Cage(pts)))
            except HcvisInputError as exc:  # the mesh does not fit a 2D cage
                self.on_message(f"cage not used: {exc}")
                return
            self.on_message(f"cage: {k} vertices - field stale, press 5 to compute")
        elif k >= 3:
            self.on_message(f"cage not valid: {problem}")
        else:
            self.on_message(f"cage: {k} of at least 3 vertices placed")

    def _change_model(self, change: Callable[[], None]) -> None:
        """Make one change of this drawing; the whole drawing is one undo step."""
        if not self.model.dragging:
            self.model.begin_step()
            self._own_step = True
        self._committing = True
        try:
            # the scene re-frames a new cage: not while drawing
            with _kept_camera(self.plotter), warnings_to_messages(self.on_message):
                change()
        finally:
            self._committing = False

    # -- drawing the draft ----------------------------------------------------------
    def _refresh(self) -> None:
        pts = self.points
        show = bool(len(pts)) and (self.kind is not None or self.problem is not None)
        self._crossing = crossing_edges(pts) if self._draft_kind == "cage" else np.zeros(0, np.int64)
        # Drawn above every layer of the scene (which stacks its layers along z);
        # with the camera looking straight down this does not shift it on screen.
        z = 0.01 * (float(np.ptp(pts, axis=0).max()) if len(pts) > 1 else 1.0)
        if show:
            self._update_actor("draft", _closed_polyline(pts, z=z), DRAFT_COLOR, width=2.0)
        else:
            self._hide("draft")
        if show and self._crossing.size:
            nxt = np.roll(pts, -1, axis=0)
            seg = np.stack([pts[self._crossing], nxt[self._crossing]], axis=1).reshape(-1, 2)
            xyz = np.column_stack([seg, np.full(len(seg), 1.01 * z)])
            import pyvista as pv

            lines = np.column_stack(
                [np.full(len(self._crossing), 2), np.arange(0, len(seg), 2), np.arange(1, len(seg), 2)]
            ).ravel()
            self._update_actor("crossing", pv.PolyData(xyz, lines=lines), CROSSING_COLOR, width=5.0)
        else:
            self._hide("crossing")
        self.plotter.render()

    def _update_actor(self, which: str, poly: "pv.PolyData", color: str, *, width: float) -> None:
        attr_actor, attr_poly = f"_{which}_actor", f"_{which}_poly"
        actor = getattr(self, attr_actor)
        if actor is None:
            stored = poly.copy()
            actor = self.plotter.add_mesh(
                stored,
                color=color,
                line_width=width,
                point_size=9.0 if which == "draft" else 1.0,
                render_points_as_spheres=which == "draft",
                pickable=False,
                reset_camera=False,
                name=f"hcvis-{which}",
            )
            setattr(self, attr_actor, actor)
            setattr(self, attr_poly, stored)
        else:
            getattr(self, attr_poly).copy_from(poly)
            actor.visibility = True

    def _hide(self, which: str) -> None:
        actor = getattr(self, f"_{which}_actor")
        if actor is not None:
            actor.visibility = False


# -- handles -----------------------------------------------------------------------------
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

    def radii_pixels(self) -> NDArray[np.float64]:
        """(N,) float: each handle's radius on screen now, in pixels."""
        return np.array(
            [w.GetRadius() / self.layer.world_per_pixel(w.GetCenter()) for w in self.widgets]
        )

    # -- building -------------------------------------------------------------------
    def _clear(self) -> None:
        for widget in self.widgets:
            widget.Off()
            widget.SetInteractor(None)
        self.widgets = []

    def rebuild(self) -> None:
        """Make one widget per vertex of the model's current cage."""
        import vtkmodules.vtkInteractionWidgets as vtk_widgets

        self._clear()
        vertices = self.model.current_vertices
        if vertices is None:
            return
        interactor = self.plotter.iren.interactor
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
            widget.AddObserver("StartInteractionEvent", self._callback(index, self._start))
            widget.AddObserver("InteractionEvent", self._callback(index, self._move))
            widget.AddObserver("EndInteractionEvent", self._callback(index, self._end))
            self.widgets.append(widget)
        self._color()
        self._size_handles()
        self.set_enabled(self.enabled)

    def set_enabled(self, enabled: bool) -> None:
        """Show the handles and let them take mouse presses (or hide them)."""
        self.enabled = bool(enabled)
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
        x, y = self.plotter.iren.interactor.GetEventPosition()
        hit = _ray_plane(renderer, x, y, center, normal)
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
            x, y = self.plotter.iren.interactor.GetEventPosition()
            hit = _ray_plane(self.layer.renderer, x, y, plane_point, normal)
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
        self._tag = self.renderer.AddObserver("StartEvent", self._before_render)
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
        height = _viewport_height(self.source)
        if camera.GetParallelProjection():
            return 2.0 * camera.GetParallelScale() / height
        position = np.array(camera.GetPosition())
        direction = np.array(camera.GetDirectionOfProjection())
        depth = float(np.dot(np.asarray(point, dtype=np.float64) - position, direction))
        depth = max(depth, 1e-6 * float(np.linalg.norm(position - np.array(camera.GetFocalPoint()))))
        return 2.0 * depth * np.tan(np.radians(camera.GetViewAngle()) / 2.0) / height


def _viewport_height(renderer: Any) -> float:
    height = renderer.GetSize()[1]
    if height <= 0:
        window = renderer.GetRenderWindow()
        size = window.GetSize() if window is not None else (0, 0)
        viewport = renderer.GetViewport()
        height = size[1] * (viewport[3] - viewport[1])
    return float(max(height, 1))


def _ray_plane(
    renderer: Any, x: float, y: float, point: NDArray[np.float64], normal: NDArray[np.float64]
) -> NDArray[np.float64] | None:
    """(3,) float: where the view ray through display (x, y) meets a plane, or None."""
    near = _display_to_world_point(renderer, x, y, 0.0)
    far = _display_to_world_point(renderer, x, y, 1.0)
    direction = far - near
    denom = float(np.dot(direction, normal))
    if abs(denom) <= 1e-12 * max(1.0, float(np.linalg.norm(direction))):
        return None
    t = float(np.dot(point - near, normal)) / denom
    return near + t * direction


# -- modes -------------------------------------------------------------------------------
class Tools:
    """The window's three interaction modes on one plotter.

    * ``"mesh"`` (key 1): left clicks place mesh vertices;
    * ``"cage"`` (key 2): left clicks place cage vertices;
    * ``"handles"`` (key 3): drag the cage's sphere handles.

    In 2D the camera looks down the z axis with a parallel projection; the left
    button pans (when it does not draw or grab a handle), the middle button pans and
    the wheel or right button zooms. In 3D the left button rotates.

    Parameters
    ----------
    plotter : pyvista.BasePlotter
    model : hcvis.model.Model
    on_message : callable, keyword-only, optional
        ``on_message(text)`` receives one-line status messages.
    """

    def __init__(
        self,
        plotter: "pv.BasePlotter",
        model: "Model",
        *,
        on_message: MessageCallback | None = None,
        mesh_subdivisions: int = 8,
    ) -> None:
        self.plotter = plotter
        self.model = model
        self.on_message = on_message or (lambda text: None)
        self.drawing = DrawingTool(
            plotter, model, on_message=self.on_message, mesh_subdivisions=mesh_subdivisions
        )
        self.handles = HandleSet(plotter, model)
        self.mode = "handles"
        self._style_dim: int | None = None
        model.on("cage", self._on_cage)
        self.apply_style()
        self.set_mode("handles")

    def close(self) -> None:
        self.model.disconnect(self)
        self.drawing.close()
        self.handles.close()

    @property
    def errors(self) -> list[BaseException]:
        """Exceptions raised inside mouse callbacks (logged, kept for tests)."""
        return [*self.drawing.errors, *self.handles.errors]

    def set_mode(self, mode: str) -> None:
        """Switch to ``mode`` (one of :data:`MODES`)."""
        if mode not in MODES:
            raise ValueError(f"unknown mode {mode!r}: choose one of {', '.join(MODES)}")
        if mode in ("mesh", "cage") and self.model.dim == 3:
            what = "a mesh" if mode == "mesh" else "a cage"
            self.mode = "handles"
            self.drawing.stop()
            self.handles.set_enabled(True)
            self.on_message(
                f"cannot draw {what} on a 3D cage (drawing is 2D only): open a file "
                "with File > Open; still dragging handles"
            )
            self.plotter.render()
            return
        self.mode = mode
        if mode == "handles":
            dropped = self.drawing.stop()  # its message says why: keep it
            self.handles.set_enabled(True)
            if not dropped:
                self.on_message("drag a handle to deform; a handle's press shows its coordinate")
        else:
            self.handles.set_enabled(False)
            self.drawing.start(mode)
            what = "cage" if mode == "cage" else "mesh"
            self.on_message(
                f"click to place {what} vertices (the polygon closes itself); "
                "Backspace removes the last one, 3 ends drawing"
            )
        self.plotter.render()

    def apply_style(self) -> None:
        """Pick the camera style for the model's dimension (2D: pan/zoom only)."""
        dim = self.model.dim or 2
        if dim == self._style_dim:
            return
        self._style_dim = dim
        if dim == 2:
            self.plotter.enable_custom_trackball_style(
                left="pan", shift_left="pan", control_left="pan",
                middle="pan", shift_middle="pan", control_middle="pan",
                right="dolly", shift_right="dolly", control_right="dolly",
            )
        else:
            self.plotter.enable_trackball_style()

    def _on_cage(self, event: "ModelEvent") -> None:
        self.apply_style()


def block_vtk_keys(interactor: Any) -> list[int]:
    """Keep key presses on ``interactor`` from VTK's and pyvista's own key bindings.

    VTK's default keys act on the view behind the model's back ("3" stereo, "w"
    wireframe, "s" surface, "e" and "q" quit, "i" switches a widget off, pyvista's "v"
    tilts a 2D view): an observer of the highest priority aborts every key event before
    them. The window's keys are Qt actions, which never go through VTK.

    Returns
    -------
    list of int: the observer tags.
    """
    tags: list[int] = []

    def swallow(obj: Any, _event: str) -> None:
        for tag in tags:
            command = obj.GetCommand(tag)
            if command is not None:
                command.SetAbortFlag(1)

    for event in ("KeyPressEvent", "KeyReleaseEvent", "CharEvent"):
        tags.append(interactor.AddObserver(event, swallow, 100.0))
    return tags


class warnings_to_messages:
    """Context manager: show warnings raised in the block as status messages.

    Binding a mesh warns when some of its points are outside the cage; in the window
    that is news for the status bar, not an error.
    """

    def __init__(self, on_message: MessageCallback) -> None:
        self.on_message = on_message

    def __enter__(self) -> None:
        self._catcher = warnings.catch_warnings(record=True)
        self._caught = self._catcher.__enter__()
        warnings.simplefilter("always")

    def __exit__(self, *exc: Any) -> None:
        self._catcher.__exit__(*exc)
        if exc[0] is None:
            for caught in self._caught:
                self.on_message(plain_message(str(caught.message)))


def plain_message(text: str) -> str:
    """``text`` without asides that name the API (``"(... in Deformer.outside)"``):
    what a status bar says to a user, not to a programmer."""
    return re.sub(r"\s*\([^()]*\b[A-Z]\w*\.[a-z_]\w*[^()]*\)", "", text)


class _kept_camera:
    """Context manager: restore the plotter's camera after the block."""

    def __init__(self, plotter: "pv.BasePlotter") -> None:
        self.plotter = plotter
        self.camera = plotter.camera

    def __enter__(self) -> None:
        cam = self.camera
        self.saved = (cam.GetPosition(), cam.GetFocalPoint(), cam.GetViewUp(),
                      cam.GetParallelScale(), cam.GetParallelProjection(), cam.GetViewAngle())

    def __exit__(self, *exc: Any) -> None:
        cam = self.camera
        position, focal, up, scale, parallel, angle = self.saved
        cam.SetPosition(position)
        cam.SetFocalPoint(focal)
        cam.SetViewUp(up)
        cam.SetParallelScale(scale)
        cam.SetParallelProjection(parallel)
        cam.SetViewAngle(angle)
        self.plotter.renderer.ResetCameraClippingRange()


def _xyz(vertex: ArrayLike) -> tuple[float, float, float]:
    v = np.asarray(vertex, dtype=np.float64).reshape(-1)
    return (float(v[0]), float(v[1]), float(v[2]) if v.size > 2 else 0.0)


def _rgb(color: str) -> tuple[float, float, float]:
    import pyvista as pv

    return pv.Color(color).float_rgb
