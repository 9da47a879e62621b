"""What the 2D and 3D painters share: the base class, the colours, the lookup tables.

:class:`Painter` keeps a painter's actors on one renderer and follows a
:class:`hcvis.model.Model`'s events (``hcvis.painters.scene2d.Painter2D`` and
``hcvis.painters.scene3d.Scene3D`` are its subclasses); the colours of the scene's parts, the
colour lookup tables and the scalar bar are made here, and so are the small helpers that
write points straight into VTK datasets.
"""

from __future__ import annotations

import functools
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from .._engine.carried import CarriedPoints
from .._typing import LABEL_BOUNDARY, LABEL_INSIDE, LABEL_OUTSIDE

if TYPE_CHECKING:  # pragma: no cover
    import pyvista as pv

    from ..cage import Cage
    from ..model import Model

__all__ = [
    "Painter",
    "COLORS",
    "LABEL_COLORS",
    "DOMINANT_TEXELS_PER_CELL",
    "POU_ERROR_FLOOR",
    "colormap_lut",
    "cut_lut",
    "categorical_lut",
    "contrast_lut",
    "annotated_lut",
    "vertex_colours",
    "map_colours",
    "make_scalar_bar",
    "colour_bar_ticks",
    "show_on_colour_bar",
    "make_colour_bar_title",
    "COLOUR_BAR_FONT_SIZES",
    "COLOUR_BAR_BOX",
    "points_view",
    "write_points",
    "renderer_size",
    "xyz",
]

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


class Painter:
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
        # name -> (the weights, the points they carry): see carried_points
        self._carried: dict[str, tuple[NDArray[np.float64], Any]] = {}

    @property
    def cage(self) -> "Cage":
        """The model's cage: a cage's painter is made for a model that has one."""
        cage = self.model.cage
        if cage is None:
            raise RuntimeError(f"{type(self).__name__} draws a cage, and the model has none")
        return cage

    @property
    def current_vertices(self) -> NDArray[np.float64]:
        """(N, dim) float: the cage's vertices now (moved, or at rest)."""
        current = self.model.current_vertices
        return self.cage.vertices if current is None else current

    def carried_points(
        self, name: str, weights: NDArray[np.float64], rest: NDArray[np.float64] | None = None
    ) -> NDArray[np.float64]:
        """(P, dim) float: the points of dataset ``name`` carried by the current cage with
        ``weights`` (P, N), as the deformer carries a mesh (updated from the last positions
        when a drag moved a few vertices; made anew when ``weights`` is another array).

        With Green coordinates the points' ``rest`` positions (P, dim) are needed too:
        they move with the faces' normals as well (:class:`hcvis.green.GreenBinding`).
        """
        state = self._carried.get(name)
        if state is None or state[0] is not weights:
            field = self.model.field
            carrier: Any
            if field is not None and field.family == "green" and rest is not None:
                from ..green import GreenBinding

                carrier = GreenBinding.at(field.cage, rest)
            else:
                carrier = CarriedPoints.dense(weights)
            state = (weights, carrier)
            self._carried[name] = state
        return state[1].place(np.asarray(self.model.current_vertices, dtype=np.float64))

    def forget_carried(self, name: str) -> None:
        """Drop what :meth:`carried_points` keeps for ``name`` (its points are at rest)."""
        self._carried.pop(name, None)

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
        labels.mapper.lookup_table = categorical_lut(
            [LABEL_COLORS[k] for k in (LABEL_OUTSIDE, LABEL_BOUNDARY, LABEL_INSIDE)]
        )
        labels.mapper.scalar_range = (-0.5, 2.5)
        self._add_labels_legend(labels)

    def _add_labels_legend(self, labels: Any) -> None:
        """A legend of the label colours, shown whenever the labels are (it follows the
        labels actor's visibility, whoever sets it)."""
        import pyvista as pv
        from vtkmodules.vtkRenderingAnnotation import vtkLegendBoxActor

        legend = vtkLegendBoxActor()
        names = (("outside", LABEL_OUTSIDE), ("next to the cage", LABEL_BOUNDARY),
                 ("inside", LABEL_INSIDE))
        legend.SetNumberOfEntries(len(names))
        symbol = pv.Disc(inner=0.0, outer=1.0, c_res=16)
        for i, (name, label) in enumerate(names):
            legend.SetEntry(i, symbol, name, list(pv.Color(LABEL_COLORS[label]).float_rgb))
        legend.GetPositionCoordinate().SetCoordinateSystemToNormalizedViewport()
        legend.GetPositionCoordinate().SetValue(0.01, 0.82)
        legend.GetPosition2Coordinate().SetValue(0.2, 0.16)
        legend.BorderOff()
        legend.UseBackgroundOn()
        legend.SetBackgroundColor(1.0, 1.0, 1.0)
        legend.SetBackgroundOpacity(0.8)
        text = legend.GetEntryTextProperty()
        text.SetColor(pv.Color(COLORS["text"]).float_rgb)
        text.SetShadow(False)
        text.SetBold(False)
        legend.SetPickable(False)
        legend.SetVisibility(labels.GetVisibility())
        labels.AddObserver("ModifiedEvent",
                           lambda actor, _event: legend.SetVisibility(actor.GetVisibility()))
        self.actors["labels_legend"] = legend
        self.renderer.add_actor(legend, name=f"hcvis-labels_legend-{id(self)}",
                                reset_camera=False, render=False)

    def _add_scalar_bar(self) -> None:
        """The colour bar (``"scalar_bar"``) and its title above it (``"scalar_bar_title"``)."""
        self._scalar_bar = make_scalar_bar()
        self._scalar_bar_title = make_colour_bar_title()
        self.actors["scalar_bar"] = self._scalar_bar
        self.actors["scalar_bar_title"] = self._scalar_bar_title
        for name in ("scalar_bar", "scalar_bar_title"):
            self.renderer.add_actor(self.actors[name], name=f"hcvis-{name}-{id(self)}",
                                    reset_camera=False, render=False)

    def _set_colour_bar(self, lut: Any, title: str) -> None:
        """Show ``lut`` on the colour bar under ``title`` (:func:`show_on_colour_bar`)."""
        show_on_colour_bar(self._scalar_bar, lut)
        self._scalar_bar_title.SetInput(title)

    def _show_colour_bar(self, visible: bool) -> None:
        self._scalar_bar.SetVisibility(bool(visible))
        self._scalar_bar_title.SetVisibility(bool(visible))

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
        self.model.disconnect(self)
        for name in list(self.actors):
            self.renderer.remove_actor(f"hcvis-{name}-{id(self)}", reset_camera=False,
                                       render=False)
        self.actors.clear()


# -- colour helpers ----------------------------------------------------------------------
@functools.lru_cache(maxsize=32)
def colormap_lut(cmap: str, scalar_range: tuple[float, float]) -> Any:
    """A 256-colour lookup table (shared: never change it after it is made)."""
    import pyvista as pv

    from ..view import check_cmap

    lut = pv.LookupTable(cmap=check_cmap(cmap), n_values=256)
    lut.scalar_range = scalar_range
    return lut


@functools.lru_cache(maxsize=32)
def cut_lut(cmap: str, scalar_range: tuple[float, float], cutoff_share: float) -> Any:
    """``colormap_lut(cmap, scalar_range)`` with its entries below ``cutoff_share`` transparent."""
    import pyvista as pv

    base = colormap_lut(cmap, scalar_range)
    lut = pv.LookupTable()
    values = np.array(base.values, dtype=np.uint8)
    values[: int(np.ceil(cutoff_share * len(values))), 3] = 0
    lut.values = values
    lut.scalar_range = scalar_range
    return lut


def categorical_lut(colours: list[Any]) -> Any:
    import pyvista as pv

    lut = pv.LookupTable()
    lut.values = np.array(
        [np.r_[np.asarray(pv.Color(c).int_rgb), 255] for c in colours], dtype=np.uint8
    )
    lut.scalar_range = (-0.5, len(colours) - 0.5)
    return lut


@functools.lru_cache(maxsize=32)
def contrast_lut(cmap: str) -> Any:
    """Isoline colours for ``cmap``: white over its dark colours, near-black over light ones."""
    import pyvista as pv

    table = np.array(colormap_lut(cmap, (0.0, 1.0)).values, dtype=np.float64) / 255.0
    luminance = table[:, :3] @ np.array([0.2126, 0.7152, 0.0722])
    light = np.array(pv.Color(COLORS["isolines"]).int_rgb + (255,))
    dark = np.array(pv.Color(COLORS["isolines_on_light"]).int_rgb + (255,))
    lut = pv.LookupTable()
    lut.values = np.where((luminance > 0.55)[:, None], dark, light).astype(np.uint8)
    lut.scalar_range = (0.0, 1.0)
    return lut


def annotated_lut(lut: Any, names: list[str]) -> Any:
    """An indexed copy of a categorical ``lut``: the scalar bar shows one swatch a name."""
    from vtkmodules.vtkCommonCore import vtkLookupTable

    indexed = vtkLookupTable()
    indexed.DeepCopy(lut)
    indexed.IndexedLookupOn()
    for k, name in enumerate(names):
        indexed.SetAnnotation(k, name)  # type: ignore[call-overload]  # (a number is a vtkVariant)
    return indexed


def vertex_colours(n: int) -> list[Any]:
    import matplotlib

    # (the tab maps are ListedColormaps, which have .colors)
    base = matplotlib.colormaps["tab20" if n > 10 else "tab10"].colors  # type: ignore[attr-defined]
    return [base[i % len(base)] for i in range(n)]


def map_colours(lut: Any, values: NDArray[np.float64]) -> NDArray[np.uint8]:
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


#: The colour bar's text sizes in points, the same in every picture and window (a size
#: made from the window's height changed from one run of the window to the next).
COLOUR_BAR_FONT_SIZES = {"title": 16, "labels": 14}
#: The colour bar's box (labels included), in normalised viewport coordinates.
COLOUR_BAR_BOX = {"left": 0.88, "bottom": 0.05, "width": 0.1, "height": 0.82}
#: Pixels between the top of the colour bar's box and its title (drawn above the box by
#: a text actor of its own: VTK's title overlapped the top label and left its box).
COLOUR_BAR_TITLE_GAP = 6
#: The colour bar's backdrop: its text stays readable over the model and on any
#: background colour (dark text on a nearly opaque light box with a thin frame).
COLOUR_BAR_BACKDROP: dict[str, Any] = {"color": "#ffffff", "opacity": 0.85, "frame": "#b0b0b0"}


def make_scalar_bar() -> Any:
    """The colour bar: vertical, on the right, fixed font sizes, on a light backdrop."""
    import pyvista as pv
    from vtkmodules.vtkRenderingAnnotation import vtkScalarBarActor

    box = COLOUR_BAR_BOX
    bar = vtkScalarBarActor()
    bar.SetOrientationToVertical()
    bar.SetPosition(box["left"], box["bottom"])
    bar.SetWidth(box["width"])
    bar.SetHeight(box["height"])
    bar.SetBarRatio(0.3)
    bar.SetLabelFormat("%.3g")
    bar.UnconstrainedFontSizeOn()  # the sizes below, whatever the bar's size
    bar.SetTextPad(4)
    for text in (bar.GetLabelTextProperty(), bar.GetAnnotationTextProperty()):
        _style_text(text, COLOUR_BAR_FONT_SIZES["labels"])
    # the title is drawn above the box (make_colour_bar_title); a blank one of half a
    # label's height keeps room in the box for the upper half of the top label
    bar.SetTitle(" ")
    _style_text(bar.GetTitleTextProperty(), COLOUR_BAR_FONT_SIZES["labels"] // 2)
    bar.SetVerticalTitleSeparation(0)
    bar.DrawBackgroundOn()
    background = bar.GetBackgroundProperty()
    background.SetColor(*pv.Color(COLOUR_BAR_BACKDROP["color"]).float_rgb)
    background.SetOpacity(COLOUR_BAR_BACKDROP["opacity"])
    bar.DrawFrameOn()
    bar.GetFrameProperty().SetColor(*pv.Color(COLOUR_BAR_BACKDROP["frame"]).float_rgb)
    bar.SetPickable(False)
    return bar


def make_colour_bar_title() -> Any:
    """The colour bar's title: a text actor right-aligned above the bar's box, on a
    backdrop of its own, :data:`COLOUR_BAR_TITLE_GAP` pixels above the box."""
    import pyvista as pv
    from vtkmodules.vtkRenderingCore import vtkCoordinate, vtkTextActor

    title = vtkTextActor()
    text = title.GetTextProperty()
    _style_text(text, COLOUR_BAR_FONT_SIZES["title"])
    text.SetJustificationToRight()
    text.SetVerticalJustificationToBottom()
    text.SetBackgroundColor(*pv.Color(COLOUR_BAR_BACKDROP["color"]).float_rgb)
    text.SetBackgroundOpacity(float(COLOUR_BAR_BACKDROP["opacity"]))
    text.SetFrame(True)
    text.SetFrameColor(*pv.Color(COLOUR_BAR_BACKDROP["frame"]).float_rgb)
    box = COLOUR_BAR_BOX
    anchor = vtkCoordinate()
    anchor.SetCoordinateSystemToNormalizedViewport()
    anchor.SetValue(box["left"] + box["width"], box["bottom"] + box["height"])
    position = title.GetPositionCoordinate()
    position.SetCoordinateSystemToDisplay()
    position.SetReferenceCoordinate(anchor)
    position.SetValue(0.0, float(COLOUR_BAR_TITLE_GAP))
    title.SetPickable(False)
    return title


def _style_text(text: Any, size: int) -> None:
    import pyvista as pv

    text.SetColor(*pv.Color(COLORS["text"]).float_rgb)
    text.SetShadow(False)
    text.SetBold(False)
    text.SetItalic(False)
    text.SetFontSize(int(size))


def colour_bar_ticks(low: float, high: float, *, most: int = 6) -> NDArray[np.float64]:
    """(K,) float: at most ``most`` round values from ``low`` to ``high``, both included
    when round (a step of 1, 2, 2.5 or 5 times a power of ten)."""
    span = float(high - low)
    if not np.isfinite(span) or span <= 0:
        return np.array([low], dtype=np.float64)
    for power in range(int(np.floor(np.log10(span / most))) - 1, 30):
        for factor in (1.0, 2.0, 2.5, 5.0):
            step = factor * 10.0**power
            if span / step <= most - 1 + 1e-9:
                first = np.ceil(low / step - 1e-9) * step
                ticks = np.arange(first, high + 1e-9 * step, step)
                return np.round(ticks / step) * step + 0.0  # no "-0"
    return np.array([low, high], dtype=np.float64)  # pragma: no cover - span is finite


def show_on_colour_bar(bar: Any, lut: Any) -> None:
    """Show ``lut`` on ``bar``: round tick values, or one swatch a name for an annotated
    (categorical) table."""
    from vtkmodules.vtkCommonCore import vtkDoubleArray

    bar.SetLookupTable(lut)
    if lut.GetIndexedLookup():
        bar.SetUseCustomLabels(False)
        return
    low, high = lut.GetRange()
    labels = vtkDoubleArray()
    for value in colour_bar_ticks(low, high):
        labels.InsertNextValue(float(value))
    bar.SetUseCustomLabels(True)
    bar.SetCustomLabels(labels)


# -- writing points into VTK datasets ------------------------------------------------------
def points_view(dataset: Any) -> NDArray[Any]:
    """(n, 3) numpy view of a dataset's VTK points (writes go straight to VTK)."""
    from vtkmodules.util.numpy_support import vtk_to_numpy

    return vtk_to_numpy(dataset.GetPoints().GetData())


def write_points(dataset: Any, xy: NDArray[np.float64], *, z: float | None = None) -> None:
    """Set a dataset's x, y (and z) in place and mark its points modified.

    Writes through a plain numpy view: pyvista's array wrapper adds about 0.3 ms a
    write, which matters for a 100,000-point mesh on every mouse move.
    """
    view = points_view(dataset)
    view[:, :2] = xy
    if z is not None:
        view[:, 2] = z
    dataset.GetPoints().Modified()


def renderer_size(renderer: Any) -> tuple[int, int]:
    """(width, height) in pixels of a renderer's viewport (at least 1 each)."""
    width, height = renderer.GetSize()
    return max(int(width), 1), max(int(height), 1)


def xyz(xy: NDArray[np.float64], z: float) -> NDArray[np.float64]:
    xy = np.asarray(xy, dtype=np.float64)
    return np.c_[xy[:, :2], np.full(len(xy), z)]
