"""Colour the drawn mesh by what the deformation did to it (any plotter, 2D and 3D).

``ViewSettings.mesh_colouring`` picks one of :data:`hcvis.model.MESH_COLOURINGS`:

* ``"none"``: the painter's own mesh colour;
* ``"displacement"``: how far each point moved (per point);
* ``"area_ratio"``: posed area / rest area of each face, on a diverging map centred
  on 1 (log scale: halving and doubling look alike), over a robust range: the
  :data:`ROBUST_PERCENTILE` th percentile of |log10 ratio| each side; faces beyond it
  take the outlier colours (:data:`OUTLIER_COLOURS`), shown as swatches on the bar;
* ``"angle_distortion"``: the largest change of a corner angle of each face, degrees.

Each has a perceptually uniform map of its own (:data:`MAPS`), never the coordinate's
(``view.cmap``; when the user picks the same, :data:`OTHER_MAPS`): sequential maps
that start light (nothing moved, nothing changed looks like the plain mesh, and the
shading keeps the shape readable) for displacement (magma reversed, cut before black)
and angle change (cividis reversed), the diverging coolwarm for area ratio. With no
moved cage every figure would be 0 (or 1): the mesh keeps its own colour and no bar is
shown (:meth:`MeshColouring.values` is None).

The figures are those of :mod:`hcvis.distortion` (the arrays ``hcvis deform`` writes),
computed from the model's rest and deformed points, so they follow a drag. A colour bar
of its own, at the left edge, names the array. A :class:`MeshColouring` listens to the model
after the painter (which owns the mesh actor) and changes only the mesh mapper's
scalars, never the painter's other actors.
"""

from __future__ import annotations

import functools
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from ..distortion import as_points3, angle_distortion, area_ratio, face_groups
from .base import COLOUR_BAR_BOX, make_colour_bar_title, make_scalar_bar

if TYPE_CHECKING:  # pragma: no cover
    import pyvista as pv

    from ..model import Model, ModelEvent

__all__ = ["MeshColouring", "COLOURING_TITLES", "MAPS", "OTHER_MAPS", "colouring_lut"]

#: Colour-bar title of each colouring.
COLOURING_TITLES = {
    "displacement": "displacement",
    "area_ratio": "face area ratio",
    "angle_distortion": "angle change (deg)",
}
#: Colour map of each colouring: (matplotlib name, the part of it used, from, to).
MAPS = {
    "displacement": ("magma_r", 0.0, 0.8),
    "area_ratio": ("coolwarm", 0.0, 1.0),
    "angle_distortion": ("cividis_r", 0.0, 1.0),
}
#: The map used instead when the coordinate's colour map (``view.cmap``) is the same.
OTHER_MAPS = {
    "displacement": ("inferno_r", 0.0, 0.8),
    "area_ratio": ("PuOr_r", 0.0, 1.0),
    "angle_distortion": ("YlGnBu", 0.0, 0.9),
}
#: The area ratio's colour range spans this percentile of |log10 ratio| on each side of 1.
ROBUST_PERCENTILE = 98.0
#: Colours of the area ratios below and above the range (RGB, 0-1).
OUTLIER_COLOURS = {"below": (0.02, 0.11, 0.33), "above": (0.38, 0.0, 0.07)}
#: The share of the frame's width the left colour bar takes (framing keeps it free).
LEFT_BAR_SHARE = 0.14
#: The left bar's height (normalised), kept below the labels' legend at the top left.
LEFT_BAR_HEIGHT = 0.62
#: Name of the array put on the drawn mesh.
_ARRAY = "hcvis_mesh_colouring"


class MeshColouring:
    """Colours a painter's ``"mesh"`` actor by ``model.view.mesh_colouring``.

    Parameters
    ----------
    plotter : pyvista.BasePlotter
    model : hcvis.model.Model
    painter : object
        Has ``actors["mesh"]`` and ``datasets["mesh"]``, and (3D) ``_mesh_point_ids``
        when the drawn surface is a volume mesh's (which mesh point each drawn point is).
    """

    def __init__(self, plotter: "pv.BasePlotter", model: "Model", painter: Any) -> None:
        self.plotter = plotter
        self.model = model
        self.painter = painter
        self._groups: tuple[int, NDArray[np.int64], list[NDArray[np.int64]]] | None = None
        self.scalar_bar, self.title = _left_bar()
        self._names = (f"hcvis-mesh-colouring-bar-{id(self)}", f"hcvis-mesh-colouring-title-{id(self)}")
        for name, actor in zip(self._names, (self.scalar_bar, self.title)):
            plotter.renderer.add_actor(actor, name=name, reset_camera=False, pickable=False)
        for event in ("mesh", "moved", "view", "field"):
            model.on(event, self._on_event)
        self.update()

    @property
    def kind(self) -> str:
        return str(getattr(self.model.view, "mesh_colouring", "none"))

    def _on_event(self, event: "ModelEvent") -> None:
        if event.type == "view" and not {"mesh_colouring", "cmap"} & set(event.changed):
            return
        if event.type == "mesh":
            self._groups = None
        self.update()

    def values(self) -> tuple[NDArray[np.float64], str] | None:
        """(the drawn mesh's values, "point" or "cell"), or None when not colouring.

        Per drawn point (displacement length) or per drawn cell (NaN on cells that are
        not polygons: the outline polyline of a 2D mesh, vertices).
        """
        kind = self.kind
        drawn = self.painter.datasets.get("mesh")
        model = self.model
        if kind == "none" or drawn is None or drawn.n_points == 0 or model.mesh is None:
            return None
        if not model.is_moved:
            return None  # nothing moved: every figure is 0 (or 1)
        rest = model.rest_points()
        posed = model.deformed_points()
        if rest is None or posed is None:
            return None
        ids = getattr(self.painter, "_mesh_point_ids", None)
        if ids is not None:
            rest, posed = rest[ids], posed[ids]
        if len(rest) != drawn.n_points:
            return None
        rest3, posed3 = as_points3(rest), as_points3(posed)
        if kind == "displacement":
            step = posed3 - rest3
            return np.sqrt(np.einsum("ij,ij->i", step, step)), "point"
        if self._groups is None or self._groups[0] != drawn.n_cells:
            cells, groups = face_groups(drawn)
            self._groups = (drawn.n_cells, cells, groups)
        _, cells, groups = self._groups
        out = np.full(drawn.n_cells, np.nan)
        if cells.size:
            figure = area_ratio if kind == "area_ratio" else angle_distortion
            out[cells] = figure(rest3, posed3, groups)
        return out, "cell"

    def update(self) -> None:
        """Recolour the mesh (or give the painter its own colour back)."""
        import pyvista as pv

        actor = self.painter.actors.get("mesh")
        drawn = self.painter.datasets.get("mesh")
        if actor is None or drawn is None:
            return
        mapper = actor.mapper
        result = self.values()
        set_left_share = getattr(self.painter, "set_left_share", None)
        if result is None:
            mapper.SetScalarVisibility(False)
            self.scalar_bar.VisibilityOff()
            self.title.VisibilityOff()
            if set_left_share is not None:
                set_left_share("mesh colouring", 0.0)
            return
        values, where = result
        kind = self.kind
        data = drawn.point_data if where == "point" else drawn.cell_data
        if _ARRAY in data and len(data[_ARRAY]) == len(values):
            data[_ARRAY][:] = values
            data.GetArray(_ARRAY).Modified()
        else:
            data[_ARRAY] = values
        lo, hi = _colour_range(kind, values)
        lut = colouring_lut(kind, (lo, hi), avoid=str(getattr(self.model.view, "cmap", "")))
        mapper.SetLookupTable(lut)
        mapper.SetScalarRange(lo, hi)
        mapper.SetUseLookupTableScalarRange(False)
        if where == "point":
            mapper.SetScalarModeToUsePointFieldData()
        else:
            mapper.SetScalarModeToUseCellFieldData()
        mapper.SelectColorArray(_ARRAY)
        mapper.SetScalarVisibility(True)
        self.scalar_bar.SetLookupTable(lut)
        outliers = kind == "area_ratio"
        self.scalar_bar.SetDrawBelowRangeSwatch(outliers)
        self.scalar_bar.SetDrawAboveRangeSwatch(outliers)
        # the swatches without their annotations: on the left bar VTK draws them on the
        # outer side, off the frame (the ticks give the range's ends)
        self.scalar_bar.SetDrawAnnotations(False)
        self.title.SetInput(COLOURING_TITLES[kind])
        self.scalar_bar.VisibilityOn()
        self.title.VisibilityOn()
        if set_left_share is not None:
            set_left_share("mesh colouring", LEFT_BAR_SHARE)

    def detach(self) -> None:
        """Stop following the model and remove the colour bar."""
        self.model.disconnect(self)
        for name in self._names:
            self.plotter.renderer.remove_actor(name, reset_camera=False, render=False)
        actor = self.painter.actors.get("mesh")
        if actor is not None:
            actor.mapper.SetScalarVisibility(False)


def colouring_lut(kind: str, scalar_range: tuple[float, float], *, avoid: str = "") -> Any:
    """The lookup table of colouring ``kind`` over ``scalar_range``: its map of
    :data:`MAPS` (of :data:`OTHER_MAPS` when ``avoid``, the coordinate's colour map, is
    the same map or its reverse); log scale and the outlier colours for area ratio."""
    name, start, stop = MAPS[kind]
    if avoid.removesuffix("_r") == name.removesuffix("_r"):
        name, start, stop = OTHER_MAPS[kind]
    return _lut(kind, name, start, stop, (float(scalar_range[0]), float(scalar_range[1])))


@functools.lru_cache(maxsize=32)
def _lut(kind: str, name: str, start: float, stop: float, scalar_range: tuple[float, float]) -> Any:
    import matplotlib
    import pyvista as pv

    colours = matplotlib.colormaps[name](np.linspace(start, stop, 256))
    lut = pv.LookupTable()
    lut.values = np.round(255 * colours).astype(np.uint8)
    lut.scalar_range = scalar_range
    lut.SetNanColor(0.85, 0.85, 0.85, 1.0)
    if kind == "area_ratio":
        lut.SetScaleToLog10()
        lut.SetUseBelowRangeColor(True)
        lut.SetUseAboveRangeColor(True)
        lut.SetBelowRangeColor(*OUTLIER_COLOURS["below"], 1.0)
        lut.SetAboveRangeColor(*OUTLIER_COLOURS["above"], 1.0)
    return lut


def _colour_range(kind: str, values: NDArray[np.float64]) -> tuple[float, float]:
    """The colour bar's range: from 0 (displacement, angles), or symmetric about 1 on a
    log scale over the :data:`ROBUST_PERCENTILE` th percentile of |log10 ratio| (area
    ratio: a few collapsed or stretched faces do not flatten the rest), never empty."""
    finite = values[np.isfinite(values)]
    if kind == "area_ratio":
        positive = finite[finite > 0]
        spread = (float(np.percentile(np.abs(np.log10(positive)), ROBUST_PERCENTILE))
                  if positive.size else 0.0)
        spread = max(spread, 0.01)
        return 10.0**-spread, 10.0**spread
    top = float(finite.max()) if finite.size else 0.0
    return 0.0, top if top > 0 else 1.0


def _left_bar() -> tuple[Any, Any]:
    """The mesh colouring's colour bar and its title: the field's bar
    (:func:`hcvis.painters.base.make_scalar_bar`) mirrored to the left edge, hidden until used."""
    box = COLOUR_BAR_BOX
    left = 1.0 - box["left"] - box["width"]
    bar = make_scalar_bar()
    bar.SetPosition(left, box["bottom"])
    bar.SetHeight(LEFT_BAR_HEIGHT)
    bar.SetTextPositionToSucceedScalarBar()  # labels right of the bar, towards the picture
    title = make_colour_bar_title()
    title.GetTextProperty().SetJustificationToLeft()
    title.GetPositionCoordinate().GetReferenceCoordinate().SetValue(
        left, box["bottom"] + LEFT_BAR_HEIGHT
    )
    bar.VisibilityOff()
    title.VisibilityOff()
    return bar, title
