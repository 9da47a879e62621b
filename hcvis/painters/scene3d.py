"""The 3D scene: what a :class:`hcvis.model.Model` with a 3D cage looks like.

:class:`Scene3D` is the painter :class:`hcvis.scene.Scene` uses when
``model.cage.dim == 3``; it draws on any ``pv.BasePlotter`` (the window's
``QtInteractor`` or an off-screen ``pv.Plotter``) and follows the model's events. Every
dataset and actor is made once; events change points and scalars in place.

What it shows
-------------
* ``"slices"``: three orthogonal planes (normal to x, y and z) through
  :attr:`Scene3D.slice_origin` (by default inside the selected vertex's region of
  influence, following the selection), each cut exactly to the inside of the rest cage
  and colour-mapped with the selected vertex's coordinate on [0, top], where top is the
  coordinate's largest value inside the cage rounded up to 1, 2, 2.5 or 5 times a power
  of ten (:meth:`Scene3D.colour_range`): a coordinate that never exceeds 0.3 inside a
  110-vertex cage still spans the whole colour map. The planes and the coordinates at
  their points come from :class:`hcvis.painters.slices3d.SliceCutter` (made once per
  field; each grid plane cut once and kept), so changing the colour map or the mode
  only changes scalars, and selecting another vertex reads its planes back or cuts
  three new ones; a moved cage carries the slices along (``view.deform_field``) by one
  matrix product.
  Modes as in 2D: ``"coordinate"``, ``"dominant"`` (largest coordinate) and
  ``"pou-error"`` (log10 |sum_i h_i - 1|).
* ``"isolines"``: contour lines of the selected coordinate on the slices (a count of
  isolines is spread evenly over the colour range).
* ``"isosurface"``: the alternative to slices (the view's ``isosurfaces``: a count or
  values): the surfaces where the selected coordinate has those values, cut to the
  cage, coloured by their value and translucent, carried along by a moved cage. While
  they are shown, the slices and their isolines are not.
* ``"cage"`` (the cage's edges as thin lines, without the diagonals its file's quads
  and polygons got when they were triangulated: :func:`polygon_edges`; no surface hides
  the mesh),
  ``"rest_cage"`` (the rest cage's edges once it has moved), ``"handles"`` (the cage
  vertices) and ``"selected"``.
* ``"mesh"``: the mesh's surface, opaque and smooth-shaded (normals recomputed for the
  deformed shape at each draw by VTK's ``vtkPolyDataNormals``; edges sharper than
  :data:`MESH_FEATURE_ANGLE` stay sharp), deformed when the cage has moved.

The camera (:meth:`Scene3D.reset_camera`) looks from the front with the model's up
axis (the view's ``up``, :data:`FRONT_VIEWS`: +Y, the OBJ/glTF convention, by default) and
is placed so that the model fills :data:`FRAME_FILL` of the frame beside the colour bar
(:mod:`hcvis.painters.camera3d`). What is cut from the field (slices, isosurfaces, label planes,
the region of influence) is made by :mod:`hcvis.painters.slices3d`; this painter keeps the
datasets and actors, follows the model's events and carries everything along with a
moved cage.
* ``"labels"`` (``view.show_labels``): the grid nodes of the three grid planes nearest
  the slices, coloured by label (outside / next to the cage / inside).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .camera3d import (
    COLOUR_BAR_SHARE,
    FRAME_FILL,
    FRONT_VIEWS,
    frame_view,
    front_view,
    turned_towards,
    view_direction,
)
from ..errors import HcvisInputError
from .._typing import LABEL_BOUNDARY, LABEL_INSIDE
from .base import (
    COLORS,
    LABEL_COLORS,
    POU_ERROR_FLOOR,
    Painter,
    annotated_lut,
    categorical_lut,
    colormap_lut,
    cut_lut,
    vertex_colours,
)
from .slices3d import (
    INFLUENCE_SHARE,
    SliceCutter,
    contour_lines,
    isosurfaces,
    label_planes,
    weights_up_to_the_cage,
)

if TYPE_CHECKING:  # pragma: no cover
    import pyvista as pv

    from ..model import Model, ModelEvent

__all__ = [
    "COLOUR_BAR_SHARE",
    "FRAME_FILL",
    "FRONT_VIEWS",
    "INFLUENCE_SHARE",
    "Scene3D",
    "front_view",
    "polygon_edges",
    "shade_mesh",
]

#: In the coordinate view, slice points where the selected coordinate is below this
#: share of the colour range are not drawn (the lookup table's lowest entries are
#: transparent): the slices show the region of influence and its fall-off, and hide
#: no more of the mesh than that.
SLICE_CUTOFF_SHARE = 0.04
#: Edges between mesh faces meeting at more than this angle (degrees) stay sharp.
MESH_FEATURE_ANGLE = 60.0
#: The share of the frame's width the labels' legend takes at the top left (framing
#: keeps it free while the labels are shown).
LABELS_LEGEND_SHARE = 0.22
#: The mesh's opacity while the field (slices or isosurfaces) is shown inside it.
MESH_OPACITY_OVER_FIELD = 0.5
#: The 3D label planes' point size (pixels) and their outside nodes' colour (lighter
#: than 2D's: three whole grid planes of them were large grey sheets).
LABEL_POINT_SIZE = 2.5
LABEL_OUTSIDE_COLOUR = "#e6e6e6"
#: The vertex numbers' text size in points (readable at any window size).
NUMBER_FONT_SIZE = 15
#: How far outside the cage a vertex number sits, as a share of the cage's size.
NUMBER_OFFSET = 0.02
#: Opacity of the isosurfaces (nested ones stay visible).
ISOSURFACE_OPACITY = 0.45
#: Colours of the 3D scene's own parts.
COLORS_3D = {
    "cage": "#4d4d4d",
    "mesh": "#d9cfbf",
    "mesh_edges": "#a89d8a",
    "isolines": "#1a1a1a",
    "slice_widgets": "#1a1a1a",
}


class Scene3D(Painter):
    """Draw a model with a 3D cage on ``plotter`` and keep the picture in step.

    Parameters
    ----------
    plotter : pyvista.BasePlotter
    model : hcvis.model.Model
        Its cage must be 3D.
    slice_origin : (3,) float, optional, keyword-only
        Where the three slice planes cross; default: in the selected vertex's region of
        influence, following the selection.

    Attributes
    ----------
    actors, datasets : dict
        By layer name (see the module docstring; plus ``"scalar_bar"`` in actors).
    slice_origin : (3,) float
    isosurface_values : (K,) float
        The values of the isosurfaces shown (the view's ``isosurfaces``; empty: slices
        are shown instead).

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
    >>> model.set_view(isosurfaces=3)   # three isosurfaces instead of the slices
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
        self._slice_field: Any = None  # the field the slice weights were read from
        self._slice_weights: NDArray[np.float64] | None = None  # (M, N)
        self._slice_rest: NDArray[np.float64] | None = None  # (M, 3)
        self._iso_weights: NDArray[np.float64] | None = None  # (K, N)
        self._iso_rest: NDArray[np.float64] | None = None  # (K, 3)
        self._influence_cache: dict[int, tuple[NDArray[np.float64] | None, float]] = {}
        self._influence_field: Any = None
        self._slice_cutter: SliceCutter | None = None
        self._slice_faces: NDArray[np.int64] | None = None
        self._slice_widgets: list[Any] = []
        self._mesh_point_ids: NDArray[np.int64] | None = None
        # the shares of the frame's width on the left kept free, by what is shown there
        self._left_shares: dict[str, float] = {}

        sl = self._add("slices", pv.PolyData(), scalars=True)
        sl.prop.lighting = False
        # drawn with the opaque geometry (depth-sorted), its transparent parts discarded
        sl.SetForceOpaque(True)
        sl.mapper.interpolate_before_map = True
        iso = self._add("isolines", pv.PolyData())
        iso.prop.color = COLORS_3D["isolines"]
        iso.prop.line_width = 1.5
        iso.prop.lighting = False
        surf = self._add("isosurface", pv.PolyData(), scalars=True)
        surf.prop.opacity = ISOSURFACE_OPACITY
        surf.mapper.interpolate_before_map = True
        self._add_labels()
        # three whole grid planes of nodes: small points, the outside ones light
        labels = self.actors["labels"]
        labels.prop.point_size = LABEL_POINT_SIZE
        colours = [LABEL_OUTSIDE_COLOUR, LABEL_COLORS[LABEL_BOUNDARY], LABEL_COLORS[LABEL_INSIDE]]
        labels.mapper.lookup_table = categorical_lut(colours)
        labels.mapper.scalar_range = (-0.5, 2.5)
        self.actors["labels_legend"].SetEntryColor(0, *pv.Color(LABEL_OUTSIDE_COLOUR).float_rgb)
        mesh = self._add("mesh", pv.PolyData())
        self._mesh_normals = shade_mesh(mesh, self.datasets["mesh"])
        for name, colour, width in (
            ("cage", COLORS_3D["cage"], 1.0),
            ("rest_cage", COLORS["rest_cage"], 1.0),
        ):
            actor = self._add(name, pv.PolyData())
            actor.prop.color = colour
            actor.prop.line_width = width
            actor.prop.lighting = False
        self._add_handles((6.0, 12.0))
        self._add_vertex_numbers()
        self._add_scalar_bar()
        self._follow()

    def detach(self) -> None:
        """Stop following the model, remove every actor and the slice widgets."""
        if self._numbers_observer is not None:
            self.renderer.RemoveObserver(self._numbers_observer)
            self._numbers_observer = None
        super().detach()
        registry = getattr(getattr(self.plotter, "widgets", None), "plane_widgets", [])
        for widget in self._slice_widgets:
            widget.Off()
            if widget in registry:
                registry.remove(widget)
        self._slice_widgets.clear()

    def _add_vertex_numbers(self) -> None:
        """``"numbers"``: the indices of the cage vertices that face the camera, as text of
        :data:`NUMBER_FONT_SIZE` points on a light backdrop, just outside the cage
        (updated before each render while shown: :meth:`visible_vertices`)."""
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
        text.SetFontSize(NUMBER_FONT_SIZE)
        text.SetBold(True)
        text.SetItalic(False)
        text.SetShadow(False)
        text.SetBackgroundColor(1.0, 1.0, 1.0)
        text.SetBackgroundOpacity(0.7)
        text.SetJustificationToCentered()
        text.SetVerticalJustificationToCentered()
        actor = vtkActor2D()
        actor.SetMapper(mapper)
        actor.SetPickable(False)
        actor.SetVisibility(False)
        self.renderer.add_actor(actor, name=f"hcvis-numbers-{id(self)}", reset_camera=False,
                                render=False)
        self.actors["numbers"] = actor
        self.datasets["numbers"] = dataset
        self._numbers_observer: int | None = self.renderer.AddObserver(
            "StartEvent", lambda *_: self._update_numbers())

    def visible_vertices(self) -> NDArray[np.int64]:
        """(K,) int: the cage vertices (as drawn) on the side of the cage facing the camera:
        their outward normal (the area-weighted normals of their faces) points towards it."""
        current = np.asarray(self.model.current_vertices, dtype=np.float64)
        faces = np.asarray(self.model.cage.faces, dtype=np.int64)
        a, b, c = (current[faces[:, k]] for k in range(3))
        face_normals = np.cross(b - a, c - a)
        if np.einsum("ij,ij->", a, face_normals) < 0:  # an inward-facing cage
            face_normals = -face_normals
        normals = np.zeros_like(current)
        for k in range(3):
            np.add.at(normals, faces[:, k], face_normals)
        camera = self.renderer.camera
        if camera.parallel_projection:
            to_camera = np.broadcast_to(
                np.asarray(camera.position) - np.asarray(camera.focal_point), current.shape)
        else:
            to_camera = np.asarray(camera.position, dtype=np.float64) - current
        return np.flatnonzero(np.einsum("ij,ij->i", normals, to_camera) > 0)

    def _update_numbers(self) -> None:
        if not self._attached or not self.actors["numbers"].GetVisibility():
            return
        import pyvista as pv

        current = np.asarray(self.model.current_vertices, dtype=np.float64)
        shown = self.visible_vertices()
        centre = 0.5 * (current.min(axis=0) + current.max(axis=0))
        size = float(np.ptp(current, axis=0).max())
        outward = current[shown] - centre
        outward /= np.maximum(np.linalg.norm(outward, axis=1, keepdims=True), 1e-300)
        labelled = pv.PolyData(current[shown] + NUMBER_OFFSET * size * outward)
        labelled.point_data["vertex_number"] = np.array([str(k) for k in shown], dtype=str)
        self.datasets["numbers"].copy_from(labelled)
        self._numbers_shown = shown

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

        Set by :meth:`set_slice_origin`; by default they follow the selected vertex i:
        they cross at the grid node of i's region of influence (the inside nodes where
        h_i is at least :data:`INFLUENCE_SHARE` of its largest value inside the cage)
        farthest from that region's border, so each plane cuts through the middle of
        what vertex i moves. Without a current field: the centre of the cage's box.
        """
        if self._slice_origin is not None:
            return self._slice_origin.copy()
        origin, _ = self._influence(self.model.view.selected_vertex)
        if origin is None:
            lower, upper = self.cage.bounds
            return 0.5 * (np.asarray(lower, dtype=np.float64) + np.asarray(upper, dtype=np.float64))
        return origin.copy()

    @property
    def slices_follow_selection(self) -> bool:
        """True while the slices pass through the selected vertex's region (no origin set)."""
        return self._slice_origin is None

    def colour_range(self) -> tuple[float, float]:
        """(0, top): the colour range of the selected coordinate.

        top is the coordinate's largest value at the grid nodes inside the cage, rounded
        up to 1, 2, 2.5 or 5 times a power of ten (at most 1): the slices and
        isosurfaces use the whole colour map even where no coordinate comes near 1.
        """
        _, top = self._influence(self.model.view.selected_vertex)
        return 0.0, top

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
        lower, upper = self.cage.bounds
        pad = 0.02 * float((upper - lower).max())
        bounds = (lower[0] - pad, upper[0] + pad, lower[1] - pad, upper[1] + pad,
                  lower[2] - pad, upper[2] + pad)
        for axis, name in enumerate("xyz"):

            def moved(normal: Any, origin: Any, axis: int = axis) -> None:
                point = self.slice_origin
                point[axis] = float(origin[axis])
                self.set_slice_origin(point)

            widget = self.plotter.add_plane_widget(
                moved,  # type: ignore[arg-type]  # (pyvista's decorator types the method unbound)
                normal=name,
                origin=tuple(self.slice_origin),
                bounds=bounds,
                assign_to_axis=name,
                normal_rotation=False,
                outline_translation=False,
                interaction_event="end",
                test_callback=False,
                outline_opacity=0.0,
                color=COLORS_3D["slice_widgets"],
            )
            self._slice_widgets.append(widget)
        return list(self._slice_widgets)

    def _place_slice_widgets(self) -> None:
        origin = self.slice_origin
        for widget in self._slice_widgets:
            widget.SetOrigin(*origin)

    @property
    def isosurface_values(self) -> NDArray[np.float64]:
        """(K,) float: the isosurface values shown (a count spread over the colour range)."""
        setting = self.model.view.isosurfaces
        if isinstance(setting, (int, np.integer)):
            n = int(setting)
            _, top = self.colour_range()
            return top * np.arange(1, n + 1, dtype=np.float64) / (n + 1)
        return np.asarray(setting, dtype=np.float64).reshape(-1)

    def reset_camera(self, *, also: ArrayLike | None = None) -> None:
        """Look from the view's viewpoint (its ``viewpoint``, ``azimuth`` and
        ``elevation`` by its ``up`` axis: :func:`view_direction`); the model fills the frame.

        ``also`` : (K, 3) float, optional -- more points to keep in view (a movie's frames).

        The cage (rest and moved) and the mesh (as drawn) span :data:`FRAME_FILL` of the
        frame's height, or of its width between the colour bars (:func:`frame_view`).
        """
        view = self.model.view
        towards, view_up = view_direction(view.up, view.viewpoint, azimuth=view.azimuth,
                                          elevation=view.elevation)
        self._frame(towards, view_up, also=also)

    @property
    def left_share(self) -> float:
        """The share of the frame's width, on the left, that framing keeps free: the
        widest of what is shown there (:meth:`set_left_share`)."""
        return max(self._left_shares.values(), default=0.0)

    def set_left_share(self, what: str, share: float) -> None:
        """Keep ``share`` of the frame's width free on the left for ``what`` (a colour
        bar or legend shown there; 0 when it is hidden). When the free share grows the
        model is framed again from the view's viewpoint, so nothing lies under it."""
        before = self.left_share
        self._left_shares[str(what)] = float(share)
        if self.left_share > before:
            self.reset_camera()

    def turn_to_vertex(self, index: int) -> bool:
        """Turn the camera about the model's up axis to the side where cage vertex
        ``index`` (as drawn) is, keeping its height, and frame the model again (as
        :meth:`reset_camera`). False (the camera unchanged) when the vertex lies on the
        up axis through the model's centre or the camera looks along that axis."""
        points = self._framed_points()
        centre = 0.5 * (points.min(axis=0) + points.max(axis=0))
        camera = self.renderer.camera
        towards = np.asarray(camera.position, dtype=np.float64) - np.asarray(camera.focal_point)
        towards /= max(float(np.linalg.norm(towards)), 1e-300)
        vertex = np.asarray(self.current_vertices, dtype=np.float64)[int(index)]
        up = self.model.view.up
        turned = turned_towards(towards, vertex - centre, up)
        if turned is None:
            return False
        axis = np.array(FRONT_VIEWS[up][0], dtype=np.float64)
        view_up = axis - (axis @ turned) * turned
        self._frame(turned, view_up / np.linalg.norm(view_up))
        return True

    def _framed_points(self, also: ArrayLike | None = None) -> NDArray[np.float64]:
        """(M, 3) float: what the camera keeps in view: the rest and moved cage, the mesh
        as drawn, and ``also``."""
        model = self.model
        boxes = [model.cage.vertices, model.current_vertices]
        points = model.deformed_points()
        if points is not None and len(points):
            boxes.append(points)
        if also is not None and len(also):
            boxes.append(np.asarray(also, dtype=np.float64))
        return np.vstack([np.asarray(b, dtype=np.float64)[:, :3] for b in boxes])

    def _frame(self, towards: ArrayLike, view_up: ArrayLike, *, also: ArrayLike | None = None) -> None:
        frame_view(self.renderer, self._framed_points(also), towards=towards, view_up=view_up,
                   right_share=COLOUR_BAR_SHARE, left_share=self.left_share)

    # -- events -------------------------------------------------------------------------
    def _on_cage(self, event: "ModelEvent | None") -> None:
        import pyvista as pv

        cage = self.model.cage
        assert cage is not None and cage.dim == 3
        edges = pv.PolyData(np.array(cage.vertices, dtype=np.float64))
        drawn = polygon_edges(cage.faces, cage.vertices)
        edges.lines = np.c_[np.full(len(drawn), 2), drawn].ravel()
        self.datasets["rest_cage"].copy_from(edges)
        self.datasets["cage"].copy_from(edges.copy())
        self._cage_edges = drawn
        self._rest_edges_of: NDArray[np.bool_] | None = None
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
            if copy.points.dtype != np.float64:  # the deformer writes float64 in place
                copy.points = np.asarray(copy.points, dtype=np.float64)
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
            self._influence_cache.clear()
            self._influence_field = None
            self._slice_cutter = None
            for name in ("slices", "isolines", "isosurface", "labels"):
                self.datasets[name].copy_from(_empty())
        # a field that arrives after the cage was moved binds the mesh: pose it now
        self._on_moved(None)

    def _show_rest_edges(self, current: NDArray[np.float64]) -> None:
        """The rest cage shows only the edges that moved: drawn over the moved cage's
        unmoved edges (the same lines), its light grey took the cage's colour away."""
        rest = np.asarray(self.model.cage.vertices, dtype=np.float64)
        moved = np.any(current != rest, axis=1) if len(current) == len(rest) else np.ones(len(rest), bool)
        if self._rest_edges_of is not None and np.array_equal(moved, self._rest_edges_of):
            return
        self._rest_edges_of = moved
        edges = self._cage_edges[moved[self._cage_edges].any(axis=1)]
        self.datasets["rest_cage"].lines = (np.c_[np.full(len(edges), 2), edges].ravel()
                                            if len(edges) else np.empty(0, dtype=np.int64))

    def _on_moved(self, event: "ModelEvent | None") -> None:
        model = self.model
        current = np.asarray(model.current_vertices, dtype=np.float64)
        self._show_rest_edges(current)
        for name in ("cage", "handles"):
            ds = self.datasets[name]
            if ds.n_points == len(current):
                ds.points[:] = current
                ds.GetPoints().Modified()
        self._update_selected()
        target = self.datasets["mesh"]
        if target.n_points:
            drawn = target.points
            if self._mesh_point_ids is None and drawn.dtype == np.float64 and (
                model.mesh is not None and drawn.shape == (model.mesh.n_points, 3)
            ):
                # the deformer writes straight into the drawn points (no copy a step)
                model.deformed_points(out=drawn)
                target.GetPoints().Modified()
            else:
                points = model.deformed_points()
                if points is not None and self._mesh_point_ids is not None:
                    points = points[self._mesh_point_ids]
                if points is not None and len(points) == target.n_points:
                    target.points[:] = points
                    target.GetPoints().Modified()
        self._warp_slices()
        self._warp_isosurface()
        self._apply_visibility()

    def _on_view(self, event: "ModelEvent") -> None:
        changed = event.changed
        if "selected_vertex" in changed and self.slices_follow_selection:
            self._build_slices()
        elif {"selected_vertex", "cmap", "mode", "isolines", "isosurfaces"} & changed:
            self._update_scalars()
        if "deform_field" in changed:
            self._warp_slices()
            self._warp_isosurface()
        if "selected_vertex" in changed:
            self._update_selected()
        if "show_labels" in changed and self._slice_field is not None:
            self._build_labels(self._slice_field, self.slice_origin)
        if {"up", "viewpoint", "azimuth", "elevation"} & changed:
            self.reset_camera()
        elif "selected_vertex" in changed and self.model.view.turn_to_selected:
            self.turn_to_vertex(self.model.view.selected_vertex)
        self._apply_visibility()

    # -- the selected vertex's region of influence ---------------------------------------
    def _influence(self, index: int) -> tuple[NDArray[np.float64] | None, float]:
        """(origin, top) for vertex ``index``: see :attr:`slice_origin`, :meth:`colour_range`.

        ``origin`` is None (and top 1) without a current field. Cached per field
        (:func:`hcvis.painters.slices3d.region_of_influence`).
        """
        cutter = self._cutter()
        if cutter is None:
            return None, 1.0
        if index not in self._influence_cache:
            self._influence_cache[index] = cutter.influence(index)
        return self._influence_cache[index]

    def _cutter(self) -> SliceCutter | None:
        """The current field's :class:`hcvis.slices3d.SliceCutter` (None without one)."""
        field = self.model.field
        if field is None or self.model.field_stale:
            return None
        if self._influence_field is not field:
            self._influence_cache.clear()
            self._influence_field = field
            self._slice_cutter = SliceCutter(field)
        return self._slice_cutter

    # -- slices --------------------------------------------------------------------------
    def _build_slices(self) -> None:
        """Cut the three planes to the rest cage and read every coordinate at their points."""
        field = self.model.field
        if field is None or self.model.field_stale:
            return
        at = self.slice_origin
        merged, weights = self._cutter().slices(at)
        rest = np.array(merged.points, dtype=np.float64)
        self._slice_rest = rest
        self._slice_weights = weights
        self._slice_field = field
        merged.point_data["value"] = np.zeros(len(rest))
        self.datasets["slices"].copy_from(merged)
        self._slice_faces = None  # (T, 3) int, read when first needed
        self._place_slice_widgets()
        self._build_labels(field, at)
        self._warp_slices(isolines=False)  # the scalars' update draws the isolines
        self._update_scalars()

    def _build_labels(self, field: Any, at: NDArray[np.float64]) -> None:
        """The grid nodes of the three grid planes nearest the slices, coloured by label
        (made when shown: ``view.show_labels``)."""
        if not self.model.view.show_labels:
            self.datasets["labels"].copy_from(_empty())
            return
        self.datasets["labels"].copy_from(label_planes(field, at))
        mapper = self.actors["labels"].mapper
        mapper.SetScalarModeToUsePointFieldData()
        mapper.SelectColorArray("label")

    def _scalar_values(self) -> tuple[NDArray[np.float64], Any, str]:
        view = self.model.view
        w = self._slice_weights
        n = self.cage.n_vertices
        if view.mode == "dominant":
            lut = categorical_lut(vertex_colours(n))
            lut.scalar_range = (-0.5, n - 0.5)
            return (np.argmax(w, axis=1).astype(np.float64) if len(w) else np.zeros(0)), lut, "largest h"
        if view.mode == "pou-error":
            err = np.abs(w.sum(axis=1) - 1.0) if len(w) else np.zeros(0)
            with np.errstate(divide="ignore"):
                values = np.maximum(np.log10(err), POU_ERROR_FLOOR)
            return values, colormap_lut("magma", (POU_ERROR_FLOOR, 0.0)), "log10 error"
        i = view.selected_vertex
        lut = cut_lut(view.cmap, self.colour_range(), SLICE_CUTOFF_SHARE)
        return w[:, i].copy(), lut, f"vertex {i}"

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
        if self.model.view.mode == "dominant" and self.cage.n_vertices <= 20:
            # one named swatch a vertex (more would not fit: then the plain bar)
            bar_lut = annotated_lut(lut, [str(k) for k in range(self.cage.n_vertices)])
        self._set_colour_bar(bar_lut, title)
        self._update_isolines()
        self._update_isosurface()

    def _isoline_values(self) -> NDArray[np.float64]:
        """(K,) float: the view's isolines; a count is spread over the colour range."""
        view = self.model.view
        if view.mode != "coordinate":
            return np.empty(0)
        if isinstance(view.isolines, (int, np.integer)):
            n = int(view.isolines)
            _, top = self.colour_range()
            return top * np.arange(1, n + 1, dtype=np.float64) / (n + 1)
        return view.isoline_values()

    def _update_isolines(self) -> None:
        ds = self.datasets["slices"]
        values = self._isoline_values()
        if ds.n_points == 0 or values.size == 0:
            self.datasets["isolines"].copy_from(_empty())
            return
        if self._slice_faces is None:
            self._slice_faces = np.asarray(ds.regular_faces, dtype=np.int64)
        lines = contour_lines(np.asarray(ds.points, dtype=np.float64), self._slice_faces,
                              np.asarray(ds.point_data["value"], dtype=np.float64), values)
        self.datasets["isolines"].copy_from(lines)

    def _update_isosurface(self) -> None:
        """The isosurfaces of the selected coordinate, cut to the cage, on the rest cage."""
        values = self.isosurface_values
        field = self._slice_field
        self._iso_weights = None
        self._iso_rest = None
        if values.size == 0 or field is None or self.model.view.mode != "coordinate":
            self.datasets["isosurface"].copy_from(_empty())
            return
        surface = isosurfaces(field, self.model.view.selected_vertex, values)
        if surface.n_points:
            self._iso_rest = np.array(surface.points, dtype=np.float64)
            self._iso_weights = weights_up_to_the_cage(field, self._iso_rest)
        self.datasets["isosurface"].copy_from(surface)
        mapper = self.actors["isosurface"].mapper
        lut = colormap_lut(self.model.view.cmap, self.colour_range())
        mapper.lookup_table = lut
        mapper.scalar_range = lut.scalar_range
        mapper.SetScalarModeToUsePointFieldData()
        mapper.SelectColorArray("h")
        self._warp_isosurface()

    def _warp_slices(self, *, isolines: bool = True) -> None:
        """Carry the slices (and their isolines) along with a moved cage."""
        ds = self.datasets["slices"]
        if self._slice_weights is None or ds.n_points != len(self._slice_rest):
            return
        self._warp("slices", self._slice_weights, self._slice_rest)
        if isolines:
            self._update_isolines()

    def _warp_isosurface(self) -> None:
        """Carry the isosurfaces along with a moved cage."""
        ds = self.datasets["isosurface"]
        if self._iso_weights is None or ds.n_points != len(self._iso_rest):
            return
        self._warp("isosurface", self._iso_weights, self._iso_rest)

    def _warp(self, name: str, weights: NDArray[np.float64], rest: NDArray[np.float64]) -> None:
        ds = self.datasets[name]
        model = self.model
        if model.moved_vertices is not None and model.view.deform_field:
            ds.points[:] = self.carried_points(name, weights, rest)
        else:
            self.forget_carried(name)
            ds.points[:] = rest
        ds.GetPoints().Modified()

    # -- small parts ---------------------------------------------------------------------
    def _update_selected(self) -> None:
        import pyvista as pv

        current = np.asarray(self.current_vertices, dtype=np.float64)
        i = self.model.view.selected_vertex
        self.datasets["selected"].copy_from(pv.PolyData(current[i : i + 1].copy()))

    def _apply_visibility(self) -> None:
        view = self.model.view
        has_field = self._slice_weights is not None
        moved = self.model.moved_vertices is not None
        isosurfaces = has_field and view.mode == "coordinate" and self.isosurface_values.size > 0
        slices = has_field and view.show_field and not isosurfaces
        self.actors["slices"].visibility = slices
        self.actors["isolines"].visibility = slices and view.mode == "coordinate"
        self.actors["isosurface"].visibility = isosurfaces and view.show_field
        self.actors["labels"].visibility = has_field and view.show_labels
        self.set_left_share("labels legend", LABELS_LEGEND_SHARE if has_field and view.show_labels else 0.0)
        self._show_colour_bar(has_field and view.show_field)
        mesh = self.actors["mesh"]
        mesh.visibility = view.show_mesh and self.datasets["mesh"].n_points > 0
        mesh.prop.show_edges = bool(view.show_edges)
        # the field lies inside the mesh: while it is shown the mesh is a translucent
        # skin (its front faces only, so no face behind shows through another)
        over_field = bool(slices or (isosurfaces and view.show_field))
        mesh.prop.opacity = MESH_OPACITY_OVER_FIELD if over_field else 1.0
        mesh.prop.SetBackfaceCulling(over_field)
        for name in ("cage", "handles", "selected"):
            self.actors[name].visibility = view.show_cage
        self.actors["numbers"].SetVisibility(bool(view.show_cage and view.show_vertex_numbers))
        self._update_numbers()  # (and before each render: the camera may have turned)
        self.actors["rest_cage"].visibility = view.show_cage and moved



def shade_mesh(actor: Any, dataset: "pv.PolyData") -> Any:
    """Draw ``dataset`` with ``actor`` opaque and smooth-shaded, as the 3D scene's mesh.

    Point normals of the current (deformed) shape are made by VTK at each draw (a few ms
    for a million points; edges sharper than :data:`MESH_FEATURE_ANGLE` stay sharp).
    Returns the ``vtkPolyDataNormals`` filter between the dataset and the actor.
    """
    from vtkmodules.vtkFiltersCore import vtkPolyDataNormals

    normals = vtkPolyDataNormals()
    normals.SetInputData(dataset)
    normals.ComputePointNormalsOn()
    normals.ComputeCellNormalsOff()
    normals.SplittingOn()
    normals.SetFeatureAngle(MESH_FEATURE_ANGLE)
    normals.ConsistencyOff()
    normals.AutoOrientNormalsOff()
    actor.mapper.SetInputConnection(normals.GetOutputPort())
    actor.prop.color = COLORS_3D["mesh"]
    actor.prop.edge_color = COLORS_3D["mesh_edges"]
    actor.prop.opacity = 1.0
    actor.prop.interpolation = "phong"
    actor.prop.specular = 0.15
    actor.prop.specular_power = 20.0
    return normals


def polygon_edges(faces: ArrayLike, vertices: ArrayLike) -> NDArray[np.int64]:
    """(E, 2) int: the edges of a triangulated cage, less its polygons' diagonals.

    A quad or polygon of a cage file becomes a fan of triangles (``hcvis._files.mesh_files.
    fan_triangles``): consecutive triangles sharing their first vertex, in one plane.
    An edge two such triangles share is a diagonal the file does not have, and is left
    out; every other edge of ``faces`` (F, 3) is kept, sorted (i < j), once.
    """
    tri = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    v = np.asarray(vertices, dtype=np.float64)
    all_edges = np.unique(np.sort(tri[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1), axis=0)
    if len(tri) < 2:
        return all_edges
    normal = np.cross(v[tri[:, 1]] - v[tri[:, 0]], v[tri[:, 2]] - v[tri[:, 0]])
    normal /= np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-300)
    first, second = tri[:-1], tri[1:]
    same_apex = first[:, 0] == second[:, 0]
    coplanar = np.einsum("ij,ij->i", normal[:-1], normal[1:]) > 1.0 - 1e-9
    # the vertex other than the apex that both triangles have (row by row)
    second_in = (first[:, 1:2] == second[:, 1:]).any(axis=1)
    third_in = (first[:, 2:3] == second[:, 1:]).any(axis=1)
    other = np.where(second_in, first[:, 1], first[:, 2])
    shares = same_apex & coplanar & (second_in ^ third_in)
    diagonals = np.sort(np.c_[first[shares, 0], other[shares]], axis=1)
    if not len(diagonals):
        return all_edges
    keep = ~(all_edges[:, None, :] == diagonals[None, :, :]).all(axis=2).any(axis=1)
    return all_edges[keep]


def _empty() -> "pv.PolyData":
    import pyvista as pv

    return pv.PolyData()
