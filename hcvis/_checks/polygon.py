"""2D cage validation: is a closed polygon simple, with edges of nonzero length and area?

:func:`validate_polygon` is what :class:`hcvis.Cage` calls for a 2D cage; every refusal
is a :class:`hcvis.CageError` that says what is wrong and where. The one edge-crossing
test (:func:`first_crossing_pair`, :func:`crossing_edges`) is shared with the drawing
tool of :mod:`hcvis.widgets`, which shows the edges a cage being drawn would be refused
for. The 3D counterpart is :mod:`hcvis._checks.surface`.
"""

from __future__ import annotations

from typing import Iterator

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .sweep import candidate_pairs
from ..errors import CageError

__all__ = [
    "validate_polygon", "first_crossing_pair", "crossing_edges", "format_point",
]


def format_point(p: NDArray[np.float64]) -> str:
    """``(x, y[, z])`` with 6 significant digits, for messages."""
    return "(" + ", ".join(f"{c:.6g}" for c in p) + ")"


def validate_polygon(v: NDArray[np.float64]) -> None:
    """Raise CageError unless ``v`` (N, 2) is a simple closed polygon of nonzero area."""
    n = len(v)
    if n < 3:
        raise CageError(f"a 2D cage needs at least 3 vertices, got {n}")
    # centred coordinates: areas and orientations far from the origin (a unit square
    # at 1e8) lose nothing to cancellation; points in messages are moved back
    centre = 0.5 * (v.min(axis=0) + v.max(axis=0))
    original, v = v, v - centre
    nxt = np.roll(v, -1, axis=0)
    seg = nxt - v
    length = np.hypot(seg[:, 0], seg[:, 1])
    scale = float(np.ptp(v, axis=0).max())
    if scale == 0.0:
        raise CageError("all cage vertices are at the same point")
    zero = np.flatnonzero(length <= 1e-12 * scale)
    if zero.size:
        i = int(zero[0])
        raise CageError(
            f"cage edge {i} (vertices {i} and {(i + 1) % n}) has zero length: "
            f"vertex {(i + 1) % n} repeats vertex {i} at {format_point(original[i])}"
        )
    area = 0.5 * float(np.dot(v[:, 0], nxt[:, 1]) - np.dot(nxt[:, 0], v[:, 1]))
    centred = v - v.mean(axis=0)
    if np.linalg.svd(centred, compute_uv=False)[-1] <= 1e-12 * scale * np.sqrt(n):
        raise CageError("the cage has zero area: all its vertices lie on one line")
    crossing = first_crossing_pair(v)
    if crossing is not None:
        a, b, p = crossing
        raise CageError(f"cage edges {a} and {b} cross at {format_point(p + centre)}")
    if abs(area) <= 1e-12 * scale * scale:
        raise CageError(f"the cage has zero area ({area:.3g}): its vertices are collinear")


def _crossings(
    v: NDArray[np.float64],
) -> Iterator[tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.float64]]]:
    """The edge-crossing test, in blocks: ``(a, b, t)`` for each pair that meets.

    Edge ``i`` joins vertex ``i`` and ``(i + 1) % N``. A pair ``a < b`` is yielded when
    the edges meet: non-adjacent edges that intersect or touch, or (adjacent or not)
    collinear edges that overlap; two adjacent edges meeting at their shared end point
    do not count. ``t`` is where along edge ``a`` (a fraction of it) they meet.
    Tolerances are 1e-12 of the polygon's size. Only pairs whose boxes (widened by the
    tolerance) overlap are tested (:func:`candidate_pairs`): O(N log N) for a cage's
    short edges instead of all N^2 pairs.
    """
    n = len(v)
    p0 = v
    p1 = np.roll(v, -1, axis=0)
    d = p1 - p0
    scale = float(np.ptp(v, axis=0).max()) or 1.0
    eps = 1e-12 * scale
    lower = np.minimum(p0, p1) - eps
    upper = np.maximum(p0, p1) + eps
    for ia, ib in candidate_pairs(lower, upper):
        hit, t = _pair_test(p0, d, ia, ib, n, eps)
        if hit.any():
            yield ia[hit], ib[hit], t[hit]


def _pair_test(
    p0: NDArray[np.float64], d: NDArray[np.float64], ia: NDArray[np.int64],
    ib: NDArray[np.int64], n: int, eps: float,
) -> tuple[NDArray[np.bool_], NDArray[np.float64]]:
    """(hit, t) for edge pairs ``(ia[k], ib[k])``, ``ia < ib`` (see :func:`_crossings`)."""
    a0, ad = p0[ia], d[ia]
    b0, bd = p0[ib], d[ib]
    r = b0 - a0
    denom = ad[:, 0] * bd[:, 1] - ad[:, 1] * bd[:, 0]
    cross_r_bd = r[:, 0] * bd[:, 1] - r[:, 1] * bd[:, 0]
    cross_r_ad = r[:, 0] * ad[:, 1] - r[:, 1] * ad[:, 0]
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        t = cross_r_bd / denom
        u = cross_r_ad / denom
    adjacent_next = ib == (ia + 1) % n
    adjacent_prev = ib == (ia - 1) % n
    lena = np.hypot(ad[:, 0], ad[:, 1])
    lenb = np.hypot(bd[:, 0], bd[:, 1])
    tol_t = eps / np.maximum(lena, eps)
    tol_u = eps / np.maximum(lenb, eps)
    parallel = np.abs(denom) <= 1e-14 * lena * lenb
    hit = (
        ~parallel
        & (t >= -tol_t) & (t <= 1 + tol_t)
        & (u >= -tol_u) & (u <= 1 + tol_u)
    )
    # Adjacent edges share one end point: that is not a crossing.
    shared_end = (adjacent_next & (t >= 1 - tol_t) & (u <= tol_u)) | (
        adjacent_prev & (t <= tol_t) & (u >= 1 - tol_u)
    )
    hit &= ~shared_end
    # Collinear overlapping edges (parallel and on one line) also cross.
    collinear = parallel & (np.abs(cross_r_ad) <= eps * lena)
    if collinear.any():
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            s0 = (r[:, 0] * ad[:, 0] + r[:, 1] * ad[:, 1]) / (lena**2)
            s1 = s0 + (bd[:, 0] * ad[:, 0] + bd[:, 1] * ad[:, 1]) / (lena**2)
        lo, hi = np.minimum(s0, s1), np.maximum(s0, s1)
        overlap = np.minimum(hi, 1.0) - np.maximum(lo, 0.0)
        ov_tol = np.where(adjacent_next | adjacent_prev, tol_t, -tol_t)
        collinear_hit = collinear & (overlap > ov_tol)
        hit |= collinear_hit
        t = np.where(collinear_hit, np.clip(np.maximum(lo, 0.0), 0, 1), t)
    hit &= ia != ib
    return hit, t


def first_crossing_pair(
    v: NDArray[np.float64],
) -> tuple[int, int, NDArray[np.float64]] | None:
    """Find two non-adjacent edges that intersect (or adjacent edges that overlap).

    Returns ``(edge_a, edge_b, point)`` for the first such pair (smallest ``edge_a``,
    then smallest ``edge_b``; ``edge_a < edge_b``), or ``None``.
    """
    p0 = np.asarray(v, dtype=np.float64)
    d = np.roll(p0, -1, axis=0) - p0
    best = None
    for ia, ib, t in _crossings(p0):
        k = int(np.lexsort((ib, ia))[0])
        pair = (int(ia[k]), int(ib[k]), float(t[k]))
        if best is None or pair[:2] < best[:2]:
            best = pair
    if best is None:
        return None
    edge_a, edge_b, along = best
    return edge_a, edge_b, p0[edge_a] + float(np.clip(along, 0.0, 1.0)) * d[edge_a]


def crossing_edges(points: ArrayLike) -> NDArray[np.int64]:
    """Edges of the closed polygon ``points`` that cross or touch a non-adjacent edge.

    Parameters
    ----------
    points : (K, 2) float
        Polygon vertices; edge ``i`` joins vertex ``i`` and ``(i + 1) % K``.

    Returns
    -------
    (E,) int: sorted indices of the offending edges (empty for a simple polygon).
    Adjacent edges that fold back onto each other count as crossing too: the edges
    :func:`validate_polygon` would refuse the polygon for.
    """
    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    if len(p) < 3:
        return np.zeros(0, dtype=np.int64)
    found = np.zeros(len(p), dtype=bool)
    for ia, ib, _ in _crossings(p):
        found[ia] = True
        found[ib] = True
    return np.flatnonzero(found).astype(np.int64)
