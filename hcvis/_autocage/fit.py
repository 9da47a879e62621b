"""Fitting a simplified cage around the mesh, and measuring the fit.

:func:`inflate` moves cage vertices outward along their normals until every mesh point
is inside by the margin, with exact distances (edges in 2D, VTK's implicit distance
in 3D) and hcvis's own inside tests for the sign (:mod:`hcvis._engine.polygon`,
:mod:`hcvis._engine.surface`). :func:`cage_quality` reports tightness, margin, smallest angle
and containment of any cage around a mesh (:class:`CageQuality`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .voxels import mesh_points
from ..cage import Cage
from ..errors import HcvisInputError


@dataclass(frozen=True)
class _Outline:
    """A closed polygon's vertices (N, 2), for the point-in-polygon test (not a checked cage)."""

    vertices: NDArray[np.float64]


@dataclass(frozen=True)
class CageQuality:
    """How good a generated cage is.

    Attributes
    ----------
    n_vertices : int
    mean_distance, max_distance : float
        Mean and largest distance from the cage (its vertices and the centres and mid
        points of its edges or triangles) to the mesh, divided by the mesh's bounding-box
        diagonal.
    min_margin : float
        Smallest distance from a mesh point to the cage, in mesh units (the margin).
    min_angle : float
        Smallest angle in degrees: of the cage's triangles in 3D; in 2D of its corners,
        measured on the sharper side (a spike and a notch both count).
    all_inside : bool
        Every mesh point is inside the cage by hcvis's inside test.
    """

    n_vertices: int
    mean_distance: float
    max_distance: float
    min_margin: float
    min_angle: float
    all_inside: bool

    def summary(self) -> str:
        """One line for people."""
        return (
            f"{self.n_vertices} vertices; distance to the mesh mean {self.mean_distance:.3f}, "
            f"max {self.max_distance:.3f} of the bounding-box diagonal; smallest margin "
            f"{self.min_margin:.4g}; smallest angle {self.min_angle:.1f} deg; "
            f"{'every mesh point inside' if self.all_inside else 'SOME MESH POINTS OUTSIDE'}"
        )


def _polygon_normals(v: NDArray[np.float64]) -> NDArray[np.float64]:
    """(N, 2) outward unit vertex normals of a counter-clockwise polygon."""
    e_next = np.roll(v, -1, axis=0) - v
    e_prev = v - np.roll(v, 1, axis=0)
    n_next = np.column_stack([e_next[:, 1], -e_next[:, 0]])
    n_prev = np.column_stack([e_prev[:, 1], -e_prev[:, 0]])
    n_next /= np.linalg.norm(n_next, axis=1, keepdims=True)
    n_prev /= np.linalg.norm(n_prev, axis=1, keepdims=True)
    n = n_next + n_prev
    return n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)


def surface_normals(v: NDArray[np.float64], f: NDArray[np.int64]) -> NDArray[np.float64]:
    """(N, 3) area-weighted outward unit vertex normals of an outward surface."""
    cross = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    n = np.zeros_like(v)
    for k in range(3):
        np.add.at(n, f[:, k], cross)
    return n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-300)


def _polygon_signed_distance(
    v: NDArray[np.float64], points: NDArray[np.float64], *, exact: bool = True
) -> tuple[NDArray[np.float64], NDArray[np.int64], NDArray[np.float64]]:
    """Signed distance (positive inside), nearest edge, and position along it.

    The sign comes from hcvis's polygon inside test.
    """
    from .._engine.polygon import point_edge_distance, contains

    a, b = v, np.roll(v, -1, axis=0)
    n = len(points)
    dist = np.empty(n)
    edge = np.empty(n, dtype=np.int64)
    where = np.empty(n)
    step = max(1, 2_000_000 // len(v))
    for lo in range(0, n, step):
        d, s = point_edge_distance(points[lo : lo + step], a, b)
        k = d.argmin(axis=1)
        rows = np.arange(len(k))
        dist[lo : lo + step] = d[rows, k]
        edge[lo : lo + step] = k
        where[lo : lo + step] = s[rows, k]
    inside = contains(_Outline(v), points, tol=0.0)
    return np.where(inside, dist, -dist), edge, where


def _surface_signed_distance(
    v: NDArray[np.float64], f: NDArray[np.int64], points: NDArray[np.float64]
) -> NDArray[np.float64]:
    """(M,) signed distance from points to a closed surface, positive inside.

    The distance is exact (VTK's :class:`vtkImplicitPolyDataDistance`, closest points on
    the triangles through a cell locator). The sign is hcvis's winding-number inside
    test (:func:`hcvis._engine.surface.winding_numbers`), evaluated on a covering subset: a
    point ``p`` within the open ball of radius ``d(q)`` around a tested point ``q``
    (``d`` its exact distance to the surface) is joined to ``q`` by a segment that
    meets no triangle, so it has ``q``'s winding number.
    """
    import pyvista as pv
    from vtkmodules.vtkCommonCore import vtkDoubleArray
    from vtkmodules.vtkFiltersCore import vtkImplicitPolyDataDistance

    from .._engine.surface import winding_numbers

    surface = pv.PolyData(v, faces=np.column_stack([np.full(len(f), 3), f]).ravel())
    function = vtkImplicitPolyDataDistance()
    function.SetInput(surface)
    values = vtkDoubleArray()
    function.FunctionValue(pv.convert_array(np.ascontiguousarray(points)), values)
    unsigned = np.abs(pv.convert_array(values).astype(np.float64))
    reps, rep_of = _covering(points, unsigned)
    ta, tb, tc = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    winding = np.empty(len(reps))
    step = max(1, 1_000_000 // len(f))
    for lo in range(0, len(reps), step):
        winding[lo : lo + step] = winding_numbers(points[reps[lo : lo + step]], ta, tb, tc)
    inside = (winding > 0.5)[rep_of]
    return np.where(inside, unsigned, -unsigned)


def _covering(
    points: NDArray[np.float64], radius: NDArray[np.float64]
) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Greedy cover of points by open balls around some of them.

    Returns ``reps`` (R,) the chosen centres and ``rep_of`` (M,) the index into ``reps``
    of a ball containing each point (distance < 0.999 of its radius).
    """
    from scipy.spatial import cKDTree

    tree = cKDTree(points)
    m = len(points)
    rep_of = np.full(m, -1, dtype=np.int64)
    reps: list[int] = []
    shrunk = 0.999 * radius
    for i in np.argsort(-radius, kind="stable").tolist():
        if rep_of[i] >= 0:
            continue
        k = len(reps)
        reps.append(i)
        rep_of[i] = k
        if shrunk[i] > 0:
            ball = np.asarray(tree.query_ball_point(points[i], shrunk[i]), dtype=np.int64)
            ball = ball[rep_of[ball] < 0]
            rep_of[ball] = k
    return np.asarray(reps, dtype=np.int64), rep_of


def _nearest_triangles(
    v: NDArray[np.float64],
    f: NDArray[np.int64],
    points: NDArray[np.float64],
    distance: NDArray[np.float64],
) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    """Nearest triangle (K,) and barycentric weights (K, 3) of the closest point.

    ``distance`` (K,) is each point's exact distance to the surface. The triangles whose
    centres are nearest are tried first; a point for which none of them is at that
    distance is compared with every triangle.
    """
    from scipy.spatial import cKDTree

    from .._engine.surface import closest_pairs, closest_points

    ta, tb, tc = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    k = min(len(f), 12)
    _, near = cKDTree((ta + tb + tc) / 3.0).query(points, k=k)
    near = near.reshape(len(points), k)
    rows = np.repeat(np.arange(len(points)), k)
    d2, w = closest_pairs(points[rows], ta[near.ravel()], tb[near.ravel()], tc[near.ravel()])
    d2 = d2.reshape(len(points), k)
    j = d2.argmin(axis=1)
    r = np.arange(len(points))
    face = near[r, j]
    weights = w.reshape(len(points), k, 3)[r, j]
    scale = float(np.ptp(v, axis=0).max())
    missed = np.flatnonzero(np.sqrt(d2[r, j]) > distance + 1e-9 * scale)
    step = max(1, 500_000 // len(f))
    for lo in range(0, missed.size, step):
        sel = missed[lo : lo + step]
        dd, ww = closest_points(points[sel], ta, tb, tc)
        jj = dd.argmin(axis=1)
        face[sel] = jj
        weights[sel] = ww[np.arange(len(sel)), jj]
    return face, weights


def inflate(
    vertices: NDArray[np.float64],
    faces: NDArray[np.int64] | None,
    points: NDArray[np.float64],
    margin: float,
    *,
    rounds: int = 40,
) -> tuple[NDArray[np.float64], bool]:
    """Move cage vertices outward until every point is inside by at least ``margin``.

    Returns the moved vertices and whether every point is now inside by the margin.
    In 3D a point's signed distance is recomputed only where it may have fallen under
    the margin: a surface whose vertices moved by at most ``d`` moved by at most ``d``
    everywhere, so a point inside by more than ``margin + d`` is still inside by more
    than ``margin`` (its bound is lowered by ``d``); the others are measured exactly.
    """
    v = vertices.copy()
    target = 1.02 * margin
    signed: NDArray[np.float64] | None = None
    moved_by = 0.0
    for _ in range(rounds):
        if faces is None:
            signed, edge, s = _polygon_signed_distance(v, points)
            bad = np.flatnonzero(signed < margin)
            if bad.size == 0:
                return v, True
            need = target - signed[bad]
            push = np.zeros(len(v))
            ends = np.stack([edge[bad], (edge[bad] + 1) % len(v)], axis=1)
            share = np.stack([1 - s[bad], s[bad]], axis=1) > 1e-9
            for c in range(2):
                np.maximum.at(push, ends[share[:, c], c], need[share[:, c]])
            v = v + push[:, None] * _polygon_normals(v)
        else:
            if signed is None:
                signed = _surface_signed_distance(v, faces, points)
            else:
                near = signed < margin + moved_by
                signed[~near] -= moved_by
                signed[near] = _surface_signed_distance(v, faces, points[near])
            bad = np.flatnonzero(signed < margin)
            if bad.size == 0:
                return v, True
            need = target - signed[bad]
            face, w = _nearest_triangles(v, faces, points[bad], np.abs(signed[bad]))
            push = np.zeros(len(v))
            corners = faces[face]
            share = w > 1e-9
            # direction: the normals of the faces that cut in, weighted by how far
            cross = np.cross(v[faces[:, 1]] - v[faces[:, 0]], v[faces[:, 2]] - v[faces[:, 0]])
            face_normal = cross / np.linalg.norm(cross, axis=1, keepdims=True)
            direction = np.zeros_like(v)
            for c in range(3):
                sel = share[:, c]
                np.maximum.at(push, corners[sel, c], need[sel])
                np.add.at(direction, corners[sel, c], need[sel, None] * face_normal[face[sel]])
            length = np.linalg.norm(direction, axis=1, keepdims=True)
            direction = np.where(length > 0, direction / np.maximum(length, 1e-300), 0.0)
            v = v + push[:, None] * direction
            moved_by = float(push.max())
    return v, False


def _smallest_angle(vertices: NDArray[np.float64], faces: NDArray[np.int64] | None) -> float:
    if faces is None:
        a = np.roll(vertices, 1, axis=0) - vertices
        b = np.roll(vertices, -1, axis=0) - vertices
        cos = np.einsum("ij,ij->i", a, b) / (np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1))
        return float(np.degrees(np.arccos(np.clip(cos, -1, 1))).min())
    angles = []
    for k in range(3):
        p = vertices[faces[:, k]]
        a = vertices[faces[:, (k + 1) % 3]] - p
        b = vertices[faces[:, (k + 2) % 3]] - p
        cos = np.einsum("ij,ij->i", a, b) / (np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1))
        angles.append(np.degrees(np.arccos(np.clip(cos, -1, 1))))
    return float(np.min(angles))


def cage_quality(cage: Cage, mesh: Any) -> CageQuality:
    """Tightness, margin, smallest angle and containment of a cage around a mesh.

    Parameters
    ----------
    cage : Cage
    mesh : pyvista.DataSet or (M, dim) float
        What the cage was made around.

    Returns
    -------
    CageQuality
    """
    points, cells, dim = mesh_points(mesh)
    if dim != cage.dim:
        raise HcvisInputError(f"the cage is {cage.dim}D but the mesh is {dim}D")
    v = np.asarray(cage.vertices)
    if cage.faces is None:
        signed, _, _ = _polygon_signed_distance(v, points)
        probes = np.concatenate([v, 0.5 * (v + np.roll(v, -1, axis=0))])
    else:
        signed = _surface_signed_distance(v, cage.faces, points)
        f = cage.faces
        probes = np.concatenate([
            v, v[f].mean(axis=1), 0.5 * (v[cage.edges[:, 0]] + v[cage.edges[:, 1]])
        ])
    distance = _distance_to_mesh(probes, points, cells)
    diagonal = float(np.linalg.norm(np.ptp(points, axis=0)))
    return CageQuality(
        n_vertices=cage.n_vertices,
        mean_distance=float(distance.mean()) / diagonal,
        max_distance=float(distance.max()) / diagonal,
        min_margin=float(signed.min()),
        min_angle=_smallest_angle(v, cage.faces),
        all_inside=bool(np.all(signed > 0)),
    )


def _distance_to_mesh(
    probes: NDArray[np.float64], points: NDArray[np.float64], cells: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Distance from probes to the mesh: its cells where it has some, else its points."""
    from scipy.spatial import cKDTree

    dist = cKDTree(points).query(probes)[0]
    if len(cells) == 0:
        return dist
    dim = points.shape[1]
    if dim == 3:
        import pyvista as pv

        faces = np.arange(3 * len(cells)).reshape(-1, 3)
        surface = pv.PolyData(cells.reshape(-1, 3), faces=np.column_stack([np.full(len(faces), 3), faces]).ravel())
        probe = pv.PolyData(probes)
        signed = probe.compute_implicit_distance(surface)["implicit_distance"]
        return np.minimum(dist, np.abs(np.asarray(signed)))
    # 2D: distance to the nearest edge, among those near the nearest point
    from .._engine.polygon import point_edge_distance

    best = dist.copy()
    a, b = cells[:, 0], cells[:, 1]
    step = max(1, 2_000_000 // len(cells))
    for lo in range(0, len(probes), step):
        d, _ = point_edge_distance(probes[lo : lo + step], a, b)
        best[lo : lo + step] = np.minimum(best[lo : lo + step], d.min(axis=1))
    return best
