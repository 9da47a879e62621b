"""The geometry backend of a cage's dimension: one switch for the engine and the families.

A backend answers, with the same names and shapes in 2D and 3D, what the lattice engine
(:mod:`hcvis._engine.lattice`) and the other coordinate families ask of a cage:
:mod:`hcvis._engine.polygon` for a polygon (simplices are edges, ``d = 2``) and
:mod:`hcvis._engine.surface` for a closed triangle surface (triangles, ``d = 3``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Protocol

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:  # pragma: no cover
    from ..cage import Cage
    from .raster import Rasterization

__all__ = ["GeometryBackend", "backend"]


class GeometryBackend(Protocol):
    """What a geometry backend module provides (see the module docstring)."""

    def rasterize(
        self, cage: "Cage", origin: NDArray[np.float64], spacing: float, dims: NDArray[np.int64]
    ) -> "Rasterization":
        """Which grid nodes are inside or on the cage, and where every arm crosses it."""
        ...

    def first_crossing(
        self, cage: "Cage", starts: NDArray[np.float64], ends: NDArray[np.float64], *,
        tol: float | None = None,
    ) -> tuple[NDArray[np.float64], NDArray[np.int64], NDArray[np.float64]]:
        """(t, simplex vertex ids, weights): where each segment first meets the cage."""
        ...

    def contains(
        self, cage: "Cage", points: NDArray[np.float64], *, tol: float | None = None
    ) -> NDArray[np.bool_]:
        """(M,) bool: points inside or on the cage."""
        ...


def backend(cage: "Cage") -> GeometryBackend:
    """The geometry module for the cage's dimension (imported when first asked for)."""
    if cage.dim == 2:
        from . import polygon

        return polygon
    from . import surface

    return surface
