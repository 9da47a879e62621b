"""Built-in examples: valid cages, meshes strictly inside, data/ files match the code."""

from __future__ import annotations

import os

import numpy as np
import pytest

import hcvis
import hcvis.examples
from hcvis import io
from hcvis._engine.polygon import contains
from hcvis.examples import distance_to_polygon

DATA = os.path.join(os.path.dirname(__file__), "..", "data")


def test_names_and_default():
    names = hcvis.examples.names()
    assert names[0] == "figure" == hcvis.examples.DEFAULT
    assert {"figure", "horseshoe", "simple"} <= set(names)


def test_unknown_example_lists_the_names():
    with pytest.raises(hcvis.HcvisInputError, match="figure, horseshoe, simple"):
        hcvis.examples.load("dragon")


@pytest.mark.parametrize("name", hcvis.examples.names())
def test_mesh_lies_strictly_inside_its_cage(name):
    example = hcvis.examples.load(name)
    points = np.asarray(example.mesh.points)
    np.testing.assert_array_equal(points[:, 2], 0.0)
    assert contains(example.cage, points[:, :2]).all()
    clearance = distance_to_polygon(np.asarray(example.cage.vertices), points[:, :2]).min()
    assert clearance > 0.02
    # the outline is the first n_outline points, one closed polyline, a simple polygon
    k = example.n_outline
    np.testing.assert_array_equal(example.mesh.lines, np.r_[k + 1, np.arange(k), 0])
    np.testing.assert_array_equal(points[:k, :2], example.outline)
    hcvis.Cage(example.outline)  # raises if it crossed itself
    assert example.mesh.n_faces > 0 and example.mesh.is_all_triangles is False  # lines too
    assert example.moved_vertices.shape == example.cage.vertices.shape


def test_shapes_are_what_they_claim():
    figure = hcvis.examples.load("figure").cage
    assert 20 <= figure.n_vertices <= 40
    # symmetric about x = 0, and concave (legs, arms)
    v = np.asarray(figure.vertices)
    assert np.allclose(np.sort(v[:, 0]), np.sort(-v[:, 0]))
    horseshoe = hcvis.examples.load("horseshoe").cage
    hull_area = _convex_hull_area(np.asarray(horseshoe.vertices))
    assert abs(horseshoe.signed_area) < 0.8 * hull_area  # strongly concave
    assert hcvis.examples.load("simple").cage.n_vertices in (4, 5)


def _convex_hull_area(points):
    from scipy.spatial import ConvexHull

    return ConvexHull(points).volume


def test_horseshoe_arm_tips_barely_influence_each_other():
    example = hcvis.examples.load("horseshoe")
    field = hcvis.harmonic_field(example.cage, level=6)
    n = example.cage.n_vertices
    tip_a = 0.5 * (example.cage.vertices[0] + example.cage.vertices[n - 1])
    tip_b = 0.5 * (example.cage.vertices[n // 2 - 1] + example.cage.vertices[n // 2])
    assert np.linalg.norm(tip_a - tip_b) < 0.5  # close in a straight line
    inward = 0.02 * np.array([0.0, 0.76])
    near_b = field.weights([tip_b * 0.98 + inward])[0]
    near_a = field.weights([tip_a * 0.98 + inward])[0]
    assert near_a[0] + near_a[n - 1] > 0.9  # the tip's own vertices dominate there ...
    assert near_b[0] + near_b[n - 1] < 1e-6  # ... and reach the other tip not at all


@pytest.mark.parametrize("name", hcvis.examples.names())
def test_data_files_match_the_code(name):
    example = hcvis.examples.load(name)
    assert io.read_cage(os.path.join(DATA, f"{name}_cage.csv")) == example.cage
    np.testing.assert_array_equal(io.read_points(os.path.join(DATA, f"{name}_moved.csv")),
                                  example.moved_vertices)
    mesh = io.read_mesh(os.path.join(DATA, f"{name}_mesh.vtp"))
    np.testing.assert_array_equal(mesh.points, example.mesh.points)
    np.testing.assert_array_equal(mesh.faces, example.mesh.faces)
    outline = io.read_mesh(os.path.join(DATA, f"{name}_outline.csv"))
    np.testing.assert_array_equal(np.asarray(outline.points)[:, :2], example.outline)


def test_make_examples_script_writes_the_same_files(tmp_path):
    import importlib.util

    spec = importlib.util.spec_from_file_location(
        "make_examples", os.path.join(os.path.dirname(__file__), "..", "scripts", "make_examples.py")
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert module.main(["--out", str(tmp_path)]) == 0
    for name in hcvis.examples.names():
        for suffix in ("_cage.csv", "_moved.csv", "_outline.csv", ".json"):
            with open(tmp_path / f"{name}{suffix}") as a, open(os.path.join(DATA, f"{name}{suffix}")) as b:
                assert a.read() == b.read(), f"data/{name}{suffix} is out of date: run scripts/make_examples.py"
