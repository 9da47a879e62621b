"""The 3D scene: what a :class:`hcvis.model.Model` with a 3D cage looks like.

:class:`Scene3D` is the painter :class:`hcvis.scene.Scene` uses when
``model.cage.dim == 3``; it draws on any ``pv.BasePlotter`` (the window's
``QtInteractor`` or an off-screen ``pv.Plotter``) and follows the model's events. Every
dataset and actor is made once; events change points and scalars in place.

What it shows
-------------
* ``"slices"``: three orthogonal planes (normal to x, y and z) through
  :attr:`Scene3D.slice_origin` (by default the centre of the cage's bounding box),
  each cut exactly to the inside of the rest cage and colour-mapped with the selected
  vertex's coordinate (range [0, 1]). The coordinates of every slice point are read once
  per field and slice position (``field.weights``), so changing the selected vertex,
  the colour map or the mode only changes scalars; a moved cage carries the slices along
  (``view.deform_field``) by one matrix product.
  Modes as in 2D: ``"coordinate"``, ``"dominant"`` (largest coordinate) and
  ``"pou-error"`` (log10 |sum_i h_i - 1|).
* ``"isolines"``: contour lines of the selected coordinate on the slices.
* ``"isosurface"``: optionally (:attr:`Scene3D.isosurface_value`, ``None`` = off) the
  surface where the selected coordinate equals that value, cut to the cage.
* ``"cage"`` (translucent surface), ``"cage_edges"``, ``"rest_cage"`` (edges of the rest
  cage once it has moved), ``"handles"`` (the cage vertices) and ``"selected"``.
* ``"mesh"``: the mesh's surface, deformed when the cage has moved.
* ``"labels"`` (``view.show_labels``): the grid nodes of the three grid planes nearest
  the slices, coloured by label (outside / next to the cage / inside).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .errors import HcvisInputError
from .painter import (
    COLORS,
    POU_ERROR_FLOOR,
    Painter,
    annotated_lut,
    categorical_lut,
    colormap_lut,
    vertex_colours,
)

if TYPE_CHECKING:  # pragma: no cover
    import pyvista as pv

    from .model import Model, ModelEvent

__all__ = ["Scene3D"]

#: Opacity of the cage's surface (its edges are opaque).
CAGE_OPACITY = 0.18
#: How far (a fraction of the way to the cage's centre) slices that follow the selected
#: vertex cross away from it.
FOLLOW_INSET = 0.1
#: Opacity of the mesh: the slices inside it stay visible.
MESH_OPACITY = 0.45
#: Colours of the 3D scene's own parts.
COLORS_3D = {
    "cage_surface": "#8fb3d9",
    "cage_edges": "#1a1a1a",
    "mesh": "#e8e0d0",
    "isolines": "#1a1a1a",
    "isosurface": "#ff7f0e",
}


class Scene3D(Painter):
    """Draw a model with a 3D cage on ``plotter`` and keep the picture in step.

    Parameters
    ----------
    plotter : pyvista.BasePlotter
    model : hcvis.model.Model
        Its cage must be 3D.
    slice_origin : (3,) float, optional, keyword-only
        Where the three slice planes cross; default the centre of the cage's box.

    Attributes
    ----------
    actors, datasets : dict
        By layer name (see the module docstring; plus ``"scalar_bar"`` in actors).
    slice_origin : (3,) float
    isosurface_value : float or None

    Examples
    --------
    >>> import pyvista as pv, hcvis
    >>> from hcvis.model import Model
    >>> from hcvis.scene import Scene
    >>> sphere = pv.Icosphere(nsub=1)
    >>> model = Model(hcvis.Cage(sphere.points, sphere.regular_faces), level=4)
    >>> _ = model.compute()
    >>> pl = pv.Plotter(off_screen=True)
    >>> scene = Scene(pl, model)         # picks Scene3D for a 3D cage
    >>> scene.painter.set_slice_origin([0.0, 0.0, 0.2])
    >>> model.select_vertex(3)           # only the scalars change
    >>> scene.render()
    """

    dim = 3

    def __init__(
        self,
        plotter: "pv.BasePlotter",
        model: "Model",
        *,
        slice_origin: ArrayLike | None = None,
    ) -> None:
        import pyvista as pv

        if model.cage is None or model.cage.dim != 3:
            raise HcvisInputError("Scene3D draws 3D cages; this model's cage is not 3D")
        super().__init__(plotter, model)
        self._slice_origin = None if slice_origin is None else self._check_point(slice_origin)
        self.isosurface_value: float | None = None
        self._slice_field: Any = None  # the field the slice weights were read from
        self._slice_weights: NDArray[np.float64] | None = None  # (M, N)
        self._slice_rest: NDArray[np.float64] | None = None  # (M, 3)
        self._mode_lut: Any = None
        self._slice_widgets: list[Any] = []
        self._mesh_point_ids: NDArray[np.int64] | None = None

        sl = self._add("slices", pv.PolyData(), scalars=True)
        sl.prop.lighting = False
        sl.mapper.interpolate_before_map = True
        iso = self._add("isolines", pv.PolyData())
        iso.prop.color = COLORS_3D["isolines"]
        iso.prop.line_width = 1.5
        iso.prop.lighting = False
        surf = self._add("isosurface", pv.PolyData())
        surf.prop.color = COLORS_3D["isosurface"]
        surf.prop.opacity = 0.55
        self._add_labels()
        mesh = self._add("mesh", pv.PolyData())
        mesh.prop.color = COLORS_3D["mesh"]
        mesh.prop.edge_color = COLORS["mesh_edges"]
        mesh.prop.opacity = MESH_OPACITY
        cage = self._add("cage", pv.PolyData())
        cage.prop.color = COLORS_3D["cage_surface"]
        cage.prop.opacity = CAGE_OPACITY
        cage.prop.lighting = False
        for name, colour, width in (
            ("cage_edges", COLORS_3D["cage_edges"], 1.6),
            ("rest_cage", COLORS["rest_cage"], 1.0),
        ):
            actor = self._add(name, pv.PolyData())
            actor.prop.color = colour
            actor.prop.line_width = width
            actor.prop.lighting = False
        self._add_handles((9.0, 16.0))
        self._add_scalar_bar()
        self._follow()

    def detach(self) -> None:
        """Stop following the model, remove every actor and the slice widgets."""
        super().detach()
        registry = getattr(getattr(self.plotter, "widgets", None), "plane_widgets", [])
        for widget in self._slice_widgets:
            widget.Off()
            if widget in registry:
                registry.remove(widget)
        self._slice_widgets.clear()

    @staticmethod
    def _check_point(point: ArrayLike) -> NDArray[np.float64]:
        try:
            p = np.asarray(point, dtype=np.float64).reshape(-1)
        except (TypeError, ValueError):
            raise HcvisInputError(f"a slice origin is three numbers, got {point!r}") from None
        if p.shape != (3,) or not np.all(np.isfinite(p)):
            raise HcvisInputError(f"a slice origin is three finite numbers, got {point!r}")
        return p

    # -- public controls ----------------------------------------------------------------
    @property
    def slice_origin(self) -> NDArray[np.float64]:
        """(3,) float: where the slice planes cross.

        Set by :meth:`set_slice_origin`; by default they follow the selected vertex: they
        cross a tenth of the way from its rest position towards the centre of the cage's
        box, so each plane shows where that vertex's influence peaks (a plane exactly
        through a vertex would lie on the faces of a box-like cage, and show nothing) —
        except the plane across the box's thinnest side, which halves the cage there
        (for a flat cage such as the airplane's, the plane of the wings).
        """
        if self._slice_origin is not None:
            return self._slice_origin.copy()
        cage = self.model.cage
        lower, upper = cage.bounds
        centre = 0.5 * (lower + upper)
        vertex = np.array(cage.vertices[self.model.view.selected_vertex], dtype=np.float64)
        origin = vertex + FOLLOW_INSET * (centre - vertex)
        thinnest = int(np.argmin(upper - lower))
        origin[thinnest] = centre[thinnest]
        return origin

    @property
    def slices_follow_selection(self) -> bool:
        """True while the slices pass through the selected vertex (no origin was set)."""
        return self._slice_origin is None

    def set_slice_origin(self, point: ArrayLike | None) -> None:
        """Move the three slice planes to cross at ``point`` (None: follow the selection)."""
        self._slice_origin = None if point is None else self._check_point(point)
        self._build_slices()
        self._apply_visibility()

    def enable_slice_widgets(self) -> list[Any]:
        """Add one plane widget per slice (VTK widgets: no Qt): drag one to move its slice.

        Each widget stays normal to its axis; on release it calls
        :meth:`set_slice_origin` with the new coordinate along that axis (so the slices
        stop following the selection). Needs a plotter with an interactor (the window's,
        or an off-screen ``pv.Plotter``). Returns the three widgets (x, y, z).
        """
        if self._slice_widgets:
            return list(self._slice_widgets)
        lower, upper = self.model.cage.bounds
        pad = 0.02 * float((upper - lower).max())
        bounds = (lower[0] - pad, upper[0] + pad, lower[1] - pad, upper[1] + pad,
                  lower[2] - pad, upper[2] + pad)
        for axis, name in enumerate("xyz"):

            def moved(normal: Any, origin: Any, axis: int = axis) -> None:
                point = self.slice_origin
                point[axis] = float(origin[axis])
                self.set_slice_origin(point)

            widget = self.plotter.add_plane_widget(
                moved,
                normal=name,
                origin=tuple(self.slice_origin),
                bounds=bounds,
                assign_to_axis=name,
                normal_rotation=False,
                outline_translation=False,
                interaction_event="end",
                test_callback=False,
                outline_opacity=0.0,
                color=COLORS_3D["cage_edges"],
            )
            self._slice_widgets.append(widget)
        return list(self._slice_widgets)

    def _place_slice_widgets(self) -> None:
        origin = self.slice_origin
        for widget in self._slice_widgets:
            widget.SetOrigin(*origin)

    def set_isosurface(self, value: float | None) -> None:
        """Show the surface where the selected coordinate equals ``value`` (None: hide)."""
        if value is not None:
            value = float(value)
            if not 0.0 < value < 1.0:
                raise HcvisInputError(f"an isosurface value lies strictly between 0 and 1, got {value}")
        self.isosurface_value = value
        self._update_isosurface()
        self._apply_visibility()

    def reset_camera(self) -> None:
        """An oblique view of the cage, the moved cage and the mesh."""
        model = self.model
        boxes = [model.cage.vertices, model.current_vertices]
        points = model.deformed_points()
        if points is not None and len(points):
            boxes.append(points)
        stacked = np.vstack([np.asarray(b)[:, :3] for b in boxes])
        lower, upper = stacked.min(axis=0), stacked.max(axis=0)
        renderer = self.renderer
        renderer.camera.parallel_projection = False
        centre = 0.5 * (lower + upper)
        size = float(np.linalg.norm(upper - lower))
        direction = np.array([1.0, -1.35, 0.9])
        direction /= np.linalg.norm(direction)
        camera = renderer.camera
        camera.focal_point = tuple(centre)
        camera.position = tuple(centre + 2.2 * size * direction)
        camera.up = (0.0, 0.0, 1.0)
        renderer.reset_camera(bounds=(lower[0], upper[0], lower[1], upper[1], lower[2], upper[2]),
                              render=False)
        renderer.ResetCameraClippingRange()

    # -- events -------------------------------------------------------------------------
    def _on_cage(self, event: "ModelEvent | None") -> None:
        import pyvista as pv

        cage = self.model.cage
        assert cage is not None and cage.dim == 3
        faces = np.c_[np.full(len(cage.faces), 3), cage.faces].ravel()
        surface = pv.PolyData(np.array(cage.vertices, dtype=np.float64), faces)
        self.datasets["cage"].copy_from(surface)
        edges = pv.PolyData(np.array(cage.vertices, dtype=np.float64))
        edges.lines = np.c_[np.full(len(cage.edges), 2), cage.edges].ravel()
        self.datasets["rest_cage"].copy_from(edges)
        self.datasets["cage_edges"].copy_from(edges.copy())
        self.datasets["handles"].copy_from(pv.PolyData(np.array(cage.vertices)))
        self._slice_field = None
        self._on_field(None)
        self._on_moved(None)
        if event is not None:
            self.reset_camera()

    def _on_mesh(self, event: "ModelEvent | None") -> None:
        import pyvista as pv

        mesh = self.model.mesh
        target = self.datasets["mesh"]
        self._mesh_point_ids = None
        if mesh is None:
            target.copy_from(pv.PolyData())
        else:
            surface = pv.wrap(mesh)
            if not isinstance(surface, pv.PolyData):
                # a volume mesh: draw its surface, remembering which mesh point each is
                surface = surface.extract_surface(
                    pass_pointid=True, pass_cellid=False, algorithm="dataset_surface"
                )
                self._mesh_point_ids = np.asarray(
                    surface.point_data["vtkOriginalPointIds"], dtype=np.int64
                )
            copy = surface.copy(deep=True)
            copy.clear_data()
            target.copy_from(copy)
        self._on_moved(None)

    def _on_field(self, event: "ModelEvent | None") -> None:
        model = self.model
        if model.field is not None and not model.field_stale:
            if self._slice_field is not model.field:
                self._build_slices()
            else:
                self._update_scalars()
        else:
            self._slice_field = None
            self._slice_weights = None
            self.datasets["slices"].copy_from(_empty())
            self.datasets["isolines"].copy_from(_empty())
            self.datasets["isosurface"].copy_from(_empty())
            self.datasets["labels"].copy_from(_empty())
        self._apply_visibility()

    def _on_moved(self, event: "ModelEvent | None") -> None:
        model = self.model
        current = np.asarray(model.current_vertices, dtype=np.float64)
        for name in ("cage", "cage_edges", "handles"):
            ds = self.datasets[name]
            if ds.n_points == len(current):
                ds.points[:] = current
                ds.GetPoints().Modified()
        self._update_selected()
        target = self.datasets["mesh"]
        if target.n_points:
            points = model.deformed_points()
            if points is not None and self._mesh_point_ids is not None:
                points = points[self._mesh_point_ids]
            if points is not None and len(points) == target.n_points:
                target.points[:] = points
                target.GetPoints().Modified()
        self._warp_slices()
        self._apply_visibility()

    def _on_view(self, event: "ModelEvent") -> None:
        changed = event.changed
        if "selected_vertex" in changed and self.slices_follow_selection:
            self._build_slices()
        elif {"selected_vertex", "cmap", "mode", "isolines"} & changed:
            self._update_scalars()
        if "deform_field" in changed:
            self._warp_slices()
        if "selected_vertex" in changed:
            self._update_selected()
        self._apply_visibility()

    # -- slices --------------------------------------------------------------------------
    def _build_slices(self) -> None:
        """Cut the three planes to the rest cage and read every coordinate at their points."""
        import pyvista as pv

        field = self.model.field
        if field is None or self.model.field_stale:
            return
        grid = field.grid
        origin = np.asarray(grid.origin, dtype=np.float64)
        spacing = float(grid.spacing[0])
        dims = np.asarray(grid.dimensions)
        cage_surface = pv.PolyData(
            np.array(field.cage.vertices),
            np.c_[np.full(len(field.cage.faces), 3), field.cage.faces].ravel(),
        )
        at = self.slice_origin
        pieces = []
        for axis in range(3):
            others = [a for a in range(3) if a != axis]
            n_u, n_w = int(dims[others[0]]), int(dims[others[1]])
            size = [1, 1, 1]
            size[others[0]], size[others[1]] = n_u, n_w
            plane_origin = origin.copy()
            plane_origin[axis] = at[axis]
            plane = pv.ImageData(dimensions=size, spacing=(spacing,) * 3, origin=plane_origin)
            surface = plane.extract_surface(pass_pointid=False, pass_cellid=False, algorithm="dataset_surface").triangulate()
            surface = surface.compute_implicit_distance(cage_surface)
            cut = surface.clip_scalar(scalars="implicit_distance", value=0.0, invert=True)
            cut = cut.extract_surface(pass_pointid=False, pass_cellid=False, algorithm="dataset_surface")
            cut.clear_data()
            if cut.n_points:
                pieces.append(cut)
        if pieces:
            merged = pieces[0].merge(pieces[1:]) if len(pieces) > 1 else pieces[0]
            merged = merged.extract_surface(
                pass_pointid=False, pass_cellid=False, algorithm="dataset_surface"
            ).triangulate()
            merged.clear_data()
        else:
            merged = _empty()
        rest = np.array(merged.points, dtype=np.float64)
        weights = _weights_up_to_the_cage(field, rest) if len(rest) else np.zeros((0, field.n_vertices))
        self._slice_rest = rest
        self._slice_weights = weights
        self._slice_field = field
        merged.point_data["value"] = np.zeros(len(rest))
        self.datasets["slices"].copy_from(merged)
        self._place_slice_widgets()
        self._build_labels(field, at)
        self._update_scalars()
        self._warp_slices()

    def _build_labels(self, field: Any, at: NDArray[np.float64]) -> None:
        """The grid nodes of the three grid planes nearest the slices, coloured by label."""
        import pyvista as pv

        grid = field.grid
        dims = np.asarray(grid.dimensions)
        origin = np.asarray(grid.origin, dtype=np.float64)
        spacing = float(grid.spacing[0])
        label = np.asarray(grid.point_data["label"]).reshape(tuple(dims), order="F")
        points, values = [], []
        for axis in range(3):
            k = int(np.clip(np.rint((at[axis] - origin[axis]) / spacing), 0, dims[axis] - 1))
            index = [slice(None)] * 3
            index[axis] = slice(k, k + 1)
            ijk = np.stack(
                np.meshgrid(*[np.arange(dims[a])[index[a]] for a in range(3)], indexing="ij"),
                axis=-1,
            ).reshape(-1, 3)
            points.append(origin + spacing * ijk)
            values.append(label[tuple(index)].reshape(-1))
        cloud = pv.PolyData(np.concatenate(points))
        cloud.point_data["label"] = np.concatenate(values).astype(np.float64)
        self.datasets["labels"].copy_from(cloud)
        mapper = self.actors["labels"].mapper
        mapper.SetScalarModeToUsePointFieldData()
        mapper.SelectColorArray("label")

    def _scalar_values(self) -> tuple[NDArray[np.float64], Any, str]:
        view = self.model.view
        w = self._slice_weights
        n = self.model.cage.n_vertices
        if view.mode == "dominant":
            lut = categorical_lut(vertex_colours(n))
            lut.scalar_range = (-0.5, n - 0.5)
            return (np.argmax(w, axis=1).astype(np.float64) if len(w) else np.zeros(0)), lut, "largest h"
        if view.mode == "pou-error":
            err = np.abs(w.sum(axis=1) - 1.0) if len(w) else np.zeros(0)
            with np.errstate(divide="ignore"):
                values = np.maximum(np.log10(err), POU_ERROR_FLOOR)
            return values, colormap_lut("magma", (POU_ERROR_FLOOR, 0.0)), "log10 error\nof sum h = 1"
        i = view.selected_vertex
        return w[:, i].copy(), colormap_lut(view.cmap, (0.0, 1.0)), f"vertex {i}"

    def _update_scalars(self) -> None:
        ds = self.datasets["slices"]
        if self._slice_weights is None or ds.n_points == 0:
            return
        values, lut, title = self._scalar_values()
        ds.point_data["value"][:] = values
        ds.point_data["value"].VTKObject.Modified()
        mapper = self.actors["slices"].mapper
        mapper.lookup_table = lut
        mapper.scalar_range = lut.scalar_range
        if self.model.view.mode == "dominant":
            # categories are not interpolated: each triangle gets the vertex that
            # dominates at its centre, so region borders show no in-between colours
            tri = ds.regular_faces
            centre_weights = self._slice_weights[tri].mean(axis=1)
            ds.cell_data["dominant"] = np.argmax(centre_weights, axis=1).astype(np.float64)
            mapper.SetScalarModeToUseCellFieldData()
            mapper.SelectColorArray("dominant")
        else:
            mapper.SetScalarModeToUsePointFieldData()
            mapper.SelectColorArray("value")
        bar_lut = lut
        if self.model.view.mode == "dominant" and self.model.cage.n_vertices <= 20:
            # one named swatch a vertex (more would not fit: then the plain bar)
            bar_lut = annotated_lut(lut, [str(k) for k in range(self.model.cage.n_vertices)])
        self._scalar_bar.SetLookupTable(bar_lut)
        self._scalar_bar.SetTitle(title)
        self._mode_lut = lut
        self._update_isolines()
        self._update_isosurface()

    def _update_isolines(self) -> None:
        view = self.model.view
        ds = self.datasets["slices"]
        values = view.isoline_values() if view.mode == "coordinate" else np.empty(0)
        if ds.n_points == 0 or values.size == 0:
            self.datasets["isolines"].copy_from(_empty())
            return
        lines = ds.contour(isosurfaces=list(values), scalars="value")
        lines.clear_data()
        self.datasets["isolines"].copy_from(lines)

    def _update_isosurface(self) -> None:
        value = self.isosurface_value
        field = self._slice_field
        if value is None or field is None or self.model.view.mode != "coordinate":
            self.datasets["isosurface"].copy_from(_empty())
            return
        import pyvista as pv

        grid = field.grid
        column = np.asarray(grid.point_data["coordinates"][:, self.model.view.selected_vertex])
        filled = _fill_outside(column, np.asarray(grid.dimensions))
        work = pv.ImageData(dimensions=grid.dimensions, spacing=grid.spacing, origin=grid.origin)
        work.point_data["h"] = filled
        surface = work.contour(isosurfaces=[value], scalars="h")
        if surface.n_points:
            cage_surface = pv.PolyData(
                np.array(field.cage.vertices),
                np.c_[np.full(len(field.cage.faces), 3), field.cage.faces].ravel(),
            )
            surface = surface.compute_implicit_distance(cage_surface)
            surface = surface.clip_scalar(scalars="implicit_distance", value=0.0, invert=True)
            surface = surface.extract_surface(pass_pointid=False, pass_cellid=False, algorithm="dataset_surface")
            surface.clear_data()
        self.datasets["isosurface"].copy_from(surface)

    def _warp_slices(self) -> None:
        """Carry the slices (and their isolines) along with a moved cage."""
        ds = self.datasets["slices"]
        if self._slice_weights is None or ds.n_points != len(self._slice_rest):
            return
        model = self.model
        if model.moved_vertices is not None and model.view.deform_field:
            ds.points[:] = self._slice_weights @ np.asarray(model.current_vertices)
        else:
            ds.points[:] = self._slice_rest
        ds.GetPoints().Modified()
        self._update_isolines()

    # -- small parts ---------------------------------------------------------------------
    def _update_selected(self) -> None:
        import pyvista as pv

        current = np.asarray(self.model.current_vertices, dtype=np.float64)
        i = self.model.view.selected_vertex
        self.datasets["selected"].copy_from(pv.PolyData(current[i : i + 1].copy()))

    def _apply_visibility(self) -> None:
        view = self.model.view
        has_field = self._slice_weights is not None
        moved = self.model.moved_vertices is not None
        self.actors["slices"].visibility = has_field and view.show_field
        self.actors["isolines"].visibility = has_field and view.show_field and view.mode == "coordinate"
        self.actors["isosurface"].visibility = has_field and self.isosurface_value is not None
        self.actors["labels"].visibility = has_field and view.show_labels
        self.actors["scalar_bar"].SetVisibility(has_field and view.show_field)
        self.actors["mesh"].visibility = view.show_mesh and self.datasets["mesh"].n_points > 0
        self.actors["mesh"].prop.show_edges = bool(view.show_edges)
        for name in ("cage", "cage_edges", "handles", "selected"):
            self.actors[name].visibility = view.show_cage
        self.actors["rest_cage"].visibility = view.show_cage and moved


def _empty() -> "pv.PolyData":
    import pyvista as pv

    return pv.PolyData()


def _weights_up_to_the_cage(field: Any, points: NDArray[np.float64]) -> NDArray[np.float64]:
    """``field.weights(points)``, with the cage's own values where a point sits on it.

    Points made by cutting a slice at the cage lie on it up to rounding; one that
    ``weights`` calls outside gets the barycentric weights of the nearest cage point.
    """
    from ._surface import closest_points

    w = field.weights(points)
    missing = np.flatnonzero(np.isnan(w[:, 0]))
    if missing.size:
        v, f = field.cage.vertices, field.cage.faces
        dist2, bary = closest_points(points[missing], v[f[:, 0]], v[f[:, 1]], v[f[:, 2]])
        nearest = np.argmin(dist2, axis=1)
        rows = np.zeros((missing.size, field.n_vertices))
        tri = f[nearest]
        b = bary[np.arange(missing.size), nearest]
        np.put_along_axis(rows, tri, b, axis=1)
        w[missing] = rows
    return w


def _fill_outside(values: NDArray[np.float64], dims: NDArray[np.int64], rings: int = 2) -> NDArray[np.float64]:
    """Values with NaN (outside) nodes next to known ones set to their neighbours' mean.

    Used before contouring the 3D grid so an isosurface reaches the cage instead of
    stopping a cell short; elsewhere outside nodes get -1 (below every isovalue).
    """
    cube = values.reshape(tuple(dims), order="F").copy()
    for _ in range(rings):
        known = ~np.isnan(cube)
        total = np.zeros_like(cube)
        count = np.zeros_like(cube)
        for axis in range(3):
            for shift in (1, -1):
                rolled = np.roll(cube, shift, axis=axis)
                ok = np.roll(known, shift, axis=axis)
                # no wrap-around across the grid's faces
                edge = [slice(None)] * 3
                edge[axis] = 0 if shift == 1 else -1
                ok[tuple(edge)] = False
                total += np.where(ok, rolled, 0.0)
                count += ok
        fill = ~known & (count > 0)
        cube[fill] = total[fill] / count[fill]
    cube[np.isnan(cube)] = -1.0
    return cube.ravel(order="F")
