"""A faithful re-implementation of the seed report's method (INF 585), as a baseline.

The seed (C++/libigl) put a 2^6 x 2^6 grid of cells over the cage and, for every cage
vertex in turn:

1. classified each cell by its four corners: all four inside the cage -> interior,
   some -> boundary, none -> exterior;
2. gave every boundary cell the cage's interpolated value (the vertex's hat function,
   linear along the cage edges) at the point of the cage nearest the cell's centre;
3. Jacobi-averaged every interior cell over its four neighbours until the mean change
   over the interior cells fell below 1e-5.

The numpy version below keeps that algorithm (one vertex at a time, the same stopping
rule) and vectorises each Jacobi sweep over the grid, so it is, if anything, faster
than a straightforward loop.
"""

from __future__ import annotations

import numpy as np


def _contains(vertices, points):
    a, b = vertices, np.roll(vertices, -1, axis=0)
    px, py = points[:, None, 0], points[:, None, 1]
    straddle = (a[None, :, 1] <= py) != (b[None, :, 1] <= py)
    with np.errstate(divide="ignore", invalid="ignore"):
        x = a[None, :, 0] + (py - a[None, :, 1]) * (b[None, :, 0] - a[None, :, 0]) / (
            b[None, :, 1] - a[None, :, 1]
        )
    return (np.count_nonzero(straddle & (x > px), axis=1) & 1).astype(bool)


def _nearest_on_cage(vertices, points):
    """For each point: the edge of the nearest cage point and the parameter along it."""
    a, b = vertices, np.roll(vertices, -1, axis=0)
    d = b - a
    rel = points[:, None, :] - a[None]
    s = np.clip(np.einsum("mej,ej->me", rel, d) / np.einsum("ej,ej->e", d, d), 0, 1)
    dist = np.linalg.norm(rel - s[..., None] * d[None], axis=2)
    edge = np.argmin(dist, axis=1)
    return edge, s[np.arange(len(points)), edge]


def seed_coordinates(vertices, *, level: int = 6, tolerance: float = 1e-5):
    """Run the seed's method. Returns (cell_centres (C, 2), values (C, N), labels (C,)).

    labels: 0 exterior, 1 boundary, 2 interior; values are NaN in exterior cells.
    """
    vertices = np.asarray(vertices, dtype=float)
    n = len(vertices)
    lower, upper = vertices.min(axis=0), vertices.max(axis=0)
    size = float((upper - lower).max())
    cells = 2**level
    h = size / cells
    # one cell of margin so that boundary cells exist all round
    nx = int(np.ceil((upper[0] - lower[0]) / h)) + 2
    ny = int(np.ceil((upper[1] - lower[1]) / h)) + 2
    origin = lower - h
    cx = origin[0] + h * np.arange(nx + 1)
    cy = origin[1] + h * np.arange(ny + 1)
    corner = np.stack(np.meshgrid(cx, cy, indexing="ij"), axis=-1).reshape(-1, 2)
    corner_in = _contains(vertices, corner).reshape(nx + 1, ny + 1)
    count = (
        corner_in[:-1, :-1].astype(int) + corner_in[1:, :-1] + corner_in[:-1, 1:] + corner_in[1:, 1:]
    )
    labels = np.where(count == 4, 2, np.where(count > 0, 1, 0))
    centres = np.stack(
        np.meshgrid(cx[:-1] + h / 2, cy[:-1] + h / 2, indexing="ij"), axis=-1
    )
    boundary = labels == 1
    interior = labels == 2
    edge, s = _nearest_on_cage(vertices, centres[boundary])
    values = np.full((nx, ny, n), np.nan)
    for i in range(n):
        u = np.zeros((nx, ny))
        hat = np.where(edge == i, 1 - s, 0.0) + np.where((edge + 1) % n == i, s, 0.0)
        u[boundary] = hat
        while True:
            avg = np.zeros_like(u)
            avg[1:-1, 1:-1] = 0.25 * (u[:-2, 1:-1] + u[2:, 1:-1] + u[1:-1, :-2] + u[1:-1, 2:])
            change = np.abs(avg[interior] - u[interior]).mean()
            u[interior] = avg[interior]
            if change < tolerance:
                break
        u[labels == 0] = np.nan
        values[..., i] = u
    return centres.reshape(-1, 2), values.reshape(-1, n), labels.reshape(-1)
