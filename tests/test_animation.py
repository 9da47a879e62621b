"""Pose sequences: interpolation between keyframes, frame after frame deformation, and the
files of hcvis.export (glTF morph targets, ParaView series, frame sequences, sparse weights)."""

from __future__ import annotations

import json
import os
import struct
import xml.etree.ElementTree as ET

import numpy as np
import pytest

import hcvis
import hcvis.io
from hcvis import export
from hcvis.animation import PoseSequence, deform_sequence

DATA = os.path.join(os.path.dirname(__file__), "..", "data", "3d")


# ---------------------------------------------------------------------------------------
# interpolation
# ---------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def square():
    return hcvis.Cage([[0, 0], [2, 0], [2, 1], [0, 1]])


def _random_poses(cage, count, seed=0):
    rng = np.random.default_rng(seed)
    return [np.asarray(cage.vertices) + 0.2 * rng.standard_normal(np.shape(cage.vertices))
            for _ in range(count)]


def test_linear_frames_are_the_straight_blend_of_the_two_poses_around_them(square):
    poses = _random_poses(square, 3)
    sequence = PoseSequence.make(square, poses, times=[0.0, 1.0, 3.0])
    cages = sequence.cages_at([0.25, 2.0, 3.0])
    np.testing.assert_allclose(cages[0], 0.75 * poses[0] + 0.25 * poses[1], atol=1e-15)
    np.testing.assert_allclose(cages[1], 0.5 * poses[1] + 0.5 * poses[2], atol=1e-15)
    np.testing.assert_array_equal(cages[2], poses[2])


@pytest.mark.parametrize("interpolation", ["linear", "catmull-rom"])
def test_every_keyframe_is_reached_exactly_and_the_ends_hold(square, interpolation):
    poses = _random_poses(square, 4, seed=1)
    times = [0.0, 0.5, 2.0, 2.25]
    sequence = PoseSequence.make(square, poses, times=times, interpolation=interpolation)
    for t, pose in zip(times, poses):
        np.testing.assert_array_equal(sequence.cages_at([t])[0], pose)
    np.testing.assert_array_equal(sequence.cages_at([-5.0])[0], poses[0])
    np.testing.assert_array_equal(sequence.cages_at([9.0])[0], poses[-1])
    blend = sequence.blend_weights(np.linspace(-1, 3, 57))
    np.testing.assert_allclose(blend.sum(axis=1), 1.0, atol=1e-14)


def test_catmull_rom_on_even_times_is_the_textbook_matrix_form(square):
    """The uniform Catmull-Rom segment between P1 and P2 (tau = 1/2), written out."""
    poses = _random_poses(square, 4, seed=2)
    sequence = PoseSequence.make(square, poses, interpolation="catmull-rom")
    p0, p1, p2, p3 = poses
    for s in (0.1, 0.5, 0.8):
        expected = 0.5 * ((2 * p1) + (-p0 + p2) * s + (2 * p0 - 5 * p1 + 4 * p2 - p3) * s**2
                          + (-p0 + 3 * p1 - 3 * p2 + p3) * s**3)
        np.testing.assert_allclose(sequence.cages_at([1.0 + s])[0], expected, atol=1e-13)


def test_catmull_rom_velocity_is_continuous_through_a_keyframe_on_uneven_times(square):
    poses = _random_poses(square, 3, seed=3)
    sequence = PoseSequence.make(square, poses, times=[0.0, 0.3, 2.0], interpolation="catmull-rom")
    h = 1e-6
    before = (sequence.cages_at([0.3])[0] - sequence.cages_at([0.3 - h])[0]) / h
    after = (sequence.cages_at([0.3 + h])[0] - sequence.cages_at([0.3])[0]) / h
    np.testing.assert_allclose(before, after, atol=1e-4)
    # the linear one has a kink there (the test can tell)
    linear = PoseSequence.make(square, poses, times=[0.0, 0.3, 2.0])
    kink = (linear.cages_at([0.3 + h])[0] - linear.cages_at([0.3])[0]) / h - (
        linear.cages_at([0.3])[0] - linear.cages_at([0.3 - h])[0]) / h
    assert np.abs(kink).max() > 1e-2


def test_catmull_rom_with_two_poses_is_the_linear_motion(square):
    poses = _random_poses(square, 2, seed=4)
    at = np.linspace(0, 1, 11)
    smooth = PoseSequence.make(square, poses, interpolation="catmull-rom").cages_at(at)
    straight = PoseSequence.make(square, poses).cages_at(at)
    np.testing.assert_allclose(smooth, straight, atol=1e-14)


@pytest.mark.parametrize(
    ("times", "message"),
    [([0.0, 0.0, 1.0], "must increase"), ([0.0, 1.0], "2 keyframe times for 3 poses"),
     ([0.0, float("nan"), 1.0], "finite")],
)
def test_bad_keyframe_times_are_refused_with_the_reason(square, times, message):
    with pytest.raises(hcvis.HcvisInputError, match=message):
        PoseSequence.make(square, _random_poses(square, 3), times=times)


def test_a_pose_of_another_cage_is_refused(square):
    with pytest.raises(hcvis.CageError, match="must match"):
        PoseSequence.make(square, [np.zeros((5, 2))])
    with pytest.raises(hcvis.HcvisInputError, match="interpolation"):
        PoseSequence.make(square, [square.vertices], interpolation="cubic")


# ---------------------------------------------------------------------------------------
# deforming frame after frame
# ---------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def character():
    """The OBJ character (UV seams), its cage, a field, three poses and a deformer."""
    mesh = hcvis.io.read_mesh(os.path.join(DATA, "character_mesh.obj"))
    cage = hcvis.io.read_cage(os.path.join(DATA, "character_cage.obj"))
    raised = hcvis.io.read_moved_cage(os.path.join(DATA, "character_posed_cage.obj"), cage)
    rest = np.asarray(cage.vertices)
    squat = rest * [1.0, 0.9, 1.0] + [0.05, 0.0, 0.0]
    field = hcvis.harmonic_field(cage, level=4)
    deformer = hcvis.Deformer(field, mesh)
    return {"mesh": mesh, "cage": cage, "poses": [rest, raised, squat], "field": field,
            "deformer": deformer}


@pytest.mark.parametrize("interpolation", ["linear", "catmull-rom"])
def test_each_frame_is_the_deformation_of_that_frames_cage(character, interpolation):
    deformer = character["deformer"]
    sequence = PoseSequence.make(character["cage"], character["poses"], times=[0, 1, 3],
                                 interpolation=interpolation)
    out = np.empty((deformer.n_points, 3))
    frames = list(deform_sequence(deformer, sequence, frames=7, out=out))
    assert [f.index for f in frames] == list(range(7))
    np.testing.assert_allclose([f.time for f in frames], np.linspace(0, 3, 7))
    assert all(f.points is out for f in frames)  # in place, frame after frame
    fresh = hcvis.Deformer(character["field"], character["mesh"])
    for frame in deform_sequence(deformer, sequence, frames=7):
        np.testing.assert_array_equal(frame.cage_vertices, sequence.cages_at([frame.time])[0])
        np.testing.assert_allclose(frame.points, fresh.deform(frame.cage_vertices),
                                   rtol=0, atol=1e-12)


def test_the_deformed_frames_are_the_same_blend_of_the_deformed_keyframes(character):
    """What lets a glTF file's morph targets replay the motion: p(sum b_k C_k) =
    p + sum b_k (p(C_k) - p), for the smooth interpolation too."""
    deformer = character["deformer"]
    sequence = PoseSequence.make(character["cage"], character["poses"], times=[0, 1, 3],
                                 interpolation="catmull-rom")
    rest = np.asarray(deformer.points)
    keyed = [deformer.deform(p) - rest for p in sequence.poses]
    at = np.linspace(0, 3, 9)
    blend = sequence.blend_weights(at)
    for t, b in zip(at, blend):
        expected = rest + sum(w * d for w, d in zip(b, keyed))
        np.testing.assert_allclose(deformer.deform(sequence.cages_at([t])[0]), expected,
                                   atol=1e-12)


# ---------------------------------------------------------------------------------------
# glTF: a strict structural reading that shares no code with the writer
# ---------------------------------------------------------------------------------------
_COMPONENTS = {5120: ("b", 1), 5121: ("B", 1), 5122: ("h", 2), 5123: ("H", 2),
               5125: ("I", 4), 5126: ("f", 4)}
_WIDTHS = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}


def read_glb_strictly(data: bytes):
    """(json, accessor arrays) of a .glb, checking what glTF 2.0 requires of its layout."""
    magic, version, length = struct.unpack_from("<4sII", data, 0)
    assert magic == b"glTF" and version == 2 and length == len(data)
    json_length, json_type = struct.unpack_from("<I4s", data, 12)
    assert json_type == b"JSON" and json_length % 4 == 0
    doc = json.loads(data[20:20 + json_length].decode("utf-8"))
    offset = 20 + json_length
    bin_length, bin_type = struct.unpack_from("<I4s", data, offset)
    assert bin_type == b"BIN\x00" and bin_length % 4 == 0
    assert offset + 8 + bin_length == len(data)
    blob = data[offset + 8:offset + 8 + bin_length]
    assert doc["asset"]["version"] == "2.0"
    assert len(doc["buffers"]) == 1 and doc["buffers"][0]["byteLength"] <= bin_length
    arrays = []
    for accessor in doc["accessors"]:
        view = doc["bufferViews"][accessor["bufferView"]]
        fmt, size = _COMPONENTS[accessor["componentType"]]
        width = _WIDTHS[accessor["type"]]
        start = view.get("byteOffset", 0) + accessor.get("byteOffset", 0)
        assert start % size == 0, "accessor not aligned to its component size"
        nbytes = accessor["count"] * width * size
        assert start + nbytes <= view.get("byteOffset", 0) + view["byteLength"] <= bin_length
        values = np.frombuffer(blob, dtype=np.dtype(fmt).newbyteorder("<"), count=accessor["count"] * width,
                               offset=start).reshape(accessor["count"], width)
        if "min" in accessor:
            np.testing.assert_array_equal(values.min(axis=0), np.float32(accessor["min"]).astype(values.dtype))
            np.testing.assert_array_equal(values.max(axis=0), np.float32(accessor["max"]).astype(values.dtype))
        arrays.append(values)
    for mesh in doc["meshes"]:
        for primitive in mesh["primitives"]:
            n = doc["accessors"][primitive["attributes"]["POSITION"]]["count"]
            for name, index in primitive["attributes"].items():
                assert name in ("POSITION", "NORMAL", "TEXCOORD_0") or name.startswith("_")
                assert doc["accessors"][index]["count"] == n
            assert "min" in doc["accessors"][primitive["attributes"]["POSITION"]]
            assert arrays[primitive["indices"]].max() < n
            assert len(mesh["weights"]) == len(primitive["targets"])
            for target in primitive["targets"]:
                assert "min" in doc["accessors"][target["POSITION"]]  # required
                assert all(doc["accessors"][i]["count"] == n for i in target.values())
    for animation in doc["animations"]:
        for sampler in animation["samplers"]:
            times = arrays[sampler["input"]].ravel()
            assert (np.diff(times) > 0).all() and times[0] >= 0
        for channel in animation["channels"]:
            node = doc["nodes"][channel["target"]["node"]]
            n_targets = len(doc["meshes"][node["mesh"]]["primitives"][0]["targets"])
            sampler = animation["samplers"][channel["sampler"]]
            assert channel["target"]["path"] == "weights"
            assert len(arrays[sampler["output"]]) == n_targets * len(arrays[sampler["input"]])
    return doc, arrays


def _primitive(doc):
    return doc["meshes"][0]["primitives"][0]


@pytest.fixture(scope="module")
def glb_file(character, tmp_path_factory):
    pytest.importorskip("pygltflib")
    path = tmp_path_factory.mktemp("glb") / "walk.glb"
    sequence = PoseSequence.make(character["cage"], character["poses"], times=[0, 1, 3])
    sparse = export.sparse_weights(character["deformer"], 6)
    info = export.write_glb(path, character["deformer"], sequence, sparse=sparse)
    return path, sequence, info, sparse


def test_glb_morph_target_k_is_pose_k_minus_rest_in_float32(character, glb_file):
    path, sequence, info, _ = glb_file
    doc, arrays = read_glb_strictly(path.read_bytes())
    deformer, mesh = character["deformer"], character["mesh"]
    primitive = _primitive(doc)
    assert info["targets"] == len(primitive["targets"]) == 3
    assert doc["meshes"][0]["extras"]["targetNames"] == ["pose_1", "pose_2", "pose_3"]
    rest = np.asarray(deformer.points)
    positions = arrays[primitive["attributes"]["POSITION"]]
    # which mesh point each glTF vertex is: the nearest rest point (exact float32 copies)
    point_of = _match_points(positions, rest)
    for k, target in enumerate(primitive["targets"]):
        expected = (deformer.deform(sequence.poses[k]) - rest).astype(np.float32)[point_of]
        np.testing.assert_array_equal(arrays[target["POSITION"]], expected)
    # every OBJ point is there, and seam points more than once (one per UV)
    assert set(point_of) == set(range(mesh.n_points))
    assert len(positions) > mesh.n_points


def _match_points(positions, rest):
    from scipy.spatial import cKDTree

    distance, index = cKDTree(rest.astype(np.float32)).query(positions.astype(np.float64))
    assert distance.max() == 0.0
    return index


def test_glb_uvs_are_the_obj_records_flipped_and_faces_are_the_objs(character, glb_file):
    from hcvis._files import obj as _obj

    path, *_ = glb_file
    doc, arrays = read_glb_strictly(path.read_bytes())
    primitive = _primitive(doc)
    uv = arrays[primitive["attributes"]["TEXCOORD_0"]]
    mesh = character["mesh"]
    table = np.asarray(mesh.field_data[_obj.TEXCOORDS_KEY])[:, :2]
    corner_vt = np.asarray(mesh.field_data[_obj.CORNER_VT_KEY])
    # each glTF vertex is one (point, vt record) pair of the file's face corners, v flipped
    point_of = _match_points(arrays[primitive["attributes"]["POSITION"]],
                             np.asarray(character["deformer"].points))
    written = {(int(p), *r) for p, r in zip(point_of, uv.tolist())}
    corners = np.concatenate(_faces(mesh))
    flipped = np.column_stack([table[corner_vt, 0], 1.0 - table[corner_vt, 1]]).astype(np.float32)
    records = {(int(p), *r) for p, r in zip(corners, flipped.tolist())}
    assert written == records
    triangles = arrays[primitive["indices"]].reshape(-1, 3)
    n_triangles = sum(len(c) - 2 for c in _faces(mesh))
    assert len(triangles) == n_triangles
    normals = arrays[primitive["attributes"]["NORMAL"]]
    np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0, atol=1e-6)


def _faces(mesh):
    faces = np.asarray(mesh.faces)
    out, i = [], 0
    while i < len(faces):
        out.append(faces[i + 1:i + 1 + faces[i]])
        i += faces[i] + 1
    return out


def test_glb_animation_plays_each_keyframe_at_its_time(glb_file):
    path, sequence, *_ = glb_file
    doc, arrays = read_glb_strictly(path.read_bytes())
    sampler = doc["animations"][0]["samplers"][0]
    np.testing.assert_array_equal(arrays[sampler["input"]].ravel(), np.float32([0, 1, 3]))
    np.testing.assert_array_equal(arrays[sampler["output"]].reshape(3, 3), np.eye(3, dtype=np.float32))
    assert sampler["interpolation"] == "LINEAR"


def test_glb_carries_the_sparse_weights_as_custom_attributes(character, glb_file):
    path, _, _, sparse = glb_file
    doc, arrays = read_glb_strictly(path.read_bytes())
    attributes = _primitive(doc)["attributes"]
    assert {"_HCVIS_CAGE_INDICES_0", "_HCVIS_CAGE_INDICES_1", "_HCVIS_CAGE_WEIGHTS_0",
            "_HCVIS_CAGE_WEIGHTS_1"} <= set(attributes)
    point_of = _match_points(arrays[attributes["POSITION"]], np.asarray(character["deformer"].points))
    weights = np.hstack([arrays[attributes["_HCVIS_CAGE_WEIGHTS_0"]], arrays[attributes["_HCVIS_CAGE_WEIGHTS_1"]]])
    indices = np.hstack([arrays[attributes["_HCVIS_CAGE_INDICES_0"]], arrays[attributes["_HCVIS_CAGE_INDICES_1"]]])
    np.testing.assert_array_equal(weights[:, :6], sparse.weights[point_of].astype(np.float32))
    np.testing.assert_array_equal(weights[:, 6:], 0.0)
    np.testing.assert_array_equal(indices[:, :6], sparse.indices[point_of])


def test_glb_per_frame_targets_with_smooth_poses(character, tmp_path):
    pytest.importorskip("pygltflib")
    sequence = PoseSequence.make(character["cage"], character["poses"], times=[0, 1, 3],
                                 interpolation="catmull-rom")
    at = sequence.frame_times(5)
    path = tmp_path / "frames.glb"
    export.write_glb(path, character["deformer"], sequence, frame_times=at, per_frame=True)
    doc, arrays = read_glb_strictly(path.read_bytes())
    primitive = _primitive(doc)
    assert len(primitive["targets"]) == 5
    rest = np.asarray(character["deformer"].points)
    point_of = _match_points(arrays[primitive["attributes"]["POSITION"]], rest)
    for target, cage in zip(primitive["targets"], sequence.cages_at(at)):
        expected = (character["deformer"].deform(cage) - rest).astype(np.float32)[point_of]
        np.testing.assert_array_equal(arrays[target["POSITION"]], expected)


def _khronos_validator():
    """``node`` and the gltf-validator package (scripts/install.sh installs them), or None."""
    import shutil

    node = shutil.which("node")
    root = os.environ.get("HCVIS_GLTF_VALIDATOR",
                          os.path.join(os.path.dirname(__file__), "..", ".tools", "node_modules",
                                       "gltf-validator"))
    if node is None or not os.path.isdir(root):
        return None
    return node, os.path.abspath(root)


def test_glb_passes_the_khronos_validator(glb_file, tmp_path):
    import subprocess

    found = _khronos_validator()
    if found is None:
        pytest.skip("the Khronos glTF validator (npm gltf-validator) is not installed")
    node, root = found
    script = (
        "const v = require(process.argv[1]); const fs = require('fs');"
        "v.validateBytes(new Uint8Array(fs.readFileSync(process.argv[2])))"
        ".then(r => console.log(JSON.stringify(r.issues)))"
        ".catch(e => { console.error(String(e)); process.exit(3); });"
    )
    path = glb_file[0]
    done = subprocess.run([node, "-e", script, root, str(path)], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    issues = json.loads(done.stdout)
    assert issues["numErrors"] == 0 and issues["numWarnings"] == 0, issues["messages"]


# ---------------------------------------------------------------------------------------
# ParaView series, frame sequences, sparse weights
# ---------------------------------------------------------------------------------------
def test_pvd_lists_one_vtp_a_frame_with_the_distortion_arrays(character, tmp_path):
    import pyvista as pv

    sequence = PoseSequence.make(character["cage"], character["poses"], times=[0, 1, 3])
    at = sequence.frame_times(4)
    sparse = export.sparse_weights(character["deformer"], 4)
    path = tmp_path / "walk.pvd"
    assert export.write_pvd(path, character["deformer"], sequence, at, sparse=sparse) == 4
    root = ET.parse(path).getroot()
    entries = root.find("Collection").findall("DataSet")
    assert [float(e.get("timestep")) for e in entries] == pytest.approx(at)
    assert sorted(os.listdir(tmp_path / "walk")) == [f"walk_{i:04d}.vtp" for i in range(1, 5)]
    for entry, t in zip(entries, at):
        frame = pv.read(tmp_path / entry.get("file"))
        np.testing.assert_allclose(frame.points, character["deformer"].deform(sequence.cages_at([t])[0]),
                                   atol=1e-12)
        for name in ("displacement", "cage_weights", "cage_weight_indices"):
            assert name in frame.point_data
        assert {"area_ratio", "angle_distortion"} <= set(frame.cell_data)
    assert [n for n in os.listdir(tmp_path) if n.startswith(".hcvis")] == []


def test_a_failing_frame_leaves_the_previous_sequence_untouched(character, tmp_path, monkeypatch):
    import hcvis.io as hio

    sequence = PoseSequence.make(character["cage"], character["poses"])
    first = export.write_frame_sequence(tmp_path / "walk.obj", character["deformer"], sequence,
                                        sequence.frame_times(3))
    assert [os.path.basename(p) for p in first] == ["walk_0001.obj", "walk_0002.obj", "walk_0003.obj"]
    before = {name: (tmp_path / name).read_bytes() for name in os.listdir(tmp_path)}
    real = hio.write_mesh
    calls = []

    def failing(mesh, path):
        calls.append(path)
        if len(calls) == 4:
            raise OSError(28, "No space left on device", str(path))
        real(mesh, path)

    monkeypatch.setattr(hio, "write_mesh", failing)
    with pytest.raises(OSError):
        export.write_frame_sequence(tmp_path / "walk.obj", character["deformer"], sequence,
                                    sequence.frame_times(6))
    assert len(calls) == 4
    after = {name: (tmp_path / name).read_bytes() for name in os.listdir(tmp_path)}
    assert after == before  # the three old frames as they were, nothing new, no staging


def test_a_shorter_sequence_removes_the_frames_beyond_it(character, tmp_path):
    sequence = PoseSequence.make(character["cage"], character["poses"])
    export.write_frame_sequence(tmp_path / "walk.obj", character["deformer"], sequence,
                                sequence.frame_times(5))
    export.write_frame_sequence(tmp_path / "walk.obj", character["deformer"], sequence,
                                sequence.frame_times(2))
    assert sorted(os.listdir(tmp_path)) == ["walk_0001.obj", "walk_0002.obj"]


def test_a_pvd_folder_holding_other_files_is_refused(character, tmp_path):
    (tmp_path / "walk").mkdir()
    (tmp_path / "walk" / "notes.txt").write_text("mine")
    sequence = PoseSequence.make(character["cage"], character["poses"])
    with pytest.raises(hcvis.HcvisInputError, match="other files than frames"):
        export.write_pvd(tmp_path / "walk.pvd", character["deformer"], sequence, [0.0, 1.0])
    assert (tmp_path / "walk" / "notes.txt").read_text() == "mine"


def test_sparse_weights_with_every_vertex_are_the_full_deformation(character):
    deformer = character["deformer"]
    full = export.sparse_weights(deformer, deformer.cage.n_vertices)
    for pose in character["poses"]:
        assert full.error(deformer, pose) < 1e-10
    four = export.sparse_weights(deformer, 4)
    inside = deformer.inside
    np.testing.assert_allclose(four.weights[inside].sum(axis=1), 1.0, atol=1e-12)
    assert (np.diff(np.abs(four.weights), axis=1) <= 1e-15).all()  # largest first
    errors = [four.error(deformer, p) for p in character["poses"]]
    assert errors[0] == 0.0 and max(errors) > 0  # the rest pose is kept exactly, others not


def test_the_npz_alone_moves_the_mesh_as_documented(character, tmp_path):
    deformer = character["deformer"]
    sparse = export.sparse_weights(deformer, 8)
    path = tmp_path / "weights.npz"
    export.write_weights_npz(path, sparse, outside=deformer.outside, errors=[0.0, 1.0, 2.0])
    with np.load(path) as data:  # allow_pickle=False: no object arrays in the file
        assert str(data["format"]) == "hcvis-sparse-weights" and int(data["version"]) == 1
        assert data["indices"].dtype == np.int32 and data["indices"].shape == (deformer.n_points, 8)
        moved = character["poses"][1]
        step = moved - data["rest_cage"]
        by_formula = data["rest_points"] + np.einsum("mj,mjd->md", data["weights"],
                                                     step[data["indices"]])
    np.testing.assert_allclose(by_formula, sparse.deform(moved), atol=1e-12)
    assert np.linalg.norm(by_formula - deformer.deform(moved), axis=1).max() < 0.1


@pytest.mark.slow
def test_blender_imports_one_shape_key_per_keyframe(glb_file):
    """scripts/blender_import_glb.py under Debian's Blender (skipped where there is none)."""
    import shutil
    import subprocess

    blender = shutil.which("blender")
    if blender is None:
        pytest.skip("Blender is not installed (apt-get install blender python3-numpy)")
    script = os.path.join(os.path.dirname(__file__), "..", "scripts", "blender_import_glb.py")
    # Blender runs Debian's own Python, which it finds on PATH: none of this Python's
    # variables, and no folder of this Python's on PATH (it would take that one's home)
    env = {k: v for k, v in os.environ.items() if not k.startswith(("PYTHON", "PYENV"))}
    ours = os.path.dirname(os.path.realpath(__import__("sys").executable))
    env["PATH"] = os.pathsep.join(
        d for d in os.environ.get("PATH", "").split(os.pathsep)
        if d and os.path.realpath(d) != ours and ".pyenv" not in d and "venv" not in d)
    done = subprocess.run([blender, "-b", "--factory-startup", "--python", script, "--",
                           str(glb_file[0])], capture_output=True, text=True, timeout=600, env=env)
    lines = [line for line in done.stdout.splitlines() if line.startswith("HCVIS-BLENDER ")]
    assert lines, done.stdout[-2000:] + done.stderr[-2000:]
    report = json.loads(lines[-1].split(" ", 1)[1])
    (mesh,) = report["meshes"]
    assert mesh["shape_keys"] == ["Basis", "pose_1", "pose_2", "pose_3"]
    assert mesh["uv_layers"] and mesh["frame_range"] == [0.0, 3.0 * report["fps"]]
    assert [c["key"] for c in mesh["frame_checks"]] == ["pose_1", "pose_2", "pose_3"]
    assert max(c["largest_difference"] for c in mesh["frame_checks"]) < 1e-6
