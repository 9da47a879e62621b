"""Green coordinates as a family: the field on the shared grid, its files, and a mesh
bound by the Deformer (face terms included, drags updated in place)."""

from __future__ import annotations

import numpy as np
import pytest

import hcvis
import hcvis.examples
from hcvis.green import GreenField, face_vectors, green_coordinates, green_deform

from shapes import dented_cube


@pytest.fixture(scope="module")
def horseshoe():
    return hcvis.examples.load("horseshoe")


@pytest.fixture(scope="module")
def horseshoe_field(horseshoe) -> GreenField:
    return hcvis.coordinate_field(horseshoe.cage, family="green", level=6)


def test_field_is_on_the_harmonic_grid_with_both_kinds_of_coordinates(horseshoe, horseshoe_field):
    field = horseshoe_field
    assert isinstance(field, GreenField) and field.family == "green"
    harmonic = hcvis.harmonic_field(horseshoe.cage, level=6)
    assert tuple(field.grid.dimensions) == tuple(harmonic.grid.dimensions)
    np.testing.assert_array_equal(field.grid.point_data["label"], harmonic.grid.point_data["label"])
    vertex = np.asarray(field.grid.point_data["coordinates"])
    face = np.asarray(field.grid.point_data["face_coordinates"])
    assert vertex.shape[1] == horseshoe.cage.n_vertices and face.shape[1] == horseshoe.cage.n_vertices
    known = ~np.isnan(vertex[:, 0])
    np.testing.assert_array_equal(known, ~np.isnan(face[:, 0]))
    nodes = np.flatnonzero(known)[::37]
    phi, psi = green_coordinates(horseshoe.cage, np.asarray(field.grid.points)[nodes, :2])
    np.testing.assert_allclose(vertex[nodes], phi, atol=1e-14)
    np.testing.assert_allclose(face[nodes], psi, atol=1e-14)
    d = field.diagnostics()
    assert d.partition_of_unity_error <= 1e-12 and d.linear_reproduction_error <= 1e-12
    assert d.min_coordinate < -0.05  # Green coordinates go negative in this concave cage


def test_weights_are_exact_and_nan_outside(horseshoe, horseshoe_field):
    inside = horseshoe.mesh.points[::50, :2]
    far = np.array([[50.0, 50.0]])
    w = horseshoe_field.weights(np.r_[inside, far])
    phi, _ = green_coordinates(horseshoe.cage, inside)
    np.testing.assert_allclose(w[:-1], phi, atol=1e-15)
    assert np.isnan(w[-1]).all() and np.isnan(horseshoe_field.face_weights(far)).all()


def test_save_and_load_round_trip(tmp_path, horseshoe_field):
    path = tmp_path / "green.vti"
    horseshoe_field.save(path)
    loaded = hcvis.CoordinateField.load(path)
    assert isinstance(loaded, GreenField)
    np.testing.assert_array_equal(loaded.grid.point_data["face_coordinates"],
                                  horseshoe_field.grid.point_data["face_coordinates"])


def test_loading_refuses_changed_face_coordinates(tmp_path, horseshoe_field):
    import pyvista as pv

    path = tmp_path / "green.vti"
    horseshoe_field.save(path)
    grid = pv.read(path)
    face = np.array(grid.point_data["face_coordinates"])
    face[~np.isnan(face[:, 0])] *= 1.01  # a 1 % change: reproduction breaks by ~1e-3
    grid.point_data["face_coordinates"] = face
    grid.save(path)
    with pytest.raises(hcvis.FileFormatError, match="do not reproduce its position"):
        hcvis.CoordinateField.load(path)
    del grid.point_data["face_coordinates"]
    grid.save(path)
    with pytest.raises(hcvis.FileFormatError, match="no 'face_coordinates'"):
        hcvis.CoordinateField.load(path)


def test_deformer_uses_the_face_terms(horseshoe, horseshoe_field):
    deformer = hcvis.Deformer(horseshoe_field, horseshoe.mesh)
    moved = horseshoe.cage.vertices.copy()
    moved[[3, 4]] += [0.3, 0.2]
    points = deformer.deform(moved)
    inside = deformer.inside
    phi, psi = green_coordinates(horseshoe.cage, deformer.points[inside])
    np.testing.assert_allclose(points[inside], green_deform(horseshoe.cage, phi, psi, moved),
                               atol=1e-13)
    # the vertex terms alone would put the points elsewhere
    assert np.abs(points[inside] - phi @ moved).max() > 1e-2
    np.testing.assert_array_equal(deformer.deform(horseshoe.cage.vertices), deformer.points)


def test_deformer_drag_steps_equal_a_full_product():
    cage = dented_cube()
    field = hcvis.coordinate_field(cage, family="green", level=4)
    rng = np.random.default_rng(3)
    lower, upper = cage.bounds
    mesh = rng.uniform(lower, upper, size=(3000, 3))
    with pytest.warns(UserWarning, match="outside the cage"):
        deformer = hcvis.Deformer(field, mesh)
    assert 0 < deformer.outside.size < len(mesh)
    moved = cage.vertices.copy()
    for step in range(30):  # one vertex at a time, like a handle drag
        moved[5] += rng.normal(scale=0.01, size=3)
        moved[11] += rng.normal(scale=0.01, size=3) if step % 3 == 0 else 0.0
        dragged = deformer.deform(moved).copy()
    inside = deformer.inside
    phi, psi = green_coordinates(cage, mesh[inside])
    np.testing.assert_allclose(dragged[inside], green_deform(cage, phi, psi, moved), atol=1e-12)
    np.testing.assert_array_equal(dragged[~inside], mesh[~inside])  # outside points stay put


def test_similarity_of_the_cage_moves_the_bound_mesh_by_it(horseshoe, horseshoe_field):
    deformer = hcvis.Deformer(horseshoe_field, horseshoe.mesh)
    angle, scale, shift = 0.4, 1.7, np.array([2.0, -1.0])
    rot = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    moved = scale * horseshoe.cage.vertices @ rot.T + shift
    expected = scale * deformer.points @ rot.T + shift
    assert np.abs(deformer.deform(moved) - expected).max() <= 1e-10


def test_face_vectors_of_the_rest_cage_are_outward(horseshoe, horseshoe_field):
    normals = face_vectors(horseshoe.cage)
    v = horseshoe.cage.vertices
    middle = 0.5 * (v + np.roll(v, -1, axis=0))
    step = 1e-3 * np.ptp(v, axis=0).max()
    assert not horseshoe_field.inside(middle + step * normals).any()
    assert horseshoe_field.inside(middle - step * normals).all()
