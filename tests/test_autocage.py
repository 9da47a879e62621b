"""Automatic cages (hcvis.make_cage): the guarantee (every point inside by the offset,
a valid cage of about N vertices), the quality figures, limbs kept apart, and the
smallest-N message. Containment and margins are checked here independently of the
module: hcvis's winding-number / crossing-parity inside tests on every point and
brute-force exact distances.
"""

from __future__ import annotations

import os
import sys

import numpy as np
import pytest
import pyvista as pv

import hcvis
import hcvis.io
from hcvis._engine import polygon as _polygon, surface as _surface
from hcvis.autocage import CageTooSmallError, cage_quality, make_cage, mesh_points

ROOT = os.path.join(os.path.dirname(__file__), "..")
DATA = os.path.join(ROOT, "data")
sys.path.insert(0, os.path.join(ROOT, "scripts"))

from make_character import LEFT_HAND, RIGHT_HAND  # noqa: E402


def _diagonal(points: np.ndarray) -> float:
    return float(np.linalg.norm(np.ptp(points, axis=0)))


def _margins_2d(cage: hcvis.Cage, points: np.ndarray) -> np.ndarray:
    """Signed distance of each point to the polygon (positive inside), brute force."""
    a = cage.vertices
    b = np.roll(a, -1, axis=0)
    dist, _ = _polygon.point_edge_distance(points, a, b)
    inside = _polygon.contains(cage, points, tol=0.0)
    return np.where(inside, dist.min(axis=1), -dist.min(axis=1))


def _margins_3d(cage: hcvis.Cage, points: np.ndarray) -> np.ndarray:
    """Signed distance to the surface (positive inside): winding numbers, all triangles."""
    v, f = cage.vertices, cage.faces
    ta, tb, tc = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    best = np.empty(len(points))
    for lo in range(0, len(points), 500):
        d2, _ = _surface.closest_points(points[lo : lo + 500], ta, tb, tc)
        best[lo : lo + 500] = np.sqrt(d2.min(axis=1))
    inside = _surface.contains(cage, points, tol=0.0)
    return np.where(inside, best, -best)


def _inside(cage: hcvis.Cage, point) -> bool:
    p = np.atleast_2d(np.asarray(point, dtype=float))
    if cage.dim == 2:
        return bool(_polygon.contains(cage, p)[0])
    return bool(_surface.contains(cage, p)[0])


# ---------------------------------------------------------------------------------------
# 2D
# ---------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def figure():
    mesh = pv.read(os.path.join(DATA, "figure_mesh.vtp"))
    return mesh, make_cage(mesh, n_vertices=40)


def test_figure_cage_is_a_valid_polygon_of_about_n_vertices_enclosing_every_point(figure):
    mesh, cage = figure
    points = np.asarray(mesh.points)[:, :2]
    assert cage.dim == 2
    assert 36 <= cage.n_vertices <= 44
    hcvis.Cage(cage.vertices)  # passes the checks again from its bare vertices
    offset = 0.02 * _diagonal(points)
    margins = _margins_2d(cage, points)
    assert margins.min() >= offset, margins.min()


def test_figure_cage_follows_the_arms_and_legs_instead_of_the_hull(figure):
    mesh, cage = figure
    from scipy.spatial import ConvexHull

    # a hull-like cage would fill its own convex hull; this one fills about 60 % of it
    hull_area = ConvexHull(cage.vertices).volume
    assert abs(cage.signed_area) < 0.75 * hull_area
    # below an arm, beside the body: outside the mesh, and outside the cage too
    assert not _inside(cage, [-1.2, 1.4])
    assert not _inside(cage, [1.2, 1.4])
    # between the legs
    assert not _inside(cage, [0.0, 0.1])


def test_figure_cage_quality_figures(figure):
    mesh, cage = figure
    quality = cage_quality(cage, mesh)
    assert quality.n_vertices == cage.n_vertices
    assert quality.all_inside
    assert quality.min_angle > 10.0
    # the cage hugs the mesh: offset 0.02 of the diagonal, cage no farther than 0.06
    assert 0.02 <= quality.mean_distance <= 0.045
    assert quality.max_distance <= 0.06
    assert quality.min_margin >= 0.02 * _diagonal(np.asarray(mesh.points)[:, :2])


def test_horseshoe_cage_keeps_the_opening_between_the_arms_open():
    mesh = pv.read(os.path.join(DATA, "horseshoe_mesh.vtp"))
    cage = make_cage(mesh, n_vertices=30)
    points = np.asarray(mesh.points)[:, :2]
    assert 27 <= cage.n_vertices <= 33
    assert _margins_2d(cage, points).min() >= 0.02 * _diagonal(points)
    # the hole in the middle and the gap between the two ends are not in the cage
    assert not _inside(cage, [0.0, 0.0])
    assert not _inside(cage, [0.0, -0.8])
    assert cage_quality(cage, mesh).min_angle > 10.0


@pytest.mark.parametrize("n_vertices", [12, 24, 60])
def test_2d_point_set_gets_a_cage_of_about_n_vertices_with_the_given_offset(n_vertices):
    rng = np.random.default_rng(3)
    # an L of scattered points (no cells): around its points
    points = np.concatenate([
        rng.uniform([0, 0], [3, 0.6], size=(400, 2)),
        rng.uniform([0, 0.6], [0.6, 2.5], size=(300, 2)),
    ])
    cage = make_cage(points, n_vertices=n_vertices, offset=0.1)
    assert abs(cage.n_vertices - n_vertices) <= max(1, 0.1 * n_vertices)
    assert _margins_2d(cage, points).min() >= 0.1
    assert not _inside(cage, [2.0, 2.0])  # the L's empty corner


def test_a_polyline_in_z_0_is_2d():
    t = np.linspace(0, 2 * np.pi, 200, endpoint=False)
    ring = np.column_stack([np.cos(t), np.sin(t), np.zeros_like(t)])
    cage = make_cage(ring, n_vertices=20)
    assert cage.dim == 2
    assert _margins_2d(cage, ring[:, :2]).min() >= 0.02 * _diagonal(ring[:, :2])


# ---------------------------------------------------------------------------------------
# 3D
# ---------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def character():
    mesh = pv.read(os.path.join(DATA, "3d", "limbs_character.obj"))
    return mesh, make_cage(mesh, n_vertices=200)


def test_character_cage_is_valid_has_180_to_220_vertices_and_encloses_every_point(character):
    mesh, cage = character
    points = np.asarray(mesh.points, dtype=float)
    assert 180 <= cage.n_vertices <= 220
    again = hcvis.Cage(cage.vertices, cage.faces)  # closed, manifold, no self-intersection
    assert not again.flipped  # outward oriented as made
    margins = _margins_3d(cage, points)
    assert margins.min() >= 0.02 * _diagonal(points), margins.min()


def test_character_cage_separates_the_limbs(character):
    mesh, cage = character
    # between the legs, between each arm and the torso: empty space stays out
    assert not _inside(cage, [0.0, 0.2, 0.0])
    assert not _inside(cage, [0.5, 1.0, 0.0])
    assert not _inside(cage, [-0.5, 1.0, 0.0])
    # the hands and the feet are in
    assert _inside(cage, RIGHT_HAND) and _inside(cage, LEFT_HAND)


def test_character_cage_quality_figures(character):
    mesh, cage = character
    quality = cage_quality(cage, mesh)
    assert quality.all_inside
    assert quality.min_angle > 10.0
    assert quality.mean_distance <= 0.04
    assert quality.max_distance <= 0.07


def test_dragging_a_hand_vertex_moves_that_hand_and_not_the_body(character):
    mesh, cage = character
    points = np.asarray(mesh.points, dtype=float)
    field = hcvis.harmonic_field(cage, level=6)
    deformer = hcvis.Deformer(field, points)
    assert len(deformer.outside) == 0
    hand_vertex = int(np.argmax(cage.vertices[:, 0]))  # the right hand's outer tip
    assert np.linalg.norm(cage.vertices[hand_vertex] - RIGHT_HAND) < 0.3
    moved = np.array(cage.vertices)
    drag = 0.3
    moved[hand_vertex, 1] += drag
    displacement = np.linalg.norm(deformer.deform(moved) - points, axis=1)
    hand = np.linalg.norm(points - RIGHT_HAND, axis=1) < 0.1
    other_hand = np.linalg.norm(points - LEFT_HAND, axis=1) < 0.1
    body = np.abs(points[:, 0]) < 0.3  # torso, head, legs
    assert hand.sum() > 50 and other_hand.sum() > 50 and body.sum() > 1000
    # measured: hand mean 0.021 (max 0.076), body max 2e-8, other hand max 2e-16
    assert displacement[hand].mean() > 0.03 * drag
    assert displacement[hand].max() > 0.15 * drag
    assert displacement[body].max() < 1e-4 * drag
    assert displacement[other_hand].max() < 1e-4 * drag


def test_airplane_cage_encloses_wings_and_tail():
    mesh = pv.read(os.path.join(DATA, "3d", "airplane_mesh.vtp"))
    cage = make_cage(mesh, n_vertices=150)
    points = np.asarray(mesh.points, dtype=float)
    assert 135 <= cage.n_vertices <= 165
    assert _margins_3d(cage, points).min() >= 0.02 * _diagonal(points)
    quality = cage_quality(cage, mesh)
    assert quality.min_angle > 10.0
    assert quality.mean_distance <= 0.05


def test_thin_plate_made_of_large_triangles_is_enclosed_with_the_margin():
    # 12 big triangles: the voxel stage must sample them, not only their corners
    plate = pv.Cube(x_length=2.0, y_length=1.0, z_length=0.02).triangulate()
    points = np.asarray(plate.points, dtype=float)
    cage = make_cage(plate, n_vertices=150, offset=0.05)
    assert 135 <= cage.n_vertices <= 165
    # the cage must cover the faces too: check points sampled on them
    rng = np.random.default_rng(0)
    on_faces = np.column_stack([
        rng.uniform(-1, 1, 2000), rng.uniform(-0.5, 0.5, 2000), rng.choice([-0.01, 0.01], 2000)
    ])
    assert _margins_3d(cage, points).min() >= 0.05
    # every point of the faces is inside by half the offset
    assert _margins_3d(cage, on_faces).min() >= 0.025
    # it stays a plate: 0.02 thick plus twice the offset is 0.12; measured 0.28
    assert np.ptp(cage.vertices[:, 2]) < 0.15 * np.ptp(cage.vertices[:, 0])


def test_point_cloud_of_two_blobs_joined_by_a_bar():
    rng = np.random.default_rng(1)
    blob = rng.normal(size=(1500, 3))
    blob /= np.linalg.norm(blob, axis=1, keepdims=True)
    cloud = np.concatenate([
        0.5 * blob + [-1.0, 0, 0],
        0.5 * blob + [1.0, 0, 0],
        np.column_stack([rng.uniform(-1, 1, 400), rng.normal(0, 0.03, 400), rng.normal(0, 0.03, 400)]),
    ])
    cage = make_cage(cloud, n_vertices=120)
    assert 108 <= cage.n_vertices <= 132
    assert _margins_3d(cage, cloud).min() >= 0.02 * _diagonal(cloud)
    # the waist between the blobs is not filled in
    assert not _inside(cage, [0.0, 0.4, 0.0])


def test_too_few_vertices_are_refused_with_the_smallest_count_that_works():
    mesh = pv.read(os.path.join(DATA, "3d", "airplane_mesh.vtp"))
    points = np.asarray(mesh.points, dtype=float)
    with pytest.raises(CageTooSmallError) as info:
        make_cage(mesh, n_vertices=10, level=5)
    error = info.value
    assert error.requested == 10 and error.smallest is not None and error.smallest > 10
    assert f"--vertices {error.smallest}" in str(error)
    cage = make_cage(mesh, n_vertices=error.smallest, level=5)  # and that count works
    assert abs(cage.n_vertices - error.smallest) <= 2
    assert _margins_3d(cage, points).min() >= 0.02 * _diagonal(points)


def test_a_2d_cage_of_four_vertices_is_a_valid_enclosing_quadrilateral():
    # in 2D any count from 3 up can enclose: few vertices give a loose, valid cage
    mesh = pv.read(os.path.join(DATA, "figure_mesh.vtp"))
    cage = make_cage(mesh, n_vertices=4)
    points = np.asarray(mesh.points)[:, :2]
    assert cage.n_vertices == 4
    assert _margins_2d(cage, points).min() >= 0.02 * _diagonal(points)


def test_pieces_too_far_apart_for_one_cage_are_refused_with_the_offset_that_joins_them():
    rng = np.random.default_rng(2)
    two = np.concatenate([rng.uniform(0, 1, (200, 2)), rng.uniform(0, 1, (200, 2)) + [3, 0]])
    with pytest.raises(hcvis.CageError, match="larger --offset"):
        make_cage(two, n_vertices=20, offset=0.05)
    cage = make_cage(two, n_vertices=20, offset=1.1)
    assert _margins_2d(cage, two).min() >= 1.1


@pytest.mark.parametrize(
    "points, kwargs, match",
    [
        (np.zeros((10, 2)), {}, "same place"),
        ([[0, 0], [1, 1]], {}, "at least 3 points"),
        ([[0, 0], [1, np.nan], [2, 0]], {}, "non-finite"),
        (np.ones((5, 4)), {}, "shape"),
        ([[0, 0], [1, 0], [0, 1]], {"offset": -1.0}, "positive"),
        ([[0, 0], [1, 0], [0, 1]], {"n_vertices": 2}, "at least 3 vertices"),
        ([[0, 0], [1, 0], [0, 1]], {"level": 30}, "--level"),
        ("text", {}, "array of numbers"),
        # 512**3 cells: refused before anything is allocated
        (np.random.default_rng(0).random((50, 3)), {"level": 9}, "voxel grid would have"),
    ],
)
def test_bad_input_is_refused_with_a_clear_message(points, kwargs, match):
    with pytest.raises(hcvis.HcvisInputError, match=match):
        make_cage(points, **kwargs)


def test_mesh_points_tells_2d_from_3d():
    assert mesh_points(np.random.rand(10, 2))[2] == 2
    flat = np.column_stack([np.random.rand(10, 2), np.zeros(10)])
    assert mesh_points(flat)[2] == 2
    assert mesh_points(np.random.rand(10, 3))[2] == 3


# ---------------------------------------------------------------------------------------
# the command line
# ---------------------------------------------------------------------------------------
def _run(capsys, *argv: str) -> tuple[int, str, str]:
    from hcvis.cli import main

    try:
        status = main(list(argv))
    except SystemExit as exc:  # argparse's own errors (exit status 2)
        status = int(exc.code)
    out, err = capsys.readouterr()
    return status, out, err


def test_cli_cage_on_the_character_then_compute(tmp_path, capsys):
    cage_path = str(tmp_path / "cage.obj")
    status, out, err = _run(
        capsys, "cage", os.path.join(DATA, "3d", "limbs_character.obj"), "-o", cage_path,
        "--vertices", "200",
    )
    assert status == 0, err
    assert "every mesh point inside" in out and "smallest angle" in out
    cage = hcvis.io.read_cage(cage_path)
    assert 180 <= cage.n_vertices <= 220
    points = np.asarray(pv.read(os.path.join(DATA, "3d", "limbs_character.obj")).points, dtype=float)
    assert _surface.contains(cage, points, tol=0.0).all()
    field_path = str(tmp_path / "f.vti")
    status, out, err = _run(capsys, "compute", cage_path, "--level", "6", "-o", field_path)
    assert status == 0, err
    assert hcvis.HarmonicField.load(field_path).weights(points).shape == (len(points), cage.n_vertices)


def test_cli_cage_2d_csv_points_to_csv(tmp_path, capsys):
    source = tmp_path / "points.csv"
    t = np.linspace(0, 2 * np.pi, 300, endpoint=False)
    ring = np.column_stack([np.cos(t) * (1 + 0.3 * np.cos(5 * t)), np.sin(t) * (1 + 0.3 * np.cos(5 * t))])
    np.savetxt(source, ring, delimiter=",")
    out_path = str(tmp_path / "cage.csv")
    status, out, err = _run(capsys, "cage", str(source), "-o", out_path, "--vertices", "30", "--offset", "0.05")
    assert status == 0, err
    cage = hcvis.io.read_cage(out_path)
    assert 27 <= cage.n_vertices <= 33
    assert _margins_2d(cage, ring).min() >= 0.05


@pytest.mark.parametrize(
    "extra, match",
    [
        (["--offset", "-1"], "positive distance"),
        (["--offset", "nan"], "positive distance"),
        (["--vertices", "2"], "at least 3"),
        (["--level", "40"], "--level"),
    ],
)
def test_cli_cage_bad_options_exit_2_with_one_line_and_no_file(tmp_path, capsys, extra, match):
    out_path = tmp_path / "cage.csv"
    status, out, err = _run(capsys, "cage", os.path.join(DATA, "figure_mesh.vtp"), "-o", str(out_path), *extra)
    assert status == 2
    assert len(err.strip().splitlines()) == 1 and match in err, err
    assert not out_path.exists()


def test_cli_cage_bad_files_exit_2(tmp_path, capsys):
    status, _, err = _run(capsys, "cage", str(tmp_path / "missing.obj"), "-o", str(tmp_path / "c.obj"))
    assert status == 2 and "Traceback" not in err
    status, _, err = _run(capsys, "cage", os.path.join(DATA, "figure_mesh.vtp"), "-o", str(tmp_path / "c.vti"))
    assert status == 2 and ".vti" in err
    # a 3D mesh cannot have a point-list cage: refused before any work
    status, _, err = _run(capsys, "cage", os.path.join(DATA, "3d", "airplane_mesh.vtp"), "-o", str(tmp_path / "c.csv"))
    assert status == 2 and "a 3D cage" in err, err
    garbage = tmp_path / "bad.obj"
    garbage.write_text("v 1 2\nf 1 2 9\nnonsense\n")
    status, _, err = _run(capsys, "cage", str(garbage), "-o", str(tmp_path / "c.obj"))
    assert status == 2 and len(err.strip().splitlines()) == 1, err
    assert not (tmp_path / "c.obj").exists()


def test_cli_cage_too_few_vertices_names_the_smallest_that_works(tmp_path, capsys):
    out_path = tmp_path / "c.obj"
    status, _, err = _run(
        capsys, "cage", os.path.join(DATA, "3d", "airplane_mesh.vtp"), "-o", str(out_path),
        "--vertices", "10", "--level", "5",
    )
    assert status == 2
    assert "the smallest vertex count that worked is" in err and "--vertices" in err
    assert not out_path.exists()


def test_demo_auto_cage_off_screen_poses_the_made_cage(tmp_path, capsys):
    from hcvis.cli.demo_cmd import auto_cage_model

    status, out, err = _run(capsys, "demo", "--no-window", "--auto-cage", "-o", str(tmp_path),
                            "--level", "5", "--size", "400x300")
    assert status == 0, err
    assert "made by hcvis cage" in out
    picture = pv.read(str(tmp_path / "hcvis-demo.png"))
    pixels = np.asarray(picture.point_data[picture.point_data.keys()[0]])
    assert len(np.unique(pixels.reshape(len(pixels), -1), axis=0)) > 50  # not blank
    model = auto_cage_model(level=4)
    moved = np.linalg.norm(model.moved_vertices - model.cage.vertices, axis=1) > 1e-9
    assert 0 < moved.sum() < model.cage.n_vertices // 2  # the right arm's vertices only
    assert (model.cage.vertices[moved, 0] > 0.9).all()
    assert auto_cage_model(level=4, cage=False).cage is None  # the window's start
