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

3D cages are drawn by ``hcvis.painters.scene3d.Scene3D(plotter, model)``; :class:`Scene` picks
the painter from the cage's dimension and swaps it when that changes.
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING, Any

from .errors import HcvisInputError
from .painters.mesh_alone import MeshAlone
from .painters.mesh_colouring import MeshColouring
from .model import Model, ModelEvent
from .painters.base import COLORS, LABEL_COLORS
from .painters.scene2d import Painter2D
from .painters.scene3d import Scene3D

if TYPE_CHECKING:  # pragma: no cover
    import pyvista as pv
    from numpy.typing import ArrayLike

__all__ = ["Scene", "render_png", "save_png", "COLORS", "LABEL_COLORS", "PAINTERS"]

#: The painter class for a cage of each dimension (as napari's ``layer_to_visual``).
PAINTERS: dict[int, type] = {2: Painter2D, 3: Scene3D}


def save_png(plotter: "pv.BasePlotter", path: str | os.PathLike[str]) -> None:
    """Save what ``plotter`` shows as a PNG at ``path``, atomically (render it first)."""
    import io

    from ._files.atomic import atomic_write_bytes

    path = os.fspath(path)
    if not path.lower().endswith(".png"):
        raise HcvisInputError(f"{path}: pictures are saved as .png")
    # encoded in memory, then written and checked by _atomic (a full disk cannot
    # leave half a picture)
    buffer = io.BytesIO()
    plotter.screenshot(buffer)
    atomic_write_bytes(path, buffer.getvalue())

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
        What draws the current cage: the 2D painter, ``hcvis.painters.scene3d.Scene3D`` for a
        3D cage; while the model has a mesh and no cage, ``hcvis.painters.mesh_alone.MeshAlone``
        (the mesh on its own); ``None`` while it has neither.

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
        self.mesh_colouring: MeshColouring | None = None
        plotter.set_background(COLORS["background"])  # type: ignore[arg-type]  # (pyvista's decorator types the method unbound)
        if multi_samples is not None and plotter.render_window is not None:
            # 4x MSAA costs about 25 ms a frame on a software renderer (llvmpipe) and
            # changes little in this flat picture: off unless asked for.
            plotter.render_window.SetMultiSamples(int(multi_samples))
        # Registered before any painter's callbacks, so a painter is swapped before
        # the old one would see the new cage.
        model.on("cage", self._on_cage)
        model.on("mesh", self._on_mesh)
        self._make_painter()

    def _painter_kind(self) -> tuple[str, int] | None:
        """What draws the model now: ("cage", its dimension), ("mesh", the mesh's
        dimension) while there is a mesh and no cage, or None (nothing to draw)."""
        if self.model.dim is not None:
            return ("cage", self.model.dim)
        mesh_dim = self.model.mesh_dim
        return None if mesh_dim is None else ("mesh", mesh_dim)

    def _make_painter(self) -> None:
        kind = self._painter_kind()
        self.mesh_colouring = None
        if kind is None:
            self.painter = None
        elif kind[0] == "mesh":
            self.painter = MeshAlone(self.plotter, self.model)
        else:
            self.painter = PAINTERS[kind[1]](self.plotter, self.model)
            # after the painter, so it recolours the mesh the painter has just drawn
            self.mesh_colouring = MeshColouring(self.plotter, self.model, self.painter)
        self._kind = kind

    def _on_cage(self, event: ModelEvent) -> None:
        if self._painter_kind() != self._kind:
            self._drop_painter()
            self._make_painter()

    def _on_mesh(self, event: ModelEvent) -> None:
        self._on_cage(event)

    def _drop_painter(self) -> None:
        painter = self.painter
        self.painter = None
        if self.mesh_colouring is not None:
            self.mesh_colouring.detach()
            self.mesh_colouring = None
        if painter is not None:
            detach = getattr(painter, "detach", None)
            if detach is not None:
                detach()

    @property
    def actors(self) -> dict[str, Any]:
        """The current painter's actors by name (empty without a cage)."""
        return dict(getattr(self.painter, "actors", {}) or {})

    def reset_camera(self, *, also: "ArrayLike | None" = None) -> None:
        """Frame the cage (rest and moved) and the mesh, and the points ``also``
        ((K, dim) float: a movie's frames' extents) when given.

        The one framing of the picture: the window's R key and an off-screen render
        frame alike (2D: from above, parallel projection, room left for the scalar bar;
        3D: an oblique view). A mesh with no cage: its own framing
        (:meth:`hcvis.painters.mesh_alone.MeshAlone.reset_camera`). Nothing: a 2D view from above.
        """
        if self.painter is not None:
            self.painter.reset_camera(also=also)
            return
        renderer = self.plotter.renderer
        renderer.enable_parallel_projection()
        renderer.view_xy(render=False)
        mesh = self.model.mesh
        if mesh is not None and mesh.n_points:
            renderer.reset_camera(bounds=mesh.bounds, render=False)

    def render(self) -> None:
        """Redraw the plotter now."""
        self.plotter.render()

    def screenshot(self, path: str | os.PathLike[str]) -> None:
        """Render and save a PNG picture of the plotter at ``path`` (atomically)."""
        self.render()
        save_png(self.plotter, path)

    def detach(self) -> None:
        """Stop following the model and remove this scene's actors."""
        self.model.disconnect(self)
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
    pl = pv.Plotter(off_screen=True, window_size=[width, height])
    scene = None
    try:
        scene = Scene(pl, model)
        scene.screenshot(path)
    finally:
        if scene is not None:
            scene.detach()  # the model no longer refers to this scene
        pl.close()
