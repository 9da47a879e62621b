"""Mean value coordinates in closed form, for 2D polygons and 3D triangle cages.

Mean value coordinates (Floater 2003) are the best-known generalised barycentric
coordinates: they need no solve, only a sum over the cage's edges (2D) or faces (3D).
hcvis offers them beside harmonic coordinates so the two can be compared: in a concave
cage mean value coordinates go *negative* (a point moves against a handle), harmonic
coordinates never do.

* 2D: Hormann & Floater, "Mean value coordinates for arbitrary planar polygons",
  ACM TOG 25(4), 2006. With ``s_i = v_i - p``, ``r_i = |s_i|`` and ``alpha_i`` the
  signed angle between ``s_i`` and ``s_{i+1}``::

      w_i = (tan(alpha_{i-1} / 2) + tan(alpha_i / 2)) / r_i,   lambda = w / sum(w)

  ``tan(alpha / 2)`` is evaluated as ``2A / (r_i r_{i+1} + D)`` when ``D >= 0`` and as
  ``(r_i r_{i+1} - D) / 2A`` otherwise (``2A = det(s_i, s_{i+1})``,
  ``D = s_i . s_{i+1}``), so no difference of nearly equal numbers is taken.
* 3D: Ju, Schaefer & Warren, "Mean value coordinates for closed triangular meshes",
  SIGGRAPH 2005, in their vector form: for each face the *mean vector*
  ``m = 1/2 sum_k theta_k n_k`` of its spherical projection is split over its three
  vertices, ``lambda_i += (c_i . m) / det(a_0, a_1, a_2)`` with ``a_i = v_i - p`` and
  ``c_i = a_{i+1} x a_{i+2}``. Each edge's ``c`` and ``theta`` are computed once and
  used with opposite signs by its two faces, so they cancel exactly in floating point,
  which keeps linear reproduction at rounding level even 1e-11 of the cage size away
  from a face. Faces seen edge-on from a point clearly outside them are skipped
  (their contribution is below rounding, as in Ju et al.'s own pseudocode).

Points on the cage (closer than :data:`ON_CAGE_TOLERANCE` times the cage's size) get the
cage's boundary values exactly: 1 at a vertex, linear along an edge, barycentric on a
face. Partition of unity holds by construction; linear reproduction holds to rounding
(about 1e-13 relative to the cage size, tested to 1e-9), also close to the cage.

The closed form is defined outside the cage too; :func:`mean_value_coordinates` returns
it there. The field API (:class:`MeanValueField`) returns NaN rows outside, like every
:class:`hcvis.CoordinateField`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .cage import Cage
from ._engine.geometry import backend
from ._engine.memory import check_field
from .errors import HcvisInputError
from ._typing import LABEL_BOUNDARY, LABEL_INSIDE, LABEL_OUTSIDE, ProgressCallback
from .field import CoordinateField
from .grid import DEFAULT_LEVEL, check_level, make_grid

if TYPE_CHECKING:  # pragma: no cover
    import pyvista as pv

__all__ = [
    "ON_CAGE_TOLERANCE",
    "MeanValueField",
    "mean_value_coordinates",
    "mean_value_field",
]

#: Points closer to the cage than this fraction of the cage's size (the longest side of
#: its bounding box) are *on* the cage and take its boundary values.
ON_CAGE_TOLERANCE = 1e-12

#: Faces seen almost edge-on (``|det(a_0, a_1, a_2)| <= this * |a_0| |a_1| |a_2|``) by a
#: point outside them contribute nothing: their true contribution is of that order, and
#: evaluating it would only amplify rounding (Ju et al. 2005 skip them the same way).
_EDGE_ON_TOLERANCE = 1e-9

#: Barycentric margin below which a face's projection counts as clearly outside it.
_EDGE_MARGIN = 1e-6

#: Elements of the largest (M, N) or (M, F) temporary made at once.
_CHUNK_ELEMENTS = 1 << 20
_CHUNK_ELEMENTS_3D = 1 << 16



# ----------------------------------------------------------------------------------
# public closed form
# ----------------------------------------------------------------------------------
def mean_value_coordinates(cage: Cage | ArrayLike, points: ArrayLike) -> NDArray[np.float64]:
    """Mean value coordinates of ``points`` with respect to ``cage``, in closed form.

    Parameters
    ----------
    cage : Cage or (N, 2) float
        A polygon array is turned into a :class:`hcvis.Cage` (and checked).
    points : (M, 2) or (M, 3) float
        (M, 3) for a 3D cage; for a 2D cage (M, 2), or (M, 3) with z = 0.

    Returns
    -------
    (M, N) float64
        Row m holds lambda_0(p_m) .. lambda_{N-1}(p_m). Rows sum to 1 and reproduce
        the point: ``lambda @ cage.vertices == points``. Defined everywhere, also
        outside the cage (use :class:`MeanValueField` for NaN rows outside).

    Examples
    --------
    >>> import hcvis
    >>> from hcvis.mean_value import mean_value_coordinates
    >>> cage = hcvis.Cage([[0, 0], [1, 0], [0, 1]])
    >>> mean_value_coordinates(cage, [[0.25, 0.5]]).round(12).tolist()
    [[0.25, 0.25, 0.5]]
    """
    if not isinstance(cage, Cage):
        cage = Cage(cage)
    p = cage.as_points(points)
    values, _ = _evaluate(cage, p)
    return values


# ----------------------------------------------------------------------------------
# the field
# ----------------------------------------------------------------------------------
class MeanValueField(CoordinateField):
    """Mean value coordinates of a cage, on the same grid as harmonic coordinates.

    Made by :func:`mean_value_field` (or ``hcvis.coordinate_field(cage,
    family="mean-value")``) or :meth:`CoordinateField.load`.
    ``grid.point_data["coordinates"]`` holds the closed form at every node inside or on
    the cage (NaN outside); :meth:`weights` evaluates the closed form *exactly* at the
    given points, with no interpolation from the grid.
    """

    family = "mean-value"

    @classmethod
    def _from_grid(cls, cage: Cage, grid: "pv.ImageData", level: int) -> "MeanValueField":
        return cls(cage, grid, level)

    def weights(self, points: ArrayLike) -> NDArray[np.float64]:
        """Mean value coordinates of arbitrary points, in closed form.

        Parameters
        ----------
        points : (M, 2) or (M, 3) float
            In 2D a third column must be zero.

        Returns
        -------
        (M, N) float64; NaN rows for points outside the cage, boundary values on it.
        """
        p = self._points(points)
        values, on_cage = _evaluate(self.cage, p)
        inside = contains_or_on(self.cage, p) | on_cage
        values[~inside] = np.nan
        return values



def mean_value_field(
    cage: Cage | ArrayLike,
    *,
    level: int = DEFAULT_LEVEL,
    progress: ProgressCallback | None = None,
) -> MeanValueField:
    """Mean value coordinates of ``cage`` at the nodes of the standard grid.

    Parameters
    ----------
    cage : Cage or (N, 2) float
    level : int, keyword-only
        ``2**level`` cells along the longest side of the cage's bounding box, the same
        grid :func:`hcvis.harmonic_field` uses at that level.
    progress : callable, keyword-only
        ``progress(fraction, stage)`` is called between blocks of nodes; it may raise
        :class:`hcvis.Cancelled` to stop (nothing is returned then).

    Returns
    -------
    MeanValueField

    Raises
    ------
    hcvis.ResourceError
        If the coordinates array would not fit in memory (choose a lower level).
    """
    if not isinstance(cage, Cage):
        cage = Cage(cage)
    level = check_level(level, cage.dim)
    grid = make_grid(cage, level)
    n_points = int(grid.n_points)
    # the (n_points, N) float64 array against what the machine, cgroup and RLIMIT_AS leave
    check_field(cage, level, itemsize=8, family="mean-value")
    if progress is not None:
        progress(0.0, "finding where the cage cuts the grid")
    label, evaluate_at = closed_form_labels(cage, grid)
    values = np.full((n_points, cage.n_vertices), np.nan)
    nodes = np.flatnonzero(evaluate_at)
    points = np.asarray(grid.points)[nodes, : cage.dim]
    # blocks of about 4M point-edge (2D) or point-face-corner (3D) pairs per progress step
    pairs_per_point = cage.n_vertices if cage.dim == 2 else 3 * len(cage.triangles)
    step = max(1, (4 * _CHUNK_ELEMENTS) // max(pairs_per_point, 1))
    for lo in range(0, len(nodes), step):
        if progress is not None:
            progress(0.05 + 0.95 * lo / max(len(nodes), 1), "mean value coordinates")
        block, _ = _evaluate(cage, points[lo : lo + step])
        values[nodes[lo : lo + step]] = block
    grid.point_data["coordinates"] = values
    grid.point_data["label"] = label
    field = MeanValueField(cage, grid, level)
    if progress is not None:
        progress(1.0, "done")
    return field


# ----------------------------------------------------------------------------------
# internals
# ----------------------------------------------------------------------------------
def _scale(cage: Cage) -> float:
    return float(np.ptp(cage.vertices, axis=0).max())


def _evaluate(
    cage: Cage, points: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """(values (M, N), on_cage (M,)) for checked (M, dim) points, in chunks."""
    values = np.empty((len(points), cage.n_vertices))
    on_cage = np.zeros(len(points), dtype=bool)
    tol = ON_CAGE_TOLERANCE * _scale(cage)
    if cage.dim == 2:
        step = max(1, _CHUNK_ELEMENTS // max(cage.n_vertices, 1))
        for lo in range(0, len(points), step):
            values[lo : lo + step], on_cage[lo : lo + step] = _mvc_2d(
                cage, points[lo : lo + step], tol
            )
    else:
        topology = _SurfaceTopology(cage)
        # (M, F) temporaries: small blocks stay in cache
        step = max(1, _CHUNK_ELEMENTS_3D // max(len(cage.triangles), cage.n_vertices, 1))
        for lo in range(0, len(points), step):
            values[lo : lo + step], on_cage[lo : lo + step] = _mvc_3d(
                cage, points[lo : lo + step], tol, topology
            )
    return values, on_cage


def _mvc_2d(
    cage: Cage, points: NDArray[np.float64], tol: float
) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """Hormann & Floater (2006) coordinates of (M, 2) points; rows on the cage exact."""
    v = cage.vertices
    n = len(v)
    edge = np.roll(v, -1, axis=0) - v  # (N, 2): e_i = v_{i+1} - v_i
    edge_length = np.hypot(edge[:, 0], edge[:, 1])
    s = v[None, :, :] - points[:, None, :]  # (M, N, 2)
    r = np.hypot(s[..., 0], s[..., 1])  # (M, N)
    s_next = np.roll(s, -1, axis=1)
    r_next = np.roll(r, -1, axis=1)
    # 2A_i = det(s_i, s_{i+1}) = det(s_i, e_i): the edge form loses less to rounding
    area2 = s[..., 0] * edge[None, :, 1] - s[..., 1] * edge[None, :, 0]
    dot = s[..., 0] * s_next[..., 0] + s[..., 1] * s_next[..., 1]
    rr = r * r_next
    with np.errstate(divide="ignore", invalid="ignore"):
        tan_half = np.where(dot >= 0.0, area2 / (rr + dot), (rr - dot) / area2)
        w = (np.roll(tan_half, 1, axis=1) + tan_half) / r
        values = w / w.sum(axis=1, keepdims=True)

    # on an edge: |distance to the edge's line| <= tol and between its ends
    on_edge = (np.abs(area2) <= tol * edge_length[None, :]) & (dot < 0.0)
    # at a vertex
    at_vertex = r <= tol
    rows_edge = on_edge.any(axis=1)
    rows_vertex = at_vertex.any(axis=1)
    if rows_edge.any():
        m_idx = np.flatnonzero(rows_edge)
        i_idx = np.argmax(on_edge[m_idx], axis=1)
        ri = r[m_idx, i_idx]
        rj = r_next[m_idx, i_idx]
        values[m_idx] = 0.0
        values[m_idx, i_idx] = rj / (ri + rj)
        values[m_idx, (i_idx + 1) % n] = ri / (ri + rj)
    if rows_vertex.any():
        m_idx = np.flatnonzero(rows_vertex)
        i_idx = np.argmin(r[m_idx], axis=1)
        values[m_idx] = 0.0
        values[m_idx, i_idx] = 1.0
    return values, np.asarray(rows_edge | rows_vertex, dtype=bool)


class _SurfaceTopology:
    """What the 3D kernel needs of a cage, computed once per evaluation.

    Attributes
    ----------
    edge_ends : (E, 2) int64
        Each undirected edge once, as stored (i, j).
    side_edge, side_sign : (F, 3) int64 / float64
        The edge of the side opposite corner k of each face (from corner k+1 to
        corner k+2) and +1 if it runs the stored way, -1 if the other way.
    normal : (F, 3) float64
        ``(v_1 - v_0) x (v_2 - v_0)``: outward, length twice the face's area.
    normal_length : (F,) float64
    opposite_length : (F, 3) float64
        Length of the side opposite corner k.
    corner_matrices : list of 3 sparse (F, N)
        Adds a per-face value of corner k into its vertex.
    """

    def __init__(self, cage: Cage) -> None:
        from scipy import sparse

        v, faces = cage.vertices, cage.triangles
        n_faces = len(faces)
        start = faces[:, [1, 2, 0]].ravel()
        end = faces[:, [2, 0, 1]].ravel()
        low, high = np.minimum(start, end), np.maximum(start, end)
        self.edge_ends, inverse = np.unique(np.c_[low, high], axis=0, return_inverse=True)
        self.side_edge = inverse.reshape(n_faces, 3)
        self.side_sign = np.where(start == self.edge_ends[inverse.ravel(), 0], 1.0, -1.0)
        self.side_sign = self.side_sign.reshape(n_faces, 3)
        v0 = v[faces[:, 0]]
        self.normal = np.cross(v[faces[:, 1]] - v0, v[faces[:, 2]] - v0)
        self.normal_length = np.linalg.norm(self.normal, axis=1)
        self.opposite_length = np.linalg.norm(
            v[faces[:, [2, 0, 1]]] - v[faces[:, [1, 2, 0]]], axis=2
        )
        self.corner_matrices = [
            sparse.csr_matrix(
                (np.ones(n_faces), (np.arange(n_faces), faces[:, k])),
                shape=(n_faces, cage.n_vertices),
            )
            for k in range(3)
        ]


def _mvc_3d(
    cage: Cage, points: NDArray[np.float64], tol: float, topology: _SurfaceTopology
) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """Ju, Schaefer & Warren (2005) coordinates of (M, 3) points; rows on the cage exact.

    Works on separate x, y, z arrays of shape (M, N) / (M, E) / (M, F) (faster than
    (..., 3) stacks); edge quantities are computed once per edge and shared, with a
    sign, by its two faces, so their contributions cancel exactly.
    """
    v = cage.vertices
    faces = cage.triangles  # outward oriented (Cage makes sure)
    m_points = len(points)
    a = [v[None, :, axis] - points[:, axis, None] for axis in range(3)]  # (M, N) each
    d = np.sqrt(a[0] ** 2 + a[1] ** 2 + a[2] ** 2)
    # per edge (i, j): c = a_i x a_j, theta = angle between a_i and a_j
    ei, ej = topology.edge_ends[:, 0], topology.edge_ends[:, 1]
    ai = [component[:, ei] for component in a]
    aj = [component[:, ej] for component in a]
    c = [
        ai[1] * aj[2] - ai[2] * aj[1],
        ai[2] * aj[0] - ai[0] * aj[2],
        ai[0] * aj[1] - ai[1] * aj[0],
    ]
    c_norm = np.sqrt(c[0] ** 2 + c[1] ** 2 + c[2] ** 2)
    theta = np.arctan2(c_norm, ai[0] * aj[0] + ai[1] * aj[1] + ai[2] * aj[2])
    with np.errstate(divide="ignore", invalid="ignore"):
        theta_over_norm = np.where(c_norm > 0.0, theta / c_norm, 0.0)
    half_theta_unit = [0.5 * component * theta_over_norm for component in c]  # (M, E)
    del ai, aj, theta, theta_over_norm, c_norm
    # per face: mean vector m = 1/2 sum_k theta_k n_k over its three sides
    side, sign = topology.side_edge, topology.side_sign
    mean_vector = [
        sum(sign[None, :, k] * component[:, side[:, k]] for k in range(3))
        for component in half_theta_unit
    ]  # (M, F) each
    # det(a_0, a_1, a_2) = a_0 . normal: accurate, from the cage's own edges
    normal = topology.normal
    det = sum(a[axis][:, faces[:, 0]] * normal[None, :, axis] for axis in range(3))
    corner_c = []  # c of the side opposite corner k, signed for this face: (M, F) x 3
    for k in range(3):
        edge = side[:, k]
        corner_c.append([sign[None, :, k] * component[:, edge] for component in c])
    # barycentric coordinates of the point's projection on each face's plane
    normal_sq = (topology.normal_length**2)[None, :]
    bary = np.stack(
        [sum(corner_c[k][axis] * normal[None, :, axis] for axis in range(3)) / normal_sq
         for k in range(3)],
        axis=2,
    )  # (M, F, 3)
    corner_d = d[:, faces[:, 0]] * d[:, faces[:, 1]] * d[:, faces[:, 2]]
    # a face seen edge-on from a point clearly outside it contributes nothing; one in
    # whose plane the point lies exactly (det == 0) and outside it neither. A point
    # whose projection is within _EDGE_MARGIN of the face (near its edges) keeps it.
    outside_face = bary.min(axis=2)
    edge_on = ((np.abs(det) <= _EDGE_ON_TOLERANCE * corner_d) & (outside_face < -_EDGE_MARGIN)) | (
        (det == 0.0) & (outside_face < 0.0)
    )
    with np.errstate(divide="ignore", invalid="ignore"):
        inverse_det = np.where(edge_on, 0.0, 1.0 / det)
    weights = np.zeros((m_points, cage.n_vertices))
    # points on a face plane (det == 0) give inf / nan here; their rows are replaced
    # by the face's barycentric coordinates below
    with np.errstate(divide="ignore", invalid="ignore"):
        for k in range(3):
            per_corner = sum(corner_c[k][axis] * mean_vector[axis] for axis in range(3))
            per_corner *= inverse_det
            per_corner[edge_on] = 0.0
            weights += np.asarray((topology.corner_matrices[k].T @ per_corner.T).T)
        values = weights / weights.sum(axis=1, keepdims=True)

    # on a face: within tol of its plane and its projection inside it
    distance = det / topology.normal_length[None, :]
    near_plane = np.abs(distance) <= tol
    on_cage = np.zeros(m_points, dtype=bool)
    if near_plane.any():
        mi, fi = np.nonzero(near_plane)
        near_bary = bary[mi, fi]
        # signed distance of the projection to the side opposite corner k
        side_distance = near_bary * (topology.normal_length[fi, None]
                                     / topology.opposite_length[fi])
        inside_face = np.all(side_distance >= -tol, axis=1)
        mi, fi, near_bary = mi[inside_face], fi[inside_face], near_bary[inside_face]
        if mi.size:
            first = np.ones(mi.size, dtype=bool)
            first[1:] = mi[1:] != mi[:-1]
            mi, fi, near_bary = mi[first], fi[first], near_bary[first]
            near_bary = np.clip(near_bary, 0.0, None)
            near_bary /= near_bary.sum(axis=1, keepdims=True)
            values[mi] = 0.0
            for k in range(3):
                values[mi, faces[fi, k]] += near_bary[:, k]
            on_cage[mi] = True
    at_vertex = d <= tol
    rows_vertex = at_vertex.any(axis=1)
    if rows_vertex.any():
        mi = np.flatnonzero(rows_vertex)
        values[mi] = 0.0
        values[mi, np.argmin(d[mi], axis=1)] = 1.0
        on_cage |= rows_vertex
    return values, on_cage


def contains_or_on(cage: Cage, points: NDArray[np.float64]) -> NDArray[np.bool_]:  # (hcvis.green too)
    """(M,) bool: inside or on the cage, by the same geometry the harmonic engine uses."""
    return np.asarray(backend(cage).contains(cage, points), dtype=bool)


def closed_form_labels(
    cage: Cage, grid: "pv.ImageData"
) -> tuple[NDArray[np.uint8], NDArray[np.bool_]]:
    """(label (n_points,) uint8, inside-or-on (n_points,) bool) for the grid's nodes.

    Uses the harmonic engine's rasterisation, so both families agree on which nodes
    are inside, on the cage (boundary) and next to it (a grid arm crosses the cage).
    """
    dim = cage.dim
    origin = np.asarray(grid.origin, dtype=np.float64)[:dim]
    spacing = float(grid.spacing[0])
    dims = np.asarray(grid.dimensions, dtype=np.int64)[:dim]
    ras = backend(cage).rasterize(cage, origin, spacing, dims)
    inside = np.asarray(ras.inside, dtype=bool)
    on_cage = np.asarray(ras.on_cage, dtype=bool)
    strides = np.concatenate([[1], np.cumprod(dims[:-1])]).astype(np.int64)
    crossed = np.zeros(inside.size, dtype=bool)
    arm_node = np.asarray(ras.arm_node, dtype=np.int64)
    crossed[arm_node] = True
    crossed[arm_node + strides[np.asarray(ras.arm_axis, dtype=np.int64)]] = True
    # an arm ending on a cage node meets the cage too
    shape = tuple(int(n) for n in dims)
    on_grid = on_cage.reshape(shape, order="F")
    near_on = np.zeros_like(on_grid)
    for axis in range(dim):
        lower = [slice(None)] * dim
        upper = [slice(None)] * dim
        lower[axis], upper[axis] = slice(0, -1), slice(1, None)
        near_on[tuple(lower)] |= on_grid[tuple(upper)]
        near_on[tuple(upper)] |= on_grid[tuple(lower)]
    crossed |= near_on.ravel(order="F")
    label = np.full(inside.size, LABEL_OUTSIDE, dtype=np.uint8)
    label[inside] = LABEL_INSIDE
    label[inside & crossed] = LABEL_BOUNDARY
    label[on_cage] = LABEL_BOUNDARY
    return label, inside | on_cage
