"""Deformer: bind once, deform by moving the cage; identities to 1e-14 of the cage's size."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import pyvista as pv

import hcvis
import hcvis.examples
from hcvis.deform import Deformer

LEVEL = 6
#: The README: the identities (an affine map of the cage moves every point by it; one
#: vertex moved by v moves p by h_i(p) v; the dense product) hold to about 1e-14 times
#: the cage's size. Tested at that figure, in units of the moved cage's size (and never
#: less than 1e-14 absolute); measured at most 5e-16 of the size (4.4e-15 for a cage 8.5
#: across), a margin of 20.
IDENTITY_TOL = 1e-14


def assert_identity(got, expected):
    """``got`` equals ``expected`` to IDENTITY_TOL times the size of ``expected``."""
    expected = np.asarray(expected)
    size = max(1.0, float(np.ptp(expected, axis=0).max())) if len(expected) else 1.0
    np.testing.assert_allclose(got, expected, rtol=0, atol=IDENTITY_TOL * size)


@pytest.fixture(scope="module")
def figure():
    return hcvis.examples.load("figure")


@pytest.fixture(scope="module")
def figure_field(figure):
    return hcvis.harmonic_field(figure.cage, level=LEVEL)


@pytest.fixture(scope="module")
def figure_points(figure):
    """The mesh points plus points close to the cage (in cells the cage cuts)."""
    rng = np.random.default_rng(7)
    cage = figure.cage.vertices
    nxt = np.roll(cage, -1, axis=0)
    t = rng.uniform(0, 1, (400, 1))
    k = rng.integers(0, len(cage), 400)
    on_edges = cage[k] * (1 - t) + nxt[k] * t
    centre = cage.mean(axis=0)
    near = on_edges + 0.004 * (centre - on_edges) / np.linalg.norm(centre - on_edges, axis=1)[:, None]
    from hcvis._engine.polygon import contains

    near = near[contains(figure.cage, near)]
    return np.vstack([np.asarray(figure.mesh.points)[:, :2], near, cage])


@pytest.fixture(scope="module")
def bound(figure_field, figure_points):
    return Deformer(figure_field, figure_points)


def _similarity(angle: float, scale: float, shift) -> tuple[np.ndarray, np.ndarray]:
    c, s = np.cos(angle), np.sin(angle)
    return scale * np.array([[c, -s], [s, c]]), np.asarray(shift, dtype=float)


def test_rest_cage_gives_back_the_rest_mesh_exactly(bound, figure):
    out = bound.deform(figure.cage.vertices)
    assert out.shape == (bound.n_points, 2)
    np.testing.assert_array_equal(out, bound.points)


@pytest.mark.parametrize(
    "angle, scale, shift",
    [(0.0, 1.0, (0.7, -1.3)), (0.9, 1.0, (0.0, 0.0)), (0.0, 2.5, (0.0, 0.0)), (-2.2, 0.4, (3.0, 5.0))],
)
def test_similarity_of_the_cage_moves_every_point_by_it(bound, figure, angle, scale, shift):
    linear, translation = _similarity(angle, scale, shift)
    moved = figure.cage.vertices @ linear.T + translation
    expected = bound.points @ linear.T + translation
    assert_identity(bound.deform(moved), expected)


def test_general_affine_map_is_reproduced(bound, figure):
    linear = np.array([[1.3, 0.4], [-0.2, 0.7]])
    moved = figure.cage.vertices @ linear.T + [0.1, 0.2]
    assert_identity(bound.deform(moved), bound.points @ linear.T + [0.1, 0.2])


@pytest.mark.parametrize("vertex", [0, 5, 17, 33])
def test_moving_one_vertex_moves_each_point_by_its_coordinate(bound, figure, figure_field, vertex):
    v = np.array([0.3, -0.2])
    moved = np.array(figure.cage.vertices)
    moved[vertex] += v
    h = figure_field.weights(bound.points)[:, vertex]
    expected = bound.points + h[:, None] * v
    assert_identity(bound.deform(moved), expected)


def test_deform_equals_the_dense_weight_product(bound, figure, figure_field):
    rng = np.random.default_rng(3)
    moved = figure.cage.vertices + rng.normal(scale=0.2, size=figure.cage.vertices.shape)
    dense = figure_field.weights(bound.points) @ moved
    assert_identity(bound.deform(moved), dense)
    np.testing.assert_allclose(bound.weights(), figure_field.weights(bound.points), atol=1e-12)


def test_cage_vertices_follow_their_handles(bound, figure):
    n = figure.cage.n_vertices
    rng = np.random.default_rng(5)
    moved = figure.cage.vertices + rng.normal(scale=0.3, size=(n, 2))
    # the cage vertices were bound last
    assert_identity(bound.deform(moved)[-n:], moved)


def test_weight_store_is_compact(figure, figure_field):
    from hcvis._engine.polygon import contains

    rng = np.random.default_rng(11)
    points = rng.uniform([-1.7, -0.34], [1.7, 3.02], (60000, 2))
    points = points[contains(figure.cage, points)]
    d = Deformer(figure_field, points)
    # 4 factors a row in plain cells, a few more in cells the cage cuts; the dense part
    # is grid nodes and cage vertices only: no point needs a row of its own
    entries = np.diff(d.interpolation.indptr)
    assert d.interpolation.shape == (d.n_points, d.n_stored_rows)
    assert np.median(entries) == 4 and entries.max() <= 12
    assert d.n_own_rows == 0
    assert d.n_stored_rows == d.n_grid_nodes + figure.cage.n_vertices
    assert d.n_grid_nodes <= figure_field.grid.n_points
    # and it is the field's weights
    check = points[::40]
    np.testing.assert_allclose(d.weights()[::40], figure_field.weights(check), atol=1e-12)


def test_outside_points_stay_put_and_one_warning_says_how_many(figure_field, figure):
    inside = np.asarray(figure.mesh.points)[:50, :2]
    outside = np.array([[5.0, 5.0], [-3.0, 0.0], [0.0, 0.3]])  # (0, 0.3): between the legs
    points = np.vstack([inside, outside])
    expected_out = np.flatnonzero(~figure_field.inside(points))
    assert expected_out.size == 3
    with pytest.warns(UserWarning, match=rf"{expected_out.size} of {len(points)} mesh points are outside") as record:
        d = Deformer(figure_field, points)
    assert len(record) == 1
    np.testing.assert_array_equal(d.outside, expected_out)
    moved = figure.cage.vertices * 2.0
    out = d.deform(moved)
    np.testing.assert_array_equal(out[d.outside], points[d.outside])
    assert_identity(out[d.inside], points[d.inside] * 2.0)


def test_no_warning_when_every_point_is_inside(figure_field, figure):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        d = Deformer(figure_field, figure.mesh)
    assert d.outside.size == 0


def test_pyvista_mesh_in_deformed_mesh_out(figure_field, figure):
    mesh = figure.mesh
    d = Deformer(figure_field, mesh)
    assert d.points.shape == (mesh.n_points, 2)
    linear, shift = _similarity(0.4, 1.5, (1.0, 2.0))
    moved = figure.cage.vertices @ linear.T + shift
    out = d.deformed_mesh(moved)
    assert isinstance(out, pv.PolyData) and out is not mesh
    assert out.points.shape == (mesh.n_points, 3)
    np.testing.assert_array_equal(out.faces, mesh.faces)
    np.testing.assert_array_equal(out.lines, mesh.lines)
    assert_identity(out.points[:, :2], np.asarray(mesh.points)[:, :2] @ linear.T + shift)
    np.testing.assert_array_equal(out.points[:, 2], 0.0)
    # the input mesh is untouched
    np.testing.assert_array_equal(mesh.points, figure.mesh.points)


def test_array_input_gives_a_point_cloud(figure_field, figure):
    d = Deformer(figure_field, np.asarray(figure.mesh.points)[:10, :2])
    cloud = d.deformed_mesh(figure.cage.vertices)
    assert isinstance(cloud, pv.PolyData) and cloud.n_points == 10


def test_points_off_the_plane_are_refused(figure_field):
    with pytest.raises(hcvis.HcvisInputError, match="z != 0"):
        Deformer(figure_field, [[0.0, 1.5, 0.2]])


@pytest.mark.parametrize("bad", [np.zeros((3,)), np.zeros((2, 4)), [[0.0, np.nan]], "abc"])
def test_bad_points_are_refused(figure_field, bad):
    with pytest.raises(hcvis.HcvisInputError):
        Deformer(figure_field, bad)


def test_moved_cage_with_other_vertex_count_is_refused(bound, figure):
    with pytest.raises(hcvis.CageError, match="moved cage has 33 vertices"):
        bound.deform(figure.cage.vertices[:-1])
    bad = np.array(figure.cage.vertices)
    bad[2, 0] = np.inf
    with pytest.raises(hcvis.CageError, match="vertex 2"):
        bound.deform(bad)


def test_field_loaded_from_file_binds_the_same(tmp_path, figure_field, figure):
    path = tmp_path / "f.vti"
    figure_field.save(path)
    loaded = hcvis.CoordinateField.load(path)
    a = Deformer(figure_field, figure.mesh).deform(figure.moved_vertices)
    b = Deformer(loaded, figure.mesh).deform(figure.moved_vertices)
    np.testing.assert_allclose(a, b, atol=1e-12)


def test_deformer_is_public():
    assert hcvis.Deformer is Deformer


def test_mean_value_field_deforms_with_the_same_identities(figure):
    field = hcvis.coordinate_field(figure.cage, family="mean-value", level=5)
    d = Deformer(field, figure.mesh)
    linear, shift = _similarity(1.1, 0.8, (0.5, 0.5))
    assert_identity(d.deform(figure.cage.vertices @ linear.T + shift), d.points @ linear.T + shift)
    moved = np.array(figure.cage.vertices)
    moved[4] += [0.2, 0.1]
    h = field.weights(d.points)[:, 4]
    assert_identity(d.deform(moved), d.points + h[:, None] * [0.2, 0.1])


def _tetrahedron_field():
    cage = hcvis.Cage(
        [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]]
    )
    return cage, hcvis.harmonic_field(cage, level=4)


def test_tetrahedron_cage_deforms_barycentrically():
    cage, field = _tetrahedron_field()
    rng = np.random.default_rng(1)
    bary = rng.dirichlet(np.ones(4), size=200)
    points = bary @ cage.vertices
    d = Deformer(field, points)
    moved = cage.vertices + rng.normal(scale=0.3, size=(4, 3))
    assert_identity(d.deform(moved), bary @ moved)


def test_few_points_on_a_fine_grid_store_one_row_each(figure):
    field = hcvis.harmonic_field(figure.cage, level=7)
    points = np.asarray(figure.mesh.points)[::50, :2]  # 22 points, thousands of nodes
    d = Deformer(field, points)
    assert d.n_grid_nodes == 0 and d.n_stored_rows == len(points)
    linear, shift = _similarity(0.3, 1.2, (0.5, 0.0))
    assert_identity(d.deform(figure.cage.vertices @ linear.T + shift), points @ linear.T + shift)
    np.testing.assert_allclose(d.weights(), field.weights(points), atol=1e-12)


def test_an_empty_mesh_binds_and_deforms_to_nothing(figure_field, figure):
    d = Deformer(figure_field, pv.PolyData())
    assert d.n_points == 0 and d.outside.size == 0
    assert d.deform(figure.moved_vertices).shape == (0, 2)
    assert d.deformed_mesh(figure.moved_vertices).n_points == 0


def test_a_drag_gives_what_a_fresh_deformer_gives(figure_field, figure):
    d = Deformer(figure_field, figure.mesh)
    fresh = Deformer(figure_field, figure.mesh)
    rng = np.random.default_rng(2)
    moved = np.array(figure.cage.vertices)
    for step in range(150):  # past a refresh of the incremental update
        vertex = step % 7 if step < 100 else rng.integers(0, len(moved))
        moved[vertex] += rng.normal(scale=0.02, size=2)
        if step % 10 == 5:
            moved[[11, 12]] += rng.normal(scale=0.02, size=(2, 2))  # three vertices at once
        if step % 40 == 39:
            moved += rng.normal(scale=0.01, size=moved.shape)  # every vertex at once
        out = d.deform(moved)
    fresh_out = fresh.deform(moved)
    np.testing.assert_allclose(out, fresh_out, rtol=0, atol=1e-13)
    # the same moved cage twice, and the rest cage after a drag
    np.testing.assert_array_equal(d.deform(moved), out)
    np.testing.assert_array_equal(d.deform(figure.cage.vertices), d.points)
    # the caller's array may change afterwards without fooling the deformer
    moved[0] += 1.0
    np.testing.assert_allclose(d.deform(moved), fresh.deform(moved), atol=1e-13)


def test_far_away_points_are_outside_without_numeric_warnings(figure_field):
    with pytest.warns(UserWarning, match="2 of 3 mesh points are outside"):
        d = Deformer(figure_field, [[1e12, -1e12], [0.0, 1.5], [-1e9, 3.0]])
    np.testing.assert_array_equal(d.outside, [0, 2])


def test_binding_reports_progress_and_can_be_cancelled(figure_field, figure):
    seen = []
    Deformer(figure_field, figure.mesh, progress=lambda fraction, stage: seen.append((fraction, stage)))
    assert seen[0][0] == 0.0 and seen[-1] == (1.0, "binding the mesh")

    def stop(fraction, stage):
        raise hcvis.Cancelled

    with pytest.raises(hcvis.Cancelled):
        Deformer(figure_field, figure.mesh, progress=stop)


def test_an_image_grid_mesh_becomes_a_structured_grid(figure_field, figure):
    image = pv.ImageData(dimensions=(6, 8, 1), origin=(-0.25, 1.2, 0.0), spacing=(0.1, 0.1, 1.0))
    d = Deformer(figure_field, image)
    moved = figure.cage.vertices * 1.5 + [0.2, 0.0]
    out = d.deformed_mesh(moved)
    assert isinstance(out, pv.StructuredGrid) and out.dimensions == image.dimensions
    assert_identity(out.points[:, :2], np.asarray(image.points)[:, :2] * 1.5 + [0.2, 0.0])


def test_whole_cells_are_bound_without_evaluating_their_weights(figure_field, figure_points, monkeypatch):
    """Points in cells the cage does not cut take the corner blend directly; the field is
    asked only for the others, and both routes give the field's own weights."""
    asked = []
    original = type(figure_field).weights

    def counting(self, points):
        asked.append(len(points))
        return original(self, points)

    monkeypatch.setattr(type(figure_field), "weights", counting)
    fast = Deformer(figure_field, figure_points)
    n_fast = sum(asked)
    monkeypatch.setattr(type(figure_field), "cell_kinds", lambda self: None)
    asked.clear()
    slow = Deformer(figure_field, figure_points)
    assert sum(asked) == len(figure_points)  # without cell kinds every point is evaluated
    assert n_fast < 0.5 * len(figure_points)
    monkeypatch.undo()
    expected = figure_field.weights(figure_points)
    np.testing.assert_allclose(fast.weights(), expected, rtol=0, atol=1e-12)
    np.testing.assert_allclose(fast.weights(), slow.weights(), rtol=0, atol=1e-13)
    np.testing.assert_array_equal(fast.outside, slow.outside)


def test_deform_writes_into_a_given_array_and_checks_it(bound, figure):
    rng = np.random.default_rng(11)
    moved = figure.cage.vertices + rng.normal(scale=0.1, size=figure.cage.vertices.shape)
    expected = bound.deform(moved)
    out = np.full_like(expected, np.nan)
    assert bound.deform(moved, out=out) is out
    np.testing.assert_array_equal(out, expected)
    # a drag step written in place equals the one returned
    step = moved.copy()
    step[4] += [0.01, -0.02]
    returned = Deformer(bound.field, bound.points).deform(moved)
    np.testing.assert_array_equal(returned, expected)
    bound.deform(step, out=out)
    np.testing.assert_allclose(out, bound.field.weights(bound.points) @ step, rtol=0, atol=1e-12)
    for bad in (np.zeros((3, 2)), np.zeros_like(expected, dtype=np.float32), [[0.0, 0.0]]):
        with pytest.raises(hcvis.HcvisInputError, match="out must be"):
            bound.deform(moved, out=bad)
    frozen = np.zeros_like(expected)
    frozen.setflags(write=False)
    with pytest.raises(hcvis.HcvisInputError, match="writable"):
        bound.deform(moved, out=frozen)


def test_identities_hold_whatever_the_fields_solver_tolerance(figure, figure_points, monkeypatch):
    """A field 1e-9 off (as an iterative solve to a loose tolerance would leave it): the
    deformer corrects its rows, so the identities still hold to IDENTITY_TOL."""
    field = hcvis.harmonic_field(figure.cage, level=LEVEL)
    node_values, weights = field.node_values, field.weights
    monkeypatch.setattr(field, "node_values", lambda ids: node_values(ids) * (1 + 1e-9))
    monkeypatch.setattr(field, "weights", lambda points: weights(points) * (1 + 1e-9))
    assert abs(field.weights(figure_points[:1]).sum() - 1) > 5e-10  # the field is off
    d = Deformer(field, figure_points)
    for angle, scale, shift in ((0.0, 1.0, (0.7, -1.3)), (-2.2, 0.4, (3.0, 5.0))):
        linear, translation = _similarity(angle, scale, shift)
        assert_identity(d.deform(figure.cage.vertices @ linear.T + translation),
                        d.points @ linear.T + translation)
    small = Deformer(field, figure_points[::200])  # one dense row a point
    assert small.n_grid_nodes == 0
    assert_identity(small.deform(figure.cage.vertices * 1.5), small.points * 1.5)


def test_a_handle_dragged_back_to_rest_gives_back_the_rest_mesh_bit_for_bit(bound, figure):
    moved = np.array(figure.cage.vertices)
    for step in (0.013, -0.021, 0.008):
        moved[3] += step
        bound.deform(moved)  # drag steps update the last result in place
    np.testing.assert_array_equal(bound.deform(figure.cage.vertices), bound.points)


def test_carried_points_follow_every_move_and_refresh_after_the_drag_updates():
    """The one helper the Deformer and the painters carry points with: each placement is
    weights @ moved; a drag (a few vertices) updates the kept positions, and a full
    product is made again every REFRESH_STEPS updates."""
    from hcvis._engine.carried import INCREMENTAL_VERTICES, REFRESH_STEPS, CarriedPoints

    rng = np.random.default_rng(3)
    weights = rng.random((500, 9))
    full_products = []
    carried = CarriedPoints.dense(weights)
    dense_full = carried._full
    carried._full = lambda moved, out: (full_products.append(1), dense_full(moved, out))
    moved = rng.random((9, 2))
    drags = 2 * (REFRESH_STEPS + 1)
    for step in range(1 + drags):  # one vertex at a time
        moved = moved.copy()
        moved[step % 9] += rng.normal(size=2)
        np.testing.assert_allclose(carried.place(moved), weights @ moved, rtol=0, atol=1e-12)
    # the first placement, then one full product after each REFRESH_STEPS updates
    assert len(full_products) == 1 + 2
    moved = moved + rng.normal(size=moved.shape)  # all vertices: more than a drag moves
    assert INCREMENTAL_VERTICES < len(moved)
    np.testing.assert_allclose(carried.place(moved), weights @ moved, rtol=0, atol=1e-12)
    assert len(full_products) == 4
