"""3D geometry backend of the lattice engine: a closed triangle surface against a cubic grid.

The dimension-generic engine (:mod:`hcvis._engine.lattice`) asks a backend for three things, with
the same names and shapes in 2D (:mod:`hcvis._engine.polygon`, simplices are edges, ``d = 2``)
and 3D (this module: simplices are triangles, ``d = 3``):

* :func:`rasterize` — which grid nodes are inside or on the cage, and where every grid
  *arm* (the segment between two neighbouring nodes) crosses the cage;
* :func:`first_crossing` — the first point where each of many segments meets the cage;
* :func:`contains` — inside-or-on tests for arbitrary points (winding number).

Validating a surface cage is :mod:`hcvis._checks.surface`'s work.

How the grid is labelled
------------------------
Everything is done in *grid units* (node ``(i, j, k)`` sits at the integer point
``(i, j, k)``); cage vertex coordinates within ``ON_CAGE_TOLERANCE`` of an integer are
snapped to it, so cages with round coordinates put nodes *exactly* on faces, edges and
vertices. For each axis, every triangle is projected along the axis and the grid lines
through the lattice points inside its projection are enumerated (no all-arms-against-
all-triangles test). Two point-in-triangle tests are made on each lattice point:

* an *inclusive* one (tolerance ``ON_CAGE_TOLERANCE`` cells) that finds the nodes lying
  on the cage — every triangle is non-vertical for at least one axis, so every node on
  the cage is found;
* an *exact, perturbed* one (symbolic perturbation of the lattice point by
  ``(eps, eps**2)``, edge functions evaluated once per undirected edge so both
  triangles of an edge see bit-identical values): a grid line through a cage edge or
  vertex is counted in exactly one triangle of the fan, so the crossings along every
  line are an even number and ray parity is exact. These crossings are the ones
  reported on the arms, so labels and crossings agree.

Parity is taken along all three axes; a node where the three disagree (only possible
through rounding in near-degenerate cases) is decided by the winding number.

All of it is vectorised with numpy; no Python loop runs per node, per point or per face.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .raster import Rasterization
from .._checks.surface import segment_triangle_hits
from .._checks.sweep import first_of_each, overlapping
from ..cage import Cage

__all__ = [
    "ON_CAGE_TOLERANCE",
    "rasterize",
    "first_crossing",
    "contains",
    "closest_points",
    "closest_pairs",
    "winding_numbers",
]

#: Nodes closer to the cage than this fraction of a cell are *on* it.
ON_CAGE_TOLERANCE = 1e-9

_CHUNK = 1 << 18  # point-triangle pairs processed at once by the (M, F) kernels
_WINDING_CHUNK = 1 << 16  # smaller: the winding kernel's temporaries then stay in cache


# ======================================================================================
# rasterization
# ======================================================================================


def _grid_units(
    vertices: NDArray[np.float64], origin: NDArray[np.float64], spacing: float
) -> NDArray[np.float64]:
    """Vertices in grid units, coordinates within the tolerance of an integer snapped."""
    q = (vertices - origin) / spacing
    r = np.rint(q)
    near = np.abs(q - r) <= ON_CAGE_TOLERANCE
    q[near] = r[near]
    return q


@dataclass
class _LineHits:
    """Lattice lines along one axis meeting cage triangles (flattened over all hits)."""

    face: NDArray[np.int64]  # (H,) triangle index
    iu: NDArray[np.int64]  # (H,) lattice coordinate along the first other axis
    iw: NDArray[np.int64]  # (H,) ... along the second other axis
    s: NDArray[np.float64]  # (H,) coordinate of the hit along the axis (grid units)
    weights: NDArray[np.float64]  # (H, 3) barycentric weights (clipped, normalised)
    exact: NDArray[np.bool_]  # (H,) counted by the perturbed (parity) test


def _edge_table(faces: NDArray[np.int64]) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.bool_]]:
    """For each triangle edge k (opposite corner k): its undirected edge id and direction.

    Returns ``(lo, hi, forward)``, each (F, 3): the edge from corner k+1 to corner k+2
    joins vertices lo < hi and ``forward`` is True when it runs lo -> hi.
    """
    start = faces[:, [1, 2, 0]]
    end = faces[:, [2, 0, 1]]
    return np.minimum(start, end), np.maximum(start, end), start < end


def _line_hits(
    q: NDArray[np.float64],
    faces: NDArray[np.int64],
    dims: NDArray[np.int64],
    axis: int,
) -> _LineHits:
    """All (triangle, lattice line along ``axis``) pairs where the line meets the triangle.

    ``q`` are the vertices in grid units. A pair is kept when the lattice point lies in
    the triangle's projection within ``ON_CAGE_TOLERANCE`` (inclusive test); ``exact``
    marks the pairs the symbolically perturbed test counts (one triangle per fan).
    """
    tol = ON_CAGE_TOLERANCE
    u_ax, w_ax = (axis + 1) % 3, (axis + 2) % 3
    pu = q[:, u_ax][faces]  # (F, 3)
    pw = q[:, w_ax][faces]
    # doubled signed projected area
    area2 = (pu[:, 1] - pu[:, 0]) * (pw[:, 2] - pw[:, 0]) - (pu[:, 2] - pu[:, 0]) * (
        pw[:, 1] - pw[:, 0]
    )
    keep = area2 != 0.0
    lo_u = np.maximum(np.ceil(pu.min(axis=1) - tol), 0).astype(np.int64)
    hi_u = np.minimum(np.floor(pu.max(axis=1) + tol), dims[u_ax] - 1).astype(np.int64)
    lo_w = np.maximum(np.ceil(pw.min(axis=1) - tol), 0).astype(np.int64)
    hi_w = np.minimum(np.floor(pw.max(axis=1) + tol), dims[w_ax] - 1).astype(np.int64)
    nu = np.maximum(hi_u - lo_u + 1, 0)
    nw = np.maximum(hi_w - lo_w + 1, 0)
    count = np.where(keep, nu * nw, 0)
    total = int(count.sum())
    face = np.repeat(np.arange(len(faces)), count)
    local = np.arange(total) - np.repeat(np.cumsum(count) - count, count)
    nw_f = nw[face]
    iu = lo_u[face] + local // np.maximum(nw_f, 1)
    iw = lo_w[face] + local % np.maximum(nw_f, 1)

    # edge functions, computed once per undirected edge orientation lo -> hi
    elo, ehi, forward = _edge_table(faces)
    ulo, wlo = q[elo, u_ax], q[elo, w_ax]  # (F, 3)
    du, dw = q[ehi, u_ax] - ulo, q[ehi, w_ax] - wlo
    px = iu.astype(np.float64)[:, None]
    py = iw.astype(np.float64)[:, None]
    g = du[face] * (py - wlo[face]) - dw[face] * (px - ulo[face])  # (H, 3)
    sign_fwd = np.where(forward[face], 1.0, -1.0)
    e = g * sign_fwd  # edge function of the directed triangle edge: > 0 on its left
    # symbolic perturbation p + (eps, eps^2): sign of (du * eps^2 - dw * eps)
    pert = np.where(dw[face] != 0, -np.sign(dw[face]), np.sign(du[face]))
    sg = np.where(g != 0, np.sign(g), pert) * sign_fwd
    orient = np.sign(area2[face])[:, None]
    exact = np.all(sg == orient, axis=1)
    edge_len = np.hypot(du, dw)[face]
    inclusive = np.all(e * orient >= -tol * edge_len, axis=1)
    sel = inclusive | exact
    face, iu, iw, e, exact = face[sel], iu[sel], iw[sel], e[sel], exact[sel]
    bary = e / area2[face][:, None]  # weight of corner k = edge function opposite k / area
    s = np.einsum("hk,hk->h", bary, q[faces[face], axis])
    w = np.clip(bary, 0.0, None)
    w /= w.sum(axis=1, keepdims=True)
    return _LineHits(face=face, iu=iu, iw=iw, s=s, weights=w, exact=exact)


def _flat(
    axis: int, iu: NDArray[np.int64], iw: NDArray[np.int64], k: NDArray[np.int64],
    dims: NDArray[np.int64],
) -> NDArray[np.int64]:
    """Flat node index of (line (iu, iw) along ``axis``, position k along it)."""
    idx: list[NDArray[np.int64]] = [k, k, k]
    idx[axis] = k
    idx[(axis + 1) % 3] = iu
    idx[(axis + 2) % 3] = iw
    nx, ny = int(dims[0]), int(dims[1])
    return np.asarray(idx[0], dtype=np.int64) + nx * (
        np.asarray(idx[1], dtype=np.int64) + ny * np.asarray(idx[2], dtype=np.int64)
    )


def _parity(hits: _LineHits, axis: int, dims: NDArray[np.int64]) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
    """Ray parity along ``axis`` for every node (flat order) from the exact crossings.

    Returns ``(inside, doubtful)``: ``doubtful`` marks nodes on lines with an odd number
    of crossings (which a closed surface cannot give; only rounding can).
    """
    u_ax, w_ax = (axis + 1) % 3, (axis + 2) % 3
    n_a, n_u, n_w = int(dims[axis]), int(dims[u_ax]), int(dims[w_ax])
    ex = hits.exact
    iu, iw, s = hits.iu[ex], hits.iw[ex], hits.s[ex]
    first_above = np.clip(np.floor(s).astype(np.int64) + 1, 0, n_a)
    line = iw * n_u + iu  # lines ordered (w, u)
    crossings = np.bincount(line * (n_a + 1) + first_above, minlength=n_w * n_u * (n_a + 1))
    toggles = (crossings & 1).astype(np.uint8).reshape(n_w, n_u, n_a + 1)
    odd_line = (toggles.sum(axis=2) & 1).astype(bool)  # (n_w, n_u)
    parity = (np.cumsum(toggles[:, :, :n_a], axis=2, dtype=np.uint8) & 1).astype(bool)
    doubtful = np.broadcast_to(odd_line[:, :, None], parity.shape)
    # parity is indexed [w, u, a]; flat order is C-order [z, y, x]
    perm = {0: (0, 1, 2), 1: (1, 2, 0), 2: (2, 0, 1)}[axis]
    # axis 0: (w, u, a) = (z, y, x): already [z, y, x]
    # axis 1: (w, u, a) = (x, z, y) -> [z, y, x] = axes (1, 2, 0)
    # axis 2: (w, u, a) = (y, x, z) -> [z, y, x] = axes (2, 0, 1)
    inside = np.ascontiguousarray(parity.transpose(perm)).reshape(-1)
    doubt = np.ascontiguousarray(doubtful.transpose(perm)).reshape(-1)
    return inside, doubt


def rasterize(
    cage: Cage,
    origin: ArrayLike,
    spacing: float,
    dims: ArrayLike,
) -> Rasterization:
    """Label the nodes of a 3D grid and find where its arms cross the cage surface.

    Parameters
    ----------
    cage : Cage
        A 3D cage.
    origin : (3,) float
        Position of node (0, 0, 0).
    spacing : float
        Side of a (cubic) cell.
    dims : (3,) int
        Nodes along x, y, z; the flat node index is ``i + nx * (j + ny * k)``.

    Returns
    -------
    Rasterization
    """
    origin = np.asarray(origin, dtype=np.float64)[:3]
    dims = np.asarray(dims, dtype=np.int64)[:3]
    spacing = float(spacing)
    faces = cage.triangles
    q = _grid_units(np.asarray(cage.vertices, dtype=np.float64), origin, spacing)
    n_points = int(np.prod(dims))
    tol = ON_CAGE_TOLERANCE

    on_flat, on_face, on_w = [], [], []
    arm_node, arm_axis, arm_t, arm_face, arm_w = [], [], [], [], []
    votes = np.zeros(n_points, dtype=np.uint8)
    doubtful = np.zeros(n_points, dtype=bool)
    for axis in range(3):
        hits = _line_hits(q, faces, dims, axis)
        n_a = int(dims[axis])
        k_near = np.rint(hits.s)
        on = (np.abs(hits.s - k_near) <= tol) & (k_near >= 0) & (k_near <= n_a - 1)
        on_flat.append(_flat(axis, hits.iu[on], hits.iw[on], k_near[on].astype(np.int64), dims))
        on_face.append(hits.face[on])
        on_w.append(hits.weights[on])
        k_low = np.floor(hits.s)
        t = hits.s - k_low
        cross = hits.exact & ~on & (t > tol) & (t < 1 - tol) & (k_low >= 0) & (k_low <= n_a - 2)
        arm_node.append(_flat(axis, hits.iu[cross], hits.iw[cross], k_low[cross].astype(np.int64), dims))
        arm_axis.append(np.full(int(cross.sum()), axis, dtype=np.int64))
        arm_t.append(t[cross])
        arm_face.append(hits.face[cross])
        arm_w.append(hits.weights[cross])
        inside_a, doubt_a = _parity(hits, axis, dims)
        votes += inside_a
        doubtful |= doubt_a

    on_flat_a = np.concatenate(on_flat)
    on_face_a = np.concatenate(on_face)
    on_w_a = np.concatenate(on_w)
    order = np.argsort(on_flat_a, kind="stable")
    on_flat_a, on_face_a, on_w_a = on_flat_a[order], on_face_a[order], on_w_a[order]
    first = np.r_[True, on_flat_a[1:] != on_flat_a[:-1]] if on_flat_a.size else np.zeros(0, bool)
    on_flat_a, on_face_a, on_w_a = on_flat_a[first], on_face_a[first], on_w_a[first]
    on_cage = np.zeros(n_points, dtype=bool)
    on_cage[on_flat_a] = True

    inside = votes >= 2
    doubtful |= (votes == 1) | (votes == 2)
    doubtful &= ~on_cage
    if doubtful.any():
        idx = np.flatnonzero(doubtful)
        ijk = np.stack(np.unravel_index(idx, tuple(dims), order="F"), axis=1)
        inside[idx] = contains(cage, origin + spacing * ijk, tol=0.0)
    inside &= ~on_cage

    return Rasterization(
        on_cage=on_cage,
        on_cage_ids=faces[on_face_a].astype(np.int64).reshape(-1, 3),
        on_cage_weights=on_w_a.reshape(-1, 3),
        inside=inside,
        arm_node=np.concatenate(arm_node).astype(np.int64),
        arm_axis=np.concatenate(arm_axis),
        arm_t=np.concatenate(arm_t),
        arm_ids=faces[np.concatenate(arm_face)].astype(np.int64).reshape(-1, 3),
        arm_weights=np.concatenate(arm_w).reshape(-1, 3),
        cut_cells=_cut_cells(q, cage.edges, dims),
    )


def _cut_cells(q: NDArray[np.float64], edges: NDArray[np.int64], dims: NDArray[np.int64]) -> NDArray[np.int64]:
    """Cells holding a cage vertex or crossed by a cage edge (grid-unit vertices ``q``).

    Each edge is cut where it crosses the integer planes; a sample between consecutive
    cuts (and each end) lies in one cell. Samples within the tolerance of a cell face
    count for the cells on both sides.
    """
    tol = ON_CAGE_TOLERANCE
    a, b = q[edges[:, 0]], q[edges[:, 1]]
    params = [np.zeros(len(edges)), np.ones(len(edges))]
    owner = [np.arange(len(edges)), np.arange(len(edges))]
    for axis in range(3):
        fa, fb = a[:, axis], b[:, axis]
        lo = np.ceil(np.minimum(fa, fb))
        hi = np.floor(np.maximum(fa, fb))
        count = np.where(fa != fb, np.maximum(hi - lo + 1, 0), 0).astype(np.int64)
        e = np.repeat(np.arange(len(edges)), count)
        local = np.arange(int(count.sum())) - np.repeat(np.cumsum(count) - count, count)
        plane = lo[e] + local
        params.append((plane - fa[e]) / (fb[e] - fa[e]))
        owner.append(e)
    par = np.concatenate(params)
    own = np.concatenate(owner)
    order = np.lexsort((par, own))
    par, own = par[order], own[order]
    same = own[1:] == own[:-1]
    mids = 0.5 * (par[1:] + par[:-1])[same]
    mid_owner = own[1:][same]
    samples = np.concatenate(
        [q, a[mid_owner] + mids[:, None] * (b[mid_owner] - a[mid_owner])]
    )
    cells = []
    for shift in np.array(np.meshgrid([-tol, tol], [-tol, tol], [-tol, tol])).T.reshape(-1, 3):
        c = np.floor(samples + shift).astype(np.int64)
        c = np.clip(c, 0, dims - 2)
        cells.append(c[:, 0] + (dims[0] - 1) * (c[:, 1] + (dims[1] - 1) * c[:, 2]))
    return np.unique(np.concatenate(cells))


# ======================================================================================
# point queries
# ======================================================================================


def _default_tol(cage: Cage) -> float:
    return 1e-12 * float(np.ptp(cage.vertices, axis=0).max())


def _ericson(
    d1: NDArray[np.float64], d2: NDArray[np.float64], d3: NDArray[np.float64],
    d4: NDArray[np.float64], d5: NDArray[np.float64], d6: NDArray[np.float64],
) -> NDArray[np.float64]:
    """Barycentric weights (..., 3) of the closest point on a triangle.

    ``d1 .. d6`` are the dot products of Ericson's region classification (Real-Time
    Collision Detection, 5.1.5): ab.ap, ac.ap, ab.bp, ac.bp, ab.cp, ac.cp.
    """
    va = d3 * d6 - d5 * d4
    vb = d5 * d2 - d1 * d6
    vc = d1 * d4 - d3 * d2
    with np.errstate(divide="ignore", invalid="ignore"):
        denom = va + vb + vc
        v_in = vb / denom
        w_in = vc / denom
        t_ab = d1 / (d1 - d3)
        t_ac = d2 / (d2 - d6)
        t_bc = (d4 - d3) / ((d4 - d3) + (d5 - d6))
    wb = np.stack([1 - v_in - w_in, v_in, w_in], axis=-1)  # interior region
    zero = np.zeros_like(d1)
    # regions in reverse priority, so the first that matches wins
    edge_bc = (va <= 0) & ((d4 - d3) >= 0) & ((d5 - d6) >= 0)
    wb = np.where(edge_bc[..., None], np.stack([zero, 1 - t_bc, t_bc], -1), wb)
    edge_ac = (vb <= 0) & (d2 >= 0) & (d6 <= 0)
    wb = np.where(edge_ac[..., None], np.stack([1 - t_ac, zero, t_ac], -1), wb)
    edge_ab = (vc <= 0) & (d1 >= 0) & (d3 <= 0)
    wb = np.where(edge_ab[..., None], np.stack([1 - t_ab, t_ab, zero], -1), wb)
    corner_c = (d6 >= 0) & (d5 <= d6)
    wb = np.where(corner_c[..., None], np.array([0.0, 0.0, 1.0]), wb)
    corner_b = (d3 >= 0) & (d4 <= d3)
    wb = np.where(corner_b[..., None], np.array([0.0, 1.0, 0.0]), wb)
    corner_a = (d1 <= 0) & (d2 <= 0)
    wb = np.where(corner_a[..., None], np.array([1.0, 0.0, 0.0]), wb)
    return np.nan_to_num(wb, nan=1.0 / 3.0)


def closest_points(
    points: NDArray[np.float64],
    tri_a: NDArray[np.float64],
    tri_b: NDArray[np.float64],
    tri_c: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Squared distances and barycentric weights of the closest points on triangles.

    Parameters
    ----------
    points : (M, 3) float
    tri_a, tri_b, tri_c : (F, 3) float
        Triangle corners.

    Returns
    -------
    dist2 : (M, F) float
        Squared distance from point m to triangle f.
    weights : (M, F, 3) float
        Barycentric weights of the closest point of triangle f to point m.
    """
    ab = tri_b - tri_a
    ac = tri_c - tri_a
    ap = points[:, None, :] - tri_a[None]
    bp = points[:, None, :] - tri_b[None]
    cp = points[:, None, :] - tri_c[None]
    d1 = np.einsum("fk,mfk->mf", ab, ap)
    d2 = np.einsum("fk,mfk->mf", ac, ap)
    d3 = np.einsum("fk,mfk->mf", ab, bp)
    d4 = np.einsum("fk,mfk->mf", ac, bp)
    d5 = np.einsum("fk,mfk->mf", ab, cp)
    d6 = np.einsum("fk,mfk->mf", ac, cp)
    wb = _ericson(d1, d2, d3, d4, d5, d6)
    closest = (
        wb[..., 0:1] * tri_a[None] + wb[..., 1:2] * tri_b[None] + wb[..., 2:3] * tri_c[None]
    )
    diff = points[:, None, :] - closest
    return np.einsum("mfk,mfk->mf", diff, diff), wb


def first_crossing(
    cage: Cage,
    starts: ArrayLike,
    ends: ArrayLike,
    *,
    tol: float | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.int64], NDArray[np.float64]]:
    """First point where each segment ``starts[m] -> ends[m]`` meets the cage surface.

    Parameters
    ----------
    starts, ends : (M, 3) float
    tol : float, optional, keyword-only
        Distance under which a start point counts as on the cage (default: 1e-12 of
        the cage's size).

    Returns
    -------
    t : (M,) float
        Fraction along the segment in [0, 1]; 0 when the start is on the cage; ``inf``
        when the segment does not meet the cage.
    ids : (M, 3) int64
        The met triangle's vertices (undefined where t is inf).
    weights : (M, 3) float64
        Barycentric weights of the meeting point in that triangle.
    """
    v = np.asarray(cage.vertices, dtype=np.float64)
    faces = cage.triangles
    starts = np.asarray(starts, dtype=np.float64).reshape(-1, 3)
    ends = np.asarray(ends, dtype=np.float64).reshape(-1, 3)
    tol = _default_tol(cage) if tol is None else float(tol)
    m = len(starts)
    n_f = len(faces)
    ta, tb, tc = v[faces[:, 0]], v[faces[:, 1]], v[faces[:, 2]]
    e1, e2 = tb - ta, tc - ta
    eps = 1e-12
    slack = max(tol, 1e-12 * float(np.ptp(v, axis=0).max()))
    f_lo = np.minimum(np.minimum(ta, tb), tc) - slack
    f_hi = np.maximum(np.maximum(ta, tb), tc) + slack
    t_out = np.full(m, np.inf)
    face_out = np.zeros(m, dtype=np.int64)
    w_out = np.zeros((m, 3))
    # Only (segment, triangle) pairs whose bounding boxes meet are tested: the engine's
    # segments are at most a cell long, so that leaves a handful of triangles each
    # (binding a 20k-point mesh: 13 s -> well under 1 s in this function).
    step = max(1, (4 * _CHUNK) // max(n_f, 1))
    for lo in range(0, m, step):
        p = starts[lo : lo + step]
        q = ends[lo : lo + step]
        si, fi = overlapping(np.minimum(p, q), np.maximum(p, q), f_lo, f_hi)
        best_t = np.full(len(p), np.inf)
        best_f = np.zeros(len(p), dtype=np.int64)
        best_u = np.zeros(len(p))
        best_w = np.zeros(len(p))
        if si.size:
            ok, u, w, t = segment_triangle_hits(p[si], q[si] - p[si], ta[fi], e1[fi], e2[fi],
                                                slack=eps, t_slack=0.0)
            si, fi, u, w, t = si[ok], fi[ok], u[ok], w[ok], t[ok]
            if si.size:
                first = first_of_each(si, t)
                rows = si[first]
                best_t[rows] = t[first]
                best_f[rows] = fi[first]
                best_u[rows] = u[first]
                best_w[rows] = w[first]
        ub = np.clip(best_u, 0, 1)
        wbv = np.clip(best_w, 0, 1)
        wts = np.stack([np.clip(1 - ub - wbv, 0, 1), ub, wbv], axis=1)
        # starts on the cage
        on, nearest, wcl = _near_surface(p, ta, tb, tc, tol)
        best_t = np.where(on, 0.0, best_t)
        best_f = np.where(on, nearest, best_f)
        wts = np.where(on[:, None], wcl, wts)
        total = wts.sum(axis=1, keepdims=True)
        wts /= np.where(total > 0, total, 1)
        t_out[lo : lo + step] = best_t
        face_out[lo : lo + step] = best_f
        w_out[lo : lo + step] = wts
    return t_out, faces[face_out].astype(np.int64), w_out


def winding_numbers(
    points: NDArray[np.float64],
    ta: NDArray[np.float64],
    tb: NDArray[np.float64],
    tc: NDArray[np.float64],
) -> NDArray[np.float64]:
    """(M,) winding numbers (1 inside, 0 outside): solid angles / 4 pi.

    Van Oosterom & Strackee's formula, one (M, F) array per coordinate (faster than
    (M, F, 3) arrays with ``np.cross``).
    """
    ax, ay, az = (ta[None, :, k] - points[:, k, None] for k in range(3))
    bx, by, bz = (tb[None, :, k] - points[:, k, None] for k in range(3))
    cx, cy, cz = (tc[None, :, k] - points[:, k, None] for k in range(3))
    la = np.sqrt(ax * ax + ay * ay + az * az)
    lb = np.sqrt(bx * bx + by * by + bz * bz)
    lc = np.sqrt(cx * cx + cy * cy + cz * cz)
    det = ax * (by * cz - bz * cy) + ay * (bz * cx - bx * cz) + az * (bx * cy - by * cx)
    denom = (
        la * lb * lc
        + (ax * bx + ay * by + az * bz) * lc
        + (ax * cx + ay * cy + az * cz) * lb
        + (bx * cx + by * cy + bz * cz) * la
    )
    return np.arctan2(det, denom).sum(axis=1) / (2.0 * np.pi)


def _near_surface(
    points: NDArray[np.float64],
    ta: NDArray[np.float64],
    tb: NDArray[np.float64],
    tc: NDArray[np.float64],
    tol: float,
) -> tuple[NDArray[np.bool_], NDArray[np.int64], NDArray[np.float64]]:
    """Which points lie within ``tol`` of a triangle, which one and where.

    Only (point, triangle) pairs whose bounding boxes are within ``tol`` are tested.

    Returns
    -------
    near : (M,) bool
    face : (M,) int64
        The nearest tested triangle (0 where not near).
    weights : (M, 3) float
        Barycentric weights of the closest point on it.
    """
    lower = np.minimum(np.minimum(ta, tb), tc) - tol
    upper = np.maximum(np.maximum(ta, tb), tc) + tol
    m = len(points)
    near = np.zeros(m, dtype=bool)
    face = np.zeros(m, dtype=np.int64)
    weights = np.zeros((m, 3))
    best = np.full(m, np.inf)
    step = max(1, (4 * _CHUNK) // max(len(ta), 1))
    for lo in range(0, m, step):
        p = points[lo : lo + step]
        box = np.ones((len(p), len(ta)), dtype=bool)
        for k in range(3):
            box &= (p[:, None, k] >= lower[None, :, k]) & (p[:, None, k] <= upper[None, :, k])
        pi, fi = np.nonzero(box)
        if pi.size == 0:
            continue
        for s in range(0, pi.size, _CHUNK):
            pp, ff = pi[s : s + _CHUNK], fi[s : s + _CHUNK]
            d2, w = closest_pairs(p[pp], ta[ff], tb[ff], tc[ff])
            gi = lo + pp
            # keep the nearest triangle per point (unbuffered minimum over pairs)
            sel = first_of_each(gi, d2)
            g = gi[sel]
            better = d2[sel] < best[g]
            g, sel = g[better], sel[better]
            best[g] = d2[sel]
            face[g] = ff[sel]
            weights[g] = w[sel]
    near = best <= tol * tol
    return near, face, weights


def closest_pairs(
    p: NDArray[np.float64], a: NDArray[np.float64], b: NDArray[np.float64], c: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Squared distances (K,) and barycentric weights (K, 3): point k to triangle k."""
    ab, ac = b - a, c - a
    ap, bp, cp = p - a, p - b, p - c
    d1 = np.einsum("ij,ij->i", ab, ap)
    d2_ = np.einsum("ij,ij->i", ac, ap)
    d3 = np.einsum("ij,ij->i", ab, bp)
    d4 = np.einsum("ij,ij->i", ac, bp)
    d5 = np.einsum("ij,ij->i", ab, cp)
    d6 = np.einsum("ij,ij->i", ac, cp)
    wts = _ericson(d1, d2_, d3, d4, d5, d6)
    closest = wts[:, 0:1] * a + wts[:, 1:2] * b + wts[:, 2:3] * c
    diff = p - closest
    return np.einsum("ij,ij->i", diff, diff), wts


def contains(cage: Cage, points: ArrayLike, *, tol: float | None = None) -> NDArray[np.bool_]:
    """(M,) bool: points inside the cage surface or on it (within ``tol``).

    Parameters
    ----------
    points : (M, 3) float
    tol : float, optional, keyword-only
        Distance under which a point counts as on the cage (default: 1e-12 of the
        cage's size).

    Inside is decided by the winding number (sum of solid angles / 4 pi), which is
    robust everywhere off the surface; points within ``tol`` of it are on it.
    """
    v = np.asarray(cage.vertices, dtype=np.float64)
    faces = cage.triangles
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    tol = _default_tol(cage) if tol is None else float(tol)
    ta, tb, tc = v[faces[:, 0]], v[faces[:, 1]], v[faces[:, 2]]
    lower, upper = v.min(axis=0) - tol, v.max(axis=0) + tol
    out = np.zeros(len(points), dtype=bool)
    in_box = np.flatnonzero(np.all((points >= lower) & (points <= upper), axis=1))
    if in_box.size == 0:
        return out
    p = points[in_box]
    wn = np.empty(len(p))
    step = max(1, _WINDING_CHUNK // max(len(faces), 1))
    for lo in range(0, len(p), step):
        wn[lo : lo + step] = winding_numbers(p[lo : lo + step], ta, tb, tc)
    res = wn > 0.5
    if tol > 0:
        res |= _near_surface(p, ta, tb, tc, tol)[0]
    out[in_box] = res
    return out
