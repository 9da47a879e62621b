"""Side by side: harmonic coordinates (left) and mean value coordinates (right).

Same cage, same vertex, same moved cage and mesh, two coordinate families. The right
side outlines where the mean value coordinate is *negative* (a point there moves
against the handle): the region is filled in :data:`NEGATIVE_COLOR` and bounded by the
zero isoline in :data:`ZERO_LINE_COLOR`. Harmonic coordinates are never negative, so
the left side never shows either colour.

Each side is an ordinary :class:`hcvis.scene.Scene` of its own :class:`hcvis.model.Model`
(one per family) drawn in one of the two renderers of a ``pv.Plotter(shape=(1, 2))``
(or a window's ``QtInteractor(shape=(1, 2))``). The two side models follow a *source*
model (the window's): its cage, mesh, moved cage and view settings are copied to both
sides as they change, so dragging a handle in the source moves both pictures.

>>> import pyvista as pv, hcvis
>>> from hcvis.model import Model
>>> from hcvis.compare import Comparison
>>> model = Model(hcvis.Cage([[0, 0], [3, 0], [3, 3], [2, 3], [2, 1], [1, 1], [1, 3], [0, 3]]),
...               level=5)
>>> pl = pv.Plotter(shape=(1, 2), off_screen=True)
>>> comparison = Comparison(pl, model)
>>> comparison.compute()          # both families, for the source's cage
>>> model.select_vertex(4)        # both sides follow
>>> round(comparison.negative_fraction(), 2) > 0
True
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING, Any, Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._typing import ProgressCallback
from ._engine.carried import CarriedPoints
from .cage import Cage
from .errors import HcvisInputError
from .grid import INTERACTIVE_LEVEL
from .model import Model, ModelEvent

if TYPE_CHECKING:  # pragma: no cover
    import pyvista as pv

    from .field import CoordinateField

__all__ = [
    "FAMILY_TITLES",
    "NEGATIVE_COLOR",
    "ZERO_LINE_COLOR",
    "Comparison",
    "render_comparison_png",
]

#: Fill colour of the region where the mean value coordinate is negative.
NEGATIVE_COLOR = "#ff5cd6"
#: Colour of the zero isoline of the mean value coordinate (drawn from half a cell
#: inside the cage: on the cage itself the coordinate is zero along most edges).
ZERO_LINE_COLOR = "#ff9900"
#: Titles drawn above each side.
FAMILY_TITLES = {"harmonic": "harmonic coordinates", "mean-value": "mean value coordinates"}
#: The two families, left to right.
SIDES = ("harmonic", "mean-value")

# Heights of the overlays, in units of 1e-3 times the cage's size (the scene's layers
# are field 0, mesh 1, isolines 2, labels 3, cage 4-7): the negative region lies on
# the field, under the mesh; the zero line above the grey isolines.
_NEGATIVE_Z = 0.5
_ZERO_LINE_Z = 2.5
_NEGATIVE_THRESHOLD = -1e-12
_LOWER_EDGE = 4  # vtkCornerAnnotation's index of the "lower_edge" position
_VIEW_FIELDS = (
    "selected_vertex", "cmap", "isolines", "show_edges", "show_labels", "show_mesh",
    "mode", "show_cage", "show_field", "deform_field",
)


class Comparison:
    """Harmonic and mean value coordinates of ``model``'s cage, side by side.

    Parameters
    ----------
    plotter : pyvista.BasePlotter
        With (at least) two renderers side by side, e.g. ``pv.Plotter(shape=(1, 2))``;
        renderer 0 shows harmonic coordinates, renderer 1 mean value coordinates.
    model : hcvis.model.Model
        The source: its 2D cage, mesh, moved cage and view settings are shown and
        followed. Its field is reused for the side of its family when current.

    Attributes
    ----------
    models : dict[str, Model]
        The side models, by family (``"harmonic"``, ``"mean-value"``).
    scenes : dict[str, hcvis.scene.Scene]
    actors : dict[str, Any]
        The comparison's own actors: ``"negative"`` (filled region), ``"zero_line"``
        the two ``"title-<family>"`` texts and the two ``"stats-<family>"`` lines under
        the pictures (smallest value of the coordinate, negative share).

    Call :meth:`compute` (or :meth:`set_field` with fields computed elsewhere) to give
    the sides their fields; after the source's cage changes they are stale until then.
    """

    def __init__(self, plotter: "pv.BasePlotter", model: Model) -> None:
        import pyvista as pv
        from pyvista.plotting.mapper import DataSetMapper

        from .scene import Scene

        renderers = getattr(plotter, "renderers", None)
        if renderers is None or len(renderers) < 2:
            raise HcvisInputError(
                "the side-by-side view needs a plotter with two renderers: "
                "pv.Plotter(shape=(1, 2))"
            )
        if model.cage is None:
            raise HcvisInputError("the side-by-side view needs a model with a cage")
        if model.cage.dim != 2:
            raise HcvisInputError("the side-by-side view draws 2D cages only")
        self.plotter = plotter
        self.source = model
        self.models: dict[str, Model] = {}
        self.scenes: dict[str, Any] = {}
        self.actors: dict[str, Any] = {}
        self.datasets: dict[str, Any] = {}
        # (field, coordinates at every node (closed form outside too), overlay grid)
        self._outside_cache: tuple[Any, NDArray[np.float64], Any] | None = None
        # overlay points at rest, their mean value coordinates (lazily), warped or not
        self._overlay_rest: dict[str, NDArray[np.float64]] = {}
        self._overlay_carried: dict[str, CarriedPoints] = {}
        self._overlay_warped = False
        previous = _active_index(plotter)
        for column, family in enumerate(SIDES):
            side = Model(model.cage, level=model.level, family=family)
            self.models[family] = side
            plotter.subplot(0, column)
            self.scenes[family] = Scene(plotter, side)
            title = plotter.add_text(
                FAMILY_TITLES[family], position="upper_edge", font_size=11, color="#1a1a1a",
                name=f"hcvis-title-{family}",
            )
            self.actors[f"title-{family}"] = title
            stats = plotter.add_text(
                "", position="lower_edge", font_size=9, color="#1a1a1a",
                name=f"hcvis-stats-{family}",
            )
            self.actors[f"stats-{family}"] = stats
        # the mean value side's overlays
        plotter.subplot(0, 1)
        for name, colour in (("negative", NEGATIVE_COLOR), ("zero_line", ZERO_LINE_COLOR)):
            dataset = pv.UnstructuredGrid() if name == "negative" else pv.PolyData()
            mapper = DataSetMapper(dataset)
            mapper.scalar_visibility = False
            actor = pv.Actor(mapper=mapper)
            actor.pickable = False
            actor.prop.color = colour
            actor.prop.lighting = False
            actor.prop.line_width = 3.0
            plotter.add_actor(actor, name=f"hcvis-{name}", reset_camera=False)
            self.actors[name] = actor
            self.datasets[name] = dataset
        _set_active_index(plotter, previous)
        self._copy_from_source(everything=True)
        self._handlers: dict[str, Callable[[ModelEvent], Any]] = {
            "cage": self._on_source_cage,
            "mesh": self._on_source_mesh,
            "field": self._on_source_field,
            "moved": self._on_source_moved,
            "view": self._on_source_view,
        }
        for event, handler in self._handlers.items():
            model.on(event, handler)
        mean_value = self.models["mean-value"]
        mean_value.on("field", self._on_overlay_change)
        mean_value.on("view", self._on_overlay_change)
        mean_value.on("moved", self._on_overlay_moved)
        self.fit_cameras()
        self._update_overlays()

    # -- fields -----------------------------------------------------------------------
    def compute(self, progress: ProgressCallback | None = None) -> None:
        """Compute every side's field that is missing or stale, at the source's level.

        ``progress(fraction, stage)`` covers both computations; it may raise
        :class:`hcvis.Cancelled` (a side computed before that keeps its field).
        """
        todo = [f for f in SIDES if self.models[f].field_stale or
                self.models[f].field is None or self.models[f].field.level != self.source.level]
        for k, family in enumerate(todo):
            side = self.models[family]
            side.level = self.source.level

            def scaled(fraction: float, stage: str, k: int = k, family: str = family) -> None:
                if progress is not None:
                    progress((k + fraction) / len(todo), f"{family}: {stage}")

            side.compute(progress=scaled if progress is not None else None)
            # the scene re-deforms the mesh on "moved": show it under the new binding
            side.set_moved(side.moved_vertices)
        if progress is not None:
            progress(1.0, "done")

    def set_field(self, field: "CoordinateField") -> None:
        """Give the side of ``field.family`` a field computed elsewhere (e.g. a worker)."""
        if field.family not in self.models:
            raise HcvisInputError(f"no side shows the {field.family!r} family")
        self.models[field.family].set_field(field)

    @property
    def fields(self) -> dict[str, "CoordinateField | None"]:
        """The current field of each side (``None`` while missing or stale)."""
        return {
            family: (None if side.field_stale else side.field)
            for family, side in self.models.items()
        }

    def negative_fraction(self) -> float:
        """Fraction of the inside grid nodes where the shown mean value coordinate < 0."""
        field = self.fields["mean-value"]
        if field is None:
            return 0.0
        values = field.coordinate(self.models["mean-value"].view.selected_vertex)
        values = values[~np.isnan(values)]
        return float(np.mean(values < _NEGATIVE_THRESHOLD)) if values.size else 0.0

    # -- drawing ----------------------------------------------------------------------
    def render(self) -> None:
        """Redraw the plotter now."""
        self.plotter.render()

    def screenshot(self, path: str | os.PathLike[str]) -> None:
        """Render and save a PNG of both sides at ``path`` (atomically)."""
        from .scene import save_png

        self.render()
        save_png(self.plotter, path)

    def detach(self) -> None:
        """Stop following the source model and remove the comparison's actors."""
        self.source.disconnect(self)
        self.models["mean-value"].disconnect(self)
        previous = _active_index(self.plotter)
        for column, family in enumerate(SIDES):
            self.plotter.subplot(0, column)
            self.scenes[family].detach()
            for name in ("title", "stats"):
                self.plotter.remove_actor(f"hcvis-{name}-{family}", reset_camera=False,
                                          render=False)
        self.plotter.subplot(0, 1)
        for name in ("negative", "zero_line"):
            self.plotter.remove_actor(f"hcvis-{name}", reset_camera=False, render=False)
        _set_active_index(self.plotter, previous)
        self.actors.clear()

    def fit_cameras(self) -> None:
        """Both renderers: straight down on the cage, filling each half, views linked."""
        cage = self.source.cage
        lower, upper = cage.bounds
        if self.source.moved_vertices is not None:  # keep the moved cage in view too
            lower = np.minimum(lower, self.source.moved_vertices.min(axis=0))
            upper = np.maximum(upper, self.source.moved_vertices.max(axis=0))
        size = float((upper - lower).max())
        margin = 0.06 * size
        width, height = self.plotter.window_size
        aspect = 0.86 * (width / 2) / max(height, 1)  # the scalar bar takes the right edge
        half_height = 0.5 * max(
            (upper[1] - lower[1]) + 2 * margin,
            ((upper[0] - lower[0]) + 2 * margin) / max(aspect, 1e-6),
        ) * 1.15  # room for the title and the line under the picture
        centre = 0.5 * (lower + upper)
        previous = _active_index(self.plotter)
        for column in range(2):
            self.plotter.subplot(0, column)
            camera = self.plotter.camera
            camera.parallel_projection = True
            camera.focal_point = (centre[0] + 0.04 * size, centre[1] + 0.03 * size, 0.0)
            camera.position = (centre[0] + 0.04 * size, centre[1] + 0.03 * size, 10.0 * size)
            camera.up = (0.0, 1.0, 0.0)
            camera.parallel_scale = half_height
            self.plotter.renderer.reset_camera_clipping_range()
        _set_active_index(self.plotter, previous)
        self.plotter.link_views()

    def _update_overlays(self) -> None:
        """Fill the negative region of the selected mean value coordinate; its zero line."""
        import pyvista as pv

        self._update_titles()
        field = self.fields["mean-value"]
        side = self.models["mean-value"]
        visible = field is not None and side.view.show_field and side.view.mode == "coordinate"
        if not visible:
            self.datasets["negative"].copy_from(pv.UnstructuredGrid(), deep=False)
            self.datasets["zero_line"].copy_from(pv.PolyData(), deep=False)
            for name in ("negative", "zero_line"):
                self.actors[name].visibility = False
            return
        index = side.view.selected_vertex
        grid = self._overlay_grid(field, index)
        size = float(np.ptp(field.cage.vertices, axis=0).max())
        # clip_scalar keeps values below `value` with invert=True, above it otherwise
        negative = grid.clip_scalar(scalars="value", value=0.0, invert=True)
        if negative.n_points:
            negative = negative.clip_scalar(scalars="depth", value=0.0, invert=False)
        if negative.n_points:
            negative.points[:, 2] = _NEGATIVE_Z * 1e-3 * size
        else:
            negative = pv.UnstructuredGrid()
        negative.clear_data()
        zero = grid.contour(isosurfaces=[0.0], scalars="value", method="contour")
        if zero.n_points:
            zero.point_data["depth"] = _signed_distance(np.asarray(zero.points), field.cage)
            # the coordinate is zero on most of the cage: draw the line inside only
            zero = zero.clip_scalar(scalars="depth", value=0.5 * field.spacing, invert=False)
        if zero.n_points:
            zero.points[:, 2] = _ZERO_LINE_Z * 1e-3 * size
        else:
            zero = pv.PolyData()
        zero.clear_data()
        self.datasets["negative"].copy_from(negative, deep=True)
        self.datasets["zero_line"].copy_from(zero, deep=True)
        self.actors["negative"].visibility = negative.n_points > 0
        self.actors["zero_line"].visibility = zero.n_points > 0
        self._overlay_rest = {
            name: np.array(self.datasets[name].points[:, :2])
            for name in ("negative", "zero_line") if self.datasets[name].n_points
        }
        self._overlay_carried = {}
        self._overlay_warped = False
        self._warp_overlays()

    def _warp_overlays(self) -> None:
        """Carry the overlays along with a moved cage when the scene's field follows it.

        The overlays are drawn where the mean value side's scene draws the field: at
        rest, or (view setting ``deform_field``) mapped by the mean value coordinates
        of the rest positions onto the moved cage, like the field and its isolines.
        """
        side = self.models["mean-value"]
        follows = bool(getattr(side.view, "deform_field", False)
                       and side.moved_vertices is not None)
        if not follows and not self._overlay_warped:
            return
        from .mean_value import mean_value_coordinates

        for name, rest in self._overlay_rest.items():
            dataset = self.datasets[name]
            if dataset.n_points != len(rest):
                continue
            if follows:
                if name not in self._overlay_carried:
                    self._overlay_carried[name] = CarriedPoints.dense(
                        mean_value_coordinates(side.cage, rest))
                xy = self._overlay_carried[name].place(np.asarray(side.current_vertices))
            else:
                xy = rest
            dataset.points[:, :2] = xy
            dataset.GetPoints().Modified()
        self._overlay_warped = follows

    def _update_titles(self) -> None:
        """Under each side: the smallest value of the shown coordinate (and, for mean
        value coordinates, how much of the cage is negative)."""
        for family in SIDES:
            field = self.fields[family]
            view = self.models[family].view
            text = ""
            if field is not None and view.mode == "coordinate":
                values = field.coordinate(view.selected_vertex)
                values = values[~np.isnan(values)]
                if values.size:
                    low = float(values.min())
                    text = f"vertex {view.selected_vertex}: min {low:.3f}"
                    if low < _NEGATIVE_THRESHOLD:
                        share = 100.0 * float(np.mean(values < _NEGATIVE_THRESHOLD))
                        text += f", < 0 on {share:.0f}% (pink)"
            self.actors[f"stats-{family}"].SetText(_LOWER_EDGE, text)

    def _overlay_grid(self, field: "CoordinateField", index: int) -> "pv.ImageData":
        """The field's grid with the coordinate ``"value"`` (the exact closed form
        outside the cage too, so contours reach the cage) and ``"depth"``, the signed
        distance to the cage (positive inside) that clips the overlays to it."""
        import pyvista as pv

        from .mean_value import mean_value_coordinates

        if self._outside_cache is None or self._outside_cache[0] is not field:
            grid = field.grid
            points = np.asarray(grid.points)[:, :2]
            values = np.array(grid.point_data["coordinates"])
            outside = np.isnan(values[:, 0])
            if outside.any():
                values[outside] = mean_value_coordinates(field.cage, points[outside])
            image = pv.ImageData(dimensions=grid.dimensions, origin=grid.origin,
                                 spacing=grid.spacing)
            image.point_data["depth"] = _signed_distance(points, field.cage)
            self._outside_cache = (field, values, image)
        _, values, image = self._outside_cache
        image.point_data["value"] = values[:, index]
        return image

    # -- following the source ---------------------------------------------------------
    def _copy_from_source(self, *, everything: bool = False) -> None:
        source = self.source
        for family, side in self.models.items():
            if everything:
                side.set_mesh(source.mesh, path=source.mesh_path)
            side.set_moved(source.moved_vertices)
            side.set_view(**{name: getattr(source.view, name) for name in _VIEW_FIELDS
                             if hasattr(source.view, name)})
            if (source.field is not None and not source.field_stale
                    and source.field.family == family and side.field is not source.field):
                side.set_field(source.field)

    def _on_source_cage(self, event: ModelEvent) -> None:
        cage = self.source.cage
        if cage is None or cage.dim != 2:
            return
        previous = _active_index(self.plotter)
        for column, family in enumerate(SIDES):
            self.plotter.subplot(0, column)  # the scene fits its camera to the new cage
            self.models[family].set_cage(cage)
        _set_active_index(self.plotter, previous)
        self._outside_cache = None
        self.fit_cameras()
        self._update_overlays()

    def _on_source_mesh(self, event: ModelEvent) -> None:
        for side in self.models.values():
            side.set_mesh(self.source.mesh, path=self.source.mesh_path)

    def _on_source_field(self, event: ModelEvent) -> None:
        self._copy_from_source()

    def _on_source_moved(self, event: ModelEvent) -> None:
        moved = self.source.moved_vertices
        for side in self.models.values():
            if event.index is not None and moved is not None and side.moved_vertices is not None:
                side.move_vertex(event.index, moved[event.index])
            else:
                side.set_moved(moved)

    def _on_source_view(self, event: ModelEvent) -> None:
        changes = {name: getattr(self.source.view, name) for name in event.changed
                   if name in _VIEW_FIELDS}
        if changes:
            for side in self.models.values():
                side.set_view(**changes)

    def _on_overlay_change(self, event: ModelEvent) -> None:
        if event.type == "view":
            if {"selected_vertex", "mode", "show_field"} & event.changed:
                self._update_overlays()
            elif "deform_field" in event.changed:
                self._warp_overlays()
            return
        self._update_overlays()

    def _on_overlay_moved(self, event: ModelEvent) -> None:
        self._warp_overlays()


def render_comparison_png(
    cage: Cage | ArrayLike,
    path: str | os.PathLike[str],
    *,
    vertex: int = 0,
    level: int = INTERACTIVE_LEVEL,
    mesh: "pv.DataSet | None" = None,
    moved_vertices: ArrayLike | None = None,
    size: tuple[int, int] = (1600, 800),
    progress: ProgressCallback | None = None,
    fields: "dict[str, CoordinateField] | None" = None,
) -> Comparison:
    """Draw the side-by-side view off-screen and save it as a PNG.

    Parameters
    ----------
    cage : Cage or (N, 2) float
    path : str or path-like
        The ``.png`` to write (atomically).
    vertex : int, keyword-only
        The cage vertex whose coordinate both sides show.
    level : int, keyword-only
        Grid level of both fields.
    mesh : pyvista.DataSet, keyword-only, optional
        A 2D mesh (z = 0) drawn on both sides, deformed by each family.
    moved_vertices : (N, 2) float, keyword-only, optional
        The moved cage both meshes follow.
    size : (width, height) int, keyword-only
        Picture size in pixels (both sides together).
    progress : callable, keyword-only, optional
        ``progress(fraction, stage)`` while the fields are computed.
    fields : dict, keyword-only, optional
        Fields already computed, by family (computed here when missing).

    Returns
    -------
    Comparison
        Detached from its (closed) plotter; its ``models`` and ``fields`` stay usable.
    """
    import pyvista as pv

    if not isinstance(cage, Cage):
        cage = Cage(cage)
    width, height = (int(s) for s in size)
    if not (32 <= width <= 8192 and 16 <= height <= 8192):
        raise HcvisInputError(
            f"picture size must be 32 to 8192 pixels wide and 16 to 8192 high, "
            f"got {width}x{height}"
        )
    model = Model(cage, level=level)
    if mesh is not None:
        model.set_mesh(mesh)
    if moved_vertices is not None:
        model.set_moved(cage.moved(moved_vertices))
    model.select_vertex(vertex)
    pl = pv.Plotter(shape=(1, 2), off_screen=True, window_size=(width, height), border=False)
    try:
        comparison = Comparison(pl, model)
        for field in (fields or {}).values():
            comparison.set_field(field)
        comparison.compute(progress=progress)
        comparison.screenshot(path)
        comparison.detach()
    finally:
        pl.close()
    return comparison


def _signed_distance(points: NDArray[np.float64], cage: Cage) -> NDArray[np.float64]:
    """(P,) float: distance of (P, 2) points to the 2D cage, positive inside."""
    from ._engine.polygon import contains

    points = np.asarray(points, dtype=np.float64)[:, :2]
    a = cage.vertices
    edge = np.roll(a, -1, axis=0) - a
    edge_sq = np.einsum("ij,ij->i", edge, edge)
    out = np.empty(len(points))
    step = max(1, (1 << 20) // len(a))
    for lo in range(0, len(points), step):
        p = points[lo : lo + step, None, :] - a[None]  # (P, E, 2)
        t = np.clip(np.einsum("pej,ej->pe", p, edge) / edge_sq, 0.0, 1.0)
        gap = p - t[..., None] * edge[None]
        out[lo : lo + step] = np.sqrt(np.einsum("pej,pej->pe", gap, gap).min(axis=1))
    return np.where(contains(cage, points, tol=0.0), out, -out)


def _active_index(plotter: "pv.BasePlotter") -> int:
    return int(getattr(plotter.renderers, "active_index", 0))


def _set_active_index(plotter: "pv.BasePlotter", index: int) -> None:
    shape = getattr(plotter, "shape", (1, 1))
    if len(plotter.renderers) > 1:
        plotter.subplot(*np.unravel_index(index, shape))
