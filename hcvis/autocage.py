"""Automatic cages: an enclosing cage around any mesh or point set, in 2D and 3D.

The route (the same in 2D and 3D, on one voxel grid):

1. **occupancy**: the mesh's points, and samples of its edges or triangles no farther
   apart than half a cell, mark the cells they fall in;
2. **dilate, fill and close**: the Euclidean distance to the marked cells
   (:func:`scipy.ndimage.distance_transform_edt`) grows the occupancy by
   ``offset + closing``; holes are filled (the inside of a closed surface, voids);
   a second distance transform shrinks it back by ``closing`` (a morphological closing
   that bridges slits narrower than ``2 (offset + closing)``, so that limbs further
   apart than that keep their own sleeves);
3. **iso-surface** of that signed distance at zero: VTK's flying edges in 3D, VTK's
   contour filter in 2D (a closed polyline);
4. **simplification** to ``n_vertices``: VTK's polyline decimation in 2D; in 3D the
   library chosen by ``benchmarks/bench_cage.py`` (see :data:`SIMPLIFIER`);
5. **inflation**: wherever the simplified cage cuts into the margin around the mesh,
   the vertices of the nearest cage edge or triangle are moved outward along their
   normals until every point is inside with at least the margin;
6. **checks**: :class:`hcvis.Cage` (simple polygon; closed, manifold, oriented,
   non-self-intersecting surface) and a final exact containment test with hcvis's own
   inside test (:mod:`hcvis._polygon` / :mod:`hcvis._surface`) and exact distances.

Where ``n_vertices`` is too few for a valid cage, :class:`CageTooSmallError` names the
smallest vertex count that worked.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .cage import Cage
from .errors import CageError, HcvisInputError

if TYPE_CHECKING:  # pragma: no cover
    import pyvista as pv

__all__ = [
    "CageQuality",
    "CageTooSmallError",
    "cage_quality",
    "make_cage",
    "mesh_points",
]

#: Default vertex counts.
DEFAULT_VERTICES_2D = 40
DEFAULT_VERTICES_3D = 200
#: Default offset, as a fraction of the mesh's bounding-box diagonal.
DEFAULT_OFFSET_FRACTION = 0.02
#: The 3D simplifiers, tried in this order at each vertex count: ``"acvd"`` (pyacvd's
#: approximate centroidal Voronoi clustering: exactly N vertices, smallest angles of
#: 20-35 degrees) and ``"quadric"`` (VTK's quadric decimation: closer to the mesh where
#: ACVD's clusters leave a non-manifold edge, but angles of 1-13 degrees).
#: ``"fast"`` (fast-simplification) and ``"pro"`` (VTK decimate pro) are available to
#: the benchmark, which measured them (benchmarks/bench_cage.py).
SIMPLIFIERS = ("acvd", "quadric")

Progress = Callable[[float, str], None]


class CageTooSmallError(CageError):
    """No valid enclosing cage has that few vertices.

    Attributes
    ----------
    requested : int
        The vertex count asked for.
    smallest : int or None
        The smallest vertex count that gave a valid cage (``None`` if none was found).
    """

    def __init__(self, message: str, *, requested: int, smallest: int | None) -> None:
        super().__init__(message)
        self.requested = requested
        self.smallest = smallest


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


# ======================================================================================
# input
# ======================================================================================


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


def _sample_cells(cells: NDArray[np.float64], spacing: float) -> NDArray[np.float64]:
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


# ======================================================================================
# the voxel stage
# ======================================================================================


@dataclass
class _Grid:
    origin: NDArray[np.float64]
    spacing: float
    shape: tuple[int, ...]
    field: NDArray[np.float64]  # signed distance, negative inside, shape ``shape``


def _offset_field(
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


def _parts_message(points, labels, origin, spacing, offset, n_parts) -> str:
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


def _contour_3d(grid: _Grid) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    import pyvista as pv

    image = pv.ImageData(dimensions=grid.shape, spacing=(grid.spacing,) * 3, origin=grid.origin)
    image.point_data["distance"] = grid.field.ravel(order="F")
    surface = image.contour([0.0], scalars="distance", method="flying_edges")
    surface = surface.clean().triangulate()
    faces = np.asarray(surface.faces).reshape(-1, 4)[:, 1:]
    return np.asarray(surface.points, dtype=np.float64), faces.astype(np.int64)


def _contour_2d(grid: _Grid) -> NDArray[np.float64]:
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
    neighbours = [[] for _ in range(n_points)]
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


# ======================================================================================
# simplification
# ======================================================================================


def _simplify_polygon(polygon: NDArray[np.float64], n_vertices: int) -> NDArray[np.float64]:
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


def _simplify_surface(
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
        normals = _surface_normals(v, f)
        move = adjacency @ v / degree[:, None] - v
        move -= np.einsum("ij,ij->i", move, normals)[:, None] * normals
        v += step * move
    return v


# ======================================================================================
# inflation and the exact checks
# ======================================================================================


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


def _surface_normals(v: NDArray[np.float64], f: NDArray[np.int64]) -> NDArray[np.float64]:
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
    from ._polygon import _point_edge_distance, contains

    a, b = v, np.roll(v, -1, axis=0)
    n = len(points)
    dist = np.empty(n)
    edge = np.empty(n, dtype=np.int64)
    where = np.empty(n)
    step = max(1, 2_000_000 // len(v))
    for lo in range(0, n, step):
        d, s = _point_edge_distance(points[lo : lo + step], a, b)
        k = d.argmin(axis=1)
        rows = np.arange(len(k))
        dist[lo : lo + step] = d[rows, k]
        edge[lo : lo + step] = k
        where[lo : lo + step] = s[rows, k]
    from types import SimpleNamespace

    inside = contains(SimpleNamespace(vertices=v), points, tol=0.0)
    return np.where(inside, dist, -dist), edge, where


def _surface_signed_distance(
    v: NDArray[np.float64], f: NDArray[np.int64], points: NDArray[np.float64]
) -> NDArray[np.float64]:
    """(M,) signed distance from points to a closed surface, positive inside.

    The distance is exact (VTK's :class:`vtkImplicitPolyDataDistance`, closest points on
    the triangles through a cell locator). The sign is hcvis's winding-number inside
    test (:func:`hcvis._surface._winding_numbers`), evaluated on a covering subset: a
    point ``p`` within the open ball of radius ``d(q)`` around a tested point ``q``
    (``d`` its exact distance to the surface) is joined to ``q`` by a segment that
    meets no triangle, so it has ``q``'s winding number.
    """
    import pyvista as pv
    from vtkmodules.vtkCommonCore import vtkDoubleArray
    from vtkmodules.vtkFiltersCore import vtkImplicitPolyDataDistance

    from ._surface import _winding_numbers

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
        winding[lo : lo + step] = _winding_numbers(points[reps[lo : lo + step]], ta, tb, tc)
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

    from ._surface import _closest_pairs, closest_points

    ta, tb, tc = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    k = min(len(f), 12)
    _, near = cKDTree((ta + tb + tc) / 3.0).query(points, k=k)
    near = near.reshape(len(points), k)
    rows = np.repeat(np.arange(len(points)), k)
    d2, w = _closest_pairs(points[rows], ta[near.ravel()], tb[near.ravel()], tc[near.ravel()])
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


def _inflate(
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
    from ._polygon import _point_edge_distance

    best = dist.copy()
    a, b = cells[:, 0], cells[:, 1]
    step = max(1, 2_000_000 // len(cells))
    for lo in range(0, len(probes), step):
        d, _ = _point_edge_distance(probes[lo : lo + step], a, b)
        best[lo : lo + step] = np.minimum(best[lo : lo + step], d.min(axis=1))
    return best


# ======================================================================================
# the public function
# ======================================================================================


def _default_spacing(points: NDArray[np.float64], offset: float, level: int | None) -> float:
    longest = float(np.ptp(points, axis=0).max())
    dim = points.shape[1]
    if level is None:
        level = int(math.ceil(math.log2(max(2.0, 2.5 * longest / offset))))
        level = min(max(level, 5), 10 if dim == 2 else 8)
    if not 3 <= level <= (12 if dim == 2 else 9):
        raise HcvisInputError(
            f"--level must be between 3 and {12 if dim == 2 else 9} for a {dim}D cage, got {level}"
        )
    return longest / 2**level


def _attempt(
    contour: tuple[NDArray[np.float64], NDArray[np.int64] | None],
    points: NDArray[np.float64],
    n_vertices: int,
    offset: float,
    methods: tuple[str, ...],
) -> Cage | str:
    """A valid enclosing cage of about ``n_vertices``, or why there is none.

    In 3D each simplifier of ``methods`` is tried in turn; the first valid cage wins.
    """
    vertices, faces = contour
    if faces is None:
        return _attempt_one(_simplify_polygon(vertices, n_vertices), None, points, offset, n_vertices)
    reasons = []
    for method in methods:
        try:
            v, f = _simplify_surface(vertices, faces, n_vertices, method)
        except (ValueError, RuntimeError, IndexError) as exc:
            reasons.append(f"{method}: the simplification failed ({exc})")
            continue
        result = _attempt_one(v, f, points, offset, n_vertices)
        if isinstance(result, Cage):
            return result
        reasons.append(f"{method}: {result}")
    return "; ".join(reasons)


def _attempt_one(
    v: NDArray[np.float64],
    f: NDArray[np.int64] | None,
    points: NDArray[np.float64],
    offset: float,
    n_vertices: int,
) -> Cage | str:
    """Check, inflate and check again one simplified cage."""
    if abs(len(v) - n_vertices) > max(2, 0.1 * n_vertices):
        return f"the simplification gave {len(v)} vertices"
    try:
        cage = Cage(v, f)
    except CageError as exc:
        return f"the simplified surface is invalid: {exc}"
    v, enclosed = _inflate(np.asarray(cage.vertices), cage.faces, points, offset)
    if not enclosed:
        return f"pushing the cage out did not bring every point inside by {offset:.3g}"
    try:
        return Cage(v, cage.faces)
    except CageError as exc:
        return f"pushing the cage out of the mesh made it invalid: {exc}"


def make_cage(
    mesh: Any,
    *,
    n_vertices: int | None = None,
    offset: float | None = None,
    level: int | None = None,
    closing: float | None = None,
    progress: Progress | None = None,
    simplifiers: tuple[str, ...] | None = None,
    find_smallest: bool = True,
) -> Cage:
    """An enclosing cage around a mesh or point set, in 2D or 3D.

    Parameters
    ----------
    mesh : pyvista.DataSet or (M, 2) / (M, 3) float
        A 2D mesh (two columns, or ``z = 0``: polygon, polyline, triangles or points)
        or a 3D triangle mesh or point cloud.
    n_vertices : int, optional, keyword-only
        About how many cage vertices (2D: within 10 %; default 40 in 2D, 200 in 3D).
    offset : float, optional, keyword-only
        The least distance from every mesh point to the cage, in mesh units
        (default 2 % of the bounding-box diagonal).
    level : int, optional, keyword-only
        Voxel grid resolution, ``2**level`` cells along the mesh's longest side
        (default: from the offset, about 2.5 cells per offset).
    closing : float, optional, keyword-only
        Radius of the morphological closing: gaps narrower than
        ``2 (offset + closing)`` are bridged (default ``offset / 2``).
    progress : callable(fraction, stage), optional, keyword-only
    simplifiers : tuple of str, optional, keyword-only
        3D simplifiers to try in order (default :data:`SIMPLIFIERS`).
    find_smallest : bool, keyword-only
        When no valid cage has ``n_vertices``, try larger counts to name the smallest
        that works in the error (default True; False fails at once).

    Returns
    -------
    Cage
        A valid cage: every mesh point is inside by at least ``offset``.

    Raises
    ------
    CageTooSmallError
        If no valid cage has ``n_vertices`` vertices; names the smallest count found.
    hcvis.CageError
        If the mesh is in pieces that one cage cannot join at this offset.
    hcvis.HcvisInputError
        For bad input (shape, non-finite, a negative offset or vertex count).
    """
    report = progress or (lambda fraction, stage: None)
    points, cells, dim = mesh_points(mesh)
    if n_vertices is None:
        n_vertices = DEFAULT_VERTICES_2D if dim == 2 else DEFAULT_VERTICES_3D
    n_vertices = int(n_vertices)
    smallest_allowed = 3 if dim == 2 else 4
    if n_vertices < smallest_allowed:
        raise HcvisInputError(f"a {dim}D cage needs at least {smallest_allowed} vertices, got {n_vertices}")
    diagonal = float(np.linalg.norm(np.ptp(points, axis=0)))
    if offset is None:
        offset = DEFAULT_OFFSET_FRACTION * diagonal
    offset = float(offset)
    if not (math.isfinite(offset) and offset > 0):
        raise HcvisInputError(f"--offset must be a positive distance, got {offset}")
    closing = 0.5 * offset if closing is None else float(closing)
    if not (math.isfinite(closing) and closing >= 0):
        raise HcvisInputError(f"closing must be zero or a positive distance, got {closing}")
    methods = tuple(simplifiers or SIMPLIFIERS)
    spacing = _default_spacing(points, offset, level)
    report(0.05, "voxels")
    samples = _sample_cells(cells, 0.5 * spacing)
    grid = _offset_field(points, samples, offset=offset + 0.9 * spacing, closing=closing, spacing=spacing)
    report(0.3, "iso-surface")
    if dim == 2:
        contour: tuple[NDArray[np.float64], NDArray[np.int64] | None] = (_contour_2d(grid), None)
    else:
        contour = _contour_3d(grid)
    # what must be inside by the offset: the points, and samples of the cells no farther
    # apart than half the offset (so every point of every cell is inside by half of it)
    targets = np.concatenate([points, _sample_cells(cells, 0.5 * offset)])
    report(0.5, "simplification")
    result = _attempt(contour, targets, n_vertices, offset, methods)
    if isinstance(result, Cage):
        report(1.0, "done")
        return result
    smallest = None
    if find_smallest:
        smallest = _smallest_working(contour, targets, n_vertices, offset, methods, report)
    if smallest is None:
        raise CageTooSmallError(
            f"no valid cage with {n_vertices}{' or more' if find_smallest else ''} vertices "
            f"encloses the mesh with offset {offset:.4g} ({result}): try "
            f"{'' if find_smallest else 'more vertices, '}a larger --offset or a higher --level",
            requested=n_vertices,
            smallest=None,
        )
    raise CageTooSmallError(
        f"no valid cage with {n_vertices} vertices encloses the mesh with offset "
        f"{offset:.4g} ({result}); the smallest vertex count that worked is "
        f"{smallest}: ask for --vertices {smallest}",
        requested=n_vertices,
        smallest=smallest,
    )


def _smallest_working(contour, targets, n_vertices, offset, methods, report) -> int | None:
    """The smallest vertex count above ``n_vertices`` found to give a valid cage.

    Grows the count by a quarter until a cage is valid, then bisects between the last
    count that failed and the first that worked (validity need not be monotonic in the
    count, so this is the smallest found, each of whose cages was checked).
    """
    failed, tried = n_vertices, n_vertices
    limit = max(len(contour[0]), n_vertices)
    works = None
    while tried < limit:
        tried = min(limit, int(math.ceil(tried * 1.25)) + 1)
        report(0.6, f"trying {tried} vertices")
        if isinstance(_attempt(contour, targets, tried, offset, methods), Cage):
            works = tried
            break
        failed = tried
    if works is None:
        return None
    for _ in range(4):
        if works - failed <= max(1, works // 20):
            break
        middle = (failed + works) // 2
        report(0.8, f"trying {middle} vertices")
        if isinstance(_attempt(contour, targets, middle, offset, methods), Cage):
            works = middle
        else:
            failed = middle
    return works
