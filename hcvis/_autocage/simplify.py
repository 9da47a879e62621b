"""Simplifying the offset contour of :func:`hcvis.autocage.make_cage` to N vertices.

2D: VTK's polyline decimation, then exactly N vertices (the least visible corner
dropped, or the longest edge split). 3D: one of the simplifiers that
``benchmarks/bench_cage.py`` measured (:data:`hcvis.autocage.SIMPLIFIERS`): pyacvd's
ACVD clustering, VTK's quadric decimation (optionally relaxed tangentially),
fast-simplification or VTK's decimate-pro.
"""

from __future__ import annotations

import warnings

import numpy as np
from numpy.typing import NDArray

from .fit import surface_normals


def simplify_polygon(polygon: NDArray[np.float64], n_vertices: int) -> NDArray[np.float64]:
    """VTK's polyline decimation of a closed polygon (K, 2) to ``n_vertices``."""
    import pyvista as pv
    from vtkmodules.vtkFiltersCore import vtkDecimatePolylineFilter

    k = len(polygon)
    if n_vertices >= k:
        return polygon.copy()
    pts = np.column_stack([polygon, np.zeros(k)])
    lines = np.concatenate([[k + 1], np.arange(k), [0]])
    poly = pv.PolyData(pts, lines=lines)
    filt = vtkDecimatePolylineFilter()
    filt.SetInputData(poly)
    filt.SetTargetReduction(1.0 - n_vertices / k)
    filt.SetMaximumError(1e30)
    filt.Update()
    out = pv.wrap(filt.GetOutput())
    ids = np.asarray(out.lines)
    # one closed polyline: [n, i0, i1, ..., i0]
    order = ids[1 : 1 + ids[0]]
    if order[0] == order[-1]:
        order = order[:-1]
    return _exact_count(np.asarray(out.points, dtype=np.float64)[order, :2], n_vertices)


def _exact_count(polygon: NDArray[np.float64], n_vertices: int) -> NDArray[np.float64]:
    """Make a polygon's vertex count exactly ``n_vertices``.

    Too many: drop the vertex whose triangle with its neighbours is smallest (the
    least visible corner). Too few: split the longest edge at its middle.
    """
    p = polygon
    while len(p) > max(n_vertices, 3):
        prev, nxt = np.roll(p, 1, axis=0), np.roll(p, -1, axis=0)
        area = np.abs(np.cross(p - prev, nxt - prev))
        p = np.delete(p, int(area.argmin()), axis=0)
    while len(p) < n_vertices:
        nxt = np.roll(p, -1, axis=0)
        k = int(np.linalg.norm(nxt - p, axis=1).argmax())
        p = np.insert(p, k + 1, 0.5 * (p[k] + nxt[k]), axis=0)
    return p


def _genus_euler(n_vertices: int, faces: NDArray[np.int64]) -> int:
    """Euler characteristic V - E + F of a closed triangle surface."""
    n_edges = len(faces) * 3 // 2
    return n_vertices - n_edges + len(faces)


def simplify_surface(
    vertices: NDArray[np.float64], faces: NDArray[np.int64], n_vertices: int, method: str
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Simplify a closed triangle surface to about ``n_vertices`` vertices."""
    import pyvista as pv

    euler = _genus_euler(len(vertices), faces)
    target_faces = max(4, 2 * (n_vertices - euler))
    reduction = 1.0 - target_faces / len(faces)
    if reduction <= 0:
        return vertices.copy(), faces.copy()
    if method == "fast":
        import fast_simplification

        v, f = fast_simplification.simplify(
            vertices.astype(np.float64), faces.astype(np.int64), target_count=target_faces
        )
        return np.asarray(v, dtype=np.float64), np.asarray(f, dtype=np.int64)
    surface = pv.PolyData(vertices, faces=np.column_stack([np.full(len(faces), 3), faces]).ravel())
    if method == "acvd":
        import pyacvd

        with warnings.catch_warnings():
            # pyacvd 0.4 uses a pyvista attribute that pyvista 0.49 deprecates
            warnings.simplefilter("ignore", DeprecationWarning)
            warnings.simplefilter("ignore", getattr(pv, "PyVistaDeprecationWarning", DeprecationWarning))
            clustering = pyacvd.Clustering(surface)
            clustering.cluster(n_vertices)
            out = clustering.create_mesh()
    elif method in ("quadric", "quadric-relaxed"):
        out = surface.decimate(reduction, volume_preservation=True)
    elif method == "pro":
        out = surface.decimate_pro(reduction, preserve_topology=True, feature_angle=180)
    else:
        raise ValueError(f"unknown simplifier {method!r}")
    out = out.clean().triangulate()
    v = np.asarray(out.points, dtype=np.float64)
    f = np.asarray(out.faces).reshape(-1, 4)[:, 1:].astype(np.int64)
    if method == "quadric-relaxed":
        v = _relax_tangentially(v, f)
    return v, f


def _relax_tangentially(
    v: NDArray[np.float64], f: NDArray[np.int64], *, rounds: int = 10, step: float = 0.5
) -> NDArray[np.float64]:
    """Move each vertex towards its neighbours' centroid within its tangent plane.

    Evens out triangle shapes (slivers of quadric decimation) while barely moving the
    surface; the inflation that follows restores the margin wherever it moved in.
    """
    from scipy.sparse import coo_matrix

    n = len(v)
    edges = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    adjacency = coo_matrix((np.ones(len(edges)), (edges[:, 0], edges[:, 1])), shape=(n, n)).tocsr()
    adjacency = ((adjacency + adjacency.T) > 0).astype(np.float64)
    degree = np.asarray(adjacency.sum(axis=1)).ravel()
    v = v.copy()
    for _ in range(rounds):
        normals = surface_normals(v, f)
        move = adjacency @ v / degree[:, None] - v
        move -= np.einsum("ij,ij->i", move, normals)[:, None] * normals
        v += step * move
    return v
