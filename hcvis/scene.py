"""The scene: what a :class:`hcvis.model.Model` looks like, on any ``pv.BasePlotter``.

:class:`Scene` draws the model on a plotter (the window's ``QtInteractor`` or an
off-screen ``pv.Plotter`` alike) and follows the model's events. Every dataset and actor
is made once; an event changes the points or scalars of the existing datasets in place
(nothing is rebuilt per mouse move).

What a 2D scene shows (bottom to top)
-------------------------------------
* ``"field"``: the selected vertex's coordinate as a colour map (range [0, 1], colour
  map by name, scalar bar), clipped exactly to the rest cage. It is drawn as the
  triangulated cage polygon with the field as a texture (one RGBA texel per grid node,
  interpolated on the GPU): much cheaper to redraw than a surface of grid cells. Nodes
  outside the cage are NaN in the field; the rings of outside nodes next to the cage
  get linearly extrapolated values so the texture and the isolines reach the cage.
  Other modes: ``"dominant"`` (which vertex has the largest coordinate) and
  ``"pou-error"`` (log10 |sum_i h_i - 1|).
* ``"mesh"``: the mesh, deformed when the cage has moved: an opaque wireframe, or
  (``show_edges`` off) a light translucent veil.
* ``"isolines"``: contour lines of the selected coordinate on the grid's ImageData,
  by ``vtkFlyingEdges2D`` (VTK's contour filter for 2D images: 1.5 ms for 10 levels at
  level 8, against 7.6 ms through ``pyvista.ImageData.contour``), clipped to the cage;
  white over the colour map's dark colours, near-black over its light ones.
* ``"labels"``: grid nodes coloured by label (outside / next to the cage / inside).
* ``"rest_cage"`` (when the cage has moved), ``"cage"``, ``"handles"`` and
  ``"selected"``: the cage's edges, its vertices, and the selected vertex, highlighted;
  ``"numbers"``: each vertex's index beside it (when ``show_vertex_numbers``).

When the cage has moved, the field's surface and isolines are carried along by it
(each rest point p goes to sum_i h_i(p) C'_i, as the mesh's points do), unless the view
setting ``deform_field`` is off.

Everything lies in the z = 0 plane, layered by tiny z offsets, seen from +z through a
parallel projection. Nothing is translucent by default (a translucent layer costs a
whole extra pass on a software renderer).

3D cages are drawn by ``hcvis.scene3d.Scene3D(plotter, model)``; :class:`Scene` picks
the painter from the cage's dimension and swaps it when that changes.
"""

from __future__ import annotations

import functools
import importlib
import os
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from .errors import HcvisInputError
from ._typing import LABEL_BOUNDARY, LABEL_INSIDE, LABEL_OUTSIDE
from .model import Model, ModelEvent

if TYPE_CHECKING:  # pragma: no cover
    import pyvista as pv

__all__ = ["Scene", "render_png", "COLORS", "LABEL_COLORS"]

#: Colours of the scene's parts (any pyvista colour).
COLORS = {
    "background": "white",
    "cage": "#1a1a1a",
    "rest_cage": "#9a9a9a",
    "handles": "#1a1a1a",
    "selected": "#ff2a00",
    "isolines": "#ffffff",
    "isolines_on_light": "#1a1a1a",
    "mesh": "#ffffff",
    "mesh_edges": "#8a8a8a",
    "mesh_lines": "#c2185b",
    "text": "#1a1a1a",
}
#: Colours of grid node labels, by label value.
LABEL_COLORS = {
    LABEL_OUTSIDE: "#b0b0b0",
    LABEL_BOUNDARY: "#ff8c00",
    LABEL_INSIDE: "#1f77b4",
}
#: Texels a grid cell in the dominant-vertex view (smooth borders between regions).
DOMINANT_TEXELS_PER_CELL = 4
#: Smallest log10 partition-of-unity error shown (the colour range's lower end).
POU_ERROR_FLOOR = -16.0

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



def save_png(plotter: "pv.BasePlotter", path: str | os.PathLike[str]) -> None:
    """Save what ``plotter`` shows as a PNG at ``path``, atomically (render it first)."""
    from ._atomic import atomic_path

    path = os.fspath(path)
    if not path.lower().endswith(".png"):
        raise HcvisInputError(f"{path}: pictures are saved as .png")
    with atomic_path(path) as tmp:
        plotter.screenshot(tmp)

class Scene:
    """Draw ``model`` on ``plotter`` and keep the picture in step with it.

    Parameters
    ----------
    plotter : pyvista.BasePlotter
        An off-screen ``pv.Plotter`` or the window's ``QtInteractor``.
    model : hcvis.model.Model

    Attributes
    ----------
    plotter, model
    multi_samples : int or None, keyword-only
        Multisample anti-aliasing of the plotter's window (0: off, measured cheapest;
        ``None`` leaves the plotter's setting alone).
    painter : object or None
        What draws the current cage: the 2D painter, ``hcvis.scene3d.Scene3D`` for a
        3D cage, or ``None`` while the model has no cage.

    Examples
    --------
    >>> import pyvista as pv, hcvis
    >>> from hcvis.model import Model
    >>> from hcvis.scene import Scene
    >>> model = Model(hcvis.Cage([[0, 0], [1, 0], [0, 1]]), level=5)
    >>> _ = model.compute()
    >>> pl = pv.Plotter(off_screen=True)
    >>> scene = Scene(pl, model)
    >>> model.select_vertex(1)   # the picture follows
    >>> scene.render()
    """

    def __init__(
        self, plotter: "pv.BasePlotter", model: Model, *, multi_samples: int | None = 0
    ) -> None:
        self.plotter = plotter
        self.model = model
        self.painter: Any = None
        plotter.set_background(COLORS["background"])
        if multi_samples is not None and plotter.render_window is not None:
            # 4x MSAA costs about 25 ms a frame on a software renderer (llvmpipe) and
            # changes little in this flat picture: off unless asked for.
            plotter.render_window.SetMultiSamples(int(multi_samples))
        # Registered before any painter's callbacks, so a painter is swapped before
        # the old one would see the new cage.
        model.on("cage", self._on_cage)
        self._make_painter()

    def _make_painter(self) -> None:
        dim = self.model.dim
        if dim is None:
            self.painter = None
        elif dim == 2:
            self.painter = Painter2D(self.plotter, self.model)
        else:
            self.painter = _scene3d_class()(self.plotter, self.model)
        self._painter_dim = dim

    def _on_cage(self, event: ModelEvent) -> None:
        if self.model.dim != self._painter_dim:
            self._drop_painter()
            self._make_painter()

    def _drop_painter(self) -> None:
        painter = self.painter
        self.painter = None
        if painter is not None:
            detach = getattr(painter, "detach", None)
            if detach is not None:
                detach()

    @property
    def actors(self) -> dict[str, Any]:
        """The current painter's actors by name (empty without a cage)."""
        return dict(getattr(self.painter, "actors", {}) or {})

    def reset_camera(self) -> None:
        """Fit the view to the cage (rest and moved) and the mesh."""
        if self.painter is not None and hasattr(self.painter, "reset_camera"):
            self.painter.reset_camera()

    def render(self) -> None:
        """Redraw the plotter now."""
        self.plotter.render()

    def screenshot(self, path: str | os.PathLike[str]) -> None:
        """Render and save a PNG picture of the plotter at ``path`` (atomically)."""
        self.render()
        save_png(self.plotter, path)

    def detach(self) -> None:
        """Stop following the model and remove this scene's actors."""
        self.model.off("cage", self._on_cage)
        self._drop_painter()


def render_png(
    model: Model,
    path: str | os.PathLike[str],
    *,
    size: tuple[int, int] = (1024, 768),
) -> None:
    """Render ``model`` off-screen to a PNG file at ``path``.

    Parameters
    ----------
    model : hcvis.model.Model
        Computed or not (without a current field only the cage and mesh are drawn).
    path : str or path-like
        Where to write the ``.png`` (atomically).
    size : (width, height) int, keyword-only
        Picture size in pixels.
    """
    import pyvista as pv

    width, height = (int(s) for s in size)
    if not (16 <= width <= 8192 and 16 <= height <= 8192):
        raise HcvisInputError(f"picture size must be 16 to 8192 pixels a side, got {width}x{height}")
    pl = pv.Plotter(off_screen=True, window_size=(width, height))
    scene = None
    try:
        scene = Scene(pl, model)
        scene.screenshot(path)
    finally:
        if scene is not None:
            scene.detach()  # the model no longer refers to this scene
        pl.close()


def _scene3d_class() -> Any:
    try:
        module = importlib.import_module("hcvis.scene3d")
    except ModuleNotFoundError as exc:
        if exc.name == "hcvis.scene3d":
            raise HcvisInputError(
                "drawing a 3D cage needs hcvis.scene3d, which this installation lacks"
            ) from None
        raise
    return module.Scene3D


# -- the 2D painter ----------------------------------------------------------------------
class _Painter:
    """What the 2D and 3D painters share: actors on one renderer, following a model.

    Subclasses implement ``_on_cage``, ``_on_mesh``, ``_on_field``, ``_on_moved`` and
    ``_on_view``, create their actors with :meth:`_add`, then call :meth:`_follow`.
    """

    def __init__(self, plotter: "pv.BasePlotter", model: Model) -> None:
        self.plotter = plotter
        # the renderer active now (a subplot of a multi-view plotter): every actor and
        # the camera belong to it, whichever subplot is active later
        self.renderer = plotter.renderer
        self.model = model
        self.actors: dict[str, Any] = {}
        self.datasets: dict[str, Any] = {}
        self._attached = True

    def _add(self, name: str, dataset: Any, *, scalars: bool = False) -> Any:
        """An unpickable actor named ``name`` showing ``dataset`` (kept in actors/datasets)."""
        import pyvista as pv

        from pyvista.plotting.mapper import DataSetMapper

        mapper = DataSetMapper(dataset)  # passes PolyData straight to the polydata mapper
        mapper.scalar_visibility = scalars
        actor = pv.Actor(mapper=mapper)
        actor.pickable = False
        self.renderer.add_actor(actor, name=f"hcvis-{name}-{id(self)}", reset_camera=False,
                                render=False)
        self.actors[name] = actor
        self.datasets[name] = dataset
        return actor

    def _add_handles(self, sizes: tuple[float, float]) -> None:
        """The cage-vertex markers and the selected vertex's, as spheres of ``sizes``."""
        import pyvista as pv

        for name, size in zip(("handles", "selected"), sizes):
            actor = self._add(name, pv.PolyData())
            actor.prop.color = COLORS[name]
            actor.prop.point_size = size
            actor.prop.render_points_as_spheres = True
            actor.prop.lighting = False

    def _add_labels(self) -> None:
        """Grid nodes coloured by label (outside / next to the cage / inside)."""
        import pyvista as pv

        labels = self._add("labels", pv.PolyData(), scalars=True)
        labels.prop.point_size = 4.0
        labels.prop.lighting = False
        labels.mapper.lookup_table = _categorical_lut(
            [LABEL_COLORS[k] for k in (LABEL_OUTSIDE, LABEL_BOUNDARY, LABEL_INSIDE)]
        )
        labels.mapper.scalar_range = (-0.5, 2.5)

    def _add_scalar_bar(self) -> None:
        self._scalar_bar = _make_scalar_bar()
        self.actors["scalar_bar"] = self._scalar_bar
        self.renderer.add_actor(self._scalar_bar, name=f"hcvis-scalar_bar-{id(self)}",
                                reset_camera=False, render=False)

    def _handlers(self) -> dict[str, Any]:
        return {
            "cage": self._on_cage,  # type: ignore[attr-defined]
            "mesh": self._on_mesh,  # type: ignore[attr-defined]
            "field": self._on_field,  # type: ignore[attr-defined]
            "moved": self._on_moved,  # type: ignore[attr-defined]
            "view": self._on_view,  # type: ignore[attr-defined]
        }

    def _follow(self) -> None:
        """Listen to the model and draw its current state."""
        for event, handler in self._handlers().items():
            self.model.on(event, handler)
        self._on_cage(None)  # type: ignore[attr-defined]
        self._on_mesh(None)  # type: ignore[attr-defined]
        self.reset_camera()  # type: ignore[attr-defined]

    def detach(self) -> None:
        """Stop following the model and remove every actor from the plotter."""
        if not self._attached:
            return
        self._attached = False
        for event, handler in self._handlers().items():
            self.model.off(event, handler)
        for name in list(self.actors):
            self.renderer.remove_actor(f"hcvis-{name}-{id(self)}", reset_camera=False,
                                       render=False)
        self.actors.clear()


class Painter2D(_Painter):
    """Draws a 2D model: datasets and actors made once, updated in place on events.

    Use it through :class:`Scene`. ``actors`` maps the layer names of the module
    docstring (and ``"scalar_bar"``) to the VTK actors; ``datasets`` maps them to the
    pyvista datasets those actors draw.
    """

    dim = 2

    def __init__(self, plotter: "pv.BasePlotter", model: Model) -> None:
        import pyvista as pv

        super().__init__(plotter, model)
        self._field_cache: _FieldCache | None = None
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
        current = np.asarray(self.model.current_vertices, dtype=np.float64)
        positions = _xyz(current + _outward(current) * 0.035 * self._size, self._z("selected"))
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
        width, height = _renderer_size(renderer)
        for x, y in np.asarray(xy)[:, :2]:
            renderer.SetWorldPoint(float(x), float(y), 0.0, 1.0)
            renderer.WorldToView()
            vx, vy, _ = renderer.GetViewPoint()
            if not (-1.0 <= vx <= 1.0 and -1.0 <= vy <= 1.0):
                return False
        return True

    def reset_camera(self) -> None:
        """Look straight down (parallel projection) at the cage, moved cage and mesh."""
        model = self.model
        boxes = [model.cage.vertices, model.current_vertices]
        mesh_points = model.deformed_points()
        if mesh_points is not None and len(mesh_points):
            boxes.append(mesh_points[:, :2])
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
        width, height = _renderer_size(pl)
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
        # text that fits a small picture as well as a large window
        bar = self._scalar_bar
        bar.GetTitleTextProperty().SetFontSize(int(np.clip(height / 48, 10, 18)))
        for text in (bar.GetLabelTextProperty(), bar.GetAnnotationTextProperty()):
            text.SetFontSize(int(np.clip(height / 56, 9, 15)))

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
                _points_view(copy)[:, 2] = self._z("mesh")  # its layer, set once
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
                self._field_cache = _FieldCache(model.field)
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
                _write_points(target, points[:, :2])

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
            ring = np.r_[n, np.arange(n), 0]
            self._replace(cage_data, pv.PolyData(_xyz(current, self._z("cage")), lines=ring))
            self._replace(self.datasets["rest_cage"],
                          pv.PolyData(_xyz(cage.vertices, self._z("rest_cage")), lines=ring))
            self._replace(handles, pv.PolyData(_xyz(current, self._z("handles"))))
        else:
            if index is None:
                cage_data.points = _xyz(current, self._z("cage"))
                handles.points = _xyz(current, self._z("handles"))
                self.datasets["rest_cage"].points = _xyz(cage.vertices, self._z("rest_cage"))
            else:  # one vertex moved: write just that point
                for data in (cage_data, handles):
                    _points_view(data)[index, :2] = current[index]
                    data.GetPoints().Modified()
        self._update_selected()
        self._update_numbers()

    def _update_selected(self) -> None:
        import pyvista as pv

        current = self.model.current_vertices
        k = self.model.view.selected_vertex
        point = _xyz(current[k : k + 1], self._z("selected"))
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
            lut = _lut(view.cmap, (0.0, 1.0))
            values = cache.filled(view.selected_vertex)
            title = f"vertex {view.selected_vertex}"
        elif view.mode == "dominant":
            n = cache.field.n_vertices
            lut = _categorical_lut(_vertex_colours(n))
            lut.scalar_range = (-0.5, n - 0.5)
            values = cache.dominant_fine(DOMINANT_TEXELS_PER_CELL)
            title = "largest h"
        else:  # "pou-error"
            lut = _lut("magma", (POU_ERROR_FLOOR, 0.0))
            values = cache.pou_error_log10()
            title = "log10 error"
        self._use_texture_factor(DOMINANT_TEXELS_PER_CELL if view.mode == "dominant" else 1)
        rgba = _map_colours(lut, values)
        bar_lut = lut
        if view.mode == "dominant":
            bar_lut = _annotated_lut(lut, [str(k) for k in range(cache.field.n_vertices)])
        self._texture_image.point_data["rgba"][:] = rgba
        self._texture_image.point_data["rgba"].VTKObject.Modified()
        self._texture_image.Modified()
        self._texture.interpolate = view.mode != "dominant"
        self._scalar_bar.SetLookupTable(bar_lut)
        if view.mode == "coordinate":
            iso_mapper = self.actors["isolines"].mapper
            iso_mapper.lookup_table = _contrast_lut(view.cmap)
            iso_mapper.scalar_range = (0.0, 1.0)
        self._scalar_bar.SetTitle(title)
        self._scalar_bar.SetNumberOfLabels(5 if view.mode == "pou-error" else 6)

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
                xy = (cache.surface_weights @ self.model.current_vertices if follows
                      else cache.surface_rest)
                _write_points(surface, xy)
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
            xy = self._isoline_weights @ self.model.current_vertices
        else:
            xy = self._isoline_rest
        _write_points(lines, xy)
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
        pixels_per_cell = cache.spacing * _renderer_size(self.renderer)[1] / (2 * camera_scale)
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
        self.actors["scalar_bar"].SetVisibility(has_field and view.show_field)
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
        translucent veil. Lines-only meshes: coloured lines.

        Translucency costs a whole extra pass on a software renderer (measured: 20-25 ms
        a frame at 1024 x 768), so the default (edges shown) draws nothing translucent.
        """
        prop = self.actors["mesh"].prop
        if not self._mesh_has_polys:
            prop.style, prop.opacity, prop.color = "surface", 1.0, COLORS["mesh_lines"]
        elif self.model.view.show_edges:
            prop.style, prop.opacity, prop.color = "wireframe", 1.0, COLORS["mesh_edges"]
        else:
            prop.style, prop.opacity, prop.color = "surface", 0.3, COLORS["mesh"]

    @staticmethod
    def _replace(target: Any, source: Any) -> None:
        """Make ``target`` hold ``source``'s geometry and arrays (the actor stays)."""
        target.copy_from(source, deep=False)


# -- field helpers -----------------------------------------------------------------------
class _FieldCache:
    """What the painter derives from one field, computed once.

    The outside nodes next to the cage get values extrapolated from the inside (a
    sparse linear operator ``fill`` applied to a coordinate column), so that the
    texture's bilinear interpolation and the contour filter see the field continue
    smoothly up to (and a little past) the cage; the polygon clip and the isolines'
    clip then cut exactly at the cage.
    """

    def __init__(self, field: Any) -> None:
        self.field = field
        grid = field.grid
        self.dims = tuple(int(d) for d in grid.dimensions)
        self.origin = np.asarray(grid.origin, dtype=np.float64)
        self.spacing = float(grid.spacing[0])
        self.coordinates = np.asarray(grid.point_data["coordinates"])
        self.inside = ~np.isnan(self.coordinates[:, 0])
        self.fill, self.filled_mask = _extrapolation_operator(self.inside, self.dims[:2])
        self._contour_grid = None
        self._filled_index: int | None = None
        self._filled_values: NDArray[np.float64] | None = None
        self._clear: NDArray[np.bool_] | None = None

    def filled(self, index: int) -> NDArray[np.float64]:
        """(n_points,) float: coordinate ``index``, extrapolated a little outside.

        Nodes that stay outside are set to -1 (below any colour or isoline in [0, 1]).
        """
        if self._filled_index == index:  # colours and isolines ask for the same column
            return self._filled_values
        column = self.coordinates[:, index]
        column = np.where(self.inside, column, 0.0)
        values = self.fill @ column
        values[~self.filled_mask] = -1.0
        self._filled_index, self._filled_values = index, values
        return values

    def _clear_cells(self) -> NDArray[np.bool_]:
        """(nx - 1, ny - 1) bool: grid cells whose four corners are LABEL_INSIDE nodes.

        No cage edge enters such a cell (every arm between its corners is free of the
        cage, and an edge entering the cell would cross one), so isoline points in it
        are inside the cage without testing.
        """
        if self._clear is None:
            nx, ny = self.dims[:2]
            label = np.asarray(self.field.grid.point_data["label"]).reshape((nx, ny), order="F")
            inside = label == LABEL_INSIDE
            self._clear = inside[:-1, :-1] & inside[1:, :-1] & inside[:-1, 1:] & inside[1:, 1:]
        return self._clear

    def _depth(self, points: NDArray[np.float64]) -> NDArray[np.float64]:
        """Signed distance to the cage, exact near it; +1 for points in clear cells."""
        nx, ny = self.dims[:2]
        cell = np.floor((points - self.origin[:2]) / self.spacing).astype(np.intp)
        i = np.clip(cell[:, 0], 0, nx - 2)
        j = np.clip(cell[:, 1], 0, ny - 2)
        clear = self._clear_cells()[i, j]
        depth = np.ones(len(points))
        near = ~clear
        if near.any():
            depth[near] = _signed_depth(points[near], self.field.cage.vertices)
        return depth

    def dominant(self) -> NDArray[np.float64]:
        """(n_points,) float: index of the largest coordinate (nearest inside outside)."""
        if not hasattr(self, "_dominant"):
            values = np.nan_to_num(self.coordinates, nan=-1.0)
            best = values.argmax(axis=1).astype(np.float64)
            # spread to the filled ring: the extrapolated coordinates' argmax
            ring = self.filled_mask & ~self.inside
            if ring.any():
                extrapolated = self.fill[ring] @ np.nan_to_num(self.coordinates, nan=0.0)
                best[ring] = np.asarray(extrapolated).argmax(axis=1)
            self._dominant = best
        return self._dominant

    def pou_error_log10(self) -> NDArray[np.float64]:
        """(n_points,) float: log10 |sum_i h_i - 1| (floored), outside extended."""
        if not hasattr(self, "_pou"):
            error = np.abs(np.nansum(self.coordinates, axis=1) - 1.0)
            logged = np.log10(np.maximum(error, 10.0**POU_ERROR_FLOOR))
            logged[~self.inside] = POU_ERROR_FLOOR
            out = self.fill @ logged
            out[~self.filled_mask] = POU_ERROR_FLOOR
            self._pou = out
        return self._pou

    def isolines(self, index: int, values: NDArray[np.float64], *, z: float) -> "pv.PolyData":
        """Isolines of coordinate ``index`` at ``values``, clipped to the cage, at height z."""
        import pyvista as pv

        from vtkmodules.vtkFiltersCore import vtkFlyingEdges2D

        if self._contour_grid is None:
            grid = pv.ImageData(
                dimensions=self.dims, origin=tuple(self.origin), spacing=(self.spacing,) * 3
            )
            grid.point_data["value"] = np.zeros(grid.n_points)
            grid.point_data.active_scalars_name = "value"
            contour = vtkFlyingEdges2D()  # pyvista's contour filter for 2D images
            contour.SetInputData(grid)
            contour.ComputeScalarsOn()  # each line carries its value (for its colour)
            self._contour_grid, self._contour = grid, contour
        grid, contour = self._contour_grid, self._contour
        grid.point_data["value"][:] = self.filled(index)
        grid.GetPointData().GetArray("value").Modified()
        contour.SetNumberOfContours(len(values))
        for k, value in enumerate(values):
            contour.SetValue(k, float(value))
        contour.Update()
        lines = pv.wrap(contour.GetOutput()).copy(deep=False)
        if lines.n_points == 0:
            return pv.PolyData()
        depth = self._depth(np.asarray(lines.points)[:, :2])
        if depth.min() >= 0.0:
            clipped = lines
        else:
            from vtkmodules.vtkFiltersCore import vtkClipPolyData

            lines.point_data["cage_depth"] = depth
            lines.point_data.active_scalars_name = "cage_depth"
            clip = vtkClipPolyData()  # keeps depth >= 0, cutting segments at depth 0
            clip.SetInputData(lines)
            clip.SetValue(0.0)
            clip.Update()
            clipped = pv.wrap(clip.GetOutput())
        if clipped.n_points:
            clipped.points[:, 2] = z
        values_on_lines = np.array(clipped.point_data["value"]) if clipped.n_points else None
        clipped.clear_data()
        if values_on_lines is not None:
            clipped.point_data["isoline_value"] = values_on_lines
        return clipped

    def empty_texture(self, factor: int = 1) -> "pv.ImageData":
        """An RGBA image (uint8, all zero) with ``factor`` texels a grid cell."""
        import pyvista as pv

        image = pv.ImageData(dimensions=self.texture_dims(factor))
        image.point_data["rgba"] = np.zeros((image.n_points, 4), dtype=np.uint8)
        image.point_data.active_scalars_name = "rgba"
        return image

    def weights_at(self, points: NDArray[np.float64]) -> NDArray[np.float64]:
        """(M, N) coordinates of rest points inside or on the cage.

        Points the field calls outside (on the cage up to rounding) get the boundary
        values of the nearest cage edge, so every row is a valid set of weights.
        """
        weights = np.asarray(self.field.weights(points), dtype=np.float64)
        bad = np.isnan(weights).any(axis=1)
        if bad.any():
            weights[bad] = _edge_weights(points[bad], self.field.cage.vertices)
        return weights

    def field_surface(self, z: float) -> "pv.PolyData":
        """The rest cage's inside as triangles, texture-mapped onto the grid image.

        The triangles have points along the cage's edges and on a grid inside (about
        48 along the longest side), so the surface can be carried along by a moved
        cage (``surface_weights @ moved_vertices``) and still look smooth; their rest
        positions are ``surface_rest``. Falls back to the bare polygon (which cannot
        follow the cage smoothly) if the constrained triangulation fails.
        """
        surface = None
        try:
            surface = self._fine_triangulation(z)
        except Exception:  # pragma: no cover - VTK's Delaunay failing on odd input
            surface = None
        if surface is None:
            surface = self._polygon_triangulation(z)
        xy = np.array(surface.points)[:, :2]
        self.surface_rest = xy
        self.surface_weights = self.weights_at(xy)
        self._set_texture_coordinates(surface)
        return surface

    def _fine_triangulation(self, z: float) -> "pv.PolyData | None":
        import pyvista as pv

        vertices = self.field.cage.vertices
        ccw = vertices if self.field.cage.signed_area > 0 else vertices[::-1]
        lower, upper = vertices.min(axis=0), vertices.max(axis=0)
        step = max(float((upper - lower).max()) / 48.0, self.spacing)
        ring = []
        for a, b in zip(ccw, np.roll(ccw, -1, axis=0)):
            pieces = max(1, int(np.ceil(np.linalg.norm(b - a) / step)))
            ring.append(a + (np.arange(pieces) / pieces)[:, None] * (b - a))
        boundary = np.vstack(ring)
        xs = np.arange(lower[0] + step / 2, upper[0], step)
        ys = np.arange(lower[1] + step / 2, upper[1], step)
        inner = np.stack(np.meshgrid(xs, ys), axis=-1).reshape(-1, 2)
        inner = inner[_signed_depth(inner, vertices) > 0.4 * step]
        m = len(boundary)
        outline = pv.PolyData(_xyz(boundary, z), faces=np.r_[m, np.arange(m)])
        cloud = pv.PolyData(_xyz(np.vstack([boundary, inner]), z))
        surface = cloud.delaunay_2d(edge_source=outline)
        if surface.n_cells == 0 or surface.n_points != len(cloud.points):
            return None
        centres = np.asarray(surface.cell_centers().points)[:, :2]
        if (_signed_depth(centres, vertices) < 0).any():
            return None  # a constraint was not recovered: triangles outside the cage
        surface.clear_data()
        return surface

    def _polygon_triangulation(self, z: float) -> "pv.PolyData":
        import pyvista as pv
        from vtkmodules.vtkFiltersGeneral import vtkContourTriangulator

        vertices = self.field.cage.vertices
        n = len(vertices)
        outline = pv.PolyData(_xyz(vertices, z), lines=np.r_[n + 1, np.arange(n), 0])
        triangulator = vtkContourTriangulator()
        triangulator.SetInputData(outline)
        triangulator.Update()
        return pv.wrap(triangulator.GetOutput())

    def _set_texture_coordinates(self, surface: "pv.PolyData") -> None:
        surface.active_texture_coordinates = self.texture_coordinates(1)

    def texture_dims(self, factor: int) -> tuple[int, int, int]:
        """Dimensions of a texture with ``factor`` texels per grid cell along each axis."""
        nx, ny = self.dims[:2]
        return (factor * (nx - 1) + 1, factor * (ny - 1) + 1, 1)

    def texture_coordinates(self, factor: int) -> NDArray[np.float64]:
        """(M, 2) texture coordinates of the surface's rest points for a texture of
        ``factor`` texels a cell (texel k sits on the grid at k / factor cells)."""
        tx, ty, _ = self.texture_dims(factor)
        step = self.spacing / factor
        xy = self.surface_rest
        # texel k's centre is at texture coordinate (k + 0.5) / n
        s = ((xy[:, 0] - self.origin[0]) / step + 0.5) / tx
        t = ((xy[:, 1] - self.origin[1]) / step + 0.5) / ty
        return np.c_[s, t]

    def dominant_fine(self, factor: int) -> NDArray[np.float64]:
        """Dominant vertex on a texture ``factor`` times finer than the grid.

        In each cell the candidates are the dominant vertices of its four corners; at
        each fine texel the candidates' coordinates are interpolated bilinearly and the
        largest wins, so region borders are smooth to 1/factor of a cell rather than
        stair steps of whole cells. Returns (n_texels,) float, x-fastest.
        """
        cached = getattr(self, "_dominant_fine", None)
        if cached is not None and cached[0] == factor:
            return cached[1]
        nx, ny = self.dims[:2]
        coarse = self.dominant().astype(np.intp).reshape((nx, ny), order="F")
        filled = np.asarray(self.fill @ np.where(self.inside[:, None], self.coordinates, 0.0))
        filled = filled.reshape((nx, ny, -1), order="F")
        corners = ((0, 0), (1, 0), (0, 1), (1, 1))
        cand = np.stack([coarse[di : nx - 1 + di, dj : ny - 1 + dj] for di, dj in corners],
                        axis=-1)  # (nx-1, ny-1, 4) candidate vertices a cell
        ii, jj = np.meshgrid(np.arange(nx - 1), np.arange(ny - 1), indexing="ij")
        values = np.stack(
            [np.take_along_axis(filled[ii + di, jj + dj], cand, axis=-1) for di, dj in corners],
            axis=-2,
        )  # (nx-1, ny-1, 4 corners, 4 candidates)
        tx, ty, _ = self.texture_dims(factor)
        result = np.empty((tx, ty))
        for a in range(factor + 1):
            for b in range(factor + 1):
                u, v = a / factor, b / factor
                w = np.array([(1 - u) * (1 - v), u * (1 - v), (1 - u) * v, u * v])
                inter = np.einsum("k,xykc->xyc", w, values)
                best = np.take_along_axis(cand, inter.argmax(axis=-1)[..., None], axis=-1)[..., 0]
                # texel (factor * i + a, factor * j + b) of cell (i, j); a = factor is
                # the next cell's a = 0 (same value at the shared edge)
                result[a : factor * (nx - 1) + a : factor, b : factor * (ny - 1) + b : factor] = best
        self._dominant_fine = (factor, result.ravel(order="F"))
        return self._dominant_fine[1]


def _extrapolation_operator(
    inside: NDArray[np.bool_], dims: tuple[int, int]
) -> tuple[Any, NDArray[np.bool_]]:
    """Sparse (n, n) operator giving inside values, extrapolated values on two outside rings.

    Ring 1 (outside nodes with an inside neighbour along a grid line): the average over
    such neighbours a (with the next node b along the same line) of ``2 v_a - v_b``
    when b is inside, else ``v_a``: linear extrapolation, exact for linear fields.
    Ring 2 (outside nodes with a ring-1 or inside node among their 8 neighbours): the
    average of those neighbours' values. Returns the operator and the mask of nodes it
    gives a value.
    """
    import scipy.sparse as sp

    nx, ny = dims
    n = nx * ny
    idx = np.arange(n).reshape((nx, ny), order="F")
    inside2 = inside.reshape((nx, ny), order="F")

    def shifted(array: NDArray[Any], di: int, dj: int, fill: Any) -> NDArray[Any]:
        """array[i + di, j + dj] with ``fill`` off the grid."""
        out = np.full_like(array, fill)
        src_i = slice(max(di, 0), nx + min(di, 0))
        dst_i = slice(max(-di, 0), nx + min(-di, 0))
        src_j = slice(max(dj, 0), ny + min(dj, 0))
        dst_j = slice(max(-dj, 0), ny + min(-dj, 0))
        out[dst_i, dst_j] = array[src_i, src_j]
        return out

    rows, cols, vals = [idx[inside2]], [idx[inside2]], [np.ones(int(inside.sum()))]
    # ring 1
    count = np.zeros((nx, ny))
    terms: list[tuple[NDArray[np.bool_], NDArray[np.int64], NDArray[np.int64], NDArray[np.bool_]]] = []
    for di, dj in ((1, 0), (-1, 0), (0, 1), (0, -1)):
        a_in = shifted(inside2, di, dj, False) & ~inside2
        b_in = shifted(inside2, 2 * di, 2 * dj, False) & a_in
        a_idx = shifted(idx, di, dj, -1)
        b_idx = shifted(idx, 2 * di, 2 * dj, -1)
        count += a_in
        terms.append((a_in, a_idx, b_idx, b_in))
    ring1 = count > 0
    r1_rows, r1_cols, r1_vals = [], [], []
    for a_in, a_idx, b_idx, b_in in terms:
        w = np.where(ring1, 1.0 / np.maximum(count, 1), 0.0)
        sel = a_in
        r1_rows.append(idx[sel])
        r1_cols.append(a_idx[sel])
        r1_vals.append(np.where(b_in[sel], 2.0, 1.0) * w[sel])
        sel_b = b_in
        r1_rows.append(idx[sel_b])
        r1_cols.append(b_idx[sel_b])
        r1_vals.append(-w[sel_b])
    base = sp.csr_matrix(
        (np.concatenate(vals + r1_vals), (np.concatenate(rows + r1_rows),
                                          np.concatenate(cols + r1_cols))),
        shape=(n, n),
    )
    # ring 2: average of known 8-neighbours
    known = inside2 | ring1
    count2 = np.zeros((nx, ny))
    r2_rows, r2_cols = [], []
    for di in (-1, 0, 1):
        for dj in (-1, 0, 1):
            if di == 0 and dj == 0:
                continue
            k = shifted(known, di, dj, False) & ~known
            count2 += k
            r2_rows.append(idx[k])
            r2_cols.append(shifted(idx, di, dj, -1)[k])
    ring2 = count2 > 0
    r2_rows_a = np.concatenate(r2_rows)
    r2_cols_a = np.concatenate(r2_cols)
    weights = 1.0 / count2.ravel(order="F")[r2_rows_a] if r2_rows_a.size else np.empty(0)
    average = sp.csr_matrix((weights, (r2_rows_a, r2_cols_a)), shape=(n, n))
    fill = (base + average @ base).tocsr()
    mask = (known | ring2).ravel(order="F")
    return fill, mask


def _outward(polygon: NDArray[np.float64]) -> NDArray[np.float64]:
    """(N, 2) unit vectors pointing out of the polygon at each vertex (edge-normal bisectors)."""
    v = np.asarray(polygon, dtype=np.float64)[:, :2]
    area = 0.5 * float(np.dot(v[:, 0], np.roll(v[:, 1], -1)) - np.dot(np.roll(v[:, 0], -1), v[:, 1]))
    edges = np.roll(v, -1, axis=0) - v  # edge k: vertex k -> k + 1
    normals = np.c_[edges[:, 1], -edges[:, 0]] * (1.0 if area >= 0 else -1.0)
    normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-300)
    both = normals + np.roll(normals, 1, axis=0)  # edges k and k - 1 meet at vertex k
    length = np.linalg.norm(both, axis=1, keepdims=True)
    return np.where(length > 1e-9, both / np.maximum(length, 1e-300), normals)


def _edge_weights(points: NDArray[np.float64], polygon: NDArray[np.float64]) -> NDArray[np.float64]:
    """(P, N) boundary weights at the point of the nearest polygon edge (linear on it)."""
    p = np.asarray(points, dtype=np.float64)
    a = np.asarray(polygon, dtype=np.float64)
    n = len(a)
    b = np.roll(a, -1, axis=0)
    ab = (b - a)[None]
    aq = p[:, None, :] - a[None]
    t = np.clip((aq * ab).sum(-1) / np.maximum((ab * ab).sum(-1), 1e-300), 0.0, 1.0)
    distance = ((aq - t[..., None] * ab) ** 2).sum(-1)
    edge = distance.argmin(axis=1)
    te = t[np.arange(len(p)), edge]
    weights = np.zeros((len(p), n))
    weights[np.arange(len(p)), edge] = 1.0 - te
    weights[np.arange(len(p)), (edge + 1) % n] += te
    return weights


def _signed_depth(points: NDArray[np.float64], polygon: NDArray[np.float64]) -> NDArray[np.float64]:
    """(P,) float: distance of each point to the polygon, positive inside, negative outside."""
    p = np.asarray(points, dtype=np.float64)
    a = np.asarray(polygon, dtype=np.float64)
    b = np.roll(a, -1, axis=0)
    out = np.empty(len(p))
    chunk = max(1, 2_000_000 // max(len(a), 1))
    for start in range(0, len(p), chunk):
        q = p[start : start + chunk, None, :]
        ab = (b - a)[None]
        aq = q - a[None]
        t = np.clip((aq * ab).sum(-1) / np.maximum((ab * ab).sum(-1), 1e-300), 0.0, 1.0)
        d = np.sqrt(((aq - t[..., None] * ab) ** 2).sum(-1)).min(axis=1)
        # even-odd rule: count edges crossed by a ray towards +x
        ya, yb = a[None, :, 1], b[None, :, 1]
        y = q[..., 1]
        straddle = (ya > y) != (yb > y)
        with np.errstate(divide="ignore", invalid="ignore"):
            x_cross = a[None, :, 0] + (y - ya) * (b[None, :, 0] - a[None, :, 0]) / (yb - ya)
        inside = (straddle & (q[..., 0] < x_cross)).sum(axis=1) % 2 == 1
        out[start : start + chunk] = np.where(inside, d, -d)
    return out


# -- colour helpers ----------------------------------------------------------------------
@functools.lru_cache(maxsize=32)
def _lut(cmap: str, scalar_range: tuple[float, float]) -> Any:
    """A 256-colour lookup table (shared: never change it after it is made)."""
    import pyvista as pv

    from .model import check_cmap

    lut = pv.LookupTable(cmap=check_cmap(cmap), n_values=256)
    lut.scalar_range = scalar_range
    return lut


def _categorical_lut(colours: list[Any]) -> Any:
    import pyvista as pv

    lut = pv.LookupTable()
    lut.values = np.array(
        [np.r_[np.asarray(pv.Color(c).int_rgb), 255] for c in colours], dtype=np.uint8
    )
    lut.scalar_range = (-0.5, len(colours) - 0.5)
    return lut


@functools.lru_cache(maxsize=32)
def _contrast_lut(cmap: str) -> Any:
    """Isoline colours for ``cmap``: white over its dark colours, near-black over light ones."""
    import pyvista as pv

    table = np.array(_lut(cmap, (0.0, 1.0)).values, dtype=np.float64) / 255.0
    luminance = table[:, :3] @ np.array([0.2126, 0.7152, 0.0722])
    light = np.array(pv.Color(COLORS["isolines"]).int_rgb + (255,))
    dark = np.array(pv.Color(COLORS["isolines_on_light"]).int_rgb + (255,))
    lut = pv.LookupTable()
    lut.values = np.where((luminance > 0.55)[:, None], dark, light).astype(np.uint8)
    lut.scalar_range = (0.0, 1.0)
    return lut


def _annotated_lut(lut: Any, names: list[str]) -> Any:
    """An indexed copy of a categorical ``lut``: the scalar bar shows one swatch a name."""
    from vtkmodules.vtkCommonCore import vtkLookupTable

    indexed = vtkLookupTable()
    indexed.DeepCopy(lut)
    indexed.IndexedLookupOn()
    for k, name in enumerate(names):
        indexed.SetAnnotation(k, name)
    return indexed


def _vertex_colours(n: int) -> list[Any]:
    import matplotlib

    base = matplotlib.colormaps["tab20"].colors if n > 10 else matplotlib.colormaps["tab10"].colors
    return [base[i % len(base)] for i in range(n)]


def _map_colours(lut: Any, values: NDArray[np.float64]) -> NDArray[np.uint8]:
    """(n, 4) uint8: ``values`` through ``lut`` (clamped to its range, opaque), as VTK does."""
    table = np.array(lut.values, dtype=np.uint8)
    table[:, 3] = 255
    packed = table.view(np.uint32).reshape(-1)  # one 4-byte colour per entry
    lo, hi = lut.scalar_range
    count = len(packed)
    scaled = (np.asarray(values, dtype=np.float64) - lo) * (count / (hi - lo))
    np.nan_to_num(scaled, copy=False, nan=0.0)
    np.clip(scaled, 0, count - 1, out=scaled)
    return packed.take(scaled.astype(np.intp)).view(np.uint8).reshape(-1, 4)


def _make_scalar_bar() -> Any:
    import pyvista as pv
    from vtkmodules.vtkRenderingAnnotation import vtkScalarBarActor

    bar = vtkScalarBarActor()
    bar.SetOrientationToVertical()
    bar.SetPosition(0.88, 0.1)
    bar.SetWidth(0.09)
    bar.SetHeight(0.8)
    bar.SetBarRatio(0.35)
    bar.SetLabelFormat("%.2g")
    bar.UnconstrainedFontSizeOn()
    colour = pv.Color(COLORS["text"]).float_rgb
    for text in (bar.GetLabelTextProperty(), bar.GetTitleTextProperty(),
                 bar.GetAnnotationTextProperty()):
        text.SetColor(*colour)
        text.SetShadow(False)
        text.SetBold(False)
        text.SetItalic(False)
        text.SetFontSize(14)
    bar.GetTitleTextProperty().SetFontSize(16)
    bar.SetPickable(False)
    return bar


def _points_view(dataset: Any) -> NDArray[Any]:
    """(n, 3) numpy view of a dataset's VTK points (writes go straight to VTK)."""
    from vtkmodules.util.numpy_support import vtk_to_numpy

    return vtk_to_numpy(dataset.GetPoints().GetData())


def _write_points(dataset: Any, xy: NDArray[np.float64], *, z: float | None = None) -> None:
    """Set a dataset's x, y (and z) in place and mark its points modified.

    Writes through a plain numpy view: pyvista's array wrapper adds about 0.3 ms a
    write, which matters for a 100,000-point mesh on every mouse move.
    """
    view = _points_view(dataset)
    view[:, :2] = xy
    if z is not None:
        view[:, 2] = z
    dataset.GetPoints().Modified()


def _renderer_size(renderer: Any) -> tuple[int, int]:
    """(width, height) in pixels of a renderer's viewport (at least 1 each)."""
    width, height = renderer.GetSize()
    return max(int(width), 1), max(int(height), 1)


def _xyz(xy: NDArray[np.float64], z: float) -> NDArray[np.float64]:
    xy = np.asarray(xy, dtype=np.float64)
    return np.c_[xy[:, :2], np.full(len(xy), z)]
