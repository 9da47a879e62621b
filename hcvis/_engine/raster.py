"""How a cage cuts a grid: the :class:`Rasterization` both geometry backends return.

A leaf module shared by the 2D backend (:mod:`hcvis._engine.polygon`), the 3D backend
(:mod:`hcvis._engine.surface`) and the engine that reads it (:mod:`hcvis._engine.lattice`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["Rasterization"]


@dataclass
class Rasterization:
    """How a cage cuts a grid: what a geometry backend's ``rasterize`` returns.

    ``d`` is the number of vertices of a cage simplex: 2 (an edge) in 2D, 3 (a
    triangle) in 3D. Flat node indices are x-fastest (``i + nx * (j + ny * k)``), flat
    cell indices likewise over the cells (``ci + (nx-1) * (cj + (ny-1) * ck)``).

    Attributes
    ----------
    on_cage : (n_points,) bool
        Nodes lying on the cage.
    on_cage_ids, on_cage_weights : (n_on, d) int64 / float64
        For the on-cage nodes in increasing index order: vertices of the cage simplex
        holding the node and the node's barycentric weights there.
    inside : (n_points,) bool
        Nodes strictly inside the cage (not on it).
    arm_node, arm_axis : (K,) int64
        Crossings of grid arms with the cage: flat index of the arm's lower node and the
        arm's axis (0 = x, 1 = y, 2 = z).
    arm_t : (K,) float64
        Where along the arm, as a fraction in (0, 1) from the lower node.
    arm_ids, arm_weights : (K, d) int64 / float64
        The crossed simplex's vertices and barycentric weights at the crossing.
    cut_cells : (C,) int64
        Flat indices of cells the cage passes through without crossing any of their
        arms (a cage vertex inside the cell; in 3D also a cage edge through a cell
        face); may repeat or include other cut cells.
    """

    on_cage: NDArray[np.bool_]
    on_cage_ids: NDArray[np.int64]
    on_cage_weights: NDArray[np.float64]
    inside: NDArray[np.bool_]
    arm_node: NDArray[np.int64]
    arm_axis: NDArray[np.int64]
    arm_t: NDArray[np.float64]
    arm_ids: NDArray[np.int64]
    arm_weights: NDArray[np.float64]
    cut_cells: NDArray[np.int64]
