"""The 2D painter: :class:`Painter2D` draws a 2D model (see :mod:`hcvis.scene`).

Datasets and actors are made once; the model's events change their points and scalars
in place. The layers, bottom to top, are listed in :mod:`hcvis.scene`'s docstring.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .field_cache import FieldCache
from .base import (
    COLORS,
    DOMINANT_TEXELS_PER_CELL,
    POU_ERROR_FLOOR,
    Painter,
    annotated_lut,
    categorical_lut,
    contrast_lut,
    colormap_lut,
    map_colours,
    points_view,
    renderer_size,
    vertex_colours,
    write_points,
    xyz,
)

if TYPE_CHECKING:  # pragma: no cover
    import pyvista as pv

    from ..model import Model, ModelEvent

__all__ = ["Painter2D"]

# Layers are stacked along z (the camera looks down -z), in units of the cage's size.
_LAYER_Z = {
    "field": 0.0,
    "mesh": 1.0,
    "isolines": 2.0,
    "labels": 3.0,
    "rest_cage": 4.0,
    "cage": 5.0,
    "handles": 6.0,
    "selected": 7.0,
}
_LAYER_STEP = 1e-3


class Painter2D(Painter):
    """Draws a 2D model: datasets and actors made once, updated in place on events.

    Use it through :class:`Scene`. ``actors`` maps the layer names of the module
    docstring (and ``"scalar_bar"``) to the VTK actors; ``datasets`` maps them to the
    pyvista datasets those actors draw.
    """

    dim = 2

    def __init__(self, plotter: "pv.BasePlotter", model: Model) -> None:
        import pyvista as pv

        super().__init__(plotter, model)
        self._field_cache: FieldCache | None = None
        self._labels_built_for: Any = None
        self._mesh_has_polys = False
        self._size = 1.0
        self._texture_factor = 1  # texels a grid cell (finer for the dominant view)
        self._field_warped = False  # is the field surface at moved positions now?
        self._isolines_warped = False
        self._isoline_rest: NDArray[np.float64] | None = None
        self._isoline_weights: NDArray[np.float64] | None = None

        # the field: a textured polygon; the texture is the RGBA image of the grid
        self._texture_image = pv.ImageData(dimensions=(2, 2, 1))
        self._texture_image.point_data["rgba"] = np.zeros((4, 4), dtype=np.uint8)
        self._texture = pv.Texture(self._texture_image)
        self._texture.SetColorModeToDirectScalars()
        self._texture.interpolate = True
        field_actor = self._add("field", pv.PolyData())
        field_actor.texture = self._texture
        field_actor.prop.color = "white"  # the texture is modulated by this colour
        field_actor.prop.lighting = False

        mesh_actor = self._add("mesh", pv.PolyData())
        mesh_actor.prop.lighting = False

        iso = self._add("isolines", pv.PolyData(), scalars=True)
        iso.prop.line_width = 1.6
        iso.prop.lighting = False
        iso.mapper.SetScalarModeToUsePointFieldData()
        iso.mapper.SelectColorArray("isoline_value")

        self._add_labels()

        for name, width in (("rest_cage", 1.5), ("cage", 2.5)):
            actor = self._add(name, pv.PolyData())
            actor.prop.color = COLORS[name]
            actor.prop.line_width = width
            actor.prop.lighting = False
        self._add_handles((11.0, 19.0))
        self._add_vertex_numbers()
        self._add_scalar_bar()
        self._follow()

    # -- set-up helpers ---------------------------------------------------------------

    def _add_vertex_numbers(self) -> None:
        """The cage vertices' indices as 2D text beside each handle (made once)."""
        import pyvista as pv
        from vtkmodules.vtkRenderingCore import vtkActor2D
        from vtkmodules.vtkRenderingLabel import vtkLabeledDataMapper

        dataset = pv.PolyData()
        mapper = vtkLabeledDataMapper()
        mapper.SetInputData(dataset)
        mapper.SetLabelModeToLabelFieldData()
        mapper.SetFieldDataName("vertex_number")
        text = mapper.GetLabelTextProperty()
        text.SetColor(*pv.Color(COLORS["text"]).float_rgb)
        text.SetFontSize(13)
        text.SetBold(False)
        text.SetItalic(False)
        text.SetShadow(False)
        text.SetJustificationToCentered()
        text.SetVerticalJustificationToCentered()
        actor = vtkActor2D()
        actor.SetMapper(mapper)
        actor.SetPickable(False)
        self.renderer.add_actor(actor, name=f"hcvis-numbers-{id(self)}", reset_camera=False,
                                render=False)
        self.actors["numbers"] = actor
        self.datasets["numbers"] = dataset

    def _update_numbers(self) -> None:
        """Place the vertex numbers just outside the (current) cage, in place."""
        import pyvista as pv

        if not self.model.view.show_vertex_numbers:
            return
        current = np.asarray(self.current_vertices, dtype=np.float64)
        positions = xyz(current + outward_normals(current) * 0.035 * self._size, self._z("selected"))
        target = self.datasets["numbers"]
        if target.n_points != len(current):
            labelled = pv.PolyData(positions)
            labelled.point_data["vertex_number"] = np.array([str(k) for k in range(len(current))])
            self._replace(target, labelled)
        else:
            target.points[:] = positions
            target.GetPoints().Modified()

    def _z(self, layer: str) -> float:
        return _LAYER_Z[layer] * _LAYER_STEP * self._size

    # -- events -----------------------------------------------------------------------
    def _on_cage(self, event: ModelEvent | None) -> None:
        cage = self.model.cage
        assert cage is not None and cage.dim == 2
        lower, upper = cage.bounds
        self._size = float((upper - lower).max())
        self._update_cage_actors()
        self._on_field(None)
        # a new cage that the view already shows (one being drawn click by click, an
        # edit) keeps the camera; one out of sight (a file opened) is brought into view
        if event is not None and not self._in_view(cage.vertices):
            self.reset_camera()

    def _in_view(self, xy: NDArray[np.float64]) -> bool:
        """True if every point (M, 2) projects inside the renderer's viewport."""
        renderer = self.renderer
        if not renderer.camera.parallel_projection:
            return False
        width, height = renderer_size(renderer)
        for x, y in np.asarray(xy)[:, :2]:
            renderer.SetWorldPoint(float(x), float(y), 0.0, 1.0)
            renderer.WorldToView()
            vx, vy, _ = renderer.GetViewPoint()
            if not (-1.0 <= vx <= 1.0 and -1.0 <= vy <= 1.0):
                return False
        return True

    def reset_camera(self, *, also: ArrayLike | None = None) -> None:
        """Look straight down (parallel projection) at the cage, moved cage and mesh,
        and the points ``also`` ((K, 2) float) when given."""
        model = self.model
        boxes = [model.cage.vertices, model.current_vertices]
        mesh_points = model.deformed_points()
        if mesh_points is not None and len(mesh_points):
            boxes.append(mesh_points[:, :2])
        if also is not None and len(also):
            boxes.append(np.asarray(also, dtype=np.float64)[:, :2])
        stacked = np.vstack([np.asarray(b)[:, :2] for b in boxes])
        lower, upper = stacked.min(axis=0), stacked.max(axis=0)
        margin = 0.08 * float((upper - lower).max())
        pl = self.renderer
        pl.camera_position = "xy"
        pl.enable_parallel_projection()
        bounds = (lower[0] - margin, upper[0] + margin, lower[1] - margin,
                  upper[1] + margin, 0.0, 0.0)
        pl.reset_camera(bounds=bounds, render=False)
        # fit the box into the part of the window left of the scalar bar
        centre = np.array([(bounds[0] + bounds[1]) / 2, (bounds[2] + bounds[3]) / 2])
        width, height = renderer_size(pl)
        left_part = 0.86
        scale = 0.5 * max(bounds[3] - bounds[2],
                          (bounds[1] - bounds[0]) * height / max(left_part * width, 1))
        # shift the view so the box's centre sits in the middle of the left part
        shift = (0.5 - left_part / 2) * width * (2 * scale / max(height, 1))
        camera = pl.camera
        camera.focal_point = (centre[0] + shift, centre[1], 0.0)
        camera.position = (centre[0] + shift, centre[1], 10.0 * self._size + 1.0)
        camera.up = (0.0, 1.0, 0.0)
        camera.parallel_scale = scale
        pl.ResetCameraClippingRange()

    def _on_mesh(self, event: ModelEvent | None) -> None:
        import pyvista as pv

        mesh = self.model.mesh
        actor = self.actors["mesh"]
        target = self.datasets["mesh"]
        if mesh is None:
            self._replace(target, pv.PolyData())
        else:
            copy = pv.wrap(mesh).copy(deep=True)
            if not isinstance(copy, pv.PolyData):
                copy = copy.extract_surface(
                    pass_pointid=False, pass_cellid=False, algorithm="dataset_surface"
                )
            copy.clear_data()
            if copy.n_points:
                points_view(copy)[:, 2] = self._z("mesh")  # its layer, set once
            self._replace(target, copy)
        has_polys = target.GetNumberOfPolys() + target.GetNumberOfStrips() > 0
        actor.prop.line_width = 1.0 if has_polys else 2.0
        actor.prop.point_size = 2.0  # a point cloud: many fat points are slow to draw
        self._mesh_has_polys = has_polys
        self._on_moved(None)
        self._apply_visibility()

    def _on_field(self, event: ModelEvent | None) -> None:
        model = self.model
        if model.field is not None and not model.field_stale:
            if self._field_cache is None or self._field_cache.field is not model.field:
                self._field_cache = FieldCache(model.field)
                self._replace(self.datasets["field"],
                              self._field_cache.field_surface(self._z("field")))
                self._texture_image.copy_from(self._field_cache.empty_texture())
                self._texture_factor = 1
                self._labels_built_for = None
                self._field_warped = False
            self._update_colours()
            self._update_isolines()
            self._warp_field()
        else:
            self._field_cache = None
        # a field computed after the cage moved comes with a new binding: the mesh
        # follows the moved cage through it
        self._update_mesh_points()
        self._update_labels()
        self._apply_visibility()

    def _on_moved(self, event: ModelEvent | None) -> None:
        self._update_cage_actors(index=None if event is None else event.index)
        self._warp_field()
        self._update_mesh_points()
        self._apply_visibility()

    def _update_mesh_points(self) -> None:
        """Put the drawn mesh where the model's current binding and moved cage say."""
        target = self.datasets["mesh"]
        if target.n_points:
            points = self.model.deformed_points()
            if points is not None and len(points) == target.n_points:
                write_points(target, points[:, :2])

    def _on_view(self, event: ModelEvent) -> None:
        changed = event.changed
        if {"selected_vertex", "cmap", "mode"} & changed and self._field_cache is not None:
            self._update_colours()
        if {"selected_vertex", "isolines", "mode"} & changed and self._field_cache is not None:
            self._update_isolines()
        if "deform_field" in changed:
            self._warp_field()
        if "selected_vertex" in changed:
            self._update_selected()
        if "show_labels" in changed:
            self._update_labels()
        if "show_vertex_numbers" in changed:
            self._update_numbers()
        self._apply_visibility()

    # -- updates ----------------------------------------------------------------------
    def _update_cage_actors(self, *, index: int | None = None) -> None:
        import pyvista as pv

        model = self.model
        cage = model.cage
        current = model.current_vertices
        n = cage.n_vertices
        cage_data = self.datasets["cage"]
        handles = self.datasets["handles"]
        if cage_data.n_points != n:
            ring = np.r_[n + 1, np.arange(n), 0]  # n + 1 ids: the ring closes
            self._replace(cage_data, pv.PolyData(xyz(current, self._z("cage")), lines=ring))
            self._replace(self.datasets["rest_cage"],
                          pv.PolyData(xyz(cage.vertices, self._z("rest_cage")), lines=ring))
            self._replace(handles, pv.PolyData(xyz(current, self._z("handles"))))
        else:
            if index is None:
                cage_data.points = xyz(current, self._z("cage"))
                handles.points = xyz(current, self._z("handles"))
                self.datasets["rest_cage"].points = xyz(cage.vertices, self._z("rest_cage"))
            else:  # one vertex moved: write just that point
                for data in (cage_data, handles):
                    points_view(data)[index, :2] = current[index]
                    data.GetPoints().Modified()
        self._update_selected()
        self._update_numbers()

    def _update_selected(self) -> None:
        import pyvista as pv

        current = self.current_vertices
        k = self.model.view.selected_vertex
        point = xyz(current[k : k + 1], self._z("selected"))
        target = self.datasets["selected"]
        if target.n_points != 1:
            self._replace(target, pv.PolyData(point))
        else:
            target.points[0] = point[0]
            target.GetPoints().Modified()

    def _update_colours(self) -> None:
        cache = self._field_cache
        view = self.model.view
        if view.mode == "coordinate":
            lut = colormap_lut(view.cmap, (0.0, 1.0))
            values = cache.filled(view.selected_vertex)
            title = f"vertex {view.selected_vertex}"
        elif view.mode == "dominant":
            n = cache.field.n_vertices
            lut = categorical_lut(vertex_colours(n))
            lut.scalar_range = (-0.5, n - 0.5)
            values = cache.dominant_fine(DOMINANT_TEXELS_PER_CELL)
            title = "largest h"
        else:  # "pou-error"
            lut = colormap_lut("magma", (POU_ERROR_FLOOR, 0.0))
            values = cache.pou_error_log10()
            title = "log10 error"
        self._use_texture_factor(DOMINANT_TEXELS_PER_CELL if view.mode == "dominant" else 1)
        rgba = map_colours(lut, values)
        bar_lut = lut
        if view.mode == "dominant":
            bar_lut = annotated_lut(lut, [str(k) for k in range(cache.field.n_vertices)])
        self._texture_image.point_data["rgba"][:] = rgba
        self._texture_image.point_data["rgba"].VTKObject.Modified()
        self._texture_image.Modified()
        self._texture.interpolate = view.mode != "dominant"
        if view.mode == "coordinate":
            iso_mapper = self.actors["isolines"].mapper
            iso_mapper.lookup_table = contrast_lut(view.cmap)
            iso_mapper.scalar_range = (0.0, 1.0)
        self._set_colour_bar(bar_lut, title)

    def _use_texture_factor(self, factor: int) -> None:
        """Give the texture ``factor`` texels a grid cell (and matching coordinates)."""
        cache = self._field_cache
        if self._texture_factor == factor:
            return
        self._texture_image.copy_from(cache.empty_texture(factor))
        self.datasets["field"].active_texture_coordinates = cache.texture_coordinates(factor)
        self._texture_factor = factor

    def _update_isolines(self) -> None:
        import pyvista as pv

        cache = self._field_cache
        view = self.model.view
        values = view.isoline_values() if view.mode == "coordinate" else np.empty(0)
        self._isoline_rest = self._isoline_weights = None
        if values.size == 0:
            self._replace(self.datasets["isolines"], pv.PolyData())
            return
        lines = cache.isolines(view.selected_vertex, values, z=self._z("isolines"))
        self._replace(self.datasets["isolines"], lines)
        if lines.n_points:
            self._isoline_rest = np.array(lines.points[:, :2])
            self._isoline_weights = None  # computed on the first move
        self._warp_isolines()

    def _field_follows(self) -> bool:
        """True when the field is drawn carried along by a moved cage."""
        model = self.model
        return bool(model.view.deform_field and model.moved_vertices is not None)

    def _warp_field(self) -> None:
        """Place the field's surface and isolines for the current cage (in place)."""
        cache = self._field_cache
        if cache is None:
            return
        surface = self.datasets["field"]
        if surface.n_points and cache.surface_weights is not None:
            follows = self._field_follows()
            if follows or self._field_warped:
                xy = (self.carried_points("field", cache.surface_weights, cache.surface_rest) if follows
                      else cache.surface_rest)
                write_points(surface, xy)
                self._field_warped = follows
        self._warp_isolines()

    def _warp_isolines(self) -> None:
        lines = self.datasets["isolines"]
        if self._isoline_rest is None or not lines.n_points:
            return
        follows = self._field_follows()
        if not follows and not self._isolines_warped:
            return
        if follows:
            if self._isoline_weights is None:
                self._isoline_weights = self._field_cache.weights_at(self._isoline_rest)
            xy = self.carried_points("isolines", self._isoline_weights, self._isoline_rest)
        else:
            xy = self._isoline_rest
        write_points(lines, xy)
        self._isolines_warped = follows

    def _update_labels(self) -> None:
        import pyvista as pv

        cache = self._field_cache
        if not self.model.view.show_labels or cache is None:
            return
        if self._labels_built_for is cache.field:
            return
        grid = cache.field.grid
        points = np.array(grid.points)
        points[:, 2] = self._z("labels")
        cloud = pv.PolyData(points)
        cloud.point_data["label"] = np.asarray(grid.point_data["label"]).astype(np.float32)
        self._replace(self.datasets["labels"], cloud)
        camera_scale = max(self.renderer.camera.parallel_scale, 1e-12)
        pixels_per_cell = cache.spacing * renderer_size(self.renderer)[1] / (2 * camera_scale)
        self.actors["labels"].prop.point_size = float(np.clip(0.5 * pixels_per_cell, 1.5, 8.0))
        self.actors["labels"].mapper.SetScalarModeToUsePointFieldData()
        self.actors["labels"].mapper.SelectColorArray("label")
        self._labels_built_for = cache.field

    def _apply_visibility(self) -> None:
        model = self.model
        view = model.view
        has_field = self._field_cache is not None
        moved = model.moved_vertices is not None and model.is_moved
        self.actors["field"].visibility = has_field and view.show_field
        self.actors["isolines"].visibility = (
            has_field and view.show_field and view.mode == "coordinate"
        )
        self._show_colour_bar(has_field and view.show_field)
        self.actors["labels"].visibility = has_field and view.show_labels
        self.actors["mesh"].visibility = view.show_mesh and model.mesh is not None
        self._style_mesh()
        # show_edges is the seed's key 4: the mesh's and the cage's edges together
        self.actors["cage"].visibility = view.show_cage and view.show_edges
        for name in ("handles", "selected"):
            self.actors[name].visibility = view.show_cage
        self.actors["rest_cage"].visibility = view.show_cage and view.show_edges and moved
        self.actors["numbers"].SetVisibility(bool(view.show_cage and view.show_vertex_numbers))

    def _style_mesh(self) -> None:
        """A filled mesh: its edges as an opaque light wireframe, or (edges hidden) a
        translucent veil; filled and opaque when coloured by a deformation figure.
        Lines-only meshes: coloured lines.

        Translucency costs a whole extra pass on a software renderer (measured: 20-25 ms
        a frame at 1024 x 768), so the default (edges shown) draws nothing translucent.
        """
        prop = self.actors["mesh"].prop
        prop.show_edges = False
        if not self._mesh_has_polys:
            prop.style, prop.opacity, prop.color = "surface", 1.0, COLORS["mesh_lines"]
        elif self.model.view.mesh_colouring != "none":
            # coloured by a deformation figure (hcvis.painters.mesh_colouring): filled, opaque
            prop.style, prop.opacity = "surface", 1.0
            prop.show_edges = bool(self.model.view.show_edges)
            prop.edge_color = COLORS["mesh_edges"]
        elif self.model.view.show_edges:
            prop.style, prop.opacity, prop.color = "wireframe", 1.0, COLORS["mesh_edges"]
        else:
            prop.style, prop.opacity, prop.color = "surface", 0.3, COLORS["mesh"]

    @staticmethod
    def _replace(target: Any, source: Any) -> None:
        """Make ``target`` hold ``source``'s geometry and arrays (the actor stays)."""
        target.copy_from(source, deep=False)


def outward_normals(polygon: NDArray[np.float64]) -> NDArray[np.float64]:
    """(N, 2) unit vectors pointing out of the polygon at each vertex (edge-normal bisectors)."""
    v = np.asarray(polygon, dtype=np.float64)[:, :2]
    area = 0.5 * float(np.dot(v[:, 0], np.roll(v[:, 1], -1)) - np.dot(np.roll(v[:, 0], -1), v[:, 1]))
    edges = np.roll(v, -1, axis=0) - v  # edge k: vertex k -> k + 1
    normals = np.c_[edges[:, 1], -edges[:, 0]] * (1.0 if area >= 0 else -1.0)
    normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-300)
    both = normals + np.roll(normals, 1, axis=0)  # edges k and k - 1 meet at vertex k
    length = np.linalg.norm(both, axis=1, keepdims=True)
    return np.where(length > 1e-9, both / np.maximum(length, 1e-300), normals)
