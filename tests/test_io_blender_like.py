"""The OBJ example of data/ (as Blender exports: mtllib, o, v, vt, vn, s, usemtl, f
v/vt/vn quads with UV seams) through the command line, end to end (issue #10.6)."""

from __future__ import annotations

import importlib.util
import os

import numpy as np
import pytest

from hcvis import io
from hcvis.cli import main

SCRIPT = os.path.join(os.path.dirname(__file__), "..", "data", "make_character_obj.py")


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    spec = importlib.util.spec_from_file_location("make_character_obj", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    folder = tmp_path_factory.mktemp("character")
    module.write(str(folder))
    return folder


def _records(path, keep=lambda line: not line.startswith(("v ", "vn "))):
    with open(path, encoding="ascii") as fh:
        return [line for line in fh.read().splitlines() if keep(line)]


def test_the_example_has_seams_quads_and_the_records_blender_writes(files):
    mesh_text = (files / "character_mesh.obj").read_text()
    for word in ("# Blender", "mtllib ", "\no ", "\nv ", "\nvt ", "\nvn ", "\ns ", "\nusemtl "):
        assert word in mesh_text
    mesh = io.read_mesh(files / "character_mesh.obj")
    n_v = len(_records(files / "character_mesh.obj", lambda ln: ln.startswith("v ")))
    n_vt = len(_records(files / "character_mesh.obj", lambda ln: ln.startswith("vt ")))
    assert mesh.n_points == n_v < n_vt  # seams: more vt records than vertices
    cage = io.read_cage(files / "character_cage.obj")
    quads = _records(files / "character_cage.obj", lambda ln: ln.startswith("f "))
    assert all(len(q.split()) == 5 for q in quads)
    assert cage.n_vertices == len(_records(files / "character_cage.obj", lambda ln: ln.startswith("v ")))
    assert len(cage.faces) == 2 * len(quads)


def test_compute_and_deform_write_the_posed_obj_record_for_record(files, capsys):
    field = str(files / "f.vti")
    assert main(["compute", str(files / "character_cage.obj"), "--level", "4", "-o", field]) == 0
    posed = str(files / "posed.obj")
    status = main(["deform", str(files / "character_cage.obj"), str(files / "character_mesh.obj"),
                   "--moved", str(files / "character_posed_cage.obj"), "--field", field, "-o", posed])
    assert status == 0, capsys.readouterr().err
    # every record but v and vn as it was; as many v and vn records
    assert _records(posed) == _records(files / "character_mesh.obj")
    for prefix in ("v ", "vn "):
        count = lambda p: len(_records(p, lambda ln: ln.startswith(prefix)))  # noqa: E731
        assert count(posed) == count(files / "character_mesh.obj")
    rest, moved = io.read_mesh(files / "character_mesh.obj"), io.read_mesh(posed)
    shift = np.linalg.norm(moved.points - rest.points, axis=1)
    raised = rest.points[:, 0] > 0.6  # the right arm's hand moved, the left one did not
    assert shift[raised].min() > 0.05 and shift[rest.points[:, 0] < -0.6].max() < 1e-2
    vn = np.array([[float(t) for t in ln.split()[1:]] for ln in _records(posed, lambda ln: ln.startswith("vn "))])
    np.testing.assert_allclose(np.linalg.norm(vn, axis=1), 1.0, atol=1e-12)


def test_deform_at_rest_gives_the_file_back(files, capsys):
    field = str(files / "f_rest.vti")
    assert main(["compute", str(files / "character_cage.obj"), "--level", "3", "-o", field]) == 0
    out = str(files / "rest.obj")
    assert main(["deform", str(files / "character_cage.obj"), str(files / "character_mesh.obj"),
                 "--moved", str(files / "character_cage.obj"), "--field", field, "-o", out]) == 0
    rest, back = io.read_mesh(files / "character_mesh.obj"), io.read_mesh(out)
    scale = np.abs(rest.points).max()
    np.testing.assert_allclose(back.points, rest.points, rtol=0, atol=1e-12 * scale)
    assert _records(out) == _records(files / "character_mesh.obj")


def test_the_files_in_data_are_the_scripts_output(files):
    data = os.path.join(os.path.dirname(__file__), "..", "data", "3d")
    for name in ("character_mesh.obj", "character_cage.obj", "character_posed_cage.obj", "character.mtl"):
        with open(os.path.join(data, name), "rb") as fh:
            assert fh.read() == (files / name).read_bytes(), name
