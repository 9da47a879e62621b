"""Which axis-aligned boxes overlap: a uniform grid of cells, for the cage validity checks.

Also the two small pieces the geometry backends' segment queries share:
:func:`overlapping` (which boxes of one set meet which of another, all pairs of a block)
and :func:`first_of_each` (per group, the entry with the smallest key).

:func:`candidate_pairs` gives the pairs of boxes that overlap; the 2D edge-crossing
test (:mod:`hcvis._checks.polygon`) and the 3D edge-through-face test
(:mod:`hcvis._checks.surface`) then run their exact tests on those pairs only, instead
of on all N^2 pairs (issue #11 item 14: 20,000 edges took 24 s, 100,000 faces 118 s).
"""

from __future__ import annotations

from typing import Iterator

import numpy as np
from numpy.typing import NDArray

__all__ = ["candidate_pairs", "first_of_each", "overlapping"]

#: Candidate edge pairs tested per block (bounds the temporaries: ~100 bytes a pair).
_PAIR_BLOCK = 1 << 20


#: Cell side: this percentile of the boxes' largest sides.
_CELL_PERCENTILE = 50
#: A box over more cells than this is paired with the others directly.
_LARGE_BOX_CELLS = 64


def _large_box_pairs(
    large_ids: NDArray[np.int64], large: NDArray[np.bool_],
    lower: NDArray[np.float64], upper: NDArray[np.float64],
) -> Iterator[tuple[NDArray[np.int64], NDArray[np.int64]]]:
    """Pairs of each large box with every box it overlaps (large pairs once)."""
    n = len(lower)
    step = max(1, _PAIR_BLOCK // n)
    others = np.arange(n, dtype=np.int64)
    for start in range(0, large_ids.size, step):
        ids = large_ids[start : start + step]
        near = np.all((lower[ids, None, :] <= upper[None, :, :])
                      & (lower[None, :, :] <= upper[ids, None, :]), axis=2)
        # a large-large pair is reported by the smaller index only; never a box itself
        near &= ~large[None, :] | (others[None, :] > ids[:, None])
        near[np.arange(ids.size), ids] = False
        row, b = np.nonzero(near)
        a = ids[row]
        yield np.minimum(a, b), np.maximum(a, b)


def candidate_pairs(
    lower: NDArray[np.float64], upper: NDArray[np.float64],
) -> Iterator[tuple[NDArray[np.int64], NDArray[np.int64]]]:
    """Pairs ``(a, b)``, ``a < b``, of boxes that overlap, in blocks, each pair once.

    Parameters
    ----------
    lower, upper : (E, d) float
        Corners of each item's axis-aligned box (already widened by any tolerance).

    A uniform grid of cells about as large as most boxes (the 90th percentile of their
    largest side): each box is entered in the cells it overlaps; boxes that share a
    cell are candidates, reported only from the first cell they share (so once), and
    kept when the boxes overlap. Work: O(E log E + P) for P the pairs that share a
    cell; for a cage's edges or faces, a small multiple of E (a 1D sweep would pair
    every box with its whole slab: E^1.5 for a surface).
    """
    n, dim = lower.shape if lower.ndim == 2 else (0, 0)
    if n < 2:
        return
    extent = upper - lower
    span = float((upper.max(axis=0) - lower.min(axis=0)).max())
    cell = float(np.percentile(extent.max(axis=1), _CELL_PERCENTILE))
    # not below 1/2^20 of the whole (bounded cell counts), never zero
    cell = max(cell, span * 2.0**-20, np.finfo(np.float64).tiny)
    origin = lower.min(axis=0)
    lo_cell = np.floor((lower - origin) / cell).astype(np.int64)
    hi_cell = np.floor((upper - origin) / cell).astype(np.int64)
    sizes = hi_cell - lo_cell + 1
    per_box = np.prod(sizes, axis=1)
    # boxes over many cells (a long edge across the cage) are few: they are paired with
    # every box directly instead of being entered in all their cells
    large = per_box > _LARGE_BOX_CELLS
    if large.any():
        yield from _large_box_pairs(np.flatnonzero(large), large, lower, upper)
        per_box = np.where(large, 0, per_box)
    # one entry per (box, cell it overlaps)
    box = np.repeat(np.arange(n, dtype=np.int64), per_box)
    local = np.arange(box.size, dtype=np.int64) - np.repeat(np.cumsum(per_box) - per_box, per_box)
    cells = np.empty((box.size, dim), dtype=np.int64)
    for k in range(dim):
        cells[:, k] = lo_cell[box, k] + local % sizes[box, k]
        local //= sizes[box, k]
    grid = hi_cell.max(axis=0) + 1
    key = cells[:, 0].copy()
    for k in range(1, dim):
        key = key * grid[k] + cells[:, k]
    order = np.argsort(key, kind="stable")
    sorted_key = key[order]
    group_end = np.searchsorted(sorted_key, sorted_key, side="right")
    entry_box, entry_cell = box[order], cells[order]
    length = group_end - np.arange(order.size) - 1
    cumulative = np.cumsum(length)
    first, m = 0, order.size
    while first < m:
        done_before = cumulative[first - 1] if first else 0
        last = int(np.searchsorted(cumulative, done_before + _PAIR_BLOCK, side="right"))
        last = min(m, max(last, first + 1))
        rows = np.arange(first, last)
        counts = length[rows]
        first = last
        total = int(counts.sum())
        if total == 0:
            continue
        left = np.repeat(rows, counts)
        right = left + 1 + np.arange(total) - np.repeat(np.cumsum(counts) - counts, counts)
        a, b = entry_box[left], entry_box[right]
        # the first cell both boxes overlap is the corner max(lo_a, lo_b): report there
        here = np.all(entry_cell[left] == np.maximum(lo_cell[a], lo_cell[b]), axis=1)
        keep = here & np.all((lower[a] <= upper[b]) & (lower[b] <= upper[a]), axis=1)
        a, b = a[keep], b[keep]
        yield np.minimum(a, b), np.maximum(a, b)


def overlapping(
    lower_a: NDArray[np.float64], upper_a: NDArray[np.float64],
    lower_b: NDArray[np.float64], upper_b: NDArray[np.float64],
) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Pairs ``(i, j)``, in increasing (i, j) order, of box i of ``a`` meeting box j of ``b``.

    Parameters
    ----------
    lower_a, upper_a : (A, d) float
    lower_b, upper_b : (B, d) float

    Every pair is tested: an (A, B) boolean array, so callers pass blocks of ``a``.
    """
    near = np.ones((len(lower_a), len(lower_b)), dtype=bool)
    for k in range(lower_a.shape[1]):
        near &= (lower_a[:, None, k] <= upper_b[None, :, k]) & (
            upper_a[:, None, k] >= lower_b[None, :, k]
        )
    first, second = np.nonzero(near)
    return first.astype(np.int64), second.astype(np.int64)


def first_of_each(groups: NDArray[np.int64], keys: NDArray[np.float64]) -> NDArray[np.int64]:
    """(G,) int: for each distinct value of ``groups`` (M,), the index of its entry with the
    smallest ``keys`` (M,); among equal keys the earliest entry. In increasing group order."""
    order = np.lexsort((keys, groups))
    sorted_groups = groups[order]
    return order[np.r_[True, sorted_groups[1:] != sorted_groups[:-1]]]
