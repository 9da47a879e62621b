"""Green coordinates (Lipman, Levin & Cohen-Or 2008): the closed form against a direct
quadrature of Green's integrals written here, reproduction of the rest cage, invariance
under similarities (and not under other affine maps), conformality in 2D, and accuracy
close to the cage."""

from __future__ import annotations

import math

import numpy as np
import pytest

import hcvis
from hcvis.green import (
    NEAR_CAGE_DISTANCE,
    face_count,
    face_vectors,
    green_coordinates,
    green_deform,
    stretch_factors,
)

from shapes import dented_cube, horseshoe, icosphere, l_prism, star

#: Reproduction and similarity: the closed form is exact up to rounding (measured about
#: 5e-16 of the cage's size at these points).
REPRODUCTION_TOL = 1e-12
SIMILARITY_TOL = 1e-10

HORSESHOE = np.array(
    [[0, 0], [3, 0], [3, 3], [2, 3], [2, 1], [1, 1], [1, 3], [0, 3]], dtype=float
)


# ----------------------------------------------------------------------------------
# helpers written for the tests (no hcvis code)
# ----------------------------------------------------------------------------------
def inside_polygon(vertices: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Even-odd ray crossing, plain numpy."""
    x, y = points[:, 0, None], points[:, 1, None]
    x0, y0 = vertices[:, 0], vertices[:, 1]
    x1, y1 = np.roll(x0, -1), np.roll(y0, -1)
    crosses = (y0 > y) != (y1 > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        at = x0 + (y - y0) * (x1 - x0) / (y1 - y0)
    return (np.sum(crosses & (x < at), axis=1) % 2) == 1


def polygon_distance(vertices: np.ndarray, points: np.ndarray) -> np.ndarray:
    a, b = vertices, np.roll(vertices, -1, axis=0)
    d = b - a
    t = np.clip(np.einsum("mnk,nk->mn", points[:, None] - a, d) / np.sum(d * d, axis=1), 0, 1)
    closest = a + t[..., None] * d
    return np.linalg.norm(points[:, None] - closest, axis=2).min(axis=1)


def inside_2d(vertices: np.ndarray, count: int, seed: int = 0, clearance: float = 0.0):
    rng = np.random.default_rng(seed)
    lower, upper = vertices.min(axis=0), vertices.max(axis=0)
    pts = rng.uniform(lower, upper, size=(count * 8 + 400, 2))
    keep = inside_polygon(vertices, pts)
    if clearance:
        keep &= polygon_distance(vertices, pts) >= clearance
    return pts[keep][:count]


def inside_3d(cage: hcvis.Cage, count: int, seed: int = 0, clearance: float = 0.0):
    """Random points inside a closed triangle surface by the winding number (the sum of
    solid angles by l'Huilier's theorem, not the formula the library uses)."""
    rng = np.random.default_rng(seed)
    lower, upper = cage.bounds
    pts = rng.uniform(lower, upper, size=(count * 6 + 3000, 3))
    v, f = cage.vertices, cage.faces
    total = np.zeros(len(pts))
    for face in f:
        p = v[face][None] - pts[:, None]  # (M, 3, 3)
        lengths = [np.linalg.norm(p[:, (k + 1) % 3] - p[:, (k + 2) % 3], axis=1) for k in range(3)]
        ang = []
        u = p / np.linalg.norm(p, axis=2, keepdims=True)
        for k in range(3):
            ang.append(2 * np.arcsin(np.clip(np.linalg.norm(u[:, (k + 1) % 3] - u[:, (k + 2) % 3], axis=1) / 2, 0, 1)))
        s = sum(ang) / 2
        t = np.tan(s / 2) * np.tan((s - ang[0]) / 2) * np.tan((s - ang[1]) / 2) * np.tan((s - ang[2]) / 2)
        excess = 4 * np.arctan(np.sqrt(np.maximum(t, 0)))
        sign = np.sign(np.einsum("mk,mk->m", p[:, 0], np.cross(p[:, 1], p[:, 2])))
        total += sign * excess
        del lengths
    keep = total > 2 * np.pi
    if clearance:
        keep &= _surface_distance(cage, pts) >= clearance
    return pts[keep][:count]


def _surface_distance(cage: hcvis.Cage, pts: np.ndarray) -> np.ndarray:
    """Distance to the nearest vertex, edge midpoint sample or face sample (a lower
    bound on the true distance is not needed here: it only thins the random points)."""
    v, f = cage.vertices, cage.faces
    bary = np.array([[a, b, 1 - a - b] for a in np.linspace(0, 1, 9) for b in np.linspace(0, 1, 9)
                     if a + b <= 1 + 1e-12])
    samples = np.einsum("sk,fkd->fsd", bary, v[f]).reshape(-1, 3)
    d = np.full(len(pts), np.inf)
    for lo in range(0, len(samples), 2000):
        d = np.minimum(d, np.linalg.norm(pts[:, None] - samples[None, lo:lo + 2000], axis=2).min(axis=1))
    return d


_GAUSS_X, _GAUSS_W = np.polynomial.legendre.leggauss(48)
_GAUSS_X = 0.5 * (_GAUSS_X + 1.0)
_GAUSS_W = 0.5 * _GAUSS_W


def quadrature_2d(vertices: np.ndarray, point) -> tuple[np.ndarray, np.ndarray]:
    """phi_i = integral of Gamma_i dG/dn, psi_j = -integral of G, G = log(r) / 2 pi:
    Gauss-Legendre on 16 pieces of every edge, outward normals from the signed area."""
    n = len(vertices)
    area = 0.5 * sum(vertices[i, 0] * vertices[(i + 1) % n, 1] - vertices[(i + 1) % n, 0] * vertices[i, 1]
                     for i in range(n))
    phi, psi = np.zeros(n), np.zeros(n)
    eta = np.asarray(point, dtype=float)
    pieces = 16
    t = ((np.arange(pieces)[:, None] + _GAUSS_X[None, :]) / pieces).ravel()
    wt = np.tile(_GAUSS_W, pieces) / pieces
    for j in range(n):
        v1, v2 = vertices[j], vertices[(j + 1) % n]
        e = v2 - v1
        length = math.hypot(*e)
        normal = np.array([e[1], -e[0]]) / length * (1 if area > 0 else -1)
        xi = v1 + t[:, None] * e
        r = xi - eta
        r2 = np.sum(r * r, axis=1)
        dgdn = (r @ normal) / r2 / (2 * math.pi)
        phi[j] += np.sum(wt * (1 - t) * dgdn) * length
        phi[(j + 1) % n] += np.sum(wt * t * dgdn) * length
        psi[j] = -np.sum(wt * np.log(r2) / (4 * math.pi)) * length
    return phi, psi


def quadrature_3d(cage: hcvis.Cage, point) -> tuple[np.ndarray, np.ndarray]:
    """The same integrals over triangles, G = -1 / (4 pi r): each triangle split in 16,
    each piece by a Duffy map of the square with 48 x 48 Gauss-Legendre nodes."""
    v, f = cage.vertices, cage.faces
    eta = np.asarray(point, dtype=float)
    phi, psi = np.zeros(len(v)), np.zeros(len(f))
    u, w = np.meshgrid(_GAUSS_X, _GAUSS_X, indexing="ij")
    weight = np.outer(_GAUSS_W, _GAUSS_W) * u
    # barycentric (1 - u, u (1 - w), u w) on a piece; pieces by 4-way splits, twice
    pieces = [np.eye(3)]
    for _ in range(2):
        split = []
        for b in pieces:
            m01, m12, m20 = (b[0] + b[1]) / 2, (b[1] + b[2]) / 2, (b[2] + b[0]) / 2
            split += [np.array([b[0], m01, m20]), np.array([m01, b[1], m12]),
                      np.array([m20, m12, b[2]]), np.array([m12, m20, m01])]
        pieces = split
    local = np.stack([1 - u, u * (1 - w), u * w], axis=-1).reshape(-1, 3)
    for j, face in enumerate(f):
        corners = v[face]
        normal = np.cross(corners[1] - corners[0], corners[2] - corners[0])
        area2 = np.linalg.norm(normal)
        normal /= area2
        for piece in pieces:  # rows: barycentric coordinates of the piece's corners
            bary = local @ piece  # (Q, 3) barycentric in the face
            xi = bary @ corners
            r = xi - eta
            dist = np.linalg.norm(r, axis=1)
            jac = area2 / 16  # twice the piece's area
            wq = weight.ravel() * jac
            dgdn = (r @ normal) / dist**3 / (4 * math.pi)
            for k in range(3):
                phi[face[k]] += np.sum(wq * bary[:, k] * dgdn)
            psi[j] += np.sum(wq / dist) / (4 * math.pi)
    return phi, psi


def rotation_3d(seed: int) -> np.ndarray:
    q, r = np.linalg.qr(np.random.default_rng(seed).normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    return q if np.linalg.det(q) > 0 else -q


def cages_3d():
    return {"icosphere": icosphere(2), "l_prism": l_prism(), "dented": dented_cube()}


# ----------------------------------------------------------------------------------
# against the quadrature
# ----------------------------------------------------------------------------------
@pytest.mark.parametrize("vertices", [HORSESHOE, star(7)[::-1] * 1.3 + [0.2, -0.1]],
                         ids=["horseshoe", "clockwise_star"])
def test_2d_closed_form_matches_a_quadrature_of_greens_integrals(vertices):
    cage = hcvis.Cage(vertices)
    points = inside_2d(vertices, 5, seed=3, clearance=0.05 * np.ptp(vertices, axis=0).max())
    assert len(points) == 5
    phi, psi = green_coordinates(cage, points)
    for m, point in enumerate(points):
        ref_phi, ref_psi = quadrature_2d(vertices, point)
        np.testing.assert_allclose(phi[m], ref_phi, atol=1e-10)
        np.testing.assert_allclose(psi[m], ref_psi, atol=1e-10)


@pytest.mark.parametrize("name", ["icosphere_1", "l_prism", "dented"])
def test_3d_closed_form_matches_a_quadrature_of_greens_integrals(name):
    cage = {"icosphere_1": icosphere(1), "l_prism": l_prism(), "dented": dented_cube()}[name]
    points = inside_3d(cage, 3, seed=5, clearance=0.15 * np.ptp(cage.vertices, axis=0).max())
    assert len(points) == 3
    phi, psi = green_coordinates(cage, points)
    for m, point in enumerate(points):
        ref_phi, ref_psi = quadrature_3d(cage, point)
        np.testing.assert_allclose(phi[m], ref_phi, atol=1e-8)
        np.testing.assert_allclose(psi[m], ref_psi, atol=1e-8)


# ----------------------------------------------------------------------------------
# reproduction of the rest cage
# ----------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "vertices", [HORSESHOE, horseshoe(), star(16), star(7)[::-1] + [10.0, -3.0]],
    ids=["square_horseshoe", "round_horseshoe", "star", "clockwise_far_star"],
)
def test_2d_rest_cage_reproduces_every_point(vertices):
    cage = hcvis.Cage(vertices)
    points = inside_2d(vertices, 400, seed=1)
    phi, psi = green_coordinates(cage, points)
    size = np.ptp(vertices, axis=0).max()
    np.testing.assert_allclose(phi.sum(axis=1), 1.0, atol=1e-12)
    error = np.abs(green_deform(cage, phi, psi, vertices) - points).max()
    assert error <= REPRODUCTION_TOL * size
    # the vertex terms alone do not reproduce the point: the face terms matter
    assert np.abs(phi @ cage.vertices - points).max() > 1e-3 * size


@pytest.mark.parametrize("name", ["icosphere", "l_prism", "dented"])
def test_3d_rest_cage_reproduces_every_point(name):
    cage = cages_3d()[name]
    points = inside_3d(cage, 300, seed=2)
    phi, psi = green_coordinates(cage, points)
    size = np.ptp(cage.vertices, axis=0).max()
    np.testing.assert_allclose(phi.sum(axis=1), 1.0, atol=1e-12)
    assert np.abs(green_deform(cage, phi, psi, cage.vertices) - points).max() <= REPRODUCTION_TOL * size
    assert np.abs(phi @ cage.vertices - points).max() > 1e-3 * size


def _near_2d(vertices, distance):
    """Points ``distance`` inside every edge (at 0.3 of it) and every vertex (on the
    bisector)."""
    edge = np.roll(vertices, -1, axis=0) - vertices
    area = 0.5 * np.sum(vertices[:, 0] * np.roll(vertices[:, 1], -1) - np.roll(vertices[:, 0], -1) * vertices[:, 1])
    normal = np.c_[edge[:, 1], -edge[:, 0]] * np.sign(area)
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    bisector = -(normal + np.roll(normal, 1, axis=0))
    bisector /= np.linalg.norm(bisector, axis=1, keepdims=True)
    return np.r_[vertices + 0.3 * edge - distance * normal, vertices + distance * bisector]


@pytest.mark.parametrize("distance", [1e-3, 1e-6, 1e-9, 1e-12])
def test_2d_reproduction_holds_close_to_edges_and_vertices(distance):
    vertices = HORSESHOE * 0.77 + 0.13  # size 2.31, no round coordinates
    size = 2.31
    points = _near_2d(vertices, distance * size)
    cage = hcvis.Cage(vertices)
    phi, psi = green_coordinates(cage, points)
    assert np.abs(green_deform(cage, phi, psi, vertices) - points).max() <= 1e-13 * size


def test_2d_points_on_the_cage_are_evaluated_just_inside():
    vertices = HORSESHOE * 0.77 + 0.13
    cage = hcvis.Cage(vertices)
    on = np.r_[vertices, vertices + 0.5 * (np.roll(vertices, -1, axis=0) - vertices)]
    phi, psi = green_coordinates(cage, on)
    assert np.isfinite(phi).all() and np.isfinite(psi).all()
    np.testing.assert_allclose(phi.sum(axis=1), 1.0, atol=1e-12)  # the inside value
    shift = np.abs(green_deform(cage, phi, psi, vertices) - on).max()
    assert shift <= 1.5 * NEAR_CAGE_DISTANCE[2] * 2.31


def _near_3d(cage, distance):
    v, f = cage.vertices, cage.faces
    normal = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    vertex_normal = np.zeros_like(v)
    for k in range(3):
        np.add.at(vertex_normal, f[:, k], normal)
    vertex_normal /= np.linalg.norm(vertex_normal, axis=1, keepdims=True)
    centre = v[f].mean(axis=1)
    # each edge once, moved along the sum of its two faces' normals (the bisector: inside
    # for any dihedral angle)
    edge_normal: dict[tuple[int, int], np.ndarray] = {}
    for j, face in enumerate(f):
        for k in range(3):
            key = tuple(sorted((int(face[k]), int(face[(k + 1) % 3]))))
            edge_normal[key] = edge_normal.get(key, 0.0) + normal[j]
    ends = np.array(list(edge_normal))
    bisector = np.array(list(edge_normal.values()))
    bisector /= np.linalg.norm(bisector, axis=1, keepdims=True)
    edge_point = 0.6 * v[ends[:, 0]] + 0.4 * v[ends[:, 1]]
    return {
        "face": centre - distance * normal,
        "edge": edge_point - distance * bisector,
        "vertex": v - distance * vertex_normal,
    }


#: Measured reproduction error, relative to the cage's size, by distance to the cage,
#: over the icosphere (162 vertices), the dented cube and the L prism (largest of the
#: three): face middles stay at rounding level (6e-16); next to edges and vertices the
#: error grows about as 2e-17 / distance: 1.4e-13 at 1e-4, 2.9e-12 at 1e-5, 2.0e-11 at
#: 1e-6, 2.1e-10 at 1e-7. Closer than NEAR_CAGE_DISTANCE[3] = 1e-8 points are evaluated
#: that far inside (next test).
NEAR_3D_TOL = {1e-2: 1e-13, 1e-4: 1e-12, 1e-6: 1e-10, 1e-7: 1e-9}


@pytest.mark.parametrize("distance", sorted(NEAR_3D_TOL, reverse=True))
def test_3d_reproduction_close_to_faces_edges_and_vertices(distance):
    for cage in (icosphere(2), dented_cube(), l_prism()):
        size = np.ptp(cage.vertices, axis=0).max()
        for kind, points in _near_3d(cage, distance * size).items():
            phi, psi = green_coordinates(cage, points)
            error = np.abs(green_deform(cage, phi, psi, cage.vertices) - points).max() / size
            tol = 1e-13 if kind == "face" else NEAR_3D_TOL[distance]
            assert error <= tol, (kind, error)


def test_3d_points_on_the_cage_are_evaluated_just_inside():
    cage = l_prism()  # round coordinates: on faces, edges and vertices exactly
    v, f = cage.vertices, cage.faces
    on = np.r_[v, v[f].mean(axis=1), 0.5 * (v[f[:, 0]] + v[f[:, 1]])]
    phi, psi = green_coordinates(cage, on)
    assert np.isfinite(phi).all() and np.isfinite(psi).all()
    # measured: sums within 3e-9 of 1, points reproduced to 1.0e-8 of the size (2)
    np.testing.assert_allclose(phi.sum(axis=1), 1.0, atol=1e-8)
    shift = np.abs(green_deform(cage, phi, psi, v) - on).max()
    assert shift <= 1.5 * NEAR_CAGE_DISTANCE[3] * 2


# ----------------------------------------------------------------------------------
# similarity invariance, and its failure for other affine maps
# ----------------------------------------------------------------------------------
def test_2d_similarity_moves_every_point_by_the_similarity():
    vertices = horseshoe()
    cage = hcvis.Cage(vertices)
    points = inside_2d(vertices, 300, seed=4)
    phi, psi = green_coordinates(cage, points)
    angle, scale, shift = 0.7, 2.3, np.array([5.0, -1.5])
    rot = np.array([[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]])
    moved = scale * vertices @ rot.T + shift
    expected = scale * points @ rot.T + shift
    assert np.abs(green_deform(cage, phi, psi, moved) - expected).max() <= SIMILARITY_TOL
    np.testing.assert_allclose(stretch_factors(cage, moved), scale, rtol=1e-13)


def test_2d_general_affine_map_is_not_followed():
    vertices = horseshoe()
    cage = hcvis.Cage(vertices)
    points = inside_2d(vertices, 300, seed=4)
    phi, psi = green_coordinates(cage, points)
    shear = np.array([[1.0, 0.6], [0.0, 1.0]])
    moved = vertices @ shear.T
    error = np.abs(green_deform(cage, phi, psi, moved) - points @ shear.T).max()
    assert error > 0.05  # measured 0.37: Green coordinates keep shapes, so they resist shear


def test_3d_similarity_moves_every_point_by_the_similarity():
    for cage in (icosphere(2), dented_cube()):
        points = inside_3d(cage, 200, seed=6)
        phi, psi = green_coordinates(cage, points)
        rot, scale, shift = rotation_3d(1), 0.37, np.array([1.0, -2.0, 0.5])
        moved = scale * cage.vertices @ rot.T + shift
        expected = scale * points @ rot.T + shift
        assert np.abs(green_deform(cage, phi, psi, moved) - expected).max() <= SIMILARITY_TOL
        np.testing.assert_allclose(stretch_factors(cage, moved), scale, rtol=1e-12)


def test_3d_general_affine_map_is_not_followed():
    cage = dented_cube()
    points = inside_3d(cage, 200, seed=6)
    phi, psi = green_coordinates(cage, points)
    stretch = np.diag([1.8, 1.0, 0.6])
    moved = cage.vertices @ stretch.T
    error = np.abs(green_deform(cage, phi, psi, moved) - points @ stretch.T).max()
    assert error > 0.05  # measured 0.36


# ----------------------------------------------------------------------------------
# conformality in 2D
# ----------------------------------------------------------------------------------
def _bent_horseshoe():
    vertices = horseshoe()
    moved = vertices.copy()
    right = vertices[:, 0] > 0.2
    angle = -0.5  # bend the right arm outward about (0.5, 0)
    rot = np.array([[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]])
    moved[right] = (vertices[right] - [0.5, 0.0]) @ rot.T + [0.5, 0.0]
    moved[0] += [-0.3, 0.2]
    return vertices, moved


def _jacobians(cage, moved, points, face_vectors_moved, step=1e-5):
    jac = np.empty((len(points), 2, 2))
    for axis in range(2):
        offset = np.zeros(2)
        offset[axis] = step
        ends = []
        for sign in (1, -1):
            phi, psi = green_coordinates(cage, points + sign * offset)
            ends.append(phi @ moved + psi @ face_vectors_moved)
        jac[:, :, axis] = (ends[0] - ends[1]) / (2 * step)
    return jac


def _conformality_defect(jac):
    """|J - nearest similarity| / |J|: a similarity has J = [[a, -b], [b, a]]."""
    a, b, c, d = jac[:, 0, 0], jac[:, 0, 1], jac[:, 1, 0], jac[:, 1, 1]
    return np.hypot(a - d, b + c) / np.sqrt(a * a + b * b + c * c + d * d)


def test_2d_deformation_is_conformal_at_every_point():
    vertices, moved = _bent_horseshoe()
    cage = hcvis.Cage(vertices)
    points = inside_2d(vertices, 200, seed=7, clearance=0.02)
    jac = _jacobians(cage, moved, points, face_vectors(cage, moved))
    # central differences of step 1e-5: truncation ~1e-10 relative, rounding ~1e-11
    assert _conformality_defect(jac).max() <= 1e-6
    # and the map really bends: the Jacobians are far from one rotation
    assert np.ptp(np.arctan2(jac[:, 1, 0], jac[:, 0, 0])) > 0.3


def test_2d_without_the_stretch_factors_the_map_is_not_conformal():
    vertices, moved = _bent_horseshoe()
    moved = moved * 1.4  # stretched edges: s_j != 1
    cage = hcvis.Cage(vertices)
    points = inside_2d(vertices, 200, seed=7, clearance=0.02)
    unit = face_vectors(cage, moved) / stretch_factors(cage, moved)[:, None]
    assert _conformality_defect(_jacobians(cage, moved, points, unit)).max() > 1e-2


def test_face_count_and_stretch_of_the_rest_cage():
    cage2 = hcvis.Cage(HORSESHOE)
    assert face_count(cage2) == 8
    np.testing.assert_allclose(stretch_factors(cage2, HORSESHOE), 1.0)
    cage3 = dented_cube()
    assert face_count(cage3) == len(cage3.faces)
    np.testing.assert_allclose(stretch_factors(cage3, cage3.vertices), 1.0, rtol=1e-13)
    # unit outward normals of the rest cage
    n = face_vectors(cage3)
    np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1.0)


def test_collapsed_moved_face_is_refused_with_a_clear_message():
    cage = hcvis.Cage(HORSESHOE)
    moved = HORSESHOE.copy()
    moved[1] = moved[0]
    with pytest.raises(hcvis.HcvisInputError, match="edge 0 has collapsed"):
        face_vectors(cage, moved)
