"""Green coordinates in closed form, for 2D polygons and 3D triangle cages.

Green coordinates (Lipman, Levin & Cohen-Or, "Green Coordinates", SIGGRAPH 2008) come
from Green's third identity: a harmonic function inside the cage is the integral of its
boundary values against the normal derivative of Green's function G, minus the integral
of its normal derivative against G. For the identity map that gives, at every point
``eta`` inside the cage::

    eta = sum_i phi_i(eta) v_i + sum_j psi_j(eta) n_j

with a *vertex coordinate* ``phi_i`` per cage vertex and a *face coordinate* ``psi_j``
per cage edge (2D) or triangle (3D), ``n_j`` the face's outward unit normal::

    phi_i(eta) = integral over the faces around v_i of Gamma_i(xi) dG/dn(xi, eta)
    psi_j(eta) = - integral over face j of G(xi, eta)

(``Gamma_i`` the hat function of vertex ``i``, linear on each face; ``G = log r / 2 pi``
in 2D, ``-1 / (4 pi r)`` in 3D). A moved cage ``v'`` deforms the point to::

    f(eta) = sum_i phi_i(eta) v'_i + sum_j psi_j(eta) s_j n'_j

where ``n'_j`` is the moved face's outward unit normal and ``s_j`` its stretch: the
length ratio ``|e'_j| / |e_j|`` in 2D; in 3D
``sqrt(|u'|^2 |v|^2 - 2 (u'.v')(u.v) + |v'|^2 |u|^2) / (sqrt(8) area_j)`` with ``u, v``
two edges of the rest triangle and ``u', v'`` of the moved one (the root mean square of
the singular values of the map between them). Rotating, uniformly scaling and
translating the cage does exactly that to every point inside; a general affine map
does not (the normals do not follow it). In 2D the map is conformal.

The closed forms, derived here (and checked in the tests against a direct quadrature of
the two integrals):

* 2D, edge ``a = v_2 - v_1``, ``b_k = v_k - eta``, ``Q = a.a``, ``c = a x b_1`` with
  the sign that makes it positive when ``eta`` is on the inner side,
  ``theta = atan2(|c|, b_1 . b_2)`` (the angle the edge subtends: no arc tangents of
  large ratios), ``theta_s = sign(c) theta``::

      c I_1 = c log(|b_2|^2 / |b_1|^2) / (2Q) - (a . b_1) theta_s / Q
      phi_1 += (theta_s - c I_1) / 2 pi,   phi_2 += c I_1 / 2 pi
      psi = -|a| / 4 pi [ (a . b_1) log(|b_2|^2 / |b_1|^2) / Q + log |b_2|^2 - 2
                          + 2 |c| theta / Q ]

* 3D, triangle ``v_1 v_2 v_3`` (outward), ``a_k = v_k - eta``, ``N`` its normal of
  length twice its area, ``n = N / |N|``, ``h = a_1 . n``:

  - for each edge of the cage, once: ``lambda = integral of 1 / r along the edge
    = log1p(L (R_1 + R_2 + L) / P)`` with ``P = R_1 R_2 + a_1 . a_2`` (as
    ``|a_1 x a_2|^2 / (R_1 R_2 - a_1 . a_2)`` when that sum cancels);
  - the signed solid angle ``Omega`` (van Oosterom & Strackee, with
    ``det(a_1, a_2, a_3) = a_1 . N``);
  - ``w = integral of (xi - eta) / r^3 over the face = Omega n - sum over its sides of
    m_s lambda_s`` (``m_s`` the side's outward normal in the face's plane);
  - ``phi_k += w . (a_{k+1} x a_{k+2}) / (4 pi |N|)`` (no division by the distance to
    the plane: the formula stays finite on it);
  - ``psi = (sum over sides of t_s lambda_s - h Omega) / 4 pi`` with
    ``t_s = m_s . a_s``.

How close to the cage the evaluation is accurate (measured, tests/test_green.py;
reproduction ``f(eta) = eta`` with the rest cage, relative to the cage's size):

* 2D: to rounding (below 2e-15) at every distance down to 1e-14 of the size from an
  edge or a vertex: the angle comes from ``atan2`` and ``c`` from the cage's own edge.
* 3D: to rounding (6e-16) near the middle of a face at any distance; next to an edge or
  a vertex the error grows about as ``2e-17 / distance`` (1.4e-13 at 1e-4 of the
  size, 2e-11 at 1e-6, 2e-10 at 1e-7), because there the solid angle of each of the
  edge's two faces changes by O(1) over that distance.
* Points closer than :data:`NEAR_CAGE_DISTANCE` (1e-13 of the size in 2D, 1e-8 in 3D)
  to the cage, also points on it, are evaluated that far inside it, along minus the sum
  of the outward normals of the edges or faces that close: the inside limit, to about
  that distance (3D: sums of ``phi`` within 3e-9 of 1).

Unlike harmonic and mean value coordinates, Green coordinates do not interpolate: a
point on the cage does not follow its face exactly, and ``phi`` alone does not
reproduce linear functions (``sum phi_i v_i != eta``; the face terms make up the
difference). ``sum_i phi_i = 1`` inside.
"""

from __future__ import annotations

from typing import Any, Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._engine.carried import INCREMENTAL_VERTICES, PRODUCT_BLOCK, REFRESH_STEPS
from .cage import Cage
from .errors import HcvisInputError
from .field import CoordinateField
from .grid import DEFAULT_LEVEL

__all__ = [
    "NEAR_CAGE_DISTANCE",
    "face_count",
    "face_vectors",
    "green_coordinates",
    "green_deform",
    "hat_values_at_nearest",
    "stretch_factors",
]

#: Points closer to the cage than this fraction of its size (the longest side of its
#: bounding box) are evaluated at this distance inside it (see the module's notes), by
#: dimension: the 2D formulas keep full precision to 1e-14 of the size from an edge or
#: a vertex; the 3D ones lose about 2e-17 / distance next to an edge or a vertex, so
#: there the step inside (an error of its size) and that loss balance at about 1e-8.
NEAR_CAGE_DISTANCE = {2: 1e-13, 3: 1e-8}

#: Elements of the largest (M, F) temporary made at once.
_CHUNK_2D = 1 << 19
_CHUNK_3D = 1 << 16

_TWO_PI = 2.0 * np.pi
_FOUR_PI = 4.0 * np.pi


# ----------------------------------------------------------------------------------
# public
# ----------------------------------------------------------------------------------
def face_count(cage: Cage) -> int:
    """F: the number of face coordinates (edges of a polygon, triangles in 3D)."""
    return cage.n_vertices if cage.dim == 2 else int(len(cage.triangles))


def green_coordinates(
    cage: Cage | ArrayLike, points: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Green coordinates of ``points`` with respect to ``cage``, in closed form.

    Parameters
    ----------
    cage : Cage or (N, 2) float
        A polygon array is turned into a :class:`hcvis.Cage` (and checked).
    points : (M, 2) or (M, 3) float
        Inside the cage (the formulas are those of the inside; outside they give
        another harmonic function, not coordinates).

    Returns
    -------
    vertex : (M, N) float64
        ``phi_i`` for each cage vertex; rows sum to 1.
    face : (M, F) float64
        ``psi_j`` for each face: polygon edge ``j`` (from vertex ``j`` to ``j + 1``) in
        2D, ``cage.faces[j]`` in 3D. ``vertex @ cage.vertices + face @ face_vectors(cage)
        == points``.

    Examples
    --------
    >>> import numpy as np, hcvis
    >>> from hcvis.green import green_coordinates, face_vectors
    >>> cage = hcvis.Cage([[0, 0], [2, 0], [2, 1], [0, 1]])
    >>> phi, psi = green_coordinates(cage, [[0.5, 0.25]])
    >>> bool(np.allclose(phi @ cage.vertices + psi @ face_vectors(cage), [[0.5, 0.25]]))
    True
    """
    if not isinstance(cage, Cage):
        cage = Cage(cage)
    p = cage.as_points(points)
    return _evaluate(cage, p)


def stretch_factors(cage: Cage, moved_vertices: ArrayLike) -> NDArray[np.float64]:
    """(F,) float: each face's stretch ``s_j`` from the rest cage to the moved one.

    2D: ``|e'_j| / |e_j|``. 3D (Lipman et al. 2008):
    ``sqrt(|u'|^2 |v|^2 - 2 (u'.v')(u.v) + |v'|^2 |u|^2) / (sqrt(8) area_j)``.
    Both are 1 for the rest cage and ``k`` for a cage scaled by ``k``.
    """
    return _stretch(cage, cage.moved(moved_vertices), None)


def face_vectors(cage: Cage, moved_vertices: ArrayLike | None = None) -> NDArray[np.float64]:
    """(F, dim) float: ``s_j n'_j``, what face coordinate ``psi_j`` multiplies.

    ``n'_j`` is the outward unit normal of face ``j`` of the moved cage (of the rest
    cage when ``moved_vertices`` is None, where ``s_j = 1``).

    Raises
    ------
    hcvis.HcvisInputError
        If a moved face has no normal (an edge or triangle collapsed to zero size).
    """
    if moved_vertices is None:
        return _face_vectors(cage, None, None)
    return _face_vectors(cage, cage.moved(moved_vertices), None)


def green_deform(
    cage: Cage, vertex: ArrayLike, face: ArrayLike, moved_vertices: ArrayLike
) -> NDArray[np.float64]:
    """(M, dim) float: ``vertex @ moved + face @ face_vectors(cage, moved)``.

    Parameters
    ----------
    cage : Cage
        The rest cage the coordinates were computed for.
    vertex, face : (M, N), (M, F) float
        From :func:`green_coordinates`.
    moved_vertices : (N, dim) float
    """
    moved = cage.moved(moved_vertices)
    return np.asarray(vertex) @ moved + np.asarray(face) @ face_vectors(cage, moved)


def hat_values_at_nearest(cage: Cage, points: NDArray[np.float64]) -> NDArray[np.float64]:
    """(P, N): the cage's piecewise linear hat functions at the point of the polygon
    nearest to each of (P, 2) ``points``.

    Just outside the cage the closed form gives the *exterior* vertex coordinates,
    which differ from the inside ones' continuation by these (the jump of a double
    layer): ``phi_outside + hat`` continues the inside values across the cage.
    """
    a = cage.vertices
    n = len(a)
    edge = np.roll(a, -1, axis=0) - a
    edge_sq = np.einsum("ij,ij->i", edge, edge)
    out = np.zeros((len(points), n))
    step = max(1, (1 << 20) // n)
    for lo in range(0, len(points), step):
        p = points[lo : lo + step, None, :] - a[None]  # (P, E, 2)
        t = np.clip(np.einsum("pej,ej->pe", p, edge) / edge_sq, 0.0, 1.0)
        gap = p - t[..., None] * edge[None]
        nearest = np.argmin(np.einsum("pej,pej->pe", gap, gap), axis=1)
        rows = np.arange(len(nearest))
        fraction = t[rows, nearest]
        block = out[lo : lo + step]
        block[rows, nearest] = 1.0 - fraction
        block[rows, (nearest + 1) % n] += fraction
    return out


# ----------------------------------------------------------------------------------
# internals
# ----------------------------------------------------------------------------------
def _scale(cage: Cage) -> float:
    return float(np.ptp(cage.vertices, axis=0).max())


def _elements(cage: Cage, index: NDArray[np.int64] | None) -> NDArray[np.int64]:
    """(K, 2) polygon edges (j, j + 1) or (K, 3) triangles: all, or those of ``index``."""
    if cage.dim == 2:
        j = np.arange(cage.n_vertices) if index is None else np.asarray(index)
        return np.c_[j, (j + 1) % cage.n_vertices]
    faces = np.asarray(cage.faces)
    return faces if index is None else faces[index]


def _stretch(
    cage: Cage, moved: NDArray[np.float64], index: NDArray[np.int64] | None
) -> NDArray[np.float64]:
    """(K,) stretch factors of all faces or those of ``index`` (see stretch_factors)."""
    rest = np.asarray(cage.vertices, dtype=np.float64)
    e = _elements(cage, index)
    if cage.dim == 2:
        rest_edge, moved_edge = rest[e[:, 1]] - rest[e[:, 0]], moved[e[:, 1]] - moved[e[:, 0]]
        return np.hypot(moved_edge[:, 0], moved_edge[:, 1]) / np.hypot(
            rest_edge[:, 0], rest_edge[:, 1]
        )
    u, v = rest[e[:, 1]] - rest[e[:, 0]], rest[e[:, 2]] - rest[e[:, 0]]
    u2, v2 = moved[e[:, 1]] - moved[e[:, 0]], moved[e[:, 2]] - moved[e[:, 0]]
    area = 0.5 * np.linalg.norm(np.cross(u, v), axis=1)
    dot = lambda x, y: np.einsum("ij,ij->i", x, y)  # noqa: E731
    numerator = dot(u2, u2) * dot(v, v) - 2.0 * dot(u2, v2) * dot(u, v) + dot(v2, v2) * dot(u, u)
    return np.sqrt(np.maximum(numerator, 0.0)) / (np.sqrt(8.0) * area)


def _face_vectors(
    cage: Cage, moved: NDArray[np.float64] | None, index: NDArray[np.int64] | None
) -> NDArray[np.float64]:
    """(K, dim) ``s_j n'_j`` of all faces or those of ``index``; unit rest normals when
    ``moved`` is None."""
    vertices = np.asarray(cage.vertices if moved is None else moved, dtype=np.float64)
    normals = _outward_normals(cage, vertices, index)
    length = np.linalg.norm(normals, axis=1)
    if np.any(length <= 0.0):
        k = int(np.flatnonzero(length <= 0.0)[0])
        j = k if index is None else int(np.asarray(index)[k])
        what = "edge" if cage.dim == 2 else "triangle"
        raise HcvisInputError(
            f"the moved cage's {what} {j} has collapsed to zero size: Green coordinates "
            f"need its normal"
        )
    unit = normals / length[:, None]
    if moved is None:
        return unit
    return unit * _stretch(cage, moved, index)[:, None]


def _outward_normals(
    cage: Cage, vertices: NDArray[np.float64], index: NDArray[np.int64] | None = None
) -> NDArray[np.float64]:
    """(K, dim): outward normals, of length |edge| (2D) or twice the area (3D)."""
    e = _elements(cage, index)
    if cage.dim == 2:
        edge = vertices[e[:, 1]] - vertices[e[:, 0]]
        sign = 1.0 if cage.signed_area > 0 else -1.0
        return sign * np.c_[edge[:, 1], -edge[:, 0]]
    return np.cross(vertices[e[:, 1]] - vertices[e[:, 0]], vertices[e[:, 2]] - vertices[e[:, 0]])


def _evaluate(
    cage: Cage, points: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(vertex (M, N), face (M, F)) for checked (M, dim) points, in chunks."""
    n, n_faces = cage.n_vertices, face_count(cage)
    vertex = np.empty((len(points), n))
    face = np.empty((len(points), n_faces))
    near = NEAR_CAGE_DISTANCE[cage.dim] * _scale(cage)
    kernel: Callable[[NDArray[np.float64], Any], tuple[NDArray[np.float64], NDArray[np.float64]]]
    topology: Any  # (the kernel's own: _PolygonTopology in 2D, _SurfaceTopology in 3D)
    if cage.dim == 2:
        kernel, step = _green_2d, max(1, _CHUNK_2D // max(n, 1))
        topology = _PolygonTopology(cage)
    else:
        kernel = _green_3d
        step = max(1, _CHUNK_3D // max(n_faces, n, 1))
        topology = _SurfaceTopology(cage)
    for lo in range(0, len(points), step):
        block = points[lo : lo + step]
        inward = topology.inward_offset(block, near)  # (m, dim), zero rows away from it
        moved = np.flatnonzero(np.any(inward != 0.0, axis=1))
        if moved.size:
            block = block.copy()
            block[moved] += inward[moved]
        vertex[lo : lo + step], face[lo : lo + step] = kernel(block, topology)
    return vertex, face


class _PolygonTopology:
    """What the 2D kernel needs of a polygon, computed once per evaluation."""

    def __init__(self, cage: Cage) -> None:
        v = np.asarray(cage.vertices, dtype=np.float64)
        self.vertices = v
        self.n_vertices = len(v)
        self.edge = np.roll(v, -1, axis=0) - v  # (N, 2): e_j = v_{j+1} - v_j
        self.edge_sq = np.einsum("ij,ij->i", self.edge, self.edge)
        self.edge_length = np.sqrt(self.edge_sq)
        # +1: the inside is to the left of each edge (counter-clockwise polygon)
        self.orientation = 1.0 if cage.signed_area > 0 else -1.0
        self.unit_normal = _outward_normals(cage, v) / self.edge_length[:, None]

    def inward_offset(self, points: NDArray[np.float64], near: float) -> NDArray[np.float64]:
        """(m, 2): ``near`` times the inward direction for points within ``near`` of the
        polygon (minus the sum of the outward normals of the edges that close), else 0."""
        b = self.vertices[None, :, :] - points[:, None, :]  # (m, N, 2)
        t = -np.einsum("mnk,nk->mn", b, self.edge) / self.edge_sq[None, :]
        t = np.clip(t, 0.0, 1.0)
        closest = b + t[..., None] * self.edge[None, :, :]
        distance = np.hypot(closest[..., 0], closest[..., 1])
        close = distance <= near  # (m, N)
        return _step_inward(points, close, self.unit_normal, near)



def _step_inward(
    points: NDArray[np.float64], close: NDArray[np.bool_], unit_normal: NDArray[np.float64], near: float
) -> NDArray[np.float64]:
    """(m, d): ``near`` along minus the sum of the outward unit normals of the faces each
    point is ``close`` (m, F) to, normalised; 0 for points close to none."""
    offset = np.zeros_like(points)
    rows = np.flatnonzero(close.any(axis=1))
    if rows.size:
        direction = -(close[rows].astype(np.float64) @ unit_normal)
        length = np.linalg.norm(direction, axis=1, keepdims=True)
        offset[rows] = near * direction / np.where(length > 0.0, length, 1.0)
    return offset

def _green_2d(
    points: NDArray[np.float64], topology: _PolygonTopology
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(vertex (M, N), face (M, N)) of (M, 2) points off the polygon."""
    v = topology.vertices
    a = topology.edge
    q = topology.edge_sq[None, :]
    bx = v[None, :, 0] - points[:, 0, None]  # b_1 = v_j - eta: (M, N)
    by = v[None, :, 1] - points[:, 1, None]
    bx2, by2 = np.roll(bx, -1, axis=1), np.roll(by, -1, axis=1)  # b_2 = v_{j+1} - eta
    # c = orientation * (b_1 x a): the distance to the edge's line times |a|, positive
    # on the inner side (the edge form: less rounding than b_1 x b_2)
    c = topology.orientation * (bx * a[None, :, 1] - by * a[None, :, 0])
    dot12 = bx * bx2 + by * by2
    theta = np.arctan2(np.abs(c), dot12)  # the angle the edge subtends, in [0, pi]
    theta_signed = np.where(c >= 0.0, theta, -theta)
    s1 = bx * bx + by * by
    s2 = bx2 * bx2 + by2 * by2
    log_ratio = np.log(s2 / s1)  # log(|b_2|^2 / |b_1|^2)
    a_dot_b1 = bx * a[None, :, 0] + by * a[None, :, 1]
    c_i1 = c * log_ratio / (2.0 * q) - a_dot_b1 * theta_signed / q
    n = topology.n_vertices
    vertex = (theta_signed - c_i1) / _TWO_PI
    vertex += np.roll(c_i1, 1, axis=1) / _TWO_PI  # edge j - 1 ends at vertex j
    integral = a_dot_b1 * log_ratio / q + np.log(s2) - 2.0 + 2.0 * np.abs(c) * theta / q
    face = -(topology.edge_length[None, :] / (2.0 * _TWO_PI)) * integral
    assert vertex.shape[1] == n
    return vertex, face


class _SurfaceTopology:
    """What the 3D kernel needs of a triangle cage, computed once per evaluation.

    Attributes
    ----------
    edge_ends : (E, 2) int
        Each undirected edge once, as (i, j) with i < j.
    side_edge, side_sign : (F, 3) int / float
        The edge of the side opposite corner k of each face (from corner k+1 to k+2)
        and +1 if it runs i -> j, -1 if j -> i.
    normal : (F, 3)
        ``(v_1 - v_0) x (v_2 - v_0)``, outward, length twice the area.
    side_normal : (F, 3, 3)
        Outward unit normal, in the face's plane, of the side opposite corner k.
    """

    def __init__(self, cage: Cage) -> None:
        from scipy import sparse

        v = np.asarray(cage.vertices, dtype=np.float64)
        faces = np.asarray(cage.faces, dtype=np.int64)
        self.vertices, self.faces = v, faces
        n_faces = len(faces)
        start = faces[:, [1, 2, 0]].ravel()
        end = faces[:, [2, 0, 1]].ravel()
        low, high = np.minimum(start, end), np.maximum(start, end)
        self.edge_ends, inverse = np.unique(np.c_[low, high], axis=0, return_inverse=True)
        inverse = inverse.ravel()
        self.side_edge = inverse.reshape(n_faces, 3)
        self.side_sign = np.where(start == self.edge_ends[inverse, 0], 1.0, -1.0).reshape(
            n_faces, 3
        )
        self.edge_vector = v[self.edge_ends[:, 1]] - v[self.edge_ends[:, 0]]
        self.edge_length = np.linalg.norm(self.edge_vector, axis=1)
        self.normal = np.cross(v[faces[:, 1]] - v[faces[:, 0]], v[faces[:, 2]] - v[faces[:, 0]])
        self.normal_length = np.linalg.norm(self.normal, axis=1)
        self.unit_normal = self.normal / self.normal_length[:, None]
        side = v[faces[:, [2, 0, 1]]] - v[faces[:, [1, 2, 0]]]  # (F, 3, 3): corner k+1 -> k+2
        side /= np.linalg.norm(side, axis=2, keepdims=True)
        self.side_normal = np.cross(side, self.unit_normal[:, None, :])
        self.corner_matrices = [
            sparse.csr_matrix(
                (np.ones(n_faces), (np.arange(n_faces), faces[:, k])),
                shape=(n_faces, cage.n_vertices),
            )
            for k in range(3)
        ]

    def inward_offset(self, points: NDArray[np.float64], near: float) -> NDArray[np.float64]:
        """(m, 3): ``near`` times the inward direction for points within ``near`` of the
        surface (minus the sum of the unit normals of the faces that close), else 0."""
        v, faces = self.vertices, self.faces
        a0 = v[faces[:, 0]][None, :, :] - points[:, None, :]  # (m, F, 3)
        height = np.einsum("mfk,fk->mf", a0, self.unit_normal)
        close = np.abs(height) <= near
        if not close.any():
            return np.zeros_like(points)
        mi, fi = np.nonzero(close)
        # the foot of the point on the face's plane, against the face's sides
        foot = points[mi] + height[mi, fi, None] * self.unit_normal[fi]
        corner_next = v[faces[fi][:, [1, 2, 0]]]  # (K, 3, 3): start of the side opp. k
        beyond = np.einsum("pcx,pcx->pc", foot[:, None, :] - corner_next, self.side_normal[fi])
        ends = v[faces[fi][:, [1, 2, 0]]], v[faces[fi][:, [2, 0, 1]]]
        seg = ends[1] - ends[0]
        t = np.clip(
            np.einsum("pcx,pcx->pc", foot[:, None, :] - ends[0], seg)
            / np.einsum("pcx,pcx->pc", seg, seg),
            0.0,
            1.0,
        )
        to_side = np.linalg.norm(foot[:, None, :] - ends[0] - t[..., None] * seg, axis=2)
        inside_face = np.all(beyond <= 0.0, axis=1)
        within = inside_face | (to_side.min(axis=1) <= near)
        close[mi[~within], fi[~within]] = False
        return _step_inward(points, close, self.unit_normal, near)


def _green_3d(
    points: NDArray[np.float64], topology: _SurfaceTopology
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(vertex (M, N), face (M, F)) of (M, 3) points off the surface.

    Separate x, y, z arrays of shape (M, N) / (M, E) / (M, F); each edge's integral
    ``lambda`` and cross product are computed once and shared by its two faces.
    """
    v, faces = topology.vertices, topology.faces
    m_points = len(points)
    a = [v[None, :, axis] - points[:, axis, None] for axis in range(3)]  # (M, N) each
    r = np.sqrt(a[0] ** 2 + a[1] ** 2 + a[2] ** 2)
    # per edge (i, j): c = a_i x a_j (as a_i x (v_j - v_i)), lambda = integral of 1/r
    ei, ej = topology.edge_ends[:, 0], topology.edge_ends[:, 1]
    ai = [component[:, ei] for component in a]
    aj = [component[:, ej] for component in a]
    e = topology.edge_vector
    c = [
        ai[1] * e[None, :, 2] - ai[2] * e[None, :, 1],
        ai[2] * e[None, :, 0] - ai[0] * e[None, :, 2],
        ai[0] * e[None, :, 1] - ai[1] * e[None, :, 0],
    ]
    ri, rj = r[:, ei], r[:, ej]
    rr = ri * rj
    dot = ai[0] * aj[0] + ai[1] * aj[1] + ai[2] * aj[2]
    c_sq = c[0] ** 2 + c[1] ** 2 + c[2] ** 2
    length = topology.edge_length[None, :]
    with np.errstate(divide="ignore", invalid="ignore"):
        p_sum = np.where(dot >= 0.0, rr + dot, c_sq / (rr - dot))  # R_i R_j + a_i . a_j
        lam = np.log1p(length * (ri + rj + length) / p_sum)  # (M, E)
    del ai, aj, ri, rj, rr, dot, c_sq
    side, sign = topology.side_edge, topology.side_sign
    lam_side = [lam[:, side[:, k]] for k in range(3)]  # (M, F) per side opposite corner k
    # signed solid angle (van Oosterom & Strackee), det(a_0, a_1, a_2) = a_0 . N
    normal = topology.normal
    corner = [[component[:, faces[:, k]] for component in a] for k in range(3)]
    corner_r = [r[:, faces[:, k]] for k in range(3)]
    det = sum(corner[0][axis] * normal[None, :, axis] for axis in range(3))

    def dot_corners(i: int, j: int):
        return sum(corner[i][axis] * corner[j][axis] for axis in range(3))

    denominator = (
        corner_r[0] * corner_r[1] * corner_r[2]
        + dot_corners(0, 1) * corner_r[2]
        + dot_corners(0, 2) * corner_r[1]
        + dot_corners(1, 2) * corner_r[0]
    )
    omega = 2.0 * np.arctan2(det, denominator)  # (M, F)
    del denominator
    unit_normal, side_normal = topology.unit_normal, topology.side_normal
    # w = Omega n - sum_s m_s lambda_s: (M, F) per axis
    w = [
        omega * unit_normal[None, :, axis]
        - sum(lam_side[k] * side_normal[None, :, k, axis] for k in range(3))
        for axis in range(3)
    ]
    inverse_area4pi = 1.0 / (_FOUR_PI * topology.normal_length)[None, :]
    vertex = np.zeros((m_points, len(v)))
    for k in range(3):
        # a_{k+1} x a_{k+2}: the cross product of the side opposite corner k, signed
        edge = side[:, k]
        per_corner = sum(
            w[axis] * (sign[None, :, k] * c[axis][:, edge]) for axis in range(3)
        ) * inverse_area4pi
        vertex += np.asarray((topology.corner_matrices[k].T @ per_corner.T).T)
    # psi = (sum_s t_s lambda_s - h Omega) / 4 pi, t_s = m_s . a_{start of side s}
    height = det / topology.normal_length[None, :]
    face = -height * omega
    for k in range(3):
        start = corner[(k + 1) % 3]
        t = sum(start[axis] * side_normal[None, :, k, axis] for axis in range(3))
        face += t * lam_side[k]
    face /= _FOUR_PI
    return vertex, face


# ----------------------------------------------------------------------------------
# the field
# ----------------------------------------------------------------------------------

class GreenField(CoordinateField):
    """Green coordinates of a cage, on the same grid as harmonic coordinates.

    Made by :func:`green_field` (or ``hcvis.coordinate_field(cage, family="green")``) or
    :meth:`CoordinateField.load`.

    * ``grid.point_data["coordinates"]`` : (n_points, N): the *vertex* coordinates
      ``phi_i`` at every node inside or on the cage (NaN outside): what the scene shows
      for a selected vertex, like the other families' coordinates.
    * ``grid.point_data["face_coordinates"]`` : (n_points, F): the *face* coordinates
      ``psi_j`` (F = edges of a polygon, triangles in 3D; NaN outside). Saved with the
      field; no picture shows them.

    :meth:`weights` and :meth:`face_weights` evaluate the closed form *exactly* at the
    given points. ``phi`` alone does not reproduce linear functions:
    :meth:`diagnostics` checks ``phi C + psi n = p`` (the rest cage's normals).
    """

    family = "green"

    @classmethod
    def _from_grid(cls, cage: Cage, grid, level: int) -> "GreenField":
        return cls(cage, grid, level)

    def weights(self, points: ArrayLike) -> NDArray[np.float64]:
        """(M, N) float64: the vertex coordinates ``phi``; NaN rows outside the cage."""
        return self.green_weights(points)[0]

    def face_weights(self, points: ArrayLike) -> NDArray[np.float64]:
        """(M, F) float64: the face coordinates ``psi``; NaN rows outside the cage."""
        return self.green_weights(points)[1]

    def green_weights(
        self, points: ArrayLike
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(phi (M, N), psi (M, F)) in closed form; NaN rows outside the cage."""
        from .mean_value import contains_or_on

        p = self._points(points)
        vertex, face = _evaluate(self.cage, p)
        outside = ~contains_or_on(self.cage, p)
        vertex[outside] = np.nan
        face[outside] = np.nan
        return vertex, face

    def diagnostics(self, points: ArrayLike | None = None):
        """As :meth:`CoordinateField.diagnostics`, with linear reproduction measured by
        the whole Green deformation of the rest cage: ``|phi C + psi n - p|``."""
        from .field import Diagnostics

        if points is None:
            values = np.asarray(self.grid.point_data["coordinates"])
            faces = np.asarray(self.grid.point_data["face_coordinates"])
            keep = ~np.isnan(values[:, 0])
            pts = np.asarray(self.grid.points)[keep][:, : self.dim]
            values, faces = values[keep], faces[keep]
        else:
            pts = self._points(points)
            values, faces = self.green_weights(pts)
            keep = ~np.isnan(values[:, 0])
            pts, values, faces = pts[keep], values[keep], faces[keep]
        if len(values) == 0:
            return Diagnostics(0.0, 0.0, float("nan"), float("nan"), 0)
        pou = float(np.abs(values.sum(axis=1) - 1.0).max())
        reproduced = values @ self.cage.vertices + faces @ face_vectors(self.cage)
        lin = float(np.abs(reproduced - pts).max())
        return Diagnostics(pou, lin, float(values.min()), float(values.max()), len(values))


def green_field(
    cage: Cage | ArrayLike,
    *,
    level: int = DEFAULT_LEVEL,
    progress=None,
) -> GreenField:
    """Green coordinates of ``cage`` at the nodes of the standard grid.

    Parameters
    ----------
    cage : Cage or (N, 2) float
    level : int, keyword-only
        ``2**level`` cells along the longest side of the cage's bounding box, the grid
        :func:`hcvis.harmonic_field` uses at that level.
    progress : callable, keyword-only
        ``progress(fraction, stage)`` between blocks of nodes; it may raise
        :class:`hcvis.Cancelled` to stop.

    Returns
    -------
    GreenField

    Raises
    ------
    hcvis.ResourceError
        If the two coordinate arrays would not fit in memory (choose a lower level).
    """
    from ._engine.memory import check_field
    from .grid import check_level, make_grid
    from .mean_value import closed_form_labels

    if not isinstance(cage, Cage):
        cage = Cage(cage)
    level = check_level(level, cage.dim)
    grid = make_grid(cage, level)
    check_field(cage, level, itemsize=8, family="green")
    if progress is not None:
        progress(0.0, "finding where the cage cuts the grid")
    label, evaluate_at = closed_form_labels(cage, grid)
    n_points = int(grid.n_points)
    vertex = np.full((n_points, cage.n_vertices), np.nan)
    face = np.full((n_points, face_count(cage)), np.nan)
    nodes = np.flatnonzero(evaluate_at)
    points = np.asarray(grid.points)[nodes, : cage.dim]
    pairs_per_point = cage.n_vertices if cage.dim == 2 else 3 * face_count(cage)
    step = max(1, (4 * _CHUNK_2D) // max(pairs_per_point, 1))
    for lo in range(0, len(nodes), step):
        if progress is not None:
            progress(0.05 + 0.95 * lo / max(len(nodes), 1), "Green coordinates")
        block_vertex, block_face = _evaluate(cage, points[lo : lo + step])
        vertex[nodes[lo : lo + step]] = block_vertex
        face[nodes[lo : lo + step]] = block_face
    grid.point_data["coordinates"] = vertex
    grid.point_data["face_coordinates"] = face
    grid.point_data["label"] = label
    field = GreenField(cage, grid, level)
    if progress is not None:
        progress(1.0, "done")
    return field


# ----------------------------------------------------------------------------------
# binding a mesh (the Deformer's store for this family)
# ----------------------------------------------------------------------------------
# A call that moves at most INCREMENTAL_VERTICES vertices since the last one updates the
# last result from their columns and their faces' columns; every REFRESH_STEPS such
# updates a full product is made again, in blocks of PRODUCT_BLOCK points (the carried
# points' constants, hcvis._engine.carried, which the Deformer and painters use).


class GreenBinding:
    """Points bound to a cage by Green coordinates: deform them by moving the cage.

    Parameters
    ----------
    cage : Cage
        The rest cage.
    points : (M, dim) float
        Rest positions, inside the cage.
    vertex, face : (M, N), (M, F) float
        Their Green coordinates (:func:`green_coordinates`).

    The coordinates are kept as one (N + F, M) C-ordered array: a full deformation is
    one product ``[v'; s n'].T @ it``; a drag of one vertex updates the last result
    with that vertex's column and the columns of the faces around it (their normals and
    stretches change), one pass over the points each.
    """

    def __init__(self, cage: Cage, points: ArrayLike, vertex: ArrayLike, face: ArrayLike) -> None:
        self.cage = cage
        self.points = np.ascontiguousarray(points, dtype=np.float64)
        vertex = np.asarray(vertex, dtype=np.float64)
        face = np.asarray(face, dtype=np.float64)
        self.n_vertices = cage.n_vertices
        self._weights_t = np.ascontiguousarray(np.hstack([vertex, face]).T)
        self._weights_t.setflags(write=False)
        elements = _elements(cage, None)
        # the faces around each vertex (whose s_j n'_j change when it moves)
        self._faces_of: list[list[int]] = [[] for _ in range(cage.n_vertices)]
        for j, element in enumerate(elements):
            for i in element:
                self._faces_of[int(i)].append(j)
        self._last: tuple | None = None  # (moved, face vectors, positions, updates)
        self._out: NDArray[np.float64] | None = None

    @classmethod
    def at(cls, cage: Cage, points: ArrayLike) -> "GreenBinding":
        """Points ``points`` (P, dim) inside ``cage``, bound by their closed form; in 2D
        points just outside it take the inside values' continuation
        (:func:`hat_values_at_nearest`), so they stay by the cage when it moves."""
        points = cage.as_points(points)
        vertex, face = _evaluate(cage, points)
        if cage.dim == 2:  # points a rounding outside (a clipped overlay's rim): continued
            from .mean_value import contains_or_on

            outside = ~contains_or_on(cage, points)
            if outside.any():
                vertex[outside] += hat_values_at_nearest(cage, points[outside])
        return cls(cage, points, vertex, face)

    def place(self, moved: NDArray[np.float64]) -> NDArray[np.float64]:
        """(M, dim) float: the positions for cage vertices ``moved`` (N, dim), in an
        array kept and changed by later calls (the painters' carried points API)."""
        if self._out is None:
            self._out = np.empty_like(self.points)
        return self.deform(np.asarray(moved, dtype=np.float64), self._out)

    def forget(self) -> None:
        """Drop the kept positions: the next call makes a full product."""
        self._last = None

    @property
    def vertex_weights(self) -> NDArray[np.float64]:
        """(M, N) float, read-only view: ``phi`` of each point."""
        return self._weights_t[: self.n_vertices].T

    @property
    def face_weights(self) -> NDArray[np.float64]:
        """(M, F) float, read-only view: ``psi`` of each point."""
        return self._weights_t[self.n_vertices :].T

    def deform(self, moved: NDArray[np.float64], out: NDArray[np.float64]) -> NDArray[np.float64]:
        """Write the deformed points for checked ``moved`` (N, dim) vertices into ``out``
        (M, dim) and return it."""
        n = self.n_vertices
        last = self._last
        if last is not None:
            last_moved, last_vectors, positions, steps = last
            changed = np.flatnonzero(np.any(moved != last_moved, axis=1))
            if changed.size == 0:
                np.copyto(out, positions)
                return out
            if changed.size <= INCREMENTAL_VERTICES and steps < REFRESH_STEPS:
                vectors = last_vectors.copy()
                touched = sorted({j for i in changed for j in self._faces_of[int(i)]})
                vectors[touched] = _face_vectors(self.cage, moved, np.asarray(touched))
                for i in changed:
                    positions += np.outer(self._weights_t[i], moved[i] - last_moved[i])
                for j in touched:
                    positions += np.outer(self._weights_t[n + j], vectors[j] - last_vectors[j])
                self._last = (moved.copy(), vectors, positions, steps + 1)
                np.copyto(out, positions)
                return out
        vectors = face_vectors(self.cage, moved)
        right = np.ascontiguousarray(np.vstack([moved, vectors]).T)  # (dim, N + F)
        for start in range(0, self._weights_t.shape[1], PRODUCT_BLOCK):
            stop = start + PRODUCT_BLOCK
            out[start:stop] = (right @ self._weights_t[:, start:stop]).T
        self._last = (moved.copy(), vectors, out.copy(), 0)
        return out

