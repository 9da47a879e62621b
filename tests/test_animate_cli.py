"""``hcvis animate``: every output from one cage, one mesh and three poses; bad input."""

from __future__ import annotations

import os

import numpy as np
import pytest

import hcvis
import hcvis.io
from hcvis.animation import PoseSequence

DATA = os.path.join(os.path.dirname(__file__), "..", "data", "3d")
CAGE = os.path.join(DATA, "character_cage.obj")
MESH = os.path.join(DATA, "character_mesh.obj")
RAISED = os.path.join(DATA, "character_posed_cage.obj")


@pytest.fixture(scope="module")
def inputs(tmp_path_factory):
    """A saved level-4 field of the character's cage and three pose files."""
    folder = tmp_path_factory.mktemp("animate")
    cage = hcvis.io.read_cage(CAGE)
    field = hcvis.harmonic_field(cage, level=4)
    field.save(str(folder / "field.vti"))
    squat = np.asarray(cage.vertices) * [1.0, 0.9, 1.0] + [0.05, 0.0, 0.0]
    hcvis.io.write_points(squat, str(folder / "squat.csv"))
    return {"folder": folder, "field": str(folder / "field.vti"), "cage": cage,
            "poses": [CAGE, RAISED, str(folder / "squat.csv")]}


def _animate(run_cli, inputs, output, *extra):
    return run_cli("animate", CAGE, MESH, "--poses", *inputs["poses"], "--field", inputs["field"],
                   *extra, "-o", output)


def test_every_frame_equals_hcvis_deform_on_that_frames_cage(run_cli, inputs, tmp_path):
    status, out, err = _animate(run_cli, inputs, tmp_path / "walk.obj", "--times", "0", "1", "3",
                                "--frames", "5", "--interpolation", "catmull-rom", "-q")
    assert status == 0, err
    frames = sorted(n for n in os.listdir(tmp_path) if n.startswith("walk_"))
    assert frames == [f"walk_{i:04d}.obj" for i in range(1, 6)]
    cage = inputs["cage"]
    poses = [hcvis.io.read_moved_cage(p, cage) for p in inputs["poses"]]
    sequence = PoseSequence.make(cage, poses, times=[0, 1, 3], interpolation="catmull-rom")
    for name, cage_at in zip(frames, sequence.cages_at(np.linspace(0, 3, 5))):
        moved = tmp_path / f"{name}.cage.csv"
        hcvis.io.write_points(cage_at, str(moved))
        single = tmp_path / f"single_{name}"
        status, _, err = run_cli("deform", CAGE, MESH, "--moved", moved, "--field", inputs["field"],
                                 "-o", single, "-q")
        assert status == 0, err
        animated = np.asarray(hcvis.io.read_mesh(str(tmp_path / name)).points)
        deformed = np.asarray(hcvis.io.read_mesh(str(single)).points)
        scale = np.abs(deformed).max()
        np.testing.assert_allclose(animated, deformed, rtol=0, atol=1e-12 * scale)
        # the records of the OBJ are kept as 'hcvis deform' keeps them: only v/vn lines differ
        assert _non_vertex_lines(tmp_path / name) == _non_vertex_lines(MESH)


def _non_vertex_lines(path):
    with open(path, "rb") as f:
        return [line for line in f.read().splitlines() if not line.startswith((b"v ", b"vn "))]


def test_glb_pvd_npz_from_the_command_line(run_cli, inputs, tmp_path):
    pytest.importorskip("pygltflib")
    status, out, err = _animate(run_cli, inputs, tmp_path / "walk.glb", "--seconds", "2",
                                "--weights", "8")
    assert status == 0, err
    assert "3 morph targets (keyframes)" in out and "sparse weights, 8 a point" in out
    status, out, err = _animate(run_cli, inputs, tmp_path / "walk.pvd", "--frames", "4")
    assert status == 0, err
    assert len(os.listdir(tmp_path / "walk")) == 4
    status, out, err = _animate(run_cli, inputs, tmp_path / "weights.npz", "--weights", "4")
    assert status == 0, err
    with np.load(tmp_path / "weights.npz") as data:
        assert data["weights"].shape[1] == 4 and data["error"].shape == (3,)


@pytest.mark.parametrize("ext", [".gif", ".mp4"])
def test_movies_have_one_picture_a_frame_that_shows_the_mesh(run_cli, inputs, tmp_path, ext):
    imageio = pytest.importorskip("imageio.v3")
    if ext == ".mp4":
        pytest.importorskip("imageio_ffmpeg")
    path = tmp_path / f"walk{ext}"
    status, out, err = _animate(run_cli, inputs, path, "--frames", "6", "--size", "320x240",
                                "--mesh-colouring", "displacement")
    assert status == 0, err
    frames = _mp4_frames(path) if ext == ".mp4" else imageio.imread(path, index=None)
    # a GIF merges two equal pictures in a row; these six frames all differ
    assert frames.shape[0] == 6 and frames.shape[1:3] == (240, 320)
    first, middle = frames[0].astype(int), frames[3].astype(int)
    assert np.abs(first - middle).max() > 50  # the mesh moved between them
    assert len(np.unique(middle.reshape(-1, middle.shape[-1]), axis=0)) > 20  # not blank


def _mp4_frames(path, size=(320, 240)):
    """(F, H, W, 3) uint8: the movie decoded by imageio-ffmpeg's own ffmpeg."""
    import subprocess

    import imageio_ffmpeg

    done = subprocess.run([imageio_ffmpeg.get_ffmpeg_exe(), "-v", "error", "-i", str(path),
                           "-f", "rawvideo", "-pix_fmt", "rgb24", "-"],
                          capture_output=True, check=True, timeout=120)
    width, height = size
    return np.frombuffer(done.stdout, np.uint8).reshape(-1, height, width, 3)


@pytest.mark.parametrize(
    ("extra", "output", "message"),
    [
        (("--times", "0", "1"), "walk.glb", "2 keyframe times for 3 poses"),
        (("--times", "0", "2", "1"), "walk.glb", "must increase"),
        (("--frames", "0"), "walk.pvd", "--frames must be 1 to"),
        (("--fps", "-3"), "walk.gif", "--fps must be a positive number"),
        (("--weights", "0"), "walk.npz", "--weights must be 1 to"),
        ((), "walk.png", "is written as"),
    ],
)
def test_bad_input_is_one_line_and_exit_2_with_nothing_written(run_cli, inputs, tmp_path, extra,
                                                               output, message):
    status, out, err = _animate(run_cli, inputs, tmp_path / output, *extra)
    assert status == 2
    assert message in err and len(err.strip().splitlines()) == 1
    assert os.listdir(tmp_path) == []


def test_a_pose_that_does_not_match_the_cage_is_refused_before_any_work(run_cli, inputs, tmp_path):
    wrong = tmp_path / "wrong.csv"
    hcvis.io.write_points(np.zeros((5, 3)) + [0, 0, 1.0], str(wrong))
    status, out, err = run_cli("animate", CAGE, MESH, "--poses", CAGE, wrong, "--field",
                               inputs["field"], "-o", tmp_path / "walk.glb")
    assert status == 2 and "wrong.csv" in err and len(err.strip().splitlines()) == 1
    assert sorted(os.listdir(tmp_path)) == ["wrong.csv"]


def test_a_glb_of_a_point_cloud_is_refused(run_cli, inputs, tmp_path):
    cloud = tmp_path / "cloud.csv"
    hcvis.io.write_points(np.array([[0.0, 1.0, 0.0], [0.1, 1.2, 0.0]]), str(cloud))
    status, out, err = run_cli("animate", CAGE, cloud, "--poses", CAGE, RAISED, "--field",
                               inputs["field"], "-o", tmp_path / "walk.glb")
    assert status == 2 and "has no faces" in err
    assert sorted(os.listdir(tmp_path)) == ["cloud.csv"]


def test_demo_animate_writes_a_gif_of_the_figure_moving(run_cli, tmp_path):
    imageio = pytest.importorskip("imageio.v3")
    status, out, err = run_cli("demo", "--animate", "--level", "5", "--size", "160x120",
                               "-o", tmp_path)
    assert status == 0, err
    assert os.listdir(tmp_path) == ["hcvis-demo.gif"]
    frames = imageio.imread(tmp_path / "hcvis-demo.gif", index=None)
    assert frames.shape[1:3] == (120, 160) and frames.shape[0] >= 30
    assert np.abs(frames[0].astype(int) - frames[12].astype(int)).max() > 50


def test_a_scene_file_brings_its_mesh_poses_and_times(run_cli, inputs, tmp_path):
    from hcvis.model import Model

    mesh = hcvis.io.read_mesh(MESH)
    model = Model(inputs["cage"], mesh, level=4)
    model.mesh_path = MESH
    model.keep_pose("rest", time=0.0)
    model.set_moved(hcvis.io.read_moved_cage(RAISED, inputs["cage"]))
    model.keep_pose("raised", time=1.5)
    scene = tmp_path / "walk.json"
    hcvis.io.write_scene(scene, model.to_scene_file())
    status, out, err = run_cli("animate", scene, "--field", inputs["field"], "--frames", "4",
                               "-o", tmp_path / "walk.pvd")
    assert status == 0, err
    assert "2 poses" in out
    import xml.etree.ElementTree as ET

    times = [float(e.get("timestep")) for e in ET.parse(tmp_path / "walk.pvd").getroot().iter("DataSet")]
    assert times == pytest.approx([0.0, 0.5, 1.0, 1.5])
    bare = tmp_path / "bare.json"
    model.delete_pose(1)
    model.delete_pose(0)
    hcvis.io.write_scene(bare, model.to_scene_file())
    status, out, err = run_cli("animate", bare, "--field", inputs["field"], "-o", tmp_path / "x.glb")
    assert status == 2 and "no poses" in err
