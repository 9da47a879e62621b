"""Coordinate families side by side: two or three of harmonic, mean value and Green.

Same cage, same vertex, same moved cage and mesh, one renderer per family (left to
right in the order given; by default harmonic beside mean value). In 2D the sides of
families that can go negative (mean value, Green) outline where the shown coordinate is
*negative* (a point there moves against the handle): the region is filled in
:data:`NEGATIVE_COLOR` and bounded by the zero isoline in :data:`ZERO_LINE_COLOR`.
Harmonic coordinates are never negative, so their side never shows either colour. In 3D
each side draws its family's slices or isosurfaces through the same vertex and the same
posed mesh, and the renderers share one camera.

Under each side a line sums the family up: the smallest and largest coordinate over the
grid, the share of negative weights (node-vertex pairs below zero), and with a mesh and
a moved cage the largest angle distortion of the posed mesh (:mod:`hcvis.distortion`).

Each side is an ordinary :class:`hcvis.scene.Scene` of its own :class:`hcvis.model.Model`
(one per family) drawn in one of the renderers of a ``pv.Plotter(shape=(1, k))`` (or a
window's ``QtInteractor(shape=(1, k))``). The side models follow a *source* model (the
window's): its cage, mesh, moved cage and view settings are copied to every side as
they change, so dragging a handle in the source moves every picture.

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
from typing import TYPE_CHECKING, Any, Callable, Sequence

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
    "DEFAULT_FAMILIES",
    "FAMILY_TITLES",
    "check_families",
    "NEGATIVE_COLOR",
    "ZERO_LINE_COLOR",
    "Comparison",
    "render_comparison_png",
]

#: Fill colour of the region where a (mean value or Green) coordinate is negative.
NEGATIVE_COLOR = "#ff5cd6"
#: Colour of the zero isoline of that coordinate (drawn from half a cell inside the
#: cage: on the cage itself the coordinate is zero along most edges).
ZERO_LINE_COLOR = "#ff9900"
#: Titles drawn above each side.
FAMILY_TITLES = {
    "harmonic": "harmonic coordinates",
    "mean-value": "mean value coordinates",
    "green": "Green coordinates",
}
#: The families shown when none are named, left to right.
DEFAULT_FAMILIES = ("harmonic", "mean-value")
#: Families whose 2D side outlines its negative region (harmonic ones never go negative).
_OUTLINED = ("mean-value", "green")

# Heights of the overlays, in units of 1e-3 times the cage's size (the scene's layers
# are field 0, mesh 1, isolines 2, labels 3, cage 4-7): the negative region lies on
# the field, under the mesh; the zero line above the grey isolines.
_NEGATIVE_Z = 0.5
_ZERO_LINE_Z = 2.5
_NEGATIVE_THRESHOLD = -1e-12
#: A weight counts as negative in the line under a side below this: far below what
#: changes a picture, far above the float32 rounding of a stored 3D harmonic field.
NEGATIVE_WEIGHT = -1e-6
_LOWER_EDGE = 4  # vtkCornerAnnotation's index of the "lower_edge" position
_VIEW_FIELDS = (
    "selected_vertex", "cmap", "isolines", "show_edges", "show_labels", "show_mesh",
    "mode", "show_cage", "show_field", "deform_field",
)


def check_families(families: "Sequence[str] | str | None") -> tuple[str, ...]:
    """Two or three distinct coordinate families, as a tuple (left to right).

    ``families`` may be a sequence or a comma-separated string (``"harmonic,green"``);
    ``None`` gives :data:`DEFAULT_FAMILIES`. HcvisInputError names what is wrong.
    """
    from .field import FAMILIES

    if families is None:
        return DEFAULT_FAMILIES
    if isinstance(families, str):
        families = [name.strip() for name in families.split(",") if name.strip()]
    chosen = tuple(str(name) for name in families)
    unknown = [name for name in chosen if name not in FAMILIES]
    if unknown:
        raise HcvisInputError(
            f"unknown coordinate family {unknown[0]!r}: choose two or three of "
            f"{', '.join(FAMILIES)}"
        )
    if len(set(chosen)) != len(chosen):
        raise HcvisInputError(f"families {', '.join(chosen)}: each family once")
    if not 2 <= len(chosen) <= 3:
        raise HcvisInputError(
            f"compare shows two or three families side by side, got {len(chosen)}"
        )
    return chosen


class Comparison:
    """Two or three coordinate families of ``model``'s cage, side by side.

    Parameters
    ----------
    plotter : pyvista.BasePlotter
        With (at least) one renderer per family side by side, e.g.
        ``pv.Plotter(shape=(1, 3))``; renderer k shows ``families[k]``.
    model : hcvis.model.Model
        The source: its cage (2D or 3D), mesh, moved cage and view settings are shown
        and followed. Its field is reused for the side of its family when current.
    families : sequence of str, keyword-only
        Two or three of ``"harmonic"``, ``"mean-value"``, ``"green"`` (default
        :data:`DEFAULT_FAMILIES`).

    Attributes
    ----------
    families : tuple of str
    models : dict[str, Model]
        The side models, by family.
    scenes : dict[str, hcvis.scene.Scene]
    actors : dict[str, Any]
        The comparison's own actors: in 2D ``"negative-<family>"`` (filled region) and
        ``"zero_line-<family>"`` for each side that can go negative, and for every side
        ``"title-<family>"`` and ``"stats-<family>"`` (the line under the picture).
    datasets : dict[str, Any]
        The overlays' datasets, by the same names.

    Call :meth:`compute` (or :meth:`set_field` with fields computed elsewhere) to give
    the sides their fields; after the source's cage changes they are stale until then.
    """

    def __init__(
        self,
        plotter: "pv.BasePlotter",
        model: Model,
        *,
        families: "Sequence[str] | str | None" = None,
    ) -> None:
        import pyvista as pv
        from pyvista.plotting.mapper import DataSetMapper

        from .scene import Scene

        self.families = check_families(families)
        renderers = getattr(plotter, "renderers", None)
        if renderers is None or len(renderers) < len(self.families):
            k = len(self.families)
            raise HcvisInputError(
                f"the side-by-side view of {k} families needs a plotter with "
                f"{('two', 'three')[k - 2]} renderers: pv.Plotter(shape=(1, {k}))"
            )
        if model.cage is None:
            raise HcvisInputError("the side-by-side view needs a model with a cage")
        self.plotter = plotter
        self.source = model
        self.models: dict[str, Model] = {}
        self.scenes: dict[str, Any] = {}
        self.actors: dict[str, Any] = {}
        self.datasets: dict[str, Any] = {}
        # per outlined family: (field, coordinates at every node, overlay grid)
        self._outside_cache: dict[str, tuple[Any, NDArray[np.float64], Any]] = {}
        # overlay points at rest and how to carry them with a moved cage, by overlay name
        self._overlay_rest: dict[str, NDArray[np.float64]] = {}
        self._overlay_carry: dict[str, Callable[[NDArray[np.float64]], NDArray[np.float64]]] = {}
        self._overlay_warped: dict[str, bool] = {}
        # per field: (min, max, negative share) over the inside nodes
        self._field_stats: dict[str, tuple[Any, tuple[float, float, float]]] = {}
        self._faces: tuple[Any, list[NDArray[np.int64]]] | None = None  # (mesh, face groups)
        self._titles_stale = False
        previous = _active_index(plotter)
        for column, family in enumerate(self.families):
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
                "", position="lower_edge", font_size=8, color="#1a1a1a",
                name=f"hcvis-stats-{family}",
            )
            self.actors[f"stats-{family}"] = stats
            if family in _OUTLINED:
                for name, colour in (("negative", NEGATIVE_COLOR), ("zero_line", ZERO_LINE_COLOR)):
                    dataset = pv.UnstructuredGrid() if name == "negative" else pv.PolyData()
                    mapper = DataSetMapper(dataset)
                    mapper.scalar_visibility = False
                    actor = pv.Actor(mapper=mapper)
                    actor.pickable = False
                    actor.visibility = False
                    actor.prop.color = colour
                    actor.prop.lighting = False
                    actor.prop.line_width = 3.0
                    key = f"{name}-{family}"
                    plotter.add_actor(actor, name=f"hcvis-{key}", reset_camera=False)
                    self.actors[key] = actor
                    self.datasets[key] = dataset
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
        for family in self.families:
            side = self.models[family]
            side.on("field", lambda event, family=family: self._on_side_change(family, event))
            side.on("view", lambda event, family=family: self._on_side_change(family, event))
            side.on("moved", lambda event, family=family: self._on_side_moved(family, event))
        self.fit_cameras()
        for family in self.families:
            self._update_overlays(family)

    # -- fields -----------------------------------------------------------------------
    def compute(self, progress: ProgressCallback | None = None) -> None:
        """Compute every side's field that is missing or stale, at the source's level.

        ``progress(fraction, stage)`` covers all computations; it may raise
        :class:`hcvis.Cancelled` (a side computed before that keeps its field).
        """
        todo = [f for f in self.families if self.models[f].field_stale or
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

    def negative_fraction(self, family: str | None = None) -> float:
        """Fraction of the inside grid nodes where the shown coordinate of ``family``
        (default: the first side that can go negative) is below zero."""
        if family is None:
            family = next((f for f in self.families if f in _OUTLINED), self.families[0])
        field = self.fields.get(family)
        if field is None:
            return 0.0
        values = field.coordinate(self.models[family].view.selected_vertex)
        values = values[~np.isnan(values)]
        return float(np.mean(values < _NEGATIVE_THRESHOLD)) if values.size else 0.0

    def summary(self, family: str) -> dict[str, float]:
        """What the line under ``family``'s side says, as numbers.

        Returns
        -------
        dict
            ``min`` and ``max`` (over every coordinate at every inside node),
            ``negative_share`` (fraction of those weights below :data:`NEGATIVE_WEIGHT`) and
            ``max_angle_distortion`` (degrees, of the posed mesh's faces; NaN without
            a mesh with faces, 0 for the rest cage). NaN values while the field is
            missing.
        """
        nan = float("nan")
        field = self.fields.get(family)
        low = high = share = nan
        if field is not None:
            low, high, share = self._stats_of(family, field)
        return {"min": low, "max": high, "negative_share": share,
                "max_angle_distortion": self._angle_distortion(family)}

    def _stats_of(self, family: str, field: "CoordinateField") -> tuple[float, float, float]:
        cached = self._field_stats.get(family)
        if cached is not None and cached[0] is field:
            return cached[1]
        low, high, negative, count = np.inf, -np.inf, 0, 0
        for _, values in field._node_blocks():
            if len(values) == 0:
                continue
            low, high = min(low, float(values.min())), max(high, float(values.max()))
            negative += int(np.count_nonzero(values < NEGATIVE_WEIGHT))
            count += values.size
        stats = (low, high, negative / count) if count else (float("nan"),) * 3
        self._field_stats[family] = (field, stats)
        return stats

    def _angle_distortion(self, family: str) -> float:
        """Largest change of a corner angle of the posed mesh's faces, degrees."""
        from .distortion import angle_distortion, face_groups

        side = self.models[family]
        mesh = side.mesh
        if mesh is None:
            return float("nan")
        if self._faces is None or self._faces[0] is not mesh:
            self._faces = (mesh, face_groups(mesh)[1])
        groups = self._faces[1]
        if not groups:
            return float("nan")
        if side.moved_vertices is None or side.deformer is None:
            return 0.0
        rest = np.asarray(mesh.points, dtype=np.float64)
        posed = np.asarray(side.deformed_points(), dtype=np.float64)
        if posed.shape[1] == 2:
            posed = np.column_stack([posed, rest[:, 2]])
        values = angle_distortion(rest, posed, groups)
        values = values[np.isfinite(values)]
        return float(values.max()) if values.size else 0.0

    # -- drawing ----------------------------------------------------------------------
    def render(self) -> None:
        """Redraw the plotter now (and the lines under the sides, after a drag)."""
        if self._titles_stale and not self.source.dragging:
            self._titles_stale = False
            self._update_titles()
        self.plotter.render()

    def screenshot(self, path: str | os.PathLike[str]) -> None:
        """Render and save a PNG of every side at ``path`` (atomically)."""
        from .scene import save_png

        self._update_titles()
        self.render()
        save_png(self.plotter, path)

    def detach(self) -> None:
        """Stop following the source model and remove the comparison's actors."""
        self.source.disconnect(self)
        previous = _active_index(self.plotter)
        for column, family in enumerate(self.families):
            self.models[family].disconnect(self)
            self.plotter.subplot(0, column)
            self.scenes[family].detach()
            for name in ("title", "stats", "negative", "zero_line"):
                key = f"{name}-{family}"
                if key in self.actors:
                    self.plotter.remove_actor(f"hcvis-{key}", reset_camera=False, render=False)
        _set_active_index(self.plotter, previous)
        self.actors.clear()

    def fit_cameras(self) -> None:
        """Every renderer: the same view of the cage, views linked (one camera).

        2D: straight down on the cage, filling each side. 3D: the scene's own camera
        of the first side (its up axis and front), shared by the others.
        """
        cage = self.source.cage
        previous = _active_index(self.plotter)
        if cage.dim == 3:
            self.plotter.subplot(0, 0)
            self.scenes[self.families[0]].reset_camera()
            first = self.plotter.renderers[0].camera
            first.zoom(0.85)  # room for the title above and the lines under the picture
            for column in range(1, len(self.families)):
                self.plotter.subplot(0, column)
                self.plotter.renderer.camera = first
            _set_active_index(self.plotter, previous)
            self.plotter.link_views()
            return
        lower, upper = cage.bounds
        if self.source.moved_vertices is not None:  # keep the moved cage in view too
            lower = np.minimum(lower, self.source.moved_vertices.min(axis=0))
            upper = np.maximum(upper, self.source.moved_vertices.max(axis=0))
        size = float((upper - lower).max())
        margin = 0.06 * size
        width, height = self.plotter.window_size
        sides = len(self.families)
        aspect = 0.86 * (width / sides) / max(height, 1)  # the scalar bar takes the right edge
        half_height = 0.5 * max(
            (upper[1] - lower[1]) + 2 * margin,
            ((upper[0] - lower[0]) + 2 * margin) / max(aspect, 1e-6),
        ) * 1.15  # room for the title and the line under the picture
        centre = 0.5 * (lower + upper)
        for column in range(sides):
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

    def _update_overlays(self, family: str) -> None:
        """Fill the negative region of ``family``'s selected coordinate; its zero line."""
        import pyvista as pv

        self._update_titles(family)
        if family not in _OUTLINED or f"negative-{family}" not in self.datasets:
            return
        names = (f"negative-{family}", f"zero_line-{family}")
        field = self.fields[family]
        side = self.models[family]
        visible = (field is not None and field.dim == 2 and side.view.show_field
                   and side.view.mode == "coordinate")
        if not visible:
            self.datasets[names[0]].copy_from(pv.UnstructuredGrid(), deep=False)
            self.datasets[names[1]].copy_from(pv.PolyData(), deep=False)
            for name in names:
                self.actors[name].visibility = False
                self._overlay_rest.pop(name, None)
            return
        index = side.view.selected_vertex
        grid = self._overlay_grid(family, field, index)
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
        for name, shape in zip(names, (negative, zero)):
            self.datasets[name].copy_from(shape, deep=True)
            self.actors[name].visibility = shape.n_points > 0
            if self.datasets[name].n_points:
                self._overlay_rest[name] = np.array(self.datasets[name].points[:, :2])
            else:
                self._overlay_rest.pop(name, None)
            self._overlay_carry.pop(name, None)
            self._overlay_warped[name] = False
        self._warp_overlays(family)

    def _warp_overlays(self, family: str) -> None:
        """Carry ``family``'s overlays along with a moved cage when its field follows it.

        The overlays are drawn where the side's scene draws the field: at rest, or
        (view setting ``deform_field``) deformed by the side's own family from the rest
        positions onto the moved cage (Green coordinates with their face terms).
        """
        side = self.models[family]
        follows = bool(getattr(side.view, "deform_field", False)
                       and side.moved_vertices is not None)
        for name in (f"negative-{family}", f"zero_line-{family}"):
            rest = self._overlay_rest.get(name)
            if rest is None or (not follows and not self._overlay_warped.get(name)):
                continue
            dataset = self.datasets[name]
            if dataset.n_points != len(rest):
                continue
            if follows:
                if name not in self._overlay_carry:
                    self._overlay_carry[name] = _carrier(family, side.cage, rest)
                xy = self._overlay_carry[name](side.current_vertices)
            else:
                xy = rest
            dataset.points[:, :2] = xy
            dataset.GetPoints().Modified()
            self._overlay_warped[name] = follows

    def _update_titles(self, family: str | None = None) -> None:
        """Under each side (or ``family``'s): min and max coordinate, the share of
        negative weights, the posed mesh's largest angle distortion."""
        for name in self.families if family is None else (family,):
            numbers = self.summary(name)
            text = ""
            if np.isfinite(numbers["min"]):
                low, high = (round(numbers[k], 3) + 0.0 for k in ("min", "max"))  # no "-0.000"
                text = (f"min {low:.3f}, max {high:.3f}, "
                        f"{100.0 * numbers['negative_share']:.1f}% of weights < 0")
                moved = self.models[name].moved_vertices is not None
                if moved and np.isfinite(numbers["max_angle_distortion"]):
                    text += (f"\nposed mesh: angles change by up to "
                             f"{numbers['max_angle_distortion']:.1f} deg")
            self.actors[f"stats-{name}"].SetText(_LOWER_EDGE, text)

    def _overlay_grid(self, family: str, field: "CoordinateField", index: int) -> "pv.ImageData":
        """The field's grid with the coordinate ``"value"`` (continued outside the cage,
        so contours reach the cage) and ``"depth"``, the signed distance to the cage
        (positive inside) that clips the overlays to it."""
        import pyvista as pv

        cached = self._outside_cache.get(family)
        if cached is None or cached[0] is not field:
            grid = field.grid
            points = np.asarray(grid.points)[:, :2]
            values = np.array(grid.point_data["coordinates"])
            outside = np.isnan(values[:, 0])
            if outside.any():
                values[outside] = _continued_outside(family, field.cage, points[outside])
            image = pv.ImageData(dimensions=grid.dimensions, origin=grid.origin,
                                 spacing=grid.spacing)
            image.point_data["depth"] = _signed_distance(points, field.cage)
            self._outside_cache[family] = cached = (field, values, image)
        _, values, image = cached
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
        if cage is None:
            return
        previous = _active_index(self.plotter)
        for column, family in enumerate(self.families):
            self.plotter.subplot(0, column)  # the scene fits its camera to the new cage
            self.models[family].set_cage(cage)
        _set_active_index(self.plotter, previous)
        self._outside_cache.clear()
        self.fit_cameras()
        for family in self.families:
            self._update_overlays(family)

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

    def _on_side_change(self, family: str, event: ModelEvent) -> None:
        if event.type == "view":
            if {"selected_vertex", "mode", "show_field"} & event.changed:
                self._update_overlays(family)
            elif "deform_field" in event.changed:
                self._warp_overlays(family)
            return
        self._update_overlays(family)

    def _on_side_moved(self, family: str, event: ModelEvent) -> None:
        self._warp_overlays(family)
        if self.source.dragging:  # the distortion line: when the drag ends (render())
            self._titles_stale = True
        else:
            self._update_titles(family)


def _carrier(
    family: str, cage: Cage, rest: NDArray[np.float64]
) -> Callable[[NDArray[np.float64]], NDArray[np.float64]]:
    """moved (N, 2) -> (P, 2): where ``family`` takes the overlay points ``rest``."""
    if family == "green":
        from .green import GreenBinding

        return GreenBinding.at(cage, rest).place
    from .mean_value import mean_value_coordinates

    carried = CarriedPoints.dense(mean_value_coordinates(cage, rest))
    return lambda moved: carried.place(np.asarray(moved, dtype=np.float64))


def _continued_outside(family: str, cage: Cage, points: NDArray[np.float64]) -> NDArray[np.float64]:
    """(P, N): ``family``'s coordinates continued just outside a 2D cage.

    Mean value coordinates: the closed form, which is continuous across the cage.
    Green coordinates: the closed form outside jumps by the hat functions across the
    cage (a double layer), so the hat values at the nearest point of the cage are added
    back: the inside values' continuation, to first order in the distance.
    """
    if family == "green":
        from .green import green_coordinates, hat_values_at_nearest

        vertex, _ = green_coordinates(cage, points)
        return vertex + hat_values_at_nearest(cage, points)
    from .mean_value import mean_value_coordinates

    return mean_value_coordinates(cage, points)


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
    families: "Sequence[str] | str | None" = None,
) -> Comparison:
    """Draw the side-by-side view off-screen and save it as a PNG.

    Parameters
    ----------
    cage : Cage or (N, 2) float
        2D or 3D.
    path : str or path-like
        The ``.png`` to write (atomically).
    vertex : int, keyword-only
        The cage vertex whose coordinate both sides show.
    level : int, keyword-only
        Grid level of both fields.
    mesh : pyvista.DataSet, keyword-only, optional
        A mesh (z = 0 for a 2D cage) drawn on every side, deformed by each family.
    moved_vertices : (N, 2) float, keyword-only, optional
        The moved cage both meshes follow.
    size : (width, height) int, keyword-only
        Picture size in pixels (both sides together).
    progress : callable, keyword-only, optional
        ``progress(fraction, stage)`` while the fields are computed.
    fields : dict, keyword-only, optional
        Fields already computed, by family (computed here when missing).
    families : sequence of str, keyword-only, optional
        Two or three families, left to right (default :data:`DEFAULT_FAMILIES`).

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
    families = check_families(families)
    pl = pv.Plotter(shape=(1, len(families)), off_screen=True, window_size=(width, height),
                    border=False)
    try:
        comparison = Comparison(pl, model, families=families)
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
