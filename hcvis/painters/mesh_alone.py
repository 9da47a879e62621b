"""A model with a mesh and no cage yet: the mesh drawn on its own, framed (no Qt).

:class:`MeshAlone` is the painter :class:`hcvis.scene.Scene` uses while the model has a
mesh but no cage (a mesh opened first, before Cage > Make cage around mesh... or a
drawn cage). A 3D mesh is drawn opaque and smooth-shaded as the 3D painter draws it
(:func:`hcvis.painters.scene3d.shade_mesh`) and seen from the front with the view's up axis
(:func:`hcvis.painters.camera3d.front_view`); a flat mesh (z = 0 everywhere,
:attr:`hcvis.model.Model.mesh_dim`) is seen from above, its lines in the 2D painter's colour. It
follows the model's mesh and view (``show_mesh``, ``show_edges``, ``up``); the scene
swaps it for the cage's painter as soon as there is a cage.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from .camera3d import front_view
from ..errors import HcvisInputError
from .base import COLORS, Painter
from .scene3d import shade_mesh

if TYPE_CHECKING:  # pragma: no cover
    import pyvista as pv

    from ..model import Model, ModelEvent

__all__ = ["MeshAlone"]

#: The colour of a flat mesh's faces drawn without a cage (its edges: the 2D painter's).
FLAT_MESH_COLOR = "#e6e6e6"
#: The margin around a flat mesh seen from above, as a share of its larger side.
FLAT_MARGIN = 0.08


class MeshAlone(Painter):
    """Draw the model's mesh while it has no cage, and keep the picture in step.

    Parameters
    ----------
    plotter : pyvista.BasePlotter
    model : hcvis.model.Model
        It has a mesh with points and no cage.

    Attributes
    ----------
    dim : int
        2 (a flat mesh, seen from above) or 3 (seen from the front).
    actors, datasets : dict
        ``"mesh"``: the mesh's surface (a volume mesh's outer surface).
    """

    def __init__(self, plotter: "pv.BasePlotter", model: "Model") -> None:
        import pyvista as pv

        dim = model.mesh_dim
        if dim is None or model.cage is not None:
            raise HcvisInputError("MeshAlone draws a mesh with no cage; this model has "
                                  + ("a cage" if model.cage is not None else "no mesh"))
        super().__init__(plotter, model)
        self.dim = dim
        actor = self._add("mesh", pv.PolyData())
        if dim == 3:
            self._mesh_normals = shade_mesh(actor, self.datasets["mesh"])
        else:
            actor.prop.lighting = False
            actor.prop.edge_color = COLORS["mesh_edges"]
        self._follow()

    # -- events (the scene makes a new painter when the cage or the mesh's kind changes)
    def _on_cage(self, event: "ModelEvent | None") -> None:
        pass

    def _on_field(self, event: "ModelEvent | None") -> None:
        pass

    def _on_moved(self, event: "ModelEvent | None") -> None:
        pass

    def _on_mesh(self, event: "ModelEvent | None") -> None:
        import pyvista as pv

        mesh = self.model.mesh
        target = self.datasets["mesh"]
        if mesh is None or not mesh.n_points:
            target.copy_from(pv.PolyData())
        else:
            surface = pv.wrap(mesh)
            if not isinstance(surface, pv.PolyData):
                surface = surface.extract_surface(pass_pointid=False, pass_cellid=False,
                                                  algorithm="dataset_surface")
            copy = surface.copy(deep=True)
            copy.clear_data()
            target.copy_from(copy)
        self._apply_visibility()

    def _on_view(self, event: "ModelEvent") -> None:
        if "up" in event.changed and self.dim == 3:
            self.reset_camera()
        self._apply_visibility()

    # -- camera and looks ---------------------------------------------------------------
    def reset_camera(self, *, also: "ArrayLike | None" = None) -> None:
        """3D: from the front with the view's up axis, the mesh filling the frame; 2D:
        straight down (parallel projection) at the mesh with a small margin. ``also``
        ((K, dim) float) is framed too (as :meth:`hcvis.scene.Scene.reset_camera` says)."""
        points = np.asarray(self.datasets["mesh"].points, dtype=np.float64)
        if also is not None:
            extra = np.asarray(also, dtype=np.float64).reshape(len(np.asarray(also)), -1)
            if len(extra):
                extra = np.c_[extra, np.zeros((len(extra), 3 - extra.shape[1]))][:, :3]
                points = np.vstack([points.reshape(-1, 3), extra])
        if not len(points):
            return
        if self.dim == 3:
            front_view(self.renderer, points, up=self.model.view.up)
            return
        lower, upper = points[:, :2].min(axis=0), points[:, :2].max(axis=0)
        margin = FLAT_MARGIN * float((upper - lower).max())
        renderer = self.renderer
        renderer.camera_position = "xy"
        renderer.enable_parallel_projection()
        renderer.reset_camera(bounds=(lower[0] - margin, upper[0] + margin,
                                      lower[1] - margin, upper[1] + margin, 0.0, 0.0),
                              render=False)

    def _apply_visibility(self) -> None:
        view = self.model.view
        target = self.datasets["mesh"]
        actor = self.actors["mesh"]
        actor.visibility = bool(view.show_mesh and target.n_points)
        actor.prop.show_edges = bool(view.show_edges)
        if self.dim == 2:
            has_polys = target.GetNumberOfPolys() + target.GetNumberOfStrips() > 0
            # lines only (a mesh drawn with key 1): the 2D painter's line colour and width
            actor.prop.color = FLAT_MESH_COLOR if has_polys else COLORS["mesh_lines"]
            actor.prop.line_width = 1.0 if has_polys else 2.0
