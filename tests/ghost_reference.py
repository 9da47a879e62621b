"""The ghost-value discretisation written out again, sharing no code with hcvis's engine.

:func:`ghost_value_solution` builds the linear system of DESIGN.md's discretisation from
its formula, with its own geometry (ray-triangle and ray-segment intersections, winding
numbers), and solves it densely with LAPACK: at every node strictly inside the cage,

    sum over the 2 d arms:  (u_j - u_i)            if the arm to neighbour j meets no cage,
                            (g - u_i) / theta      if it meets the cage first at a fraction
                                                   theta of a cell, where g is the exact
                                                   boundary value there (Gibou et al. 2002)
    = 0.

Only the grid's geometry (origin, spacing, dimensions: where the nodes are, not how the
equations are made) is taken from :func:`hcvis.grid.make_grid`. Cages must be in general
position: no grid node on the cage (checked), no arm touching it tangentially.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg


def _node_positions(origin, spacing, dims) -> np.ndarray:
    axes = [origin[a] + spacing * np.arange(dims[a]) for a in range(len(dims))]
    mesh = np.meshgrid(*axes, indexing="ij")
    return np.stack([m.ravel(order="F") for m in mesh], axis=1)  # x fastest


def winding_number_3d(points, vertices, faces) -> np.ndarray:
    """(M,) generalised winding number of a closed triangle surface (solid angles)."""
    out = np.zeros(len(points))
    tri = vertices[faces]
    for start in range(0, len(points), 2048):
        p = points[start:start + 2048]
        r = tri[None] - p[:, None, None, :]
        n = np.linalg.norm(r, axis=-1)
        a, b, c = r[:, :, 0], r[:, :, 1], r[:, :, 2]
        num = np.einsum("mfk,mfk->mf", a, np.cross(b, c))
        den = (n[..., 0] * n[..., 1] * n[..., 2] + np.einsum("mfk,mfk->mf", a, b) * n[..., 2]
               + np.einsum("mfk,mfk->mf", b, c) * n[..., 0]
               + np.einsum("mfk,mfk->mf", c, a) * n[..., 1])
        out[start:start + 2048] = 2 * np.arctan2(num, den).sum(axis=1) / (4 * np.pi)
    return out


def winding_number_2d(points, polygon) -> np.ndarray:
    """(M,) winding number of a closed polygon (sum of the edges' signed angles)."""
    a = polygon[None] - points[:, None, :]
    b = np.roll(polygon, -1, axis=0)[None] - points[:, None, :]
    cross = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    dot = np.einsum("mnk,mnk->mn", a, b)
    return np.arctan2(cross, dot).sum(axis=1) / (2 * np.pi)


def _crossings_3d(start, direction, vertices, faces):
    """Nearest crossing t in (0, 1] of segments start + t direction with the surface.

    Returns (t (M,), inf where none; values (M, N): barycentric boundary values there).
    Moller-Trumbore against every triangle.
    """
    m, n = len(start), len(vertices)
    best = np.full(m, np.inf)
    values = np.zeros((m, n))
    for f in faces:
        v0, v1, v2 = vertices[f]
        e1, e2 = v1 - v0, v2 - v0
        pvec = np.cross(direction, e2)
        det = pvec @ e1
        ok = np.abs(det) > 1e-300
        inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
        tvec = start - v0
        u = np.einsum("mk,mk->m", tvec, pvec) * inv
        qvec = np.cross(tvec, e1)
        w = np.einsum("mk,mk->m", direction, qvec) * inv
        t = (qvec @ e2) * inv
        hit = ok & (u >= 0) & (w >= 0) & (u + w <= 1) & (t > 0) & (t <= 1) & (t < best)
        best[hit] = t[hit]
        values[hit] = 0.0
        values[hit, f[0]] = 1 - u[hit] - w[hit]
        values[hit, f[1]] = u[hit]
        values[hit, f[2]] = w[hit]
    return best, values


def _crossings_2d(start, direction, polygon):
    """The same for a polygon's edges (linear boundary values along each edge)."""
    m, n = len(start), len(polygon)
    best = np.full(m, np.inf)
    values = np.zeros((m, n))
    for i in range(n):
        a, b = polygon[i], polygon[(i + 1) % n]
        e = b - a
        det = direction[:, 0] * (-e[1]) - direction[:, 1] * (-e[0])
        ok = np.abs(det) > 1e-300
        rhs = a - start
        safe = np.where(ok, det, 1.0)
        t = (rhs[:, 0] * (-e[1]) - rhs[:, 1] * (-e[0])) / safe
        s = (direction[:, 0] * rhs[:, 1] - direction[:, 1] * rhs[:, 0]) / safe
        hit = ok & (s >= 0) & (s <= 1) & (t > 0) & (t <= 1) & (t < best)
        best[hit] = t[hit]
        values[hit] = 0.0
        values[hit, i] = 1 - s[hit]
        values[hit, (i + 1) % n] += s[hit]
    return best, values


def ghost_value_solution(cage, level: int):
    """(inside node ids (K,), their coordinates (K, N)) of the ghost-value scheme, solved
    densely. ``cage`` is an :class:`hcvis.Cage` (its vertices and faces are all that is read).
    """
    from hcvis.grid import make_grid

    grid = make_grid(cage, level)
    dim = cage.dim
    dims = np.asarray(grid.dimensions)[:dim]
    origin = np.asarray(grid.origin)[:dim]
    h = float(grid.spacing[0])
    nodes = _node_positions(origin, h, dims)
    v = np.asarray(cage.vertices, dtype=float)
    if dim == 3:
        wn = winding_number_3d(nodes, v, np.asarray(cage.faces))
    else:
        wn = np.abs(winding_number_2d(nodes, v))
    near_vertex = np.linalg.norm(nodes[:, None, :] - v[None], axis=2).min(axis=1) < 1e-9 * h
    if np.any(np.abs(wn - 0.5) < 0.25) or near_vertex.any():
        raise ValueError("a grid node lies on the cage: choose a cage in general position")
    inside = np.flatnonzero(wn > 0.5)
    index = np.full(len(nodes), -1)
    index[inside] = np.arange(len(inside))
    strides = np.concatenate([[1], np.cumprod(dims[:-1])])
    k, n = len(inside), len(v)
    A = np.zeros((k, k))
    B = np.zeros((k, n))
    rows = np.arange(k)
    for axis in range(dim):
        for sign in (1, -1):
            step = np.zeros(dim)
            step[axis] = sign * h
            start = nodes[inside]
            if dim == 3:
                theta, g = _crossings_3d(start, np.broadcast_to(step, start.shape).copy(), v,
                                         np.asarray(cage.faces))
            else:
                theta, g = _crossings_2d(start, np.broadcast_to(step, start.shape).copy(), v)
            cross = np.isfinite(theta)
            neighbour = index[inside + sign * strides[axis]]
            if np.any(~cross & (neighbour < 0)):
                raise ValueError("an arm leaves the cage without crossing it (tangency)")
            free = ~cross
            A[rows[free], rows[free]] += 1.0
            A[rows[free], neighbour[free]] -= 1.0
            A[rows[cross], rows[cross]] += 1.0 / theta[cross]
            B[cross] += g[cross] / theta[cross, None]
    return inside, scipy.linalg.solve(A, B, assume_a="pos")
