"""Drawing a cage or a mesh polygon by left clicks on the z = 0 plane (no Qt).

:class:`DrawingTool` adds a vertex where a left click meets the plane
(:func:`hcvis.interaction.picking.display_to_world`). The polygon being drawn (the *draft*) closes
between its last and first vertex; edges that cross another edge are drawn red and the
reason is kept in :attr:`DrawingTool.problem` (:func:`polygon_problem`). A valid cage
draft becomes the model's cage; a mesh draft becomes the model's mesh, a closed
polyline with several segments per drawn edge (:func:`subdivided_polygon`) so that it
bends when the cage deforms it. The whole drawing is one undo step.
"""

from __future__ import annotations

import logging
from typing import TYPE_CHECKING, Any, Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._checks.polygon import crossing_edges
from ..cage import Cage
from ..errors import CageError, HcvisInputError
from .messages import MessageCallback, warnings_to_messages
from .picking import display_to_world, interactor_of

if TYPE_CHECKING:  # pragma: no cover
    import pyvista as pv

    from ..model import Model, ModelEvent

__all__ = ["CROSSING_COLOR", "DRAFT_COLOR", "DrawingTool", "polygon_problem", "subdivided_polygon"]

log = logging.getLogger(__name__)

#: Priority of the drawing tool's mouse observer: above every widget and style.
_CLICK_PRIORITY = 10.0

DRAFT_COLOR = "darkorange"
CROSSING_COLOR = "red"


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
        interactor = interactor_of(self.plotter)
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
            interactor_of(self.plotter).RemoveObserver(self._observer_tag)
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
            # Ctrl+Z is offered only when the drawing changed the model (else Undo is off)
            kept = ("the last valid outline drawn is the cage; Ctrl+Z undoes the drawing"
                    if given else "the cage is as it was")
            self.on_message(f"drawing dropped ({problem}): {kept}")
        self._refresh()
        return had_draft and problem is not None

    def cancel(self) -> bool:
        """Stop drawing and put the model back as it was before the drawing (Esc).

        Returns
        -------
        bool: True if there was a drawing to cancel.
        """
        if self.kind is None and not self._points:
            return False
        changed = self._own_step
        self._points = []
        self._draft_kind = None
        self._crossing = np.zeros(0, dtype=np.int64)
        self.stop()  # ends the drawing's undo step
        if changed and self.model.can_undo:
            self.model.undo()  # the drawing was one step: the cage or mesh from before
        return True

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
