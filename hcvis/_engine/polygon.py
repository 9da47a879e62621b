"""2D geometry backend of the lattice engine: a closed polygon against a square grid.

The dimension-generic engine (:mod:`hcvis._engine.lattice`) asks a backend for four things,
with the same names and shapes in 2D (this module: the cage's simplices are its edges,
``d = 2`` vertices each) and 3D (:mod:`hcvis._engine.surface`: triangles, ``d = 3``):

* :func:`rasterize` — which grid nodes are inside or on the cage, and where every grid
  *arm* (the segment between two neighbouring nodes) crosses the cage;
* :func:`first_crossing` — the first point where each of many segments meets the cage;
* :func:`contains` — inside-or-on tests for arbitrary points.

All of it is vectorised with numpy; no Python loop runs per node or per point.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .raster import Rasterization
from .._checks.sweep import first_of_each, overlapping
from .._typing import PolygonLike
from ..cage import Cage

__all__ = ["rasterize", "first_crossing", "contains", "point_edge_distance", "ON_CAGE_TOLERANCE"]

#: Nodes closer to the cage than this fraction of a cell are *on* it (they take the
#: cage's value directly instead of an arm crossing at theta < 1e-9).
ON_CAGE_TOLERANCE = 1e-9

_CHUNK = 1 << 21  # elements of an (M, E) temporary processed at once


def _line_hits(
    a: NDArray[np.float64],
    b: NDArray[np.float64],
    origin: NDArray[np.float64],
    spacing: float,
    dims: NDArray[np.int64],
    axis: int,
) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.float64], NDArray[np.float64]]:
    """Intersections of edges a->b with the grid lines ``coord[axis] = origin + k h``.

    Returns ``(edge, k, s, other)`` flattened over all hits: the edge index, the line
    index ``k``, the edge parameter ``s`` in [0, 1] and the other coordinate, in cells
    from the origin (a float). Edges parallel to the lines are skipped.
    """
    other = 1 - axis
    fa = (a[:, axis] - origin[axis]) / spacing
    fb = (b[:, axis] - origin[axis]) / spacing
    lo = np.ceil(np.minimum(fa, fb)).astype(np.int64)
    hi = np.floor(np.maximum(fa, fb)).astype(np.int64)
    lo = np.maximum(lo, 0)
    hi = np.minimum(hi, dims[axis] - 1)
    count = np.where(fa != fb, np.maximum(hi - lo + 1, 0), 0)
    edge = np.repeat(np.arange(len(a), dtype=np.int64), count)
    start = np.repeat(lo - np.concatenate([[0], np.cumsum(count)[:-1]]), count)
    k = start + np.arange(edge.size)
    s = (k - fa[edge]) / (fb[edge] - fa[edge])
    s = np.clip(s, 0.0, 1.0)
    ga = (a[edge, other] - origin[other]) / spacing
    gb = (b[edge, other] - origin[other]) / spacing
    g = ga + s * (gb - ga)
    return edge, k, s, g


def rasterize(
    cage: Cage,
    origin: NDArray[np.float64],
    spacing: float,
    dims: NDArray[np.int64],
) -> Rasterization:
    """Label the nodes of a 2D grid and find where its arms cross the polygon.

    Parameters
    ----------
    cage : Cage
        A 2D cage.
    origin : (2,) float
        Position of node (0, 0).
    spacing : float
        Side of a (square) cell.
    dims : (2,) int
        Number of nodes along x and y; flat node index is ``i + nx * j``.
    """
    v = cage.vertices
    n = len(v)
    origin = np.asarray(origin, dtype=np.float64)[:2]
    dims = np.asarray(dims, dtype=np.int64)[:2]
    nx, ny = int(dims[0]), int(dims[1])
    a, b = v, np.roll(v, -1, axis=0)
    tol = ON_CAGE_TOLERANCE

    on_nodes: list[NDArray[np.int64]] = []
    on_edge: list[NDArray[np.int64]] = []
    on_s: list[NDArray[np.float64]] = []
    arm_node, arm_axis, arm_t, arm_edge, arm_s = [], [], [], [], []
    for line_axis in (0, 1):
        # lines x = const (line_axis 0) are crossed on vertical arms (axis 1) and v.v.
        edge, k, s, g = _line_hits(a, b, origin, spacing, dims, line_axis)
        j = np.floor(g).astype(np.int64)
        t = g - j
        near_lo = t <= tol
        near_hi = t >= 1 - tol
        on = near_lo | near_hi
        node_j = np.where(near_hi, j + 1, j)
        valid = (node_j >= 0) & (node_j < dims[1 - line_axis])
        on &= valid
        if line_axis == 0:
            on_flat = k[on] + nx * node_j[on]
        else:
            on_flat = node_j[on] + nx * k[on]
        on_nodes.append(on_flat)
        on_edge.append(edge[on])
        on_s.append(s[on])
        cross = ~(near_lo | near_hi) & (j >= 0) & (j < dims[1 - line_axis] - 1)
        if line_axis == 0:
            flat = k[cross] + nx * j[cross]
            axis = 1
        else:
            flat = j[cross] + nx * k[cross]
            axis = 0
        arm_node.append(flat)
        arm_axis.append(np.full(flat.size, axis, dtype=np.int64))
        arm_t.append(t[cross])
        arm_edge.append(edge[cross])
        arm_s.append(s[cross])

    # cage vertices that sit on a node (the line hits above already catch most)
    fv = (v - origin) / spacing
    iv = np.rint(fv).astype(np.int64)
    at_node = np.all(np.abs(fv - iv) <= tol, axis=1)
    if at_node.any():
        idx = np.flatnonzero(at_node)
        on_nodes.append(iv[idx, 0] + nx * iv[idx, 1])
        on_edge.append(idx)
        on_s.append(np.zeros(idx.size))

    on_flat = np.concatenate(on_nodes)
    on_e = np.concatenate(on_edge)
    on_sv = np.concatenate(on_s)
    order = np.lexsort((on_sv, on_flat))
    on_flat, on_e, on_sv = on_flat[order], on_e[order], on_sv[order]
    first = np.ones(on_flat.size, dtype=bool)
    first[1:] = on_flat[1:] != on_flat[:-1]
    on_flat, on_e, on_sv = on_flat[first], on_e[first], on_sv[first]
    on_cage = np.zeros(nx * ny, dtype=bool)
    on_cage[on_flat] = True

    # inside by ray parity along x, with the half-open rule (no double counts at vertices)
    inside = _parity_inside(a, b, origin, spacing, nx, ny)
    inside &= ~on_cage

    edges_cross = np.concatenate(arm_edge)
    s_cross = np.concatenate(arm_s)
    ids = np.stack([edges_cross, (edges_cross + 1) % n], axis=1)
    weights = np.stack([1.0 - s_cross, s_cross], axis=1)
    on_ids = np.stack([on_e, (on_e + 1) % n], axis=1)
    on_w = np.stack([1.0 - on_sv, on_sv], axis=1)

    cell = np.floor(fv).astype(np.int64)
    in_grid = np.all((cell >= 0) & (cell < dims - 1), axis=1)
    cut_cells = cell[in_grid, 0] + (nx - 1) * cell[in_grid, 1]
    return Rasterization(
        on_cage=on_cage,
        on_cage_ids=on_ids.astype(np.int64),
        on_cage_weights=on_w,
        inside=inside,
        arm_node=np.concatenate(arm_node).astype(np.int64),
        arm_axis=np.concatenate(arm_axis),
        arm_t=np.concatenate(arm_t),
        arm_ids=ids.astype(np.int64),
        arm_weights=weights,
        cut_cells=cut_cells.astype(np.int64),
    )


def _parity_inside(
    a: NDArray[np.float64], b: NDArray[np.float64], origin: NDArray[np.float64],
    spacing: float, nx: int, ny: int,
) -> NDArray[np.bool_]:
    """Crossing-number inside test for every grid node, one ray along +x per row."""
    ya = (a[:, 1] - origin[1]) / spacing
    yb = (b[:, 1] - origin[1]) / spacing
    lo = np.minimum(ya, yb)
    hi = np.maximum(ya, yb)
    # rows j with lo <= j < hi (half-open: a vertex on a row counts for one edge only)
    jlo = np.maximum(np.ceil(lo).astype(np.int64), 0)
    jhi = np.minimum(np.ceil(hi).astype(np.int64) - 1, ny - 1)
    count = np.maximum(jhi - jlo + 1, 0)
    edge = np.repeat(np.arange(len(a)), count)
    start = np.repeat(jlo - np.concatenate([[0], np.cumsum(count)[:-1]]), count)
    j = start + np.arange(edge.size)
    s = (j - ya[edge]) / (yb[edge] - ya[edge])
    xa = (a[edge, 0] - origin[0]) / spacing
    xb = (b[edge, 0] - origin[0]) / spacing
    x = xa + s * (xb - xa)
    # nodes with i > x are to the right of the crossing
    first_right = np.clip(np.floor(x).astype(np.int64) + 1, 0, nx)
    toggles = np.zeros((ny, nx + 1), dtype=np.int64)
    np.add.at(toggles, (j, first_right), 1)
    parity = np.cumsum(toggles, axis=1)[:, :nx] & 1
    return parity.astype(bool).reshape(-1)  # row-major (j, i) == flat i + nx * j


def point_edge_distance(
    points: NDArray[np.float64], a: NDArray[np.float64], b: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(M, E) distances and edge parameters s of the closest points."""
    d = b - a
    dd = np.einsum("ij,ij->i", d, d)
    rel = points[:, None, :] - a[None, :, :]
    s = np.clip(np.einsum("mej,ej->me", rel, d) / dd, 0.0, 1.0)
    closest = a[None] + s[..., None] * d[None]
    dist = np.linalg.norm(points[:, None, :] - closest, axis=2)
    return dist, s


def _tolerance(cage: PolygonLike) -> float:
    return 1e-12 * float(np.ptp(cage.vertices, axis=0).max())


def first_crossing(
    cage: Cage,
    starts: NDArray[np.float64],
    ends: NDArray[np.float64],
    *,
    tol: float | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.int64], NDArray[np.float64]]:
    """First point where each segment ``starts[m] -> ends[m]`` meets the polygon.

    Parameters
    ----------
    starts, ends : (M, 2) float
    tol : float, optional
        Distance under which a start point counts as on the cage (default: 1e-12 of the
        cage's size).

    Returns
    -------
    t : (M,) float
        Fraction along the segment in [0, 1]; 0 when the start is on the cage; ``inf``
        when the segment does not meet the cage.
    ids : (M, 2) int64
        The edge's two vertices (undefined where t is inf).
    weights : (M, 2) float64
        Barycentric weights of the meeting point on that edge.
    """
    v = cage.vertices
    n = len(v)
    a, b = v, np.roll(v, -1, axis=0)
    tol = _tolerance(cage) if tol is None else tol
    m = len(starts)
    t_out = np.full(m, np.inf)
    edge_out = np.zeros(m, dtype=np.int64)
    s_out = np.zeros(m)
    ed = b - a
    dd = np.einsum("ij,ij->i", ed, ed)
    # Only (segment, edge) pairs whose bounding boxes meet are tested (padded by more
    # than tol, so an edge within tol of a start is among them): the engine's segments
    # are at most a cell long, which leaves a handful of edges each.
    slack = max(tol, 1e-12 * float(np.ptp(v, axis=0).max()))
    e_lo = np.minimum(a, b) - slack
    e_hi = np.maximum(a, b) + slack
    step = max(1, _CHUNK // max(n, 1))
    for lo in range(0, m, step):
        p = starts[lo : lo + step]
        q = ends[lo : lo + step]
        si, ei = overlapping(np.minimum(p, q), np.maximum(p, q), e_lo, e_hi)
        t_best = np.full(len(p), np.inf)
        e_best = np.zeros(len(p), dtype=np.int64)
        s_best = np.zeros(len(p))
        if si.size:
            ps, ea, ee = p[si], a[ei], ed[ei]
            # start on the cage? (the closest point of each near edge)
            rel = ps - ea
            s_close = np.clip(np.einsum("ij,ij->i", rel, ee) / dd[ei], 0.0, 1.0)
            gap = rel - s_close[:, None] * ee
            dist = np.sqrt(np.einsum("ij,ij->i", gap, gap))
            # segment/edge intersections: p + t r = a + s e
            r = q[si] - ps
            w = -rel
            denom = r[:, 0] * ee[:, 1] - r[:, 1] * ee[:, 0]
            with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
                t = (w[:, 0] * ee[:, 1] - w[:, 1] * ee[:, 0]) / denom
                s = (w[:, 0] * r[:, 1] - w[:, 1] * r[:, 0]) / denom
            ok = (denom != 0) & (t >= 0) & (t <= 1) & (s >= -1e-14) & (s <= 1 + 1e-14)
            if ok.any():
                hit_si, hit_t = si[ok], t[ok]
                first = first_of_each(hit_si, hit_t)  # per segment, the first crossing
                rows = hit_si[first]
                t_best[rows] = hit_t[first]
                e_best[rows] = ei[ok][first]
                s_best[rows] = np.clip(s[ok][first], 0.0, 1.0)
            on_pair = dist <= tol
            if on_pair.any():
                on_si, on_dist = si[on_pair], dist[on_pair]
                first = first_of_each(on_si, on_dist)  # per segment, the nearest edge
                rows = on_si[first]
                t_best[rows] = 0.0
                e_best[rows] = ei[on_pair][first]
                s_best[rows] = s_close[on_pair][first]
        t_out[lo : lo + step] = t_best
        edge_out[lo : lo + step] = e_best
        s_out[lo : lo + step] = s_best
    ids = np.stack([edge_out, (edge_out + 1) % n], axis=1)
    weights = np.stack([1.0 - s_out, s_out], axis=1)
    return t_out, ids, weights


def contains(
    cage: PolygonLike, points: NDArray[np.float64], *, tol: float | None = None
) -> NDArray[np.bool_]:
    """(M,) bool: points inside the polygon or on it (within ``tol``)."""
    v = cage.vertices
    a, b = v, np.roll(v, -1, axis=0)
    tol = _tolerance(cage) if tol is None else tol
    points = np.asarray(points, dtype=np.float64)[:, :2]
    out = np.zeros(len(points), dtype=bool)
    step = max(1, _CHUNK // max(len(v), 1))
    for lo in range(0, len(points), step):
        p = points[lo : lo + step]
        px, py = p[:, None, 0], p[:, None, 1]
        ax, ay, bx, by = a[None, :, 0], a[None, :, 1], b[None, :, 0], b[None, :, 1]
        straddle = (ay <= py) != (by <= py)
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            x = ax + (py - ay) * (bx - ax) / (by - ay)
        crossings = np.count_nonzero(straddle & (x > px), axis=1)
        inside = (crossings & 1).astype(bool)
        dist, _ = point_edge_distance(p, a, b)
        out[lo : lo + step] = inside | (dist.min(axis=1) <= tol)
    return out
