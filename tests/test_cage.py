"""hcvis.Cage: valid polygons are accepted; every invalid one names its problem."""

from __future__ import annotations

import numpy as np
import pytest

import hcvis


def test_valid_polygon_keeps_vertex_order_and_orientation():
    square = [[0, 0], [0, 1], [1, 1], [1, 0]]  # clockwise
    cage = hcvis.Cage(square)
    assert cage.dim == 2 and cage.n_vertices == 4
    np.testing.assert_array_equal(cage.vertices, square)
    assert cage.signed_area == pytest.approx(-1.0)
    assert not cage.vertices.flags.writeable


def test_cage_error_is_a_value_error():
    assert issubclass(hcvis.CageError, ValueError)


@pytest.mark.parametrize(
    "vertices, message",
    [
        ([[0, 0], [1, 0]], "at least 3 vertices, got 2"),
        ([[0, 0], [np.nan, 0], [0, 1]], "vertex 1 has a non-finite coordinate"),
        ([[0, 0], [np.inf, 0], [0, 1]], "vertex 1 has a non-finite coordinate"),
        ([[0, 0], [1, 0], [1, 0], [0, 1]], "edge 1 (vertices 1 and 2) has zero length"),
        ([[0, 0], [1, 0], [0, 1], [0, 0]], "edge 3 (vertices 3 and 0) has zero length"),
        ([[0, 0], [1, 1], [1, 0], [0, 1]], "cage edges 0 and 2 cross at (0.5, 0.5)"),
        ([[0, 0], [2, 0], [2, 2], [1, -1], [0, 2]], "cage edges 0 and 2 cross"),
        ([[0, 0], [1, 0], [2, 0]], "zero area"),
        ([[0, 0], [1, 1], [2, 2], [3, 3]], "zero area"),
        ([[0, 0, 0], [1, 0, 0], [0, 1, 0]], "a 3D cage needs faces"),
        ([[[0, 0]]], "shape (N, 2) or (N, 3)"),
        ("abc", "not an array of numbers"),
    ],
)
def test_invalid_polygon_names_the_problem(vertices, message):
    with pytest.raises(hcvis.CageError) as info:
        hcvis.Cage(vertices)
    assert message in str(info.value)


def test_vertex_touching_another_edge_is_a_crossing():
    # vertex 3 lies on edge 0 (a "pinched" polygon)
    with pytest.raises(hcvis.CageError, match="cage edges 0 and 2 cross at"):
        hcvis.Cage([[0, 0], [2, 0], [2, 2], [1, 0], [0, 2]])


def test_moved_vertices_must_match_the_rest_cage():
    cage = hcvis.Cage([[0, 0], [1, 0], [0, 1]])
    np.testing.assert_array_equal(cage.moved([[0, 0], [2, 0], [0, 2]])[1], [2, 0])
    with pytest.raises(hcvis.CageError, match="the moved cage has 4 vertices"):
        cage.moved([[0, 0], [1, 0], [0, 1], [1, 1]])
    with pytest.raises(hcvis.CageError, match="non-finite"):
        cage.moved([[0, 0], [np.nan, 0], [0, 1]])
