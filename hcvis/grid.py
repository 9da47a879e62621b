"""The grid a field lives on: :func:`make_grid` and the levels it accepts.

``2**level`` square (2D) or cubic (3D) cells along the longest side of the cage's
bounding box, plus a margin of at least ``MARGIN_CELLS`` cells on every side; the lower
corner of the bounding box is a node at every level, so successive levels are nested.
:func:`check_level` is the one check of a level (the field, the model, the commands).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .errors import HcvisInputError

if TYPE_CHECKING:  # pragma: no cover
    import pyvista as pv

    from .cage import Cage

__all__ = ["MARGIN_CELLS", "DEFAULT_LEVEL", "INTERACTIVE_LEVEL", "MAX_LEVEL", "make_grid", "check_level"]

#: Cells of margin around the cage's bounding box on every side.
MARGIN_CELLS = 2
#: The level a field is computed at when none is given: harmonic_field, coordinate_field
#: and the commands that compute one (compute, deform, animate, demo).
DEFAULT_LEVEL = 8
#: The level of a model when none is given: the window, scene files, render, compare and
#: the comparison picture (one level lower: an eighth of the work in 3D, a quarter in 2D).
INTERACTIVE_LEVEL = 7


def make_grid(cage: "Cage", level: int, *, margin: int = MARGIN_CELLS) -> "pv.ImageData":
    """An empty grid for ``cage`` at ``level``: ``2**level`` cells along the longest side.

    Parameters
    ----------
    cage : Cage
    level : int
        1 <= level <= 14 (2D) or 1 <= level <= 9 (3D).
    margin : int, keyword-only
        Cells added on every side of the bounding box (at least 2).

    Returns
    -------
    pyvista.ImageData with ``dimensions`` ``(nx, ny, 1)`` in 2D, ``(nx, ny, nz)`` in 3D,
    square cells of side ``spacing = longest_side / 2**level``, and no arrays yet.
    """
    import pyvista as pv

    level = check_level(level, cage.dim)
    if margin < 2:
        raise ValueError(f"margin must be at least 2 cells, got {margin}")
    lower, upper = cage.bounds
    extent = upper - lower
    spacing = float(extent.max()) / 2**level
    cells = np.ceil(extent / spacing - 1e-9).astype(int) + 2 * margin
    # the lower corner of the bounding box is a node at every level, so the grids of
    # successive levels are nested (every node of level S is a node of level S + 1)
    origin = lower - margin * spacing
    dims = cells + 1
    if cage.dim == 2:
        dims3 = (int(dims[0]), int(dims[1]), 1)
        origin3 = (float(origin[0]), float(origin[1]), 0.0)
        spacing3 = (spacing, spacing, spacing)
    else:
        dims3 = (int(dims[0]), int(dims[1]), int(dims[2]))
        origin3 = (float(origin[0]), float(origin[1]), float(origin[2]))
        spacing3 = (spacing, spacing, spacing)
    return pv.ImageData(dimensions=dims3, origin=origin3, spacing=spacing3)


#: The largest grid level of a 2D and a 3D cage (what check_level, the command line and
#: the window's level dialog accept).
MAX_LEVEL = {2: 14, 3: 9}


def check_level(level: int, dim: int) -> int:
    """``level`` as an int, or :class:`hcvis.HcvisInputError` if it is not a whole number
    in 1..14 (2D, ``dim == 2``) or 1..9 (3D)."""
    if isinstance(level, bool) or not isinstance(level, (int, np.integer)):
        raise HcvisInputError(f"level must be a whole number, got {level!r}")
    top = MAX_LEVEL[2 if dim == 2 else 3]
    if not 1 <= int(level) <= top:
        raise HcvisInputError(
            f"level must be between 1 and {top} for a {dim}D cage, got {level}"
        )
    return int(level)
