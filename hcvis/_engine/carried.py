"""Points carried along by a moved cage: the full product, and the drag's cheap update.

Every point bound to a cage moves to ``p' = sum_i w_i(p) C'_i`` when the cage moves to
``C'``. The :class:`hcvis.Deformer` does it for a mesh, the painters for the field's
slices, isosurfaces, surface and isolines, and the comparison for its overlays; this is
the one home of how:

* a *full product* (:func:`blocked_product`: blocks of rows that OpenBLAS runs on one
  thread) whenever many vertices moved, and every :data:`REFRESH_STEPS` updates;
* a *drag update* when at most :data:`INCREMENTAL_VERTICES` vertices moved since the last
  call: ``p' += w_i (C'_i - C_i)`` for each, in place in the kept positions, one pass over
  the points and no BLAS call (OpenBLAS's threads, spinning after a threaded product,
  made a 1,000,000-point drag step twice as slow on a 2-core machine:
  benchmarks/bench_bind.py, benchmarks/bench_deform.py).

:class:`CarriedPoints` keeps the last cage and positions and chooses between the two;
its owner says how to make the full product and a vertex's weight column.
"""

from __future__ import annotations

from typing import Callable

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "INCREMENTAL_VERTICES",
    "REFRESH_STEPS",
    "PRODUCT_BLOCK",
    "CarriedPoints",
    "blocked_product",
    "blocked_product_t",
]

#: A call that moves at most this many cage vertices since the last one updates the
#: last positions from those vertices' weight columns (a drag moves one vertex) ...
INCREMENTAL_VERTICES = 4
#: ... and after this many such updates a full product is made again, so rounding never
#: builds up.
REFRESH_STEPS = 64
#: Rows per block of a dense product. OpenBLAS splits a larger product over threads,
#: which on a busy 2-core machine made it 20 times slower (25 ms instead of 1.2 ms for
#: 31,000 x 64 rows, benchmarks/bench_deform.py); blocks this size run on one thread.
PRODUCT_BLOCK = 4096

#: ``full(moved, out)`` writes the positions for cage vertices ``moved`` (N, dim) into
#: ``out`` (M, dim).
FullProduct = Callable[[NDArray[np.float64], NDArray[np.float64]], None]
#: ``column(i)``: (M,) float, the weight of cage vertex ``i`` at every point.
WeightColumn = Callable[[int], NDArray[np.float64]]


def blocked_product(matrix: NDArray[np.float64], right: NDArray[np.float64]) -> NDArray[np.float64]:
    """``matrix @ right`` for a tall ``matrix`` (R, N) and a thin ``right`` (N, k), in
    blocks of :data:`PRODUCT_BLOCK` rows (each runs on one OpenBLAS thread)."""
    out = np.empty((matrix.shape[0], right.shape[1]))
    for start in range(0, matrix.shape[0], PRODUCT_BLOCK):
        stop = start + PRODUCT_BLOCK
        np.matmul(matrix[start:stop], right, out=out[start:stop])
    return out


def blocked_product_t(left: NDArray[np.float64], matrix: NDArray[np.float64]) -> NDArray[np.float64]:
    """``left @ matrix`` for a wide ``matrix`` (N, R), in blocks of :data:`PRODUCT_BLOCK`
    columns."""
    out = np.empty((left.shape[0], matrix.shape[1]))
    for start in range(0, matrix.shape[1], PRODUCT_BLOCK):
        stop = start + PRODUCT_BLOCK
        np.matmul(left, matrix[:, start:stop], out=out[:, start:stop])
    return out


class CarriedPoints:
    """M points that follow a cage: the positions for each new cage, made cheaply on a drag.

    Parameters
    ----------
    full : callable ``full(moved, out)``
        Writes the positions for cage vertices ``moved`` (N, dim) into ``out`` (M, dim).
    column : callable ``column(i) -> (M,) float``
        The weight of cage vertex ``i`` at every point.
    n_points, dim : int
        The shape (M, dim) of the positions.

    :meth:`place` returns the kept positions array (changed in place by later calls:
    copy it to keep it). :meth:`dense` makes one for points with dense weights.
    """

    def __init__(self, full: FullProduct, column: WeightColumn, n_points: int, dim: int) -> None:
        self._full = full
        self._column = column
        self._shape = (int(n_points), int(dim))
        # (cage vertices of the kept positions, the positions, updates since a full product)
        self._last: tuple[NDArray[np.float64], NDArray[np.float64], int] | None = None
        self._scratch: NDArray[np.float64] | None = None

    @classmethod
    def dense(cls, weights: NDArray[np.float64]) -> "CarriedPoints":
        """Points with dense weights (M, N): ``weights @ moved``; the positions have the
        cage's dimension, known at the first :meth:`place`."""
        weights = np.asarray(weights, dtype=np.float64)

        def full(moved: NDArray[np.float64], out: NDArray[np.float64]) -> None:
            np.copyto(out, blocked_product(weights, moved))

        def column(vertex: int) -> NDArray[np.float64]:
            return weights[:, vertex]

        return cls(full, column, weights.shape[0], 0)

    def forget(self) -> None:
        """Drop the kept positions: the next :meth:`place` makes a full product."""
        self._last = None

    def place(self, moved: NDArray[np.float64]) -> NDArray[np.float64]:
        """(M, dim) float64: the positions for cage vertices ``moved`` (N, dim).

        A full product unless at most :data:`INCREMENTAL_VERTICES` vertices changed since
        the last call and fewer than :data:`REFRESH_STEPS` updates were made since the
        last full product; then the kept positions are updated in place.
        """
        moved = np.array(moved, dtype=np.float64)  # a copy: the caller may change its own
        last = self._last
        if last is not None and last[0].shape == moved.shape:
            last_moved, positions, steps = last
            changed = np.flatnonzero(np.any(moved != last_moved, axis=1))
            if changed.size == 0:
                return positions
            if changed.size <= INCREMENTAL_VERTICES and steps < REFRESH_STEPS:
                scratch = self._scratch_like(positions)
                for vertex in (int(v) for v in changed):
                    # (an outer product: einsum's is twice as fast as broadcasting's)
                    np.einsum("i,j->ij", self._column(vertex), moved[vertex] - last_moved[vertex],
                              out=scratch)
                    positions += scratch
                self._last = (moved, positions, steps + 1)
                return positions
            kept = positions
        else:
            kept = np.empty((self._shape[0], self._shape[1] or moved.shape[1]))
        self._full(moved, kept)
        self._last = (moved, kept, 0)
        return kept

    def _scratch_like(self, positions: NDArray[np.float64]) -> NDArray[np.float64]:
        """An (M, dim) work array for drag updates, made once."""
        if self._scratch is None or self._scratch.shape != positions.shape:
            self._scratch = np.empty_like(positions)
        return self._scratch
