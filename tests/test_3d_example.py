"""The 3D example in data/3d: made by scripts/make_example_3d.py, usable as shipped."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

import hcvis
from hcvis import io
from hcvis._engine.surface import contains

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DATA = os.path.join(ROOT, "data", "3d")


def test_the_scene_file_holds_a_valid_cage_around_the_airplane():
    scene = io.read_scene(os.path.join(DATA, "airplane.json"))
    cage = scene.cage
    assert cage.dim == 3 and 30 <= cage.n_vertices <= 80
    mesh = scene.mesh
    assert mesh is not None and mesh.n_points == 1335  # pyvista's airplane
    assert contains(cage, np.asarray(mesh.points), tol=0.0).all()
    assert scene.moved_vertices is not None and scene.moved_vertices.shape == cage.vertices.shape
    np.testing.assert_allclose(io.read_points(os.path.join(DATA, "airplane_moved.csv")), scene.moved_vertices)
    assert io.read_cage(os.path.join(DATA, "airplane_cage.vtp")) == cage


def test_the_script_remakes_the_same_example(tmp_path):
    out = subprocess.run(
        [sys.executable, os.path.join(ROOT, "scripts", "make_example_3d.py"), "--out", str(tmp_path),
         "--level", "6"],
        capture_output=True, text=True, check=True,
    )
    assert "52 vertices" in out.stdout
    made = io.read_cage(tmp_path / "airplane_cage.vtp")
    shipped = io.read_cage(os.path.join(DATA, "airplane_cage.vtp"))
    np.testing.assert_allclose(made.vertices, shipped.vertices, atol=1e-12)
    np.testing.assert_array_equal(made.faces, shipped.faces)


@pytest.mark.slow
def test_the_airplane_follows_its_cage():
    scene = io.read_scene(os.path.join(DATA, "airplane.json"))
    field = hcvis.harmonic_field(scene.cage, level=4)
    deformer = hcvis.Deformer(field, scene.mesh)
    assert len(deformer.outside) == 0
    posed = deformer.deform(scene.moved_vertices)
    rest = np.asarray(scene.mesh.points)
    # the wing tips rise, the fuselage's middle stays put
    tip = np.argmax(np.abs(rest[:, 0]))
    assert posed[tip, 2] - rest[tip, 2] > 0.1
    middle = np.argmin(np.linalg.norm(rest, axis=1))
    assert np.linalg.norm(posed[middle] - rest[middle]) < 0.02
    # linear reproduction: an affine map of the cage moves the mesh by the same map, to
    # the README's 1e-14 of the size (the cage moves, so this is arithmetic, not the
    # deformer's rest-cage shortcut)
    c, s = np.cos(0.3), np.sin(0.3)
    linear = 1.2 * np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]) + [[0, 0, 0.1], [0, 0, 0], [0, 0, 0]]
    shift = np.array([0.5, -0.2, 0.3])
    expected = rest @ linear.T + shift
    size = float(np.ptp(expected, axis=0).max())
    moved = deformer.deform(scene.cage.vertices @ linear.T + shift)
    np.testing.assert_allclose(moved, expected, rtol=0, atol=1e-14 * max(size, 1.0))
    np.testing.assert_array_equal(deformer.deform(scene.cage.vertices), rest)  # and at rest
