"""Mean value coordinates: closed form against an independent evaluation, the
properties every coordinate family must have, the negative values in concave cages
(that harmonic coordinates do not have), and the field (grid, labels, files)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import hcvis
from hcvis._engine.polygon import contains
from hcvis.mean_value import MeanValueField, mean_value_coordinates, mean_value_field

from polygons import simple_polygons

#: hcvis.mean_value: partition of unity and linear reproduction hold to rounding, about
#: 1e-13 of the cage's size (these cages are about 2 across); measured about 1e-15.
TOL = 1e-13
#: Points within 1e-12 of the cage's size of it take the boundary values (docs/families.md),
#: so there linear reproduction is off by up to that distance: tested at 4e-12 (2e-12
#: of a cage 2 across; these are 1-2.6 across); measured at most 1.7e-12.
NEAR_CAGE_TOL = 4e-12

# A horseshoe (U open at the top): strongly concave, two reflex vertices (4 and 5).
HORSESHOE = np.array(
    [[0, 0], [3, 0], [3, 3], [2, 3], [2, 1], [1, 1], [1, 3], [0, 3]], dtype=float
)
# A five-pointed star, clockwise, with coordinates that are not round.
_angles = np.pi / 2 - np.arange(10) * np.pi / 5
STAR = np.c_[np.cos(_angles), np.sin(_angles)] * np.where(np.arange(10) % 2, 0.45, 1.3)[:, None]
STAR = STAR + [0.137, -0.071]


def floater_by_loops(vertices: np.ndarray, point: tuple[float, float]) -> list[float]:
    """Floater's tan(alpha/2) weights, written out with plain loops and math.atan2.

    Independent of the implementation: angles come from atan2 of cross and dot
    products, not from the half-angle identities the library uses.
    """
    n = len(vertices)
    px, py = point
    s = [(float(x) - px, float(y) - py) for x, y in vertices]
    r = [math.hypot(sx, sy) for sx, sy in s]
    alpha = []
    for i in range(n):
        (ax, ay), (bx, by) = s[i], s[(i + 1) % n]
        alpha.append(math.atan2(ax * by - ay * bx, ax * bx + ay * by))
    w = [(math.tan(alpha[i - 1] / 2) + math.tan(alpha[i] / 2)) / r[i] for i in range(n)]
    total = sum(w)
    return [x / total for x in w]


def random_inside(cage: hcvis.Cage, count: int, seed: int = 0) -> np.ndarray:
    from hcvis._engine.polygon import contains

    rng = np.random.default_rng(seed)
    lower, upper = cage.bounds
    pts = lower + rng.random((4 * count, 2)) * (upper - lower)
    return pts[contains(cage, pts)][:count]


def near_cage_points(vertices: np.ndarray, distances, seed: int = 1) -> np.ndarray:
    """Points at the given distances from every edge (both sides) and every vertex."""
    rng = np.random.default_rng(seed)
    n = len(vertices)
    out = []
    for i in range(n):
        a, b = vertices[i], vertices[(i + 1) % n]
        e = b - a
        normal = np.array([-e[1], e[0]]) / np.linalg.norm(e)
        for t in rng.random(6):
            for d in distances:
                out.append(a + t * e + d * normal)
                out.append(a + t * e - d * normal)
        for d in distances:
            direction = rng.normal(size=(4, 2))
            direction /= np.linalg.norm(direction, axis=1, keepdims=True)
            out.extend(a + d * direction)
    return np.array(out)


# -- the closed form -----------------------------------------------------------------
@pytest.mark.parametrize(
    "point",
    [(0.5, 2.5), (2.5, 2.9), (1.5, 0.5), (0.2, 0.1), (2.95, 1.7), (1.01, 0.99)],
)
def test_horseshoe_matches_floater_formula_written_out(point):
    expected = floater_by_loops(HORSESHOE, point)
    got = mean_value_coordinates(hcvis.Cage(HORSESHOE), [point])[0]
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12)


@pytest.mark.parametrize("point", [(0.1, 0.2), (0.9, -0.3), (-0.4, 0.05), (0.137, -0.071)])
def test_clockwise_star_matches_floater_formula_written_out(point):
    expected = floater_by_loops(STAR, point)
    got = mean_value_coordinates(hcvis.Cage(STAR), [point])[0]
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12)


def test_outside_points_follow_the_same_formula():
    # the closed form is defined outside too (the field API masks it with NaN)
    point = (4.0, 1.5)
    got = mean_value_coordinates(hcvis.Cage(HORSESHOE), [point])[0]
    np.testing.assert_allclose(got, floater_by_loops(HORSESHOE, point), atol=1e-12)


def test_triangle_gives_barycentric_coordinates_everywhere():
    tri = np.array([[0.2, -0.1], [1.7, 0.3], [0.4, 1.9]])
    rng = np.random.default_rng(3)
    bary = rng.normal(size=(200, 3))
    bary[:, 2] = 1.0 - bary[:, 0] - bary[:, 1]  # inside and outside
    got = mean_value_coordinates(hcvis.Cage(tri), bary @ tri)
    np.testing.assert_allclose(got, bary, atol=1e-11)


@pytest.mark.parametrize("vertices", [HORSESHOE, STAR], ids=["horseshoe", "star"])
def test_partition_of_unity_and_linear_reproduction_inside(vertices):
    cage = hcvis.Cage(vertices)
    pts = random_inside(cage, 500)
    w = mean_value_coordinates(cage, pts)
    assert np.abs(w.sum(axis=1) - 1).max() <= TOL
    assert np.abs(w @ vertices - pts).max() <= TOL


@pytest.mark.parametrize("vertices", [HORSESHOE, STAR], ids=["horseshoe", "star"])
def test_partition_of_unity_and_linear_reproduction_close_to_the_cage(vertices):
    cage = hcvis.Cage(vertices)
    pts = near_cage_points(vertices, [1e-6, 1e-9, 1e-12, 1e-14, 0.0])
    w = mean_value_coordinates(cage, pts)
    assert np.isfinite(w).all()
    assert np.abs(w.sum(axis=1) - 1).max() <= NEAR_CAGE_TOL
    assert np.abs(w @ vertices - pts).max() <= NEAR_CAGE_TOL


def test_points_on_the_cage_get_the_boundary_values():
    cage = hcvis.Cage(HORSESHOE)
    w = mean_value_coordinates(cage, HORSESHOE)  # every vertex
    np.testing.assert_array_equal(w, np.eye(len(HORSESHOE)))
    # a quarter of the way along edge 4 -> 5 (the top of the notch)
    p = 0.75 * HORSESHOE[4] + 0.25 * HORSESHOE[5]
    w = mean_value_coordinates(cage, [p])[0]
    expected = np.zeros(len(HORSESHOE))
    expected[4], expected[5] = 0.75, 0.25
    np.testing.assert_allclose(w, expected, atol=1e-15)


@settings(max_examples=40, deadline=None)
@given(vertices=simple_polygons(), seed=st.integers(0, 2**16))
def test_random_simple_polygons_reproduce_linear_functions(vertices, seed):
    """Any simple polygon (most not star-shaped); a refusal by Cage fails the test."""
    cage = hcvis.Cage(vertices)
    rng = np.random.default_rng(seed)
    lower, upper = cage.bounds
    pts = rng.uniform(lower, upper, size=(200, 2))
    pts = pts[contains(cage, pts)]
    assert len(pts) > 0
    w = mean_value_coordinates(cage, pts)
    assert np.abs(w.sum(axis=1) - 1).max() <= TOL
    assert np.abs(w @ cage.vertices - pts).max() <= TOL


def test_bad_points_are_refused_with_a_clear_message():
    cage = hcvis.Cage(HORSESHOE)
    with pytest.raises(hcvis.HcvisInputError, match="shape"):
        mean_value_coordinates(cage, np.zeros((3, 4)))
    with pytest.raises(hcvis.HcvisInputError, match="z != 0"):
        mean_value_coordinates(cage, [[1.0, 1.0, 0.5]])
    with pytest.raises(hcvis.HcvisInputError, match="non-finite"):
        mean_value_coordinates(cage, [[1.0, np.nan]])


# -- concave cages: the reason hcvis uses harmonic coordinates ------------------------
# In the left arm of the horseshoe the coordinates of the right arm's inner vertices
# (3 and 4) are negative: dragging vertex 4 right pulls these points left.
LEFT_ARM = np.array([[0.5, 2.5], [0.5, 2.0], [0.3, 2.8], [0.7, 1.6]])


def test_concave_cage_has_negative_mean_value_coordinates_where_harmonic_has_none():
    cage = hcvis.Cage(HORSESHOE)
    mvc = mean_value_coordinates(cage, LEFT_ARM)
    assert (mvc[:, 3] < -0.01).all() and (mvc[:, 4] < -0.01).all()
    assert mvc.min() < -0.03
    harmonic = hcvis.harmonic_field(cage, level=6).weights(LEFT_ARM)
    assert harmonic.min() >= -1e-12
    np.testing.assert_allclose(harmonic.sum(axis=1), 1.0, atol=1e-9)


def test_moving_a_handle_right_moves_a_left_arm_point_left():
    cage = hcvis.Cage(HORSESHOE)
    moved = HORSESHOE.copy()
    moved[4, 0] += 1.0  # drag the inner corner of the right arm to the right
    p = LEFT_ARM[:1]
    mvc_new = mean_value_coordinates(cage, p) @ moved
    harmonic_new = hcvis.harmonic_field(cage, level=6).weights(p) @ moved
    assert mvc_new[0, 0] < p[0, 0] - 0.01  # against the handle
    assert harmonic_new[0, 0] >= p[0, 0] - 1e-12  # never against it


# -- the field ------------------------------------------------------------------------
@pytest.fixture(scope="module")
def horseshoe_field() -> MeanValueField:
    return mean_value_field(hcvis.Cage(HORSESHOE), level=5)


def test_field_nodes_hold_the_closed_form_inside_and_nan_outside(horseshoe_field):
    grid = horseshoe_field.grid
    values = grid.point_data["coordinates"]
    assert values.shape == (grid.n_points, len(HORSESHOE))
    inside = ~np.isnan(values[:, 0])
    assert np.isnan(values[~inside]).all()
    pts = np.asarray(grid.points)[inside, :2]
    np.testing.assert_allclose(values[inside], mean_value_coordinates(horseshoe_field.cage, pts),
                               atol=1e-14)
    assert grid.field_data["family"][0] == "mean-value"
    assert horseshoe_field.family == "mean-value"


def test_field_agrees_with_the_harmonic_grid_on_inside_and_labels(horseshoe_field):
    harmonic = hcvis.harmonic_field(horseshoe_field.cage, level=5)
    assert harmonic.grid.dimensions == horseshoe_field.grid.dimensions
    np.testing.assert_array_equal(
        np.isnan(harmonic.grid.point_data["coordinates"][:, 0]),
        np.isnan(horseshoe_field.grid.point_data["coordinates"][:, 0]),
    )
    np.testing.assert_array_equal(
        harmonic.grid.point_data["label"], horseshoe_field.grid.point_data["label"]
    )
    labels = set(np.unique(horseshoe_field.grid.point_data["label"]).tolist())
    assert labels == {hcvis.LABEL_OUTSIDE, hcvis.LABEL_BOUNDARY, hcvis.LABEL_INSIDE}


def test_field_weights_are_exact_and_nan_outside(horseshoe_field):
    pts = np.array([[0.5, 2.5], [1.5, 2.0], [3.5, 1.0], [1.2345, 0.3]])  # 2nd, 3rd outside
    w = horseshoe_field.weights(pts)
    assert np.isnan(w[1]).all() and np.isnan(w[2]).all()
    np.testing.assert_allclose(w[[0, 3]], mean_value_coordinates(horseshoe_field.cage, pts[[0, 3]]),
                               atol=0)
    np.testing.assert_array_equal(horseshoe_field.inside(pts), [True, False, False, True])
    # points of a z = 0 mesh and points on the cage
    w3 = horseshoe_field.weights(np.c_[HORSESHOE, np.zeros(len(HORSESHOE))])
    np.testing.assert_array_equal(w3, np.eye(len(HORSESHOE)))


def test_field_diagnostics_show_the_negative_minimum(horseshoe_field):
    diag = horseshoe_field.diagnostics()
    assert diag.partition_of_unity_error <= 1e-12
    assert diag.linear_reproduction_error <= 1e-12
    assert diag.min_coordinate < -0.03
    assert 0.0 < horseshoe_field.negative_fraction() < 1.0
    assert horseshoe_field.negative_fraction(0) < horseshoe_field.negative_fraction()


def test_coordinate_field_dispatches_on_family():
    field = hcvis.coordinate_field(HORSESHOE, family="mean-value", level=4)
    assert isinstance(field, MeanValueField)
    with pytest.raises(hcvis.HcvisInputError, match="unknown coordinate family"):
        hcvis.coordinate_field(HORSESHOE, family="cubic-mean", level=4)


def test_save_and_load_round_trip(tmp_path, horseshoe_field):
    path = tmp_path / "mvc.vti"
    horseshoe_field.save(path)
    for loader in (hcvis.CoordinateField.load, MeanValueField.load):
        loaded = loader(path)
        assert isinstance(loaded, MeanValueField)
        assert loaded.cage == horseshoe_field.cage
        assert loaded.level == horseshoe_field.level
        np.testing.assert_array_equal(
            loaded.grid.point_data["coordinates"], horseshoe_field.grid.point_data["coordinates"]
        )
        np.testing.assert_array_equal(
            loaded.grid.point_data["label"], horseshoe_field.grid.point_data["label"]
        )
        np.testing.assert_array_equal(loaded.weights(LEFT_ARM), horseshoe_field.weights(LEFT_ARM))
    with pytest.raises(hcvis.FileFormatError, match="not a 'harmonic'"):
        hcvis.HarmonicField.load(path)


def test_progress_is_reported_and_can_cancel():
    stages = []
    mean_value_field(HORSESHOE, level=4, progress=lambda f, s: stages.append((f, s)))
    fractions = [f for f, _ in stages]
    assert fractions[0] == 0.0 and fractions[-1] == 1.0
    assert fractions == sorted(fractions)

    def cancel(fraction, stage):
        if fraction > 0.0:
            raise hcvis.Cancelled

    with pytest.raises(hcvis.Cancelled):
        mean_value_field(HORSESHOE, level=4, progress=cancel)


def test_too_fine_a_grid_is_refused_before_allocating(monkeypatch):
    from hcvis._engine import memory as _memory

    # against what is available (here 1 GB), not a fixed cap
    monkeypatch.setattr(_memory, "available_bytes", lambda: 1_000_000_000)
    with pytest.raises(hcvis.ResourceError, match=r"only 1\.0 GB are available: use level \d+ or lower"):
        mean_value_field(HORSESHOE, level=14)


# -- 3D ---------------------------------------------------------------------------------
def _surface_cage(mesh) -> hcvis.Cage:
    return hcvis.Cage(np.asarray(mesh.points, dtype=float), mesh.regular_faces)


def _near_faces(cage: hcvis.Cage, distances, seed: int = 2) -> np.ndarray:
    """Points at the given distances inside every face (and near an edge of each)."""
    rng = np.random.default_rng(seed)
    v, out = cage.vertices, []
    for face in cage.faces:
        a, b, c = v[face]
        normal = np.cross(b - a, c - a)
        normal /= np.linalg.norm(normal)  # outward
        for d in distances:
            for bary in rng.dirichlet([1, 1, 1], size=3):
                out.append(bary @ v[face] - d * normal)
            out.append(a + rng.random() * (b - a) - d * normal)
    for vertex in v:
        for d in distances:
            out.append(vertex + d * (v.mean(axis=0) - vertex) / np.linalg.norm(v.mean(axis=0) - vertex))
    return np.array(out)


def test_tetrahedron_gives_barycentric_coordinates():
    import pyvista as pv

    tet = np.array([[0.1, 0.0, -0.2], [1.3, 0.2, 0.0], [0.2, 1.1, 0.1], [0.3, 0.2, 1.4]])
    faces = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    cage = _surface_cage(pv.PolyData.from_regular_faces(tet, faces))
    bary = np.random.default_rng(4).dirichlet([1, 1, 1, 1], size=300)
    got = mean_value_coordinates(cage, bary @ tet)
    np.testing.assert_allclose(got, bary, atol=1e-12)


@pytest.mark.parametrize("shape", ["cube", "icosphere"])
def test_3d_partition_of_unity_and_linear_reproduction(shape):
    import pyvista as pv

    mesh = pv.Cube().triangulate() if shape == "cube" else pv.Icosphere(nsub=2, radius=1.3)
    cage = _surface_cage(mesh)
    rng = np.random.default_rng(5)
    pts = np.r_[(rng.random((300, 3)) - 0.5) * 0.8, _near_faces(cage, [1e-3, 1e-6, 1e-9, 1e-13, 0])]
    w = mean_value_coordinates(cage, pts)
    assert np.isfinite(w).all()
    assert np.abs(w.sum(axis=1) - 1).max() <= NEAR_CAGE_TOL
    assert np.abs(w @ cage.vertices - pts).max() <= NEAR_CAGE_TOL
    # convex cage: mean value coordinates are non-negative inside (Floater et al. 2005)
    assert w.min() >= -1e-12


def test_3d_vertex_and_face_points_get_boundary_values():
    import pyvista as pv

    cage = _surface_cage(pv.Icosphere(nsub=1))
    np.testing.assert_allclose(mean_value_coordinates(cage, cage.vertices),
                               np.eye(cage.n_vertices), atol=0)
    face = cage.faces[7]
    bary = np.array([0.2, 0.3, 0.5])
    w = mean_value_coordinates(cage, [bary @ cage.vertices[face]])[0]
    expected = np.zeros(cage.n_vertices)
    expected[face] = bary
    np.testing.assert_allclose(w, expected, atol=1e-12)


def test_3d_field_save_load_round_trip(tmp_path):
    import pyvista as pv

    cage = _surface_cage(pv.Icosphere(nsub=1))
    field = mean_value_field(cage, level=3)
    values = field.grid.point_data["coordinates"]
    inside = ~np.isnan(values[:, 0])
    assert inside.sum() > 0 and (~inside).sum() > 0
    assert np.abs(values[inside].sum(axis=1) - 1).max() <= 1e-12
    field.save(tmp_path / "mvc3.vti")
    loaded = hcvis.CoordinateField.load(tmp_path / "mvc3.vti")
    assert isinstance(loaded, MeanValueField) and loaded.dim == 3
    np.testing.assert_array_equal(loaded.grid.point_data["coordinates"], values)


def ju_by_loops(vertices: np.ndarray, faces: np.ndarray, point) -> list[float]:
    """Ju, Schaefer & Warren's (2005) pseudocode, with plain loops and the math module.

    Independent of the implementation (which uses the mean-vector form): angles by
    arcsin of chord lengths, the c_i / s_i spherical-trigonometry weights.
    """
    x = [float(c) for c in point]
    n = len(vertices)
    d, u = [], []
    for p in vertices:
        diff = [float(p[k]) - x[k] for k in range(3)]
        length = math.sqrt(sum(c * c for c in diff))
        d.append(length)
        u.append([c / length for c in diff])
    total = [0.0] * n
    for face in faces:
        ids = [int(i) for i in face]
        uu = [u[i] for i in ids]
        theta = []
        for k in range(3):
            a, b = uu[(k + 1) % 3], uu[(k - 1) % 3]
            chord = math.sqrt(sum((a[j] - b[j]) ** 2 for j in range(3)))
            theta.append(2.0 * math.asin(min(chord / 2.0, 1.0)))
        h = sum(theta) / 2.0
        u0, u1, u2 = uu
        det = (u0[0] * (u1[1] * u2[2] - u1[2] * u2[1]) - u0[1] * (u1[0] * u2[2] - u1[2] * u2[0])
               + u0[2] * (u1[0] * u2[1] - u1[1] * u2[0]))
        c = [2.0 * math.sin(h) * math.sin(h - theta[k])
             / (math.sin(theta[(k + 1) % 3]) * math.sin(theta[(k - 1) % 3])) - 1.0
             for k in range(3)]
        s = [math.copysign(math.sqrt(max(0.0, 1.0 - ck * ck)), det) for ck in c]
        if any(abs(sk) <= 1e-12 for sk in s):
            continue
        for k in range(3):
            w = (theta[k] - c[(k + 1) % 3] * theta[(k - 1) % 3] - c[(k - 1) % 3] * theta[(k + 1) % 3])
            w /= d[ids[k]] * math.sin(theta[(k + 1) % 3]) * s[(k - 1) % 3]
            total[ids[k]] += w
    norm = sum(total)
    return [t / norm for t in total]


def dented_box() -> hcvis.Cage:
    """A box whose top is pushed down in the middle: concave, with coplanar faces."""
    import pyvista as pv

    box = pv.Box(level=2).triangulate().clean()
    points = np.asarray(box.points).copy()
    top = np.isclose(points[:, 2], 1.0) & (np.abs(points[:, 0]) < 0.6) & (np.abs(points[:, 1]) < 0.6)
    points[top, 2] = -0.2
    return _surface_cage(pv.PolyData.from_regular_faces(points, box.regular_faces))


@pytest.mark.parametrize("point", [(0.1, -0.2, -0.5), (-0.7, 0.6, 0.8), (0.05, 0.02, -0.9)])
def test_3d_matches_ju_schaefer_warren_pseudocode(point):
    cage = dented_box()
    expected = ju_by_loops(cage.vertices, cage.faces, point)
    got = mean_value_coordinates(cage, [point])[0]
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-10)


def test_3d_concave_cage_has_negative_values_and_stays_exact_near_faces():
    cage = dented_box()
    beside_the_dent = np.array([[0.8, 0.8, 0.9], [-0.8, 0.0, 0.5]])  # inside; the dent's
    # vertices reach below them
    pts = np.r_[_near_faces(cage, [1e-3, 1e-6, 1e-9, 1e-11, 0]), beside_the_dent]
    w = mean_value_coordinates(cage, pts)
    assert np.abs(w.sum(axis=1) - 1).max() <= NEAR_CAGE_TOL
    assert np.abs(w @ cage.vertices - pts).max() <= NEAR_CAGE_TOL
    mvc = mean_value_coordinates(cage, beside_the_dent)
    assert (mvc.min(axis=1) < -1e-3).all()  # mean value coordinates go negative in 3D too
    harmonic = hcvis.harmonic_field(cage, level=4).weights(beside_the_dent)
    assert harmonic.min() >= -1e-12  # harmonic coordinates do not, at the same points
    np.testing.assert_allclose(harmonic.sum(axis=1), 1.0, atol=1e-9)
