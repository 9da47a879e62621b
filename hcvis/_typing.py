"""One home for hcvis's type aliases and shared constants (as trimesh's ``typed.py``).

A leaf module: it imports nothing from hcvis, so every layer can use it.

* :data:`ProgressCallback` — ``progress(fraction, message)``, ``fraction`` in [0, 1];
  raising :class:`hcvis.Cancelled` from it stops the work between blocks.
* ``LABEL_OUTSIDE`` / ``LABEL_BOUNDARY`` / ``LABEL_INSIDE`` — the values of a field
  grid's ``point_data["label"]`` (see :mod:`hcvis.field`).
* ``CELL_OUTSIDE`` / ``CELL_MULTILINEAR`` / ``CELL_OTHER`` — kinds of grid cells
  (:meth:`hcvis.CoordinateField.cell_kinds`).
"""

from __future__ import annotations

from typing import Callable, Protocol

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "ProgressCallback",
    "PolygonLike",
    "LABEL_OUTSIDE",
    "LABEL_BOUNDARY",
    "LABEL_INSIDE",
    "CELL_OUTSIDE",
    "CELL_MULTILINEAR",
    "CELL_OTHER",
]

#: ``progress(fraction, message)``: how far a long computation is, ``fraction`` in [0, 1].
ProgressCallback = Callable[[float, str], None]

class PolygonLike(Protocol):
    """What a point-in-polygon test reads of a 2D cage: its vertices (N, 2), in order.

    A :class:`hcvis.Cage` is one; so is a polygon not yet checked as a cage (the
    automatic cage's fitting tests points against its simplified outline).
    """

    @property
    def vertices(self) -> NDArray[np.float64]: ...


#: The node is outside the cage.
LABEL_OUTSIDE = 0
#: The node is on the cage, or inside it with a grid arm that crosses the cage.
LABEL_BOUNDARY = 1
#: Every other inside node.
LABEL_INSIDE = 2

#: Kinds of grid cells (:meth:`hcvis.CoordinateField.cell_kinds`): every point of the
#: cell is outside the cage ...
CELL_OUTSIDE = 0
#: ... the cell's weights are exactly the multilinear blend of its corner nodes ...
CELL_MULTILINEAR = 1
#: ... anything else (a cell the cage cuts).
CELL_OTHER = 2
