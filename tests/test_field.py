"""Harmonic coordinates in 2D: exact cases, properties, convergence, locality, files."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import hcvis
from hcvis._engine.polygon import contains
from hcvis._engine.solvers import cholmod_available

from reference import dense_solution
from polygons import simple_polygons
from shapes import horseshoe, points_near_edges, star, trefoil

#: The README: partition of unity and linear reproduction hold to rounding, about 1e-13,
#: and so do the exact cases (triangle, rectangle). Measured: at most 2e-15 on these cages
#: (unit-sized), so 1e-13 is the claim itself with a margin of 50 over what is seen.
TOL = 1e-13


def barycentric(points, triangle):
    a, b, c = np.asarray(triangle, dtype=float)
    m = np.column_stack([b - a, c - a])
    lam = np.linalg.solve(m, (points - a).T).T
    return np.column_stack([1 - lam.sum(axis=1), lam])


def sample_inside_and_near(cage, field, n, rng):
    """Random points inside the cage, a third of them within one cell of its edges."""
    lower, upper = cage.bounds
    p = rng.uniform(lower, upper, size=(4 * n, 2))
    near = np.concatenate(
        [
            points_near_edges(cage.vertices, 8, field.spacing * f, rng)
            for f in (1.0, 0.5, 1e-3, 1e-8)
        ]
    )
    p = np.concatenate([p, near])
    return p[contains(cage, p)]


# -- exact cases ---------------------------------------------------------------------
@pytest.mark.parametrize("level", [3, 5, 7])
def test_triangle_gives_barycentric_coordinates(level):
    rng = np.random.default_rng(level)
    triangle = np.array([[0.1, -0.2], [1.3, 0.15], [0.4, 0.9]])
    cage = hcvis.Cage(triangle)
    field = hcvis.harmonic_field(cage, level=level)
    p = sample_inside_and_near(cage, field, 500, rng)
    p = np.concatenate([p, triangle, (triangle + np.roll(triangle, -1, 0)) / 2])
    np.testing.assert_allclose(field.weights(p), barycentric(p, triangle), atol=TOL)


@pytest.mark.parametrize("level", [3, 5, 7])
def test_axis_aligned_rectangle_gives_bilinear_coordinates(level):
    # round coordinates: grid nodes lie exactly on the cage's edges and vertices
    rng = np.random.default_rng(level)
    x0, y0, w, h = -1.0, 0.5, 2.0, 1.0
    cage = hcvis.Cage([[x0, y0], [x0 + w, y0], [x0 + w, y0 + h], [x0, y0 + h]])
    field = hcvis.harmonic_field(cage, level=level)
    p = sample_inside_and_near(cage, field, 500, rng)
    u, v = (p[:, 0] - x0) / w, (p[:, 1] - y0) / h
    expected = np.column_stack([(1 - u) * (1 - v), u * (1 - v), u * v, (1 - u) * v])
    np.testing.assert_allclose(field.weights(p), expected, atol=TOL)
    # and on the grid nodes themselves, on the cage included
    nodes = np.asarray(field.grid.points)[:, :2]
    known = ~np.isnan(field.grid.point_data["coordinates"][:, 0])
    assert known.sum() == contains(cage, nodes).sum()


# -- properties on random polygons ------------------------------------------------------
@st.composite
def placed_polygons(draw):
    """A simple polygon (see polygons.py) scaled by 1e-3 to 1e3 and moved by up to ten
    times its size: nothing in hcvis may depend on the unit square."""
    v = np.asarray(draw(simple_polygons()), dtype=float)
    scale = 10.0 ** draw(st.floats(-3, 3))
    shift = np.array([draw(st.floats(-10, 10)), draw(st.floats(-10, 10))])
    return (v + shift) * scale


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(vertices=placed_polygons(), level=st.integers(4, 7), seed=st.integers(0, 2**16))
def test_coordinates_have_the_properties_on_random_polygons(vertices, level, seed):
    """Any simple polygon (most of them not star-shaped: untangled random walks, combs),
    anywhere and at any scale, levels 4 to 7; every one is robustly simple, so a refusal
    by Cage fails the test. Tolerances are the README's, relative to the cage's size and
    position (rounding of coordinates of that magnitude)."""
    cage = hcvis.Cage(vertices)
    rng = np.random.default_rng(seed)
    field = hcvis.harmonic_field(cage, level=level)
    lower, upper = cage.bounds
    size = float(np.max(np.abs(np.concatenate([lower, upper]))))
    p = sample_inside_and_near(cage, field, 200, rng)
    w = field.weights(p)
    assert not np.isnan(w).any()
    np.testing.assert_allclose(w.sum(axis=1), 1.0, atol=TOL)  # partition of unity
    np.testing.assert_allclose(w @ cage.vertices, p, atol=TOL * size)  # linear reproduction
    assert w.min() >= -1e-12 and w.max() <= 1 + 1e-12  # non-negativity
    # the solve itself, before the row correction: a float64 direct solve is ~1e-14 off
    # on ordinary cages; hypothesis found 1.0012e-12 on a cage with two vertices 1e-12
    # apart (conditioning), so 1e-10, still 10x inside the documented float64 bound
    # (CORRECTION_BOUNDS, 1e-9) and far below a planted 1e-4 noise (>= 1e-5)
    d = field.diagnostics()
    assert d.raw_partition_of_unity_error < 1e-10 and d.correction < 1e-10
    # interpolation: delta at the vertices, linear along every edge
    v = cage.vertices
    np.testing.assert_allclose(field.weights(v), np.eye(cage.n_vertices), atol=TOL)
    s = rng.random(cage.n_vertices)
    on_edges = (1 - s)[:, None] * v + s[:, None] * np.roll(v, -1, axis=0)
    expected = np.zeros((cage.n_vertices, cage.n_vertices))
    i = np.arange(cage.n_vertices)
    expected[i, i] = 1 - s
    expected[i, (i + 1) % cage.n_vertices] = s
    np.testing.assert_allclose(field.weights(on_edges), expected, atol=TOL)


def test_grid_nodes_have_the_properties_and_labels():
    cage = hcvis.Cage(star())
    field = hcvis.harmonic_field(cage, level=6)
    d = field.diagnostics()
    assert d.partition_of_unity_error < TOL and d.linear_reproduction_error < TOL
    assert d.min_coordinate >= -1e-12 and d.max_coordinate <= 1 + 1e-12
    label = field.grid.point_data["label"]
    values = field.grid.point_data["coordinates"]
    nodes = np.asarray(field.grid.points)[:, :2]
    inside = contains(cage, nodes)
    assert set(np.unique(label)) == {hcvis.LABEL_OUTSIDE, hcvis.LABEL_BOUNDARY, hcvis.LABEL_INSIDE}
    np.testing.assert_array_equal(label == hcvis.LABEL_OUTSIDE, ~inside)
    assert np.isnan(values[~inside]).all() and not np.isnan(values[inside]).any()
    # boundary-labelled nodes are within one cell of the cage; inside ones farther
    from hcvis._engine.polygon import point_edge_distance

    dist, _ = point_edge_distance(nodes, cage.vertices, np.roll(cage.vertices, -1, 0))
    dist = dist.min(axis=1)
    assert dist[label == hcvis.LABEL_BOUNDARY].max() <= field.spacing * (1 + 1e-9)
    assert dist[label == hcvis.LABEL_INSIDE].min() >= field.spacing * (1 - 1e-9) * 0.5


def test_grid_layout_follows_the_design():
    cage = hcvis.Cage([[0, 0], [3, 0], [3, 1], [0, 1]])
    field = hcvis.harmonic_field(cage, level=5)
    grid = field.grid
    assert grid.dimensions[2] == 1
    assert grid.spacing[0] == grid.spacing[1] == pytest.approx(3 / 32)
    lower = np.asarray(grid.origin[:2])
    upper = lower + (np.asarray(grid.dimensions[:2]) - 1) * grid.spacing[0]
    assert np.all(lower <= np.array([0, 0]) - 2 * grid.spacing[0] + 1e-12)
    assert np.all(upper >= np.array([3, 1]) + 2 * grid.spacing[0] - 1e-12)
    assert grid.point_data["coordinates"].shape == (grid.n_points, 4)
    # x-fastest order: reshaping with order="F" puts x on the first axis
    x = np.asarray(grid.points)[:, 0].reshape(grid.dimensions, order="F")
    assert np.all(np.diff(x[:, 0, 0]) > 0)


# -- convergence and locality ---------------------------------------------------------------
def test_convergence_is_second_order():
    """RMS error against a solve two levels finer falls by about 4 per level."""
    cage = hcvis.Cage(trefoil())
    rng = np.random.default_rng(0)
    p = rng.uniform(-1.3, 1.3, size=(6000, 2))
    p = p[contains(cage, p)]
    fields = {level: hcvis.harmonic_field(cage, level=level) for level in range(4, 10)}
    errors = []
    for level in range(4, 8):
        e = fields[level].weights(p) - fields[level + 2].weights(p)
        errors.append(np.sqrt(np.mean(e**2)))
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    assert np.all(ratios > 2.8), ratios
    assert 3.3 < np.exp(np.mean(np.log(ratios))) < 5.0, ratios


def test_interior_locality_on_a_horseshoe():
    """The tip of one arm barely influences the tip of the other, 1 apart in a line."""
    cage = hcvis.Cage(horseshoe(gap=0.1))
    field = hcvis.harmonic_field(cage, level=7)
    left_tip = 0
    right_arm_tip, left_arm_tip = [[0.5, 1.9]], [[-0.5, 1.9]]
    assert field.weights(right_arm_tip)[0, left_tip] < 1e-3
    assert field.weights(left_arm_tip)[0, left_tip] > 0.3


def test_a_slit_thinner_than_a_cell_separates_its_sides():
    gap = 0.01
    cage = hcvis.Cage(horseshoe(gap=gap))
    field = hcvis.harmonic_field(cage, level=4)
    assert field.spacing > 10 * gap
    w = field.weights([[gap, 1.0], [-gap, 1.0], [0.0, 1.0]])
    assert np.isnan(w[2]).all()  # in the slit: outside the cage
    assert w[0, 0] < 1e-2 * w[1, 0]  # the left tip's coordinate does not leak across
    fine = hcvis.harmonic_field(cage, level=6).weights([[gap, 1.0], [-gap, 1.0]])
    np.testing.assert_allclose(w[:2, 0], fine[:, 0], rtol=0.5, atol=1e-6)
    d = field.diagnostics(np.array([[gap, 0.5], [-gap, 1.5], [0.9 * gap, 1.0]]))
    assert d.partition_of_unity_error < TOL and d.linear_reproduction_error < TOL


# -- the API -----------------------------------------------------------------------------
def test_weights_of_points_outside_are_nan_rows_and_shapes_are_checked():
    field = hcvis.harmonic_field([[0, 0], [1, 0], [0, 1]], level=4)
    w = field.weights([[0.2, 0.2], [2.0, 2.0], [-5, 0.1], [0.6, 0.6]])
    assert w.shape == (4, 3)
    assert not np.isnan(w[0]).any() and np.isnan(w[1:]).all()
    # a z = 0 mesh may be passed as (M, 3)
    np.testing.assert_allclose(field.weights([[0.2, 0.2, 0.0]]), w[:1])
    with pytest.raises(hcvis.HcvisInputError, match="z != 0"):
        field.weights([[0.2, 0.2, 1.0]])
    with pytest.raises(hcvis.HcvisInputError, match="shape"):
        field.weights(np.zeros((3, 4)))
    assert field.weights(np.zeros((0, 2))).shape == (0, 3)


@pytest.mark.parametrize("level", [0, 15, 2.5, "8", True])
def test_bad_levels_are_refused(level):
    with pytest.raises(hcvis.HcvisInputError, match="level"):
        hcvis.harmonic_field([[0, 0], [1, 0], [0, 1]], level=level)


def test_save_and_load_round_trip(tmp_path):
    cage = hcvis.Cage(star(8))
    field = hcvis.harmonic_field(cage, level=5)
    path = tmp_path / "star.vti"
    field.save(path)
    loaded = hcvis.HarmonicField.load(path)
    assert isinstance(loaded, hcvis.HarmonicField) and loaded.level == 5
    assert loaded.cage == cage
    p = sample_inside_and_near(cage, field, 300, np.random.default_rng(3))
    np.testing.assert_array_equal(loaded.weights(p), field.weights(p))
    assert hcvis.CoordinateField.load(path).family == "harmonic"
    assert [f.name for f in tmp_path.iterdir()] == ["star.vti"]  # no temporary left


def test_load_refuses_what_is_not_a_field(tmp_path):
    with pytest.raises(hcvis.FileFormatError, match="no such file"):
        hcvis.HarmonicField.load(tmp_path / "missing.vti")
    garbage = tmp_path / "garbage.vti"
    garbage.write_bytes(b"\x00\x01 not xml at all")
    with pytest.raises(hcvis.FileFormatError, match="garbage.vti"):
        hcvis.HarmonicField.load(garbage)
    import pyvista as pv

    plain = tmp_path / "plain.vti"
    pv.ImageData(dimensions=(3, 3, 1)).save(plain)
    with pytest.raises(hcvis.FileFormatError, match="not an hcvis field"):
        hcvis.HarmonicField.load(plain)


def test_progress_is_reported_and_cancel_stops(tmp_path):
    seen = []
    hcvis.harmonic_field(star(), level=5, progress=lambda f, stage: seen.append(f))
    assert seen[0] == 0.0 and seen[-1] == 1.0 and seen == sorted(seen)

    def cancel(fraction, stage):
        if fraction > 0.1:
            raise hcvis.Cancelled()

    with pytest.raises(hcvis.Cancelled):
        hcvis.harmonic_field(star(), level=5, progress=cancel)


@pytest.mark.parametrize(
    "method",
    [
        "superlu",
        pytest.param("cholmod", marks=pytest.mark.skipif(
            not cholmod_available(),
            reason="CHOLMOD is not installed (scikit-sparse: pip install 'hcvis[fast]'), "
                   "so only SuperLU is compared with the dense solve")),
    ],
)
def test_solvers_agree_with_an_independent_dense_solve(method):
    cage = hcvis.Cage(star())
    unknown, expected = dense_solution(cage, 6)
    assert len(unknown) > 1000
    field = hcvis.harmonic_field(cage, level=6, solver=method)
    np.testing.assert_allclose(field.node_values(unknown), expected, rtol=0, atol=1e-13)


def test_saved_files_get_the_usual_permissions(tmp_path):
    import os
    import stat

    field = hcvis.harmonic_field([[0, 0], [1, 0], [0, 1]], level=3)
    field.save(tmp_path / "f.vti")
    umask = os.umask(0)
    os.umask(umask)
    mode = stat.S_IMODE(os.stat(tmp_path / "f.vti").st_mode)
    assert mode == 0o666 & ~umask


def test_a_level_too_large_for_memory_is_refused_before_it_starts(monkeypatch):
    import hcvis._engine.memory as memory

    monkeypatch.setattr(memory, "available_bytes", lambda: 50_000_000)
    cage = hcvis.Cage(star())
    with pytest.raises(hcvis.ResourceError, match=r"level 9 needs about .* use level \d or lower"):
        hcvis.harmonic_field(cage, level=9)
    hcvis.harmonic_field(cage, level=5)  # a small one still works


def test_non_finite_points_are_refused_with_their_index():
    field = hcvis.harmonic_field([[0, 0], [1, 0], [0, 1]], level=3)
    with pytest.raises(hcvis.HcvisInputError, match="point 1 has a non-finite coordinate"):
        field.weights([[0.2, 0.2], [np.nan, 0.1]])


def test_a_vertex_a_subnormal_away_from_a_grid_line_gives_no_numeric_warning():
    # found by the random-polygon test: an edge of slope 2e-313 overflowed a division
    # in the 2D geometry (a RuntimeWarning, an error under this suite's filterwarnings)
    cage = hcvis.Cage([[0.0, 0.0], [0.0, 1.0], [1.0, 1.0], [1.0, 2.2250738585e-313]])
    field = hcvis.harmonic_field(cage, level=4)
    p = np.array([[0.5, 0.5], [0.999, 0.001], [0.25, 1e-300]])
    u, v = p[:, 0], p[:, 1]
    bilinear = np.column_stack([(1 - u) * (1 - v), (1 - u) * v, u * v, u * (1 - v)])
    np.testing.assert_allclose(field.weights(p), bilinear, rtol=0, atol=TOL)
