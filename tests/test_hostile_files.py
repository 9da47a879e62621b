"""Crafted and corrupted files end in one clean line (issue #11 items 5, 6, 7, 10, 14).

Every case runs through the real command line in ONE subprocess
(tests/hostile_runner.py): a crash of a C++ reader kills that process and fails the
test with the case's name, instead of killing pytest. A case is handled cleanly when
the command exits 2 with one line on stderr (bounded, no terminal escapes, no
traceback, no VTK output) and leaves no output file; a mutated file that is still a
valid file may also succeed (exit 0).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest
import pyvista as pv

import hcvis
from obj_samples import BLENDER_CUBE

RUNNER = os.path.join(os.path.dirname(__file__), "hostile_runner.py")
TRIANGLE = "0, 0\n1, 0\n0, 1\n"


def _mutants(data: bytes, count: int, seed: int, header: int = 300) -> list[bytes]:
    """Byte-mutated copies: random bytes (mostly in the header), cuts, inflated numbers."""
    rng = np.random.default_rng(seed)
    out = []
    for k in range(count):
        b = bytearray(data)
        kind = k % 4
        if kind == 0:  # a few random bytes, in the header
            for _ in range(int(rng.integers(1, 5))):
                b[int(rng.integers(0, min(header, len(b))))] = int(rng.integers(0, 256))
        elif kind == 1:  # a few random bytes anywhere
            for _ in range(int(rng.integers(1, 9))):
                b[int(rng.integers(0, len(b)))] = int(rng.integers(0, 256))
        elif kind == 2:  # cut short
            b = b[: int(rng.integers(1, len(b)))]
        else:  # a number in the header made huge
            digits = [i for i in range(min(header, len(b))) if 48 <= b[i] <= 57]
            if digits:
                at = digits[int(rng.integers(0, len(digits)))]
                b[at : at + 1] = b"4000000000"
        out.append(bytes(b))
    return out


def _cases(tmp_path) -> list[dict]:
    from plyfile import PlyData, PlyElement

    d = tmp_path
    out_vti = str(d / "out_none.vti")
    cases: list[dict] = []

    def compute(name, filename, data, mode="wb"):
        path = d / filename
        path.write_bytes(data) if isinstance(data, bytes) else path.write_text(data)
        out = str(d / f"out{len(cases)}.vti")  # each case its own: a valid mutant writes one
        cases.append({"name": name, "argv": ["compute", str(path), "--level", "2", "-o", out],
                      "output": out})

    def with_field(name, field_path):
        out = str(d / f"out{len(cases)}.csv")
        cases.append({"name": name, "output": out, "argv": [
            "deform", str(d / "tri.csv"), str(d / "pts.csv"), "--moved", str(d / "tri.csv"),
            "--field", str(field_path), "-o", out]})

    (d / "tri.csv").write_text(TRIANGLE)
    (d / "pts.csv").write_text("0.2, 0.2\n0.3, 0.1\n")

    # -- PLY (#11.5): a 119-byte file claiming 4e9 vertices, ASCII and binary ------------
    for fmt in ("ascii", "binary_little_endian"):
        head = (f"ply\nformat {fmt} 1.0\nelement vertex 4000000000\nproperty float x\n"
                f"property float y\nproperty float z\nelement face 1\n"
                f"property list uchar int vertex_indices\nend_header\n").encode()
        compute(f"ply 4e9 vertices {fmt}", f"huge_{fmt}.ply", head + b"0 0 0\n" * 2)
    cube = pv.read(str(_write(d / "cube.vtp", None)))  # a valid cube surface
    vertex = np.array([tuple(p) for p in cube.points], dtype=[("x", "f4"), ("y", "f4"), ("z", "f4")])
    faces = np.array([(f,) for f in cube.faces.reshape(-1, 4)[:, 1:]], dtype=[("vertex_indices", "i4", (3,))])
    for text in (True, False):
        path = d / f"cube_{'a' if text else 'b'}.ply"
        PlyData([PlyElement.describe(vertex, "vertex"), PlyElement.describe(faces, "face")],
                text=text).write(str(path))
        for k, m in enumerate(_mutants(path.read_bytes(), 12, seed=1 + text)):
            compute(f"ply {'ascii' if text else 'binary'} mutant {k}", f"m{k}_{text}.ply", m)
    # -- XML VTK (#11.5): NumberOfPoints 9e11, WholeExtent in the millions, mutants ------
    vtp = (d / "cube.vtp").read_bytes()
    compute("vtp NumberOfPoints=9e11", "huge.vtp",
            vtp.replace(b'NumberOfPoints="8"', b'NumberOfPoints="900000000000"'))
    for k, m in enumerate(_mutants(vtp, 12, seed=3, header=600)):
        compute(f"vtp mutant {k}", f"m{k}.vtp", m)
    field = hcvis.harmonic_field(hcvis.Cage(np.array([[0, 0], [1, 0], [0, 1.0]])), level=3)
    field.save(d / "field.vti")
    vti = (d / "field.vti").read_bytes()
    import re

    whole = re.search(rb'WholeExtent="([^"]*)"', vti).group(1)
    huge = vti.replace(whole, b"0 4000000 0 4000000 0 0")
    (d / "huge.vti").write_bytes(huge)
    with_field("vti WholeExtent in the millions", d / "huge.vti")
    for k, m in enumerate(_mutants(vti, 12, seed=4, header=600)):
        (d / f"m{k}.vti").write_bytes(m)
        with_field(f"vti mutant {k}", d / f"m{k}.vti")
    # -- legacy .vtk (#11.5, #11.6) ------------------------------------------------------
    cube.save(str(d / "cube_b.vtk"), binary=True)
    cube.save(str(d / "cube_a.vtk"), binary=False)
    for name in ("cube_a.vtk", "cube_b.vtk"):
        for k, m in enumerate(_mutants((d / name).read_bytes(), 10, seed=5 + len(name), header=200)):
            compute(f"vtk {name} mutant {k}", f"m{k}_{name}", m)
    compute("vtk polyline naming point 99 of 4", "poly99.vtk",
            "# vtk DataFile Version 3.0\nbad\nASCII\nDATASET POLYDATA\nPOINTS 4 float\n"
            "0 0 0 1 0 0 1 1 0 0 1 0\nLINES 1 6\n5 0 1 2 99 0\n")
    compute("vtk POINTS 4e9", "points4e9.vtk",
            "# vtk DataFile Version 3.0\nbad\nBINARY\nDATASET POLYDATA\nPOINTS 4000000000 float\n")
    # -- OBJ / STL / OFF mutants ---------------------------------------------------------
    for k, m in enumerate(_mutants(BLENDER_CUBE.encode(), 8, seed=6, header=2000)):
        compute(f"obj mutant {k}", f"m{k}.obj", m)
    cube.save(str(d / "cube.stl"))
    for k, m in enumerate(_mutants((d / "cube.stl").read_bytes(), 6, seed=7, header=84)):
        compute(f"stl mutant {k}", f"m{k}.stl", m)
    compute("off claiming 4e9 vertices", "huge.off", "OFF\n4000000000 1 0\n0 0 0\n")
    off = "OFF\n8 6 12\n" + "".join(f"{x} {y} {z}\n" for x, y, z in pv.Cube().clean().points)
    off += "".join("4 " + " ".join(map(str, f)) + "\n" for f in pv.Cube().clean().faces.reshape(-1, 5)[:, 1:])
    for k, m in enumerate(_mutants(off.encode(), 6, seed=8, header=40)):
        compute(f"off mutant {k}", f"m{k}.off", m)
    grid = pv.UnstructuredGrid({pv.CellType.TRIANGLE: cube.faces.reshape(-1, 4)[:, 1:]}, cube.points)
    grid.save(str(d / "cube.vtu"))
    for k, m in enumerate(_mutants((d / "cube.vtu").read_bytes(), 8, seed=9, header=600)):
        compute(f"vtu mutant {k}", f"m{k}.vtu", m)
    # -- JSON (#11.6) -------------------------------------------------------------------
    compute("json 400-digit integer", "int400.json", '{"vertices": [[0, 0], [1, 0], [0, %s]]}' % ("9" * 400))
    compute("json 5000-digit integer", "int5000.json", '{"vertices": [[0, 0], [1, 0], [0, %s]]}' % ("9" * 5000))
    compute("json nested 100,000 deep", "deep.json", "[" * 100_000 + "]" * 100_000)
    compute("json face index 1e30", "face1e30.json",
            '{"vertices": [[0,0,0],[1,0,0],[0,1,0],[0,0,1]], "faces": [[0,1,2],[0,1,3],[0,2,3],[1,2,1e30]]}')
    compute("json face index 10**30", "face10e30.json",
            '{"vertices": [[0,0,0],[1,0,0],[0,1,0],[0,0,1]], "faces": [[0,1,2],[0,1,3],[0,2,3],[1,2,%s]]}' % (10**30))
    scene = {"format": "hcvis-scene", "version": 1, "cage": {"vertices": [[0, 0], [1, 0], [0, 1]]}}
    deep = json.dumps(scene)[:-1] + ', "extra": ' + "[" * 100_000 + "]" * 100_000 + "}"
    (d / "deep_scene.json").write_text(deep)
    cases.append({"name": "scene extra key nested 100,000 deep", "output": None,
                  "argv": ["info", str(d / "deep_scene.json")]})
    # -- .vti level 'abc' or empty (#11.6) ------------------------------------------------
    for label, value in (("'abc'", np.array(["abc"])), ("empty", None)):
        grid = pv.read(str(d / "field.vti"))
        if value is None:
            grid.field_data.remove("level")
            grid.field_data["level"] = np.array([""])
        else:
            grid.field_data["level"] = value
        grid.save(str(d / f"level_{label.strip(chr(39))}.vti"))
        with_field(f"vti level {label}", d / f"level_{label.strip(chr(39))}.vti")
    # -- what a path is (#11.7) ---------------------------------------------------------
    os.mkfifo(d / "fifo.csv")
    compute("a FIFO as the cage", "fifo.csv", None) if False else cases.append(
        {"name": "a FIFO as the cage", "output": out_vti,
         "argv": ["compute", str(d / "fifo.csv"), "--level", "2", "-o", out_vti]})
    os.mkdir(d / "folder.vti")
    with_field("a folder as the field", d / "folder.vti")
    with_field("--field cage.csv", d / "tri.csv")
    # -- echoing untrusted text (#11.10), text files read whole (#11.14) ------------------
    compute("a 2 MB line", "long.csv", "0, 0\n" + "x" * 2_000_000 + "\n")
    compute("terminal escapes in a line", "esc.csv", "0, 0\n1, 0\n\x1b[2J\x1b]0;owned\x07 1\n")
    scene_esc = dict(scene, mesh={"path": "mesh\x1b[31m\x1b]0;t\x07.vtp"})
    (d / "esc_scene.json").write_text(json.dumps(scene_esc))
    cases.append({"name": "terminal escapes in a scene's mesh path", "output": None,
                  "argv": ["info", str(d / "esc_scene.json")]})
    with open(d / "sparse.csv", "wb") as fh:  # 3 GB, sparse: no disk used
        fh.truncate(3 * 1024**3)
    compute("a 3 GB text file", "sparse.csv", None) if False else cases.append(
        {"name": "a 3 GB text file", "output": out_vti,
         "argv": ["compute", str(d / "sparse.csv"), "--level", "2", "-o", out_vti]})
    return cases


def _write(path, _):
    pv.Cube().triangulate().clean().save(str(path))
    return path


def _run(tmp_path, cases):
    (tmp_path / "cases.json").write_text(json.dumps(cases))
    env = dict(os.environ, VTK_DEFAULT_OPENGL_WINDOW="vtkEGLRenderWindow")
    proc = subprocess.run(
        [sys.executable, RUNNER, str(tmp_path / "cases.json")], capture_output=True,
        text=True, timeout=600, cwd=os.path.dirname(os.path.dirname(__file__)), env=env,
    )
    events = [json.loads(ln) for ln in proc.stdout.splitlines() if ln.startswith("{")]
    results = [e for e in events if "status" in e]
    if proc.returncode != 0:
        started = [e["started"] for e in events if "started" in e]
        pytest.fail(f"the runner died (status {proc.returncode}) during {started[-1:]}: "
                    f"{proc.stderr[-2000:]}")
    return results


def _clean(result) -> bool:
    lines = result["stderr"].splitlines()
    if result["status"] == 0:
        return len(lines) <= 1 and "Traceback" not in result["stderr"]
    return (result["status"] == 2 and len(lines) == 1 and len(lines[0]) < 600
            and "\x1b" not in lines[0] and "\x07" not in lines[0]
            and not result["output_exists"])


def test_every_hostile_file_ends_in_one_clean_line(tmp_path):
    cases = _cases(tmp_path)
    results = _run(tmp_path, cases)
    assert len(results) == len(cases)
    unclean = [(r["name"], r["status"], r["stderr"][:300]) for r in results if not _clean(r)]
    refused = sum(r["status"] == 2 for r in results)
    print(f"hostile cases: {len(results)} tried, {len(results) - len(unclean)} clean "
          f"({refused} refused with exit 2 and one line, {len(results) - refused} still valid files)")
    assert not unclean, unclean
    by_name = {r["name"]: r for r in results}
    # the crafted cases must be refused (not read) and say why
    for name, words in {
        "ply 4e9 vertices ascii": "claims",
        "ply 4e9 vertices binary_little_endian": "claims",
        "vtp NumberOfPoints=9e11": "claims 900000000000 points",
        "vti WholeExtent in the millions": "xtent",
        "vtk polyline naming point 99 of 4": "point 99",
        "vtk POINTS 4e9": "POINTS",
        "json 5000-digit integer": "not finite",
        "json nested 100,000 deep": "nested too deeply",
        "json face index 1e30": "faces",
        "json face index 10**30": "faces",
        "scene extra key nested 100,000 deep": "nested too deeply",
        "vti level 'abc'": "not a whole number",
        "a FIFO as the cage": "named pipe",
        "a folder as the field": "folder",
        "--field cage.csv": "a field file is a .vti",
        "a 3 GB text file": "larger than",
    }.items():
        r = by_name[name]
        assert r["status"] == 2 and words in r["stderr"], (name, r["stderr"])
    assert len(by_name["a 2 MB line"]["stderr"]) < 600
    assert "\\x1b" in by_name["terminal escapes in a scene's mesh path"]["stderr"]
