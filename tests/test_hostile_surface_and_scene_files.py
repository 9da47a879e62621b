"""Surface, scene and text files that the hostile-input trial of issue #24 broke (item 7).

Through the real command line, in one runner process (tests/hostile_runner.py):

* an OBJ that starts with a UTF-8 byte order mark lost its first vertex, and every
  index shifted (8 points for 9 'v' records, deform exited 0): it now reads whole;
* PLY faces with float indices were truncated silently; a scalar ``vertex_indices``
  and an ``x`` that is a list raised tracebacks; a binary PLY element of 10**12
  records with no properties made the reader loop for ever;
* OFF face indices of 2**63 and more raised OverflowError;
* a scene whose ``"view"`` is not an object was ignored silently; a NUL or a lone
  surrogate in a scene's mesh path raised (a regression of the first trial);
* under a 2 GB address-space limit every text input failed with a bare MemoryError,
  because the reader asked for a 2 GiB buffer up front (a subprocess under prlimit).
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from test_hostile_files import _clean, _run

ROOT = Path(__file__).resolve().parents[1]
BOM = b"\xef\xbb\xbf"
TETRA_OBJ = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n"
PLY_HEAD = ("ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
            "property float z\n")
PLY_POINTS = "0 0 0\n1 0 0\n0 1 0\n0 0 1\n"
SCENE = {"format": "hcvis-scene", "version": 1, "cage": {"vertices": [[0, 0], [1, 0], [0, 1]]}}

REFUSED = {  # name: (file name, bytes, words the one line must hold)
    "PLY float face indices": ("float.ply", (
        PLY_HEAD + "element face 4\nproperty list uchar float vertex_indices\nend_header\n"
        + PLY_POINTS + "3 0.9 1.7 2.2\n3 0 1 3\n3 0 2 3\n3 1 2 3\n").encode(), "floats"),
    "PLY scalar vertex_indices": ("scalar.ply", (
        PLY_HEAD + "element face 1\nproperty int vertex_indices\nend_header\n" + PLY_POINTS
        + "2\n").encode(), "must be a list"),
    "PLY x as a list": ("xlist.ply", (
        "ply\nformat ascii 1.0\nelement vertex 3\nproperty list uchar float x\nproperty float y\n"
        "property float z\nend_header\n1 0 0 0\n1 1 0 0\n1 0 1 0\n").encode(), "not a list"),
    "PLY element of 10**12 records, no properties": ("huge.ply", (
        b"ply\nformat binary_little_endian 1.0\nelement junk 1000000000000\nelement vertex 0\n"
        b"property float x\nproperty float y\nproperty float z\nend_header\n"), "1000000000000"),
    "OFF face index 2**63": ("big.off", (
        "OFF\n4 1 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 1 9223372036854775808\n").encode(),
        "9223372036854775808"),
    "scene view a list": ("view_list.json", json.dumps(dict(SCENE, view=[1, 2])).encode(),
                          "'view' must be an object"),
    "scene view a string": ("view_str.json", json.dumps(dict(SCENE, view="big")).encode(),
                            "'view' must be an object"),
    "scene mesh path with a NUL": ("nul.json", json.dumps(dict(SCENE, mesh={"path": "a\u0000b.vtp"})).encode(),
                                   "not a file name"),
    "scene mesh path with a lone surrogate": ("surrogate.json", json.dumps(
        dict(SCENE, mesh={"path": "a\ud800b.vtp"})).encode(), "not a file name"),
}


def test_hostile_surface_and_scene_files_end_in_one_line(tmp_path):
    cases = []
    for name, (filename, data, _) in REFUSED.items():
        (tmp_path / filename).write_bytes(data)
        cases.append({"name": name, "output": None, "argv": ["info", str(tmp_path / filename)]})
    (tmp_path / "bom.obj").write_bytes(BOM + TETRA_OBJ)
    cases.append({"name": "OBJ with a BOM", "output": None, "argv": ["info", str(tmp_path / "bom.obj")]})
    results = {r["name"]: r for r in _run(tmp_path, cases)}
    for name, (_, _, words) in REFUSED.items():
        r = results[name]
        assert r["status"] == 2 and _clean(r) and words in r["stderr"], (name, r["status"], r["stderr"][-600:])
    bom = results["OBJ with a BOM"]
    assert bom["status"] == 0, bom["stderr"]


def test_an_obj_with_a_byte_order_mark_keeps_every_vertex_and_the_mark(tmp_path):
    import numpy as np

    from hcvis import io

    (tmp_path / "bom.obj").write_bytes(BOM + TETRA_OBJ)
    mesh = io.read_mesh(tmp_path / "bom.obj")
    plain = io.read_mesh(_write(tmp_path / "plain.obj", TETRA_OBJ))
    assert mesh.n_points == 4
    np.testing.assert_array_equal(mesh.points, plain.points)
    np.testing.assert_array_equal(mesh.faces, plain.faces)
    io.write_mesh(mesh, tmp_path / "out.obj")
    out = (tmp_path / "out.obj").read_bytes()
    assert out.startswith(BOM + b"v ") and out.count(b"\nv ") == 3


def _write(path: Path, data: bytes) -> Path:
    path.write_bytes(data)
    return path


def test_a_small_text_file_reads_under_a_2_gb_address_space_limit(tmp_path):
    prlimit = shutil.which("prlimit")
    if prlimit is None:
        pytest.skip("prlimit (util-linux) is not installed")
    (tmp_path / "tri.csv").write_text("0, 0\n1, 0\n0, 1\n")
    done = subprocess.run([prlimit, "--as=2000000000", sys.executable, "-m", "hcvis", "info",
                           str(tmp_path / "tri.csv")], capture_output=True, text=True,
                          cwd=ROOT, timeout=120)
    assert done.returncode == 0, done.stderr
    assert "3 vertices" in done.stdout
