"""3D cages: validation (each CageError case) and the geometry backend (hcvis._engine.surface).

The backend's promises checked here: labels agree with the winding number at every
node, also when nodes lie exactly on faces, edges and vertices (cages with round
coordinates); every arm between an inside and an outside node carries an odd number of
crossings and every other arm an even number; reported crossings and on-cage nodes lie
on the cage at the barycentric point reported.
"""

from __future__ import annotations

import numpy as np
import pytest
import pyvista as pv

import hcvis
from hcvis import Cage, CageError
from hcvis._engine.surface import (
    ON_CAGE_TOLERANCE,
    contains,
    first_crossing,
    rasterize,
)
from hcvis._checks.surface import segment_triangle_hits, validate_surface
from hcvis.field import make_grid

from shapes import TET_F, TET_V


def icosphere(nsub: int = 2) -> Cage:
    s = pv.Icosphere(nsub=nsub)
    return Cage(s.points, s.regular_faces)


def cube(half: float = 1.0) -> Cage:
    c = pv.Cube(x_length=2 * half, y_length=2 * half, z_length=2 * half).triangulate().clean()
    return Cage(c.points, c.regular_faces)


def prism(polygon, z0: float, z1: float, fan_from: int = 0) -> Cage:
    """Extrude a counter-clockwise polygon (N, 2) from z0 to z1 (caps fanned from a vertex
    that sees the whole polygon)."""
    poly = np.asarray(polygon, dtype=float)
    n = len(poly)
    v = np.r_[np.c_[poly, np.full(n, z0)], np.c_[poly, np.full(n, z1)]]
    order = [(fan_from + i) % n for i in range(n)]
    fan = [(order[0], order[i], order[i + 1]) for i in range(1, n - 1)]
    faces = [(a, c, b) for a, b, c in fan] + [(a + n, b + n, c + n) for a, b, c in fan]
    for i in range(n):
        j = (i + 1) % n
        faces += [(i, j, j + n), (i, j + n, i + n)]
    return Cage(v, faces)


L_SHAPE = [[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2]]  # reflex vertex 3 sees all


def l_prism() -> Cage:
    return prism(L_SHAPE, 0.0, 1.0, fan_from=3)


# ----------------------------------------------------------------------------------
# validation
# ----------------------------------------------------------------------------------


def test_tetrahedron_is_accepted_and_kept_outward():
    cage = Cage(TET_V, TET_F)
    assert cage.dim == 3 and cage.n_vertices == 4 and len(cage.faces) == 4
    assert not cage.flipped
    np.testing.assert_array_equal(cage.faces, TET_F)


def signed_volume(cage: Cage) -> float:
    v, f = cage.vertices, cage.faces
    return float(np.einsum("ij,ij->i", v[f[:, 0]], np.cross(v[f[:, 1]], v[f[:, 2]])).sum() / 6)


def test_inward_surface_is_flipped_not_refused():
    cage = Cage(TET_V, TET_F[:, ::-1])
    assert cage.flipped
    assert signed_volume(cage) == pytest.approx(1 / 6)
    sphere = pv.Icosphere(nsub=1)
    inward = Cage(sphere.points, sphere.regular_faces[:, ::-1])
    assert inward.flipped and signed_volume(inward) > 0


def test_quads_and_vtk_connectivity_are_triangulated():
    box = pv.Cube().clean()  # six quads, VTK padded connectivity
    cage = Cage(box.points, box.faces)
    assert cage.faces.shape == (12, 3)
    assert signed_volume(cage) == pytest.approx(1.0)
    cage2 = Cage(box.points, box.regular_faces)  # (6, 4)
    np.testing.assert_array_equal(np.sort(cage.faces, axis=1), np.sort(cage2.faces, axis=1))


def test_open_surface_names_a_boundary_edge():
    sphere = pv.Icosphere(nsub=1)
    faces = sphere.regular_faces[1:]
    with pytest.raises(CageError, match=r"not closed: edge \(\d+, \d+\) belongs to one triangle only"):
        Cage(sphere.points, faces)


def test_non_manifold_edge_names_the_edge_and_faces():
    # two tetrahedra sharing the edge (0, 1): four triangles meet along it
    v = np.array([[0, 0, 0], [1, 0, 0], [0.5, 1, 0], [0.5, 0.5, 1],
                  [0.5, -1, 0], [0.5, -0.5, -1]], dtype=float)
    f = [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3],
         [0, 4, 1], [0, 1, 5], [0, 5, 4], [1, 4, 5]]
    # orient the second tetrahedron outward too
    cage_faces = np.array(f)
    with pytest.raises(CageError, match=r"edge \(0, 1\) is shared by 4 triangles \(faces "):
        validate_surface(v, cage_faces)


def test_pinched_vertex_is_refused():
    # two tetrahedra touching at vertex 0 only
    v = np.r_[TET_V, -TET_V[1:]]
    f = np.r_[TET_F, [[0, 5, 4], [0, 4, 6], [0, 6, 5], [4, 5, 6]]]
    with pytest.raises(CageError, match=r"not manifold at vertex 0"):
        Cage(v, f)


def test_separate_pieces_are_refused():
    v = np.r_[TET_V, TET_V + 5]
    f = np.r_[TET_F, TET_F + 4]
    with pytest.raises(CageError, match=r"2 separate pieces"):
        Cage(v, f)


def test_inconsistent_orientation_names_two_neighbouring_faces():
    sphere = pv.Icosphere(nsub=1)
    faces = sphere.regular_faces.copy()
    faces[7] = faces[7, ::-1]
    with pytest.raises(CageError, match=r"not consistently oriented: neighbouring faces (7 and \d+|\d+ and 7)"):
        Cage(sphere.points, faces)


def test_degenerate_triangles_are_refused():
    with pytest.raises(CageError, match=r"face 2 \(vertices 0, 3, 3\) is degenerate: it uses a vertex twice"):
        Cage(TET_V, [[0, 2, 1], [0, 1, 3], [0, 3, 3], [1, 2, 3]])
    # a fifth vertex on the edge (0, 1): triangle (0, 4, 1) has zero area
    v = np.r_[TET_V, [[0.5, 0, 0]]]
    f = [[0, 2, 4], [4, 2, 1], [0, 4, 3], [4, 1, 3], [0, 3, 2], [1, 2, 3], [0, 4, 1]]
    with pytest.raises(CageError, match=r"face 6 \(vertices 0, 4, 1\) is degenerate: its area is zero"):
        validate_surface(v, f)


def test_non_finite_vertex_is_refused():
    v = TET_V.copy()
    v[2, 1] = np.nan
    with pytest.raises(CageError, match=r"cage vertex 2 has a non-finite coordinate"):
        Cage(v, TET_F)


@pytest.mark.parametrize(
    "faces, message",
    [
        ([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 4]], r"face 3 uses vertex index 4, but the cage has vertices 0\.\.3"),
        ([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, -1]], r"face 3 uses vertex index -1"),
        ([[0, 2], [0, 1], [0, 3], [1, 2]], r"shape \(F, 3\)"),
        ([[0, 2, 1.5], [0, 1, 3], [0, 3, 2], [1, 2, 3]], r"whole-number"),
        ([[0, 2, 1], [0, 1, 3]], r"at least 4 vertices and 4 triangles"),
        ("abc", r"integer vertex indices"),
    ],
)
def test_bad_face_arrays(faces, message):
    with pytest.raises(CageError, match=message):
        Cage(TET_V, faces)


def test_self_intersecting_surface_is_refused():
    # the north pole of an icosphere pushed through its south side
    sphere = pv.Icosphere(nsub=1)
    v = np.asarray(sphere.points).copy()
    v[np.argmax(v[:, 2])] = [0.0, 0.0, -1.5]
    with pytest.raises(CageError, match=r"intersects itself: edge \(\d+, \d+\) passes through face \d+"):
        Cage(v, sphere.regular_faces)
    # a concave but valid cage (the dented cube) is accepted
    box = pv.Cube(x_length=2, y_length=2, z_length=2).triangulate().subdivide(1).clean()
    w = np.asarray(box.points).copy()
    w[np.flatnonzero(np.all(np.isclose(w, [0, 0, 1]), axis=1))[0]] = [0, 0, -0.9]
    assert Cage(w, box.regular_faces).n_vertices == len(w)


def test_unused_vertex_is_refused():
    with pytest.raises(CageError, match=r"cage vertex 4 .* is used by no face"):
        Cage(np.r_[TET_V, [[3, 3, 3]]], TET_F)


def test_repeated_triangle_is_refused():
    f = np.r_[TET_F, TET_F[:1]]
    with pytest.raises(CageError, match=r"faces 0 and 4 are the same triangle"):
        Cage(TET_V, f)


# ----------------------------------------------------------------------------------
# rasterize
# ----------------------------------------------------------------------------------


def grid_of(cage: Cage, level: int):
    g = make_grid(cage, level)
    return g, np.asarray(g.origin), float(g.spacing[0]), np.asarray(g.dimensions)


def check_consistency(cage: Cage, ras, grid) -> None:
    """Labels vs winding numbers, arm crossing parity, crossings on the cage."""
    pts = np.asarray(grid.points)
    dims = np.asarray(grid.dimensions)
    h = float(grid.spacing[0])
    assert not np.any(ras.inside & ras.on_cage)
    known = ras.inside | ras.on_cage
    np.testing.assert_array_equal(known, contains(cage, pts, tol=ON_CAGE_TOLERANCE * h))
    ijk = np.stack(np.unravel_index(np.arange(len(pts)), tuple(dims), order="F"), axis=1)
    strides = [1, dims[0], dims[0] * dims[1]]
    outside = ~known
    for axis in range(3):
        lower = np.flatnonzero(ijk[:, axis] < dims[axis] - 1)
        upper = lower + strides[axis]
        sel = ras.arm_axis == axis
        count = np.bincount(ras.arm_node[sel], minlength=len(pts))[lower]
        mixed = (ras.inside[lower] & outside[upper]) | (outside[lower] & ras.inside[upper])
        same = (ras.inside[lower] & ras.inside[upper]) | (outside[lower] & outside[upper])
        assert np.all(count[mixed] % 2 == 1), f"axis {axis}: in/out arm without a crossing"
        assert np.all(count[same] % 2 == 0), f"axis {axis}: odd crossings on a same-side arm"
    assert np.all((ras.arm_t > 0) & (ras.arm_t < 1))
    v = cage.vertices
    p = pts[ras.arm_node].copy()
    p[np.arange(len(p)), ras.arm_axis] += h * ras.arm_t
    q = np.einsum("kd,kdj->kj", ras.arm_weights, v[ras.arm_ids])
    np.testing.assert_allclose(p, q, atol=1e-12 * h + 1e-14)
    assert np.all(ras.arm_weights >= 0)
    np.testing.assert_allclose(ras.arm_weights.sum(axis=1), 1.0)
    on = np.flatnonzero(ras.on_cage)
    assert ras.on_cage_ids.shape == (on.size, 3)
    q_on = np.einsum("kd,kdj->kj", ras.on_cage_weights, v[ras.on_cage_ids])
    np.testing.assert_allclose(pts[on], q_on, atol=1e-9 * h)
    # every reported triangle is a face of the cage
    faces = {tuple(sorted(f)) for f in cage.faces.tolist()}
    assert {tuple(sorted(f)) for f in ras.arm_ids.tolist()} <= faces


@pytest.mark.parametrize("level", [3, 4, 5])
def test_icosphere_rasterization_is_consistent(level):
    cage = icosphere(2)
    grid, origin, h, dims = grid_of(cage, level)
    ras = rasterize(cage, origin, h, dims)
    assert ras.inside.sum() > 0 and ras.arm_t.size > 0
    check_consistency(cage, ras, grid)


@pytest.mark.parametrize("level", [3, 4, 5])
def test_cube_with_nodes_on_faces_edges_and_vertices(level):
    cage = cube(1.0)  # [-1, 1]^3 : with 2**level cells nodes land exactly on the cube
    grid, origin, h, dims = grid_of(cage, level)
    ras = rasterize(cage, origin, h, dims)
    pts = np.asarray(grid.points)
    linf = np.abs(pts).max(axis=1)
    np.testing.assert_array_equal(ras.on_cage, np.isclose(linf, 1.0, atol=1e-12))
    np.testing.assert_array_equal(ras.inside, linf < 1 - 1e-12)
    assert ras.arm_t.size == 0  # every crossing is at a node
    assert ras.on_cage.sum() == (2**level + 1) ** 3 - (2**level - 1) ** 3
    check_consistency(cage, ras, grid)


@pytest.mark.parametrize("level", [3, 5])
def test_concave_l_prism_with_round_coordinates(level):
    cage = l_prism()
    grid, origin, h, dims = grid_of(cage, level)
    ras = rasterize(cage, origin, h, dims)
    x, y, z = np.asarray(grid.points).T
    eps = 1e-12
    in_l = ((x > eps) & (x < 2 - eps) & (y > eps) & (y < 1 - eps)) | (
        (x > eps) & (x < 1 - eps) & (y > eps) & (y < 2 - eps)
    )
    in_l |= (x > eps) & (x < 1 - eps) & (np.abs(y - 1) < eps)  # the inner seam
    strictly = in_l & (z > eps) & (z < 1 - eps)
    np.testing.assert_array_equal(ras.inside, strictly)
    check_consistency(cage, ras, grid)


def test_shifted_rotated_cube_with_a_dent():
    # a concave cage in general position: the cube with its top centre pushed down
    box = pv.Cube(x_length=2, y_length=2, z_length=2).triangulate().subdivide(1).clean()
    v = np.asarray(box.points).copy()
    top_centre = np.flatnonzero(np.all(np.isclose(v, [0, 0, 1]), axis=1))
    assert top_centre.size == 1
    v[top_centre] = [0, 0, -0.5]
    rot = pv.transformations.axis_angle_rotation([1, 2, 3], 25)[:3, :3]
    cage = Cage(v @ rot.T + [0.3, -0.2, 0.1], box.regular_faces)
    grid, origin, h, dims = grid_of(cage, 4)
    ras = rasterize(cage, origin, h, dims)
    check_consistency(cage, ras, grid)


def test_cut_cells_hold_the_cage_vertices():
    cage = icosphere(1)
    grid, origin, h, dims = grid_of(cage, 4)
    ras = rasterize(cage, origin, h, dims)
    cells = np.floor((cage.vertices - origin) / h).astype(int)
    flat = cells[:, 0] + (dims[0] - 1) * (cells[:, 1] + (dims[1] - 1) * cells[:, 2])
    assert set(flat.tolist()) <= set(ras.cut_cells.tolist())
    assert ras.cut_cells.max() < np.prod(dims - 1)


# ----------------------------------------------------------------------------------
# first_crossing, contains
# ----------------------------------------------------------------------------------


def test_first_crossing_from_the_inside_out():
    cage = icosphere(2)
    rng = np.random.default_rng(3)
    d = rng.normal(size=(200, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    starts = 0.2 * rng.uniform(-1, 1, size=(200, 3))
    ends = starts + 3 * d
    t, ids, w = first_crossing(cage, starts, ends)
    assert np.all(np.isfinite(t)) and np.all((t > 0) & (t < 1))
    hit = starts + t[:, None] * (ends - starts)
    np.testing.assert_allclose(hit, np.einsum("kd,kdj->kj", w, cage.vertices[ids]), atol=1e-12)
    # the hit is on the sphere's polyhedron: between the inscribed and the circumscribed radius
    r = np.linalg.norm(hit, axis=1)
    assert np.all((r > 0.9) & (r <= 1 + 1e-12))
    # segments that stop short, and a start on the cage
    t2, _, _ = first_crossing(cage, starts, starts + 0.1 * d)
    assert np.all(np.isinf(t2))
    t3, ids3, w3 = first_crossing(cage, cage.vertices[:5], cage.vertices[:5] * 0.5)
    np.testing.assert_array_equal(t3, 0.0)
    np.testing.assert_allclose(np.einsum("kd,kdj->kj", w3, cage.vertices[ids3]), cage.vertices[:5], atol=1e-12)


def test_contains_counts_the_surface_as_inside():
    cage = cube(1.0)
    on = np.array([[1, 0.3, -0.2], [1, 1, 0.5], [1, 1, 1], [0, -1, 0]], dtype=float)
    assert contains(cage, on).all()
    assert not contains(cage, on * (1 + 1e-6)).any()
    assert contains(cage, on * (1 - 1e-6)).all()
    rng = np.random.default_rng(0)
    p = rng.uniform(-1.5, 1.5, size=(3000, 3))
    np.testing.assert_array_equal(contains(cage, p), np.abs(p).max(axis=1) <= 1)


def test_contains_concave():
    cage = l_prism()
    p = np.array([[0.5, 0.5, 0.5], [1.5, 1.5, 0.5], [1.5, 0.5, 0.5], [0.5, 1.5, 0.5], [0.5, 0.5, 1.5]])
    np.testing.assert_array_equal(contains(cage, p), [True, False, True, True, False])


def test_harmonic_field_accepts_a_3d_cage_api():
    field = hcvis.harmonic_field(Cage(TET_V, TET_F), level=3)
    assert field.dim == 3
    assert tuple(field.grid.dimensions)[2] > 1


def test_the_one_segment_triangle_test_finds_where_a_segment_meets_a_triangle():
    corner = np.zeros((4, 3))
    e1 = np.tile([1.0, 0.0, 0.0], (4, 1))
    e2 = np.tile([0.0, 1.0, 0.0], (4, 1))
    starts = np.array([[0.25, 0.25, -1.0], [0.25, 0.25, 0.5], [0.9, 0.9, -1.0], [0.5, 0.0, -1.0]])
    directions = np.tile([0.0, 0.0, 2.0], (4, 1))  # through z = 0 at t = 0.5 (the first)
    hit, u, w, t = segment_triangle_hits(starts, directions, corner, e1, e2, slack=1e-12, t_slack=0.0)
    # through the face; starting above it; beside it (u + w = 1.8); on its edge (w = 0)
    np.testing.assert_array_equal(hit, [True, False, False, True])
    np.testing.assert_allclose([u[0], w[0], t[0]], [0.25, 0.25, 0.5])
    np.testing.assert_allclose([u[3], w[3], t[3]], [0.5, 0.0, 0.5])
