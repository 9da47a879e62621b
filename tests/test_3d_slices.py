"""The slices the 3D painter draws, made by hcvis.painters.slices3d.SliceCutter.

Selecting a vertex moves the slices into its region of influence, so its three planes
are cut afresh (issue 20: 0.8 s at level 6, 1.85 s at level 8, where slices3d.cut_slices
measured every node's distance to the cage and slice_weights evaluated every point off
the grid's nodes). The cutter must make the same slices with the same values: checked
here against the straightforward cut, against exact coordinates (a tetrahedron's are
barycentric), and point by point against the field.
"""

from __future__ import annotations

import numpy as np
import pytest

import hcvis
from hcvis._engine.surface import closest_points, contains
from hcvis.model import Model
from hcvis.painters import slices3d
from hcvis.painters.slices3d import SliceCutter, contour_lines, cut_slices

from shapes import TET_F, TET_V


@pytest.fixture(scope="module")
def character_field():
    from character import character_cage

    model = Model(character_cage(), level=5)
    return model.compute()


@pytest.fixture(scope="module")
def tetrahedron_field():
    return hcvis.harmonic_field(hcvis.Cage(TET_V, TET_F), level=5)


def barycentric(points: np.ndarray) -> np.ndarray:
    """(M, 4): the tetrahedron's barycentric coordinates (its harmonic coordinates)."""
    return np.c_[1.0 - points.sum(axis=1), points]


def test_the_slices_of_a_tetrahedron_carry_its_barycentric_coordinates(tetrahedron_field):
    field = tetrahedron_field
    cutter = SliceCutter(field)
    origin, _, _ = field.grid_geometry()
    spacing = field.spacing
    # through grid nodes (the fast cut), and through a point off the grid's planes
    for at in (origin + spacing * np.array([6, 5, 7]), np.array([0.23, 0.31, 0.27])):
        surface, weights = cutter.slices(at)
        points = np.asarray(surface.points)
        assert len(points) > 100 and weights.shape == (len(points), 4)
        assert contains(field.cage, points, tol=1e-9).all()
        # nodes (stored rows) and the points the clip made on the cage (boundary values)
        np.testing.assert_allclose(weights, barycentric(points), atol=2e-6)
        for axis in range(3):
            assert np.isclose(points[:, axis], at[axis], atol=1e-9).sum() > 20


def test_the_cutter_cuts_the_planes_the_straightforward_way_does(character_field):
    field = character_field
    cutter = SliceCutter(field)
    cage = field.cage
    v, f = cage.vertices, cage.faces

    def outside_by(points):  # (M,) how far outside the cage each point is, in cells
        out = ~contains(cage, points, tol=1e-9)
        gap = np.zeros(len(points))
        if out.any():
            dist2, _ = closest_points(points[out], v[f[:, 0]], v[f[:, 1]], v[f[:, 2]])
            gap[out] = np.sqrt(dist2.min(axis=1)) / field.spacing
        return gap

    origins = {tuple(cutter.influence(i)[0]) for i in range(0, cage.n_vertices, 5)}
    assert len(origins) >= 4
    for at in sorted(origins)[:4]:
        at = np.array(at)
        surface, weights = cutter.slices(at)
        reference = cut_slices(field, at)
        assert surface.n_points > 0
        assert abs(surface.area - reference.area) < 2e-3 * reference.area
        points = np.asarray(surface.points)
        # inside the cage, or as far outside as the straightforward cut's points (the
        # clip places a point where the distance, linear along an edge, is 0)
        assert outside_by(points).max() <= outside_by(np.asarray(reference.points)).max() + 1e-9
        np.testing.assert_allclose(weights.sum(axis=1), 1.0, atol=1e-12)
        origin, spacing, _ = field.grid_geometry()
        relative = (points - origin) / spacing
        at_node = np.all(np.abs(relative - np.rint(relative)) < 1e-9, axis=1)
        # grid nodes: the field's own values there (the stored row: a node that lies on
        # the cage differs from its boundary value by the solve's residual, 2e-9 here)
        np.testing.assert_allclose(weights[at_node], field.weights(points[at_node]), atol=1e-8)
        # the other points lie on the cage (within half a cell: the clip puts a point
        # where the distance, linear along a triangle's edge, is 0) and carry the cage's
        # boundary values at a point of the cage in their plane: those weights reproduce
        # a point q on the cage, in the plane, near the point
        others = points[~at_node]
        assert len(others) > 0
        dist2, _ = closest_points(others, v[f[:, 0]], v[f[:, 1]], v[f[:, 2]])
        assert np.sqrt(dist2.min(axis=1)).max() < 0.5 * spacing
        q = weights[~at_node] @ v
        q_gap2, _ = closest_points(q, v[f[:, 0]], v[f[:, 1]], v[f[:, 2]])
        assert np.sqrt(q_gap2.min(axis=1)).max() < 1e-9
        in_plane = np.isclose(others, at, atol=1e-9)
        assert np.all((np.isclose(q, at, atol=1e-9) & in_plane).any(axis=1))
        assert np.linalg.norm(q - others, axis=1).max() < 0.5 * spacing
        # at most three cage vertices (one triangle) a point
        assert (np.abs(weights[~at_node]) > 0).sum(axis=1).max() <= 3


def test_the_cutter_finds_each_vertex_region_where_the_whole_grid_search_does(character_field):
    field = character_field
    cutter = SliceCutter(field)
    for index in range(field.n_vertices):
        origin, top = cutter.influence(index)
        expected_origin, expected_top = slices3d.region_of_influence(field, index)
        assert top == expected_top
        np.testing.assert_array_equal(origin, expected_origin)


def test_a_plane_cut_once_is_read_back(character_field, monkeypatch):
    cutter = SliceCutter(character_field)
    cuts = []
    cut = SliceCutter._cut
    monkeypatch.setattr(SliceCutter, "_cut", lambda self, *a: cuts.append(a) or cut(self, *a))
    at, _ = cutter.influence(12)
    first, first_weights = cutter.slices(at)
    assert len(cuts) == 3
    cutter.slices(cutter.influence(60)[0])
    again, again_weights = cutter.slices(at)
    assert len(cuts) == 6  # vertex 12's planes were kept
    np.testing.assert_array_equal(again.points, first.points)
    np.testing.assert_array_equal(again_weights, first_weights)


def test_contour_lines_are_the_whole_surface_contour(character_field):
    cutter = SliceCutter(character_field)
    surface, weights = cutter.slices(cutter.influence(40)[0])
    values = weights[:, 40]
    levels = np.linspace(0.05, 0.5, 7)
    surface.point_data["value"] = values
    whole = surface.contour(isosurfaces=list(levels), scalars="value")
    lines = contour_lines(np.asarray(surface.points), np.asarray(surface.regular_faces), values, levels)
    assert lines.n_cells > 10
    length = lambda poly: float(poly.compute_cell_sizes(length=True, area=False, volume=False)["Length"].sum())
    assert abs(length(lines) - length(whole)) < 1e-9 * length(whole)
