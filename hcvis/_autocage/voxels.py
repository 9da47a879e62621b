"""The voxel stage of :func:`hcvis.autocage.make_cage`: the mesh's points and cells in,
one closed offset contour out.

The mesh's points, and samples of its edges or triangles no farther apart than half a
cell, mark the cells they fall in; the Euclidean distance to them grows the occupancy
by ``offset + closing``, holes are filled, a second distance transform shrinks it back by
``closing`` (a morphological closing), and the zero iso-contour of that signed distance
is the cage before simplification: VTK's flying edges in 3D, its contour filter in 2D.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import CageError, HcvisInputError


def mesh_points(mesh: Any) -> tuple[NDArray[np.float64], NDArray[np.float64], int]:
    """Points of a mesh, samples of its cells, and its dimension.

    Parameters
    ----------
    mesh : pyvista.DataSet or (M, 2) / (M, 3) float
        A 2D mesh has two columns or ``z = 0`` everywhere.

    Returns
    -------
    points : (M, dim) float
        The mesh's points (what the cage must enclose).
    segments_or_triangles : (K, 2, dim) or (K, 3, dim) float
        Its edges (2D) or triangles (3D) to sample, possibly empty (a point set).
    dim : int
    """
    cells = np.zeros((0, 2, 2))
    if hasattr(mesh, "points") and hasattr(mesh, "n_points"):
        points = np.asarray(mesh.points, dtype=np.float64)
        pieces = mesh
    else:
        try:
            points = np.array(mesh, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise HcvisInputError(f"mesh points are not an array of numbers: {exc}") from None
        pieces = None
    if points.ndim != 2 or points.shape[1] not in (2, 3):
        raise HcvisInputError(f"mesh points must have shape (M, 2) or (M, 3), got {points.shape}")
    if len(points) < 3:
        raise HcvisInputError(f"a cage needs a mesh of at least 3 points, got {len(points)}")
    bad = np.flatnonzero(~np.isfinite(points).all(axis=1))
    if bad.size:
        raise HcvisInputError(f"mesh point {bad[0]} has a non-finite coordinate")
    size = float(np.ptp(points, axis=0).max())
    if size == 0.0:
        raise HcvisInputError("all mesh points are at the same place")
    dim = 3
    if points.shape[1] == 2:
        dim = 2
    elif np.all(np.abs(points[:, 2]) <= 1e-9 * size):
        dim = 2
        points = points[:, :2]
    points = np.ascontiguousarray(points)
    if pieces is not None:
        cells = _cells_of(pieces, points, dim)
    else:
        cells = np.zeros((0, dim, dim))
    return points, cells, dim


def _cells_of(mesh: Any, points: NDArray[np.float64], dim: int) -> NDArray[np.float64]:
    """(K, dim, dim) corners of the edges (2D) or triangles (3D) of a pyvista mesh."""
    import pyvista as pv

    if not isinstance(mesh, pv.PolyData):
        try:
            mesh = mesh.extract_surface(algorithm=None)
        except Exception:  # noqa: BLE001 - a dataset without a surface is a point set
            return np.zeros((0, dim, dim))
    if dim == 2:
        edges = mesh.extract_all_edges() if mesh.n_cells else None
        if edges is None or edges.n_lines == 0:
            return np.zeros((0, 2, 2))
        ids = np.asarray(edges.lines).reshape(-1, 3)[:, 1:]
        return points[ids]
    if np.asarray(mesh.faces).size == 0:
        return np.zeros((0, 3, 3))
    tri = mesh if mesh.is_all_triangles else mesh.triangulate()
    if tri.n_lines or tri.n_verts:
        tri = pv.PolyData(tri.points, faces=tri.faces)
    ids = np.asarray(tri.faces).reshape(-1, 4)[:, 1:]
    return points[ids]


def sample_cells(cells: NDArray[np.float64], spacing: float) -> NDArray[np.float64]:
    """Points on edges/triangles (K, c, dim) no farther apart than about ``spacing``."""
    if len(cells) == 0:
        return np.zeros((0, cells.shape[-1]))
    corners = cells.shape[1]
    lengths = np.linalg.norm(cells - np.roll(cells, -1, axis=1), axis=2).max(axis=1)
    steps = np.ceil(lengths / spacing).astype(np.int64)
    out = []
    for k in np.unique(steps):
        if k <= 1:
            continue
        group = cells[steps == k]
        if corners == 2:
            t = np.linspace(0.0, 1.0, k + 1)[1:-1]
            out.append((group[:, None, 0] * (1 - t)[None, :, None] + group[:, None, 1] * t[None, :, None]).reshape(-1, group.shape[-1]))
        else:
            i, j = np.meshgrid(np.arange(k + 1), np.arange(k + 1), indexing="ij")
            keep = i + j <= k
            u, w = i[keep] / k, j[keep] / k
            bary = np.stack([1 - u - w, u, w], axis=1)  # (S, 3)
            out.append(np.einsum("sc,kcd->ksd", bary, group).reshape(-1, group.shape[-1]))
    return np.concatenate(out) if out else np.zeros((0, cells.shape[-1]))


@dataclass
class _Grid:
    origin: NDArray[np.float64]
    spacing: float
    shape: tuple[int, ...]
    field: NDArray[np.float64]  # signed distance, negative inside, shape ``shape``


def offset_field(
    points: NDArray[np.float64],
    samples: NDArray[np.float64],
    *,
    offset: float,
    closing: float,
    spacing: float,
) -> _Grid:
    """The signed distance (negative inside) of the closed, dilated occupancy."""
    from scipy import ndimage

    dim = points.shape[1]
    lower, upper = points.min(axis=0), points.max(axis=0)
    pad = offset + closing + 3 * spacing
    origin = lower - pad
    shape = tuple(int(s) for s in np.ceil((upper + pad - origin) / spacing).astype(int) + 1)
    n_cells = math.prod(shape)
    if n_cells > 20_000_000:  # the distance transforms need about 40 bytes a cell
        raise HcvisInputError(
            f"the voxel grid would have {n_cells:,} cells: use a lower --level or a larger --offset"
        )
    seeds = np.concatenate([points, samples]) if len(samples) else points
    idx = np.rint((seeds - origin) / spacing).astype(np.int64)
    occupied = np.zeros(shape, dtype=bool)
    occupied[tuple(idx.T)] = True
    # distance (mesh units) from every node to the nearest marked node
    to_mesh = ndimage.distance_transform_edt(~occupied) * spacing
    grown = ndimage.binary_fill_holes(to_mesh <= offset + closing)
    if closing > 0:
        depth = ndimage.distance_transform_edt(grown) * spacing
        field = np.where(grown, closing - depth, to_mesh - offset)
    else:
        field = to_mesh - offset
    labels, n_parts = ndimage.label(field < 0)
    if n_parts > 1:
        raise CageError(_parts_message(points, labels, origin, spacing, offset, n_parts))
    return _Grid(origin=origin, spacing=spacing, shape=shape, field=field)


def _parts_message(
    points: NDArray[np.float64], labels: NDArray[np.int64], origin: NDArray[np.float64],
    spacing: float, offset: float, n_parts: int,
) -> str:
    """Explain that the mesh is in pieces too far apart, and which offset joins them."""
    from scipy.spatial import cKDTree

    idx = np.clip(np.rint((points - origin) / spacing).astype(np.int64), 0, np.array(labels.shape) - 1)
    part = labels[tuple(idx.T)]
    main = np.bincount(part).argmax()
    a, b = points[part == main], points[part != main]
    gap = float(cKDTree(a).query(b)[0].min()) if len(a) and len(b) else float("nan")
    return (
        f"the mesh is in {n_parts} pieces that a cage with offset {offset:.4g} cannot join "
        f"(they are {gap:.4g} apart): give a larger --offset (about {0.5 * gap:.4g}) or "
        f"make a cage for each piece"
    )


def contour_3d(grid: _Grid) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    import pyvista as pv

    image = pv.ImageData(dimensions=grid.shape, spacing=(grid.spacing,) * 3, origin=grid.origin)
    image.point_data["distance"] = grid.field.ravel(order="F")
    surface = image.contour([0.0], scalars="distance", method="flying_edges")
    surface = surface.clean().triangulate()
    faces = np.asarray(surface.faces).reshape(-1, 4)[:, 1:]
    return np.asarray(surface.points, dtype=np.float64), faces.astype(np.int64)


def contour_2d(grid: _Grid) -> NDArray[np.float64]:
    """(K, 2) the zero contour of a 2D field as one closed polygon (counter-clockwise)."""
    import pyvista as pv

    image = pv.ImageData(dimensions=(*grid.shape, 1), spacing=(grid.spacing,) * 3,
                         origin=(*grid.origin, 0.0))
    image.point_data["distance"] = grid.field.ravel(order="F")
    lines = image.contour([0.0], scalars="distance").clean()
    ids = np.asarray(lines.lines).reshape(-1, 3)[:, 1:]
    loop = _longest_loop(ids, lines.n_points)
    polygon = np.asarray(lines.points, dtype=np.float64)[loop, :2]
    if _signed_area(polygon) < 0:
        polygon = polygon[::-1]
    return polygon


def _longest_loop(segments: NDArray[np.int64], n_points: int) -> NDArray[np.int64]:
    """Chain segments (S, 2) into closed loops; the one with most points, in order."""
    neighbours: list[list[int]] = [[] for _ in range(n_points)]
    for a, b in segments:
        neighbours[a].append(b)
        neighbours[b].append(a)
    seen = np.zeros(n_points, dtype=bool)
    best: list[int] = []
    for start in range(n_points):
        if seen[start] or len(neighbours[start]) != 2:
            continue
        loop = [start]
        seen[start] = True
        prev, cur = start, neighbours[start][0]
        while cur != start and not seen[cur] and len(neighbours[cur]) == 2:
            loop.append(cur)
            seen[cur] = True
            nxt = neighbours[cur][0] if neighbours[cur][0] != prev else neighbours[cur][1]
            prev, cur = cur, nxt
        if cur == start and len(loop) > len(best):
            best = loop
    if len(best) < 3:
        raise CageError("the offset contour around the mesh is not one closed curve")
    return np.asarray(best, dtype=np.int64)


def _signed_area(p: NDArray[np.float64]) -> float:
    x, y = p[:, 0], p[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))
