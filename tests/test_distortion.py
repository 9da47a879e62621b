"""What a deformation did to a mesh: displacement, area ratio, angle distortion."""

from __future__ import annotations

import numpy as np
import pytest
import pyvista as pv

import hcvis
import hcvis.examples
from hcvis.distortion import add_distortion_arrays, angle_distortion, area_ratio, face_groups


def _square_grid() -> pv.PolyData:
    """A 3 x 2 grid of unit quads in z = 0, with one vertex cell and one line cell too."""
    plane = pv.Plane(center=(1.5, 1.0, 0), i_size=3, j_size=2, i_resolution=3, j_resolution=2)
    mesh = pv.PolyData(plane.points, faces=plane.faces, lines=[2, 0, 1], verts=[1, 5])
    return mesh


def test_face_groups_find_the_polygons_and_their_cell_ids():
    mesh = _square_grid().merge(pv.PolyData(np.eye(3), faces=[3, 0, 1, 2]), merge_points=False)
    mesh = pv.PolyData(mesh.points, faces=mesh.faces, lines=[2, 0, 1], verts=[1, 5])
    ids, groups = face_groups(mesh)
    assert sorted(len(g[0]) for g in groups) == [3, 4]
    assert sum(len(g) for g in groups) == mesh.GetNumberOfPolys() == 7
    # vertices and lines come first in a PolyData's cells
    assert ids.min() == 2 and ids.max() == mesh.n_cells - 1


def test_a_similarity_keeps_angles_and_scales_areas_by_the_square():
    mesh = _square_grid()
    angle, scale = 0.7, 1.7
    c, s = np.cos(angle), np.sin(angle)
    rotation = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    posed = np.asarray(mesh.points) @ rotation.T * scale + [3.0, -1.0, 2.0]
    _, groups = face_groups(mesh)
    np.testing.assert_allclose(area_ratio(mesh.points, posed, groups), scale**2, rtol=1e-13)
    np.testing.assert_allclose(angle_distortion(mesh.points, posed, groups), 0, atol=1e-11)


def test_a_stretch_and_a_shear_give_the_expected_figures():
    mesh = _square_grid()
    _, groups = face_groups(mesh)
    stretch = np.asarray(mesh.points) * [2.0, 1.0, 1.0]
    np.testing.assert_allclose(area_ratio(mesh.points, stretch, groups), 2.0, rtol=1e-14)
    # a rectangle stays a rectangle: its corner angles do not change
    np.testing.assert_allclose(angle_distortion(mesh.points, stretch, groups), 0, atol=1e-11)
    shear = np.asarray(mesh.points) + np.asarray(mesh.points)[:, [1]] * [0.5, 0, 0]
    np.testing.assert_allclose(area_ratio(mesh.points, shear, groups), 1.0, rtol=1e-14)
    expected = np.degrees(np.arctan(0.5))  # the right angles open/close by atan(1/2)
    np.testing.assert_allclose(angle_distortion(mesh.points, shear, groups), expected, rtol=1e-12)


def test_degenerate_rest_faces_give_nan_not_inf():
    rest = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0]], dtype=float)  # collinear
    posed = np.array([[0, 0, 0], [1, 1, 0], [2, 0, 0]], dtype=float)
    groups = [np.array([[0, 1, 2]])]
    with np.errstate(all="raise"):
        assert np.isnan(area_ratio(rest, posed, groups)).all()
        assert np.isnan(angle_distortion(rest, posed, groups)).all()


def test_the_posed_mesh_carries_the_three_arrays():
    mesh = _square_grid()
    posed = mesh.copy()
    posed.points = np.asarray(mesh.points) * [2.0, 1.0, 1.0]
    summary = add_distortion_arrays(posed, mesh.points)
    np.testing.assert_allclose(
        posed.point_data["displacement"], np.asarray(mesh.points) * [1.0, 0, 0], atol=0
    )
    ratio = posed.cell_data["area_ratio"]
    assert np.isnan(ratio[:2]).all()  # the vertex and the line cells have no area
    np.testing.assert_allclose(ratio[2:], 2.0, rtol=1e-14)
    assert summary.max_displacement == pytest.approx(3.0, rel=1e-15)
    assert summary.min_area_ratio == summary.max_area_ratio == pytest.approx(2.0, rel=1e-14)
    assert summary.max_angle_distortion == pytest.approx(0.0, abs=1e-11)
    line = summary.line()
    assert "displacement max 3 " in line and "x2 to x2" in line


def test_deformed_mesh_reports_what_a_cage_move_did():
    figure = hcvis.examples.load("figure")
    field = hcvis.harmonic_field(figure.cage, level=6)
    deformer = hcvis.Deformer(field, figure.mesh)
    posed = deformer.deformed_mesh(figure.moved_vertices)
    rest = np.asarray(figure.mesh.points)
    np.testing.assert_allclose(
        posed.point_data["displacement"], np.asarray(posed.points) - rest, rtol=0, atol=0
    )
    ratio = posed.cell_data["area_ratio"]
    angle = posed.cell_data["angle_distortion"]
    assert ratio.shape == angle.shape == (posed.n_cells,)
    faces, _ = face_groups(posed)
    assert np.isnan(np.delete(ratio, faces)).all()  # the outline polyline has no area
    ratio, angle = ratio[faces], angle[faces]
    assert np.isfinite(ratio).all() and (ratio > 0).all()
    # the figure's pose bends the limbs: some faces change, not all of them alike
    assert np.ptp(ratio) > 0.01 and angle.max() > 1.0
    summary = deformer.last_distortion
    assert summary.max_displacement == pytest.approx(
        float(np.linalg.norm(posed.point_data["displacement"], axis=1).max())
    )
    # at rest nothing moved or changed
    still = deformer.deformed_mesh(figure.cage.vertices)
    assert np.abs(still.point_data["displacement"]).max() == 0
    np.testing.assert_allclose(still.cell_data["area_ratio"][faces], 1.0, rtol=0, atol=0)
