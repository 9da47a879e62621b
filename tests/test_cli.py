"""Command line: compute / deform / info round trips on data/, and every bad-input case."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys

import numpy as np
import pytest
import pyvista as pv

import hcvis
import hcvis.examples
from hcvis import io
from hcvis.cli import main

DATA = os.path.join(os.path.dirname(__file__), "..", "data")
LEVEL = "5"


def data(name: str) -> str:
    return os.path.join(DATA, name)


def _assert_clean_failure(status: int, err: str, folder, *, match: str) -> None:
    assert status == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err
    assert match in lines[0], lines[0]
    assert os.listdir(folder) == [] or all(not n.startswith(".") for n in os.listdir(folder))


# -- round trips --------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["figure", "horseshoe", "simple"])
def test_compute_then_info_then_deform_with_the_field(run_cli, tmp_path, name):
    field_path = str(tmp_path / f"{name}.vti")
    status, out, err = run_cli("compute", data(f"{name}_cage.csv"), "--level", LEVEL, "-o", field_path)
    assert status == 0, err
    assert field_path in out and "partition of unity error" in out
    field = hcvis.CoordinateField.load(field_path)
    example = hcvis.examples.load(name)
    assert field.cage == example.cage and field.level == int(LEVEL) and field.family == "harmonic"
    d = field.diagnostics()
    # the README's claim: partition of unity and linear reproduction to 1e-13, and the
    # solve itself (before the row correction) as good
    assert d.partition_of_unity_error < 1e-13 and d.linear_reproduction_error < 1e-13
    assert d.raw_partition_of_unity_error < 1e-12 and d.correction < 1e-12

    status, out, err = run_cli("info", field_path)
    assert status == 0, err
    assert "field (harmonic coordinates)" in out and f"level:" in out
    assert f"{example.cage.n_vertices} vertices" in out and "partition of unity error" in out

    out_path = str(tmp_path / "posed.vtp")
    status, out, err = run_cli(
        "deform", data(f"{name}_cage.csv"), data(f"{name}_mesh.vtp"),
        "--moved", data(f"{name}_moved.csv"), "--field", field_path, "-o", out_path,
    )
    assert status == 0, err
    posed = io.read_mesh(out_path)
    expected = hcvis.Deformer(field, example.mesh).deformed_mesh(example.moved_vertices)
    np.testing.assert_allclose(posed.points, expected.points, atol=1e-12)
    np.testing.assert_array_equal(posed.faces, example.mesh.faces)
    # the pose really moved something, and only inside points exist in these examples
    assert np.abs(posed.points - example.mesh.points).max() > 0.05


def test_deform_computes_the_field_and_keeps_a_text_format(run_cli, tmp_path):
    out_path = str(tmp_path / "outline_posed.csv")
    status, out, err = run_cli(
        "deform", data("figure_cage.csv"), data("figure_outline.csv"),
        "--moved", data("figure_moved.csv"), "--level", LEVEL, "-o", out_path,
    )
    assert status == 0, err
    example = hcvis.examples.load("figure")
    field = hcvis.harmonic_field(example.cage, level=int(LEVEL))
    expected = hcvis.Deformer(field, example.outline).deform(example.moved_vertices)
    np.testing.assert_allclose(io.read_points(out_path), expected, atol=1e-12)


def test_deform_default_output_is_beside_the_mesh_in_its_format(run_cli, tmp_path):
    shutil.copy(data("simple_mesh.vtp"), tmp_path / "m.vtp")
    status, out, err = run_cli(
        "deform", data("simple_cage.csv"), str(tmp_path / "m.vtp"),
        "--moved", data("simple_moved.csv"), "--level", LEVEL,
    )
    assert status == 0, err
    assert (tmp_path / "m_deformed.vtp").exists()


def test_translated_cage_translates_the_mesh(run_cli, tmp_path):
    example = hcvis.examples.load("horseshoe")
    io.write_points(example.cage.vertices + [2.0, -1.0], tmp_path / "shifted.json")
    status, _, err = run_cli(
        "deform", data("horseshoe_cage.csv"), data("horseshoe_mesh.vtp"),
        "--moved", str(tmp_path / "shifted.json"), "--level", LEVEL, "-o", str(tmp_path / "o.vtk"),
    )
    assert status == 0, err
    out = io.read_mesh(tmp_path / "o.vtk")
    np.testing.assert_allclose(out.points, example.mesh.points + [2.0, -1.0, 0.0], atol=1e-9)


def test_outside_points_warn_once_on_stderr(run_cli, tmp_path):
    io.write_points(np.array([[0.0, 1.5], [0.1, 1.4], [9.0, 9.0]]), tmp_path / "pts.csv")
    status, out, err = run_cli(
        "deform", data("figure_cage.csv"), str(tmp_path / "pts.csv"),
        "--moved", data("figure_moved.csv"), "--level", LEVEL, "-o", str(tmp_path / "o.csv"),
    )
    assert status == 0
    assert err.count("warning") == 1 and "1 of 3 mesh points are outside" in err
    np.testing.assert_array_equal(io.read_points(tmp_path / "o.csv")[2], [9.0, 9.0])


def test_quiet_prints_nothing(run_cli, tmp_path):
    status, out, err = run_cli(
        "compute", data("simple_cage.csv"), "--level", "4", "-o", str(tmp_path / "f.vti"), "--quiet"
    )
    assert status == 0 and out == "" and err == ""


@pytest.mark.parametrize("name", ["figure_cage.csv", "figure_mesh.vtp", "figure.json", "figure_outline.csv"])
def test_info_on_data_files(run_cli, name):
    status, out, err = run_cli("info", data(name))
    assert status == 0, err
    kind = {"figure_cage.csv": "point list", "figure_mesh.vtp": "mesh",
            "figure.json": "scene", "figure_outline.csv": "point list"}[name]
    assert f"kind:" in out and kind in out
    assert "bounding box" in out
    if name == "figure_cage.csv":
        assert "valid cage:   yes (2D, 34 vertices" in out
        assert "(-1.7, -0.34) to (1.7, 3.02)" in out


def test_info_says_why_a_cage_is_invalid(run_cli, tmp_path):
    path = tmp_path / "bow.csv"
    path.write_text("0 0\n1 1\n1 0\n0 1\n")
    status, out, err = run_cli("info", str(path))
    assert status == 0
    assert "valid cage:" in out and "no: cage edges" in out and "cross" in out


def test_compute_mean_value_family(run_cli, tmp_path):
    path = str(tmp_path / "mv.vti")
    status, out, err = run_cli("compute", data("simple_cage.csv"), "--level", "4",
                           "--family", "mean-value", "-o", path)
    assert status == 0, err
    assert hcvis.CoordinateField.load(path).family == "mean-value"


# -- help and version ---------------------------------------------------------------------
@pytest.mark.parametrize("command", ["compute", "deform", "info"])
def test_help_on_each_command(capsys, command):
    with pytest.raises(SystemExit) as exit_info:
        main([command, "--help"])
    assert exit_info.value.code == 0
    out = capsys.readouterr().out
    assert f"usage: hcvis {command}" in out and "--quiet" in out


# -- bad input ----------------------------------------------------------------------------
def _bad_files(folder):
    files = {}
    files["garbage"] = folder / "garbage.vtp"
    files["garbage"].write_bytes(bytes(range(256)) * 4)
    files["garbage_csv"] = folder / "garbage.csv"
    files["garbage_csv"].write_bytes(b"\x89PNG\r\n\x1a\n\x00\x00" + bytes(range(200)))
    files["nan"] = folder / "nan.csv"
    files["nan"].write_text("0, 0\n1, 0\nnan, 1\n")
    files["few"] = folder / "few.csv"
    files["few"].write_text("0, 0\n1, 0\n")
    files["crossing"] = folder / "crossing.csv"
    files["crossing"].write_text("0 0\n1 1\n1 0\n0 1\n")
    files["unknown"] = folder / "cage.xyz"
    files["unknown"].write_text("0 0\n1 0\n0 1\n")
    return {k: str(v) for k, v in files.items()}


@pytest.mark.parametrize(
    "case, match",
    [
        ("missing", "no such file"),
        ("unknown", "unknown format ('.xyz')"),
        ("garbage", "not a readable .vtp file"),
        ("garbage_csv", "not a text file"),
        ("nan", "line 3: coordinate is not finite"),
        ("few", "a 2D cage needs at least 3 vertices, got 2"),
        ("crossing", "cage edges"),
    ],
)
@pytest.mark.parametrize("command", ["compute", "deform", "info"])
def test_bad_cage_fails_cleanly(run_cli, tmp_path, case, match, command):
    inputs = tmp_path / "in"
    inputs.mkdir()
    files = _bad_files(inputs)
    cage = files.get(case, str(inputs / "missing.csv"))
    out_folder = tmp_path / "out"
    out_folder.mkdir()
    if command == "compute":
        argv = ["compute", cage, "--level", LEVEL, "-o", str(out_folder / "f.vti")]
    elif command == "deform":
        argv = ["deform", cage, data("figure_mesh.vtp"), "--moved", data("figure_moved.csv"),
                "--level", LEVEL, "-o", str(out_folder / "o.vtp")]
    else:
        argv = ["info", cage]
    status, out, err = run_cli(*argv)
    if command == "info" and case in ("few", "crossing"):
        # info describes a readable but invalid cage rather than failing
        assert status == 0 and "valid cage:" in out and match in out
        return
    _assert_clean_failure(status, err, out_folder, match=match)
    assert os.listdir(out_folder) == []
    assert err.startswith(f"hcvis {command}: error: ")


def test_moved_cage_with_a_different_vertex_count(run_cli, tmp_path):
    status, out, err = run_cli(
        "deform", data("figure_cage.csv"), data("figure_mesh.vtp"),
        "--moved", data("simple_moved.csv"), "--level", LEVEL, "-o", str(tmp_path / "o.vtp"),
    )
    _assert_clean_failure(status, err, tmp_path, match="the moved cage has 5 vertices")
    assert "simple_moved.csv" in err and "34" in err
    assert os.listdir(tmp_path) == []


@pytest.mark.parametrize(
    "mesh_text, match",
    [("0 0\n1 0\nnan 1\n", "line 3: coordinate is not finite"),
     ("0 0\n1 zero\n", "line 2: expected 2 numbers")],
)
def test_bad_mesh(run_cli, tmp_path, mesh_text, match):
    (tmp_path / "in").mkdir()
    mesh = tmp_path / "in" / "mesh.csv"
    mesh.write_text(mesh_text)
    out = tmp_path / "out"
    out.mkdir()
    status, _, err = run_cli("deform", data("simple_cage.csv"), str(mesh),
                         "--moved", data("simple_moved.csv"), "--level", LEVEL, "-o", str(out / "o.csv"))
    _assert_clean_failure(status, err, out, match=match)
    assert os.listdir(out) == []


def test_field_of_another_cage_is_refused(run_cli, tmp_path):
    field_path = str(tmp_path / "simple.vti")
    assert run_cli("compute", data("simple_cage.csv"), "--level", "4", "-o", field_path)[0] == 0
    status, _, err = run_cli("deform", data("figure_cage.csv"), data("figure_mesh.vtp"),
                         "--moved", data("figure_moved.csv"), "--field", field_path,
                         "-o", str(tmp_path / "o.vtp"))
    _assert_clean_failure(status, err, tmp_path, match="computed for another cage")
    assert not (tmp_path / "o.vtp").exists()


@pytest.mark.parametrize(
    "argv, match",
    [
        (["compute", "CAGE", "-o", "OUT/f.png"], "a field is written as .vti"),
        (["compute", "CAGE", "--level", "40", "-o", "OUT/f.vti"], "level must be between 1 and 14"),
        (["compute", "CAGE", "--level", "x", "-o", "OUT/f.vti"], "invalid int value"),
        (["compute", "CAGE", "-o", "OUT/nofolder/f.vti"], "does not exist"),
        (["compute", "CAGE", "--family", "magic", "-o", "OUT/f.vti"], "invalid choice"),
        (["deform", "CAGE", "MESH", "--moved", "MOVED", "-o", "OUT/o.docx"], "a mesh is written as"),
        (["deform", "CAGE", "MESH", "--moved", "MOVED", "--level", "5", "--field", "F.vti"], "not allowed with"),
        (["deform", "CAGE", "MESH", "--moved", "MOVED", "--field", "OUT/missing.vti", "-o", "OUT/o.vtp"], "missing.vti: no such file"),
        (["deform", "CAGE", "MESH", "-o", "OUT/o.vtp"], "the following arguments are required: --moved"),
    ],
)
def test_bad_options_fail_cleanly(capsys, tmp_path, argv, match):
    names = {"CAGE": data("figure_cage.csv"), "MESH": data("figure_mesh.vtp"),
             "MOVED": data("figure_moved.csv")}
    argv = [names.get(a, a.replace("OUT", str(tmp_path))) for a in argv]
    try:
        status = main(argv)
    except SystemExit as exc:  # argparse's own errors
        status = exc.code
    err = capsys.readouterr().err
    assert status == 2
    assert match in err and "Traceback" not in err
    assert len(err.strip().splitlines()) <= 2  # argparse adds its usage line
    assert os.listdir(tmp_path) == []


def test_3d_mesh_for_a_2d_cage_is_refused(run_cli, tmp_path):
    pv.Sphere().save(str(tmp_path / "sphere.vtp"))
    out = tmp_path / "out"
    out.mkdir()
    status, _, err = run_cli("deform", data("simple_cage.csv"), str(tmp_path / "sphere.vtp"),
                         "--moved", data("simple_moved.csv"), "--level", "4", "-o", str(out / "o.vtp"))
    _assert_clean_failure(status, err, out, match="z != 0")


# -- real processes -----------------------------------------------------------------------
#: Real processes run with Python's UserWarnings as errors.
STRICT = {"PYTHONWARNINGS": "error::UserWarning"}


def test_subprocess_round_trip(hcvis_process, tmp_path):
    field_path = str(tmp_path / "f.vti")
    done = hcvis_process("compute", data("figure_cage.csv"), "--level", LEVEL, "-o", field_path,
                         env=STRICT)
    assert done.returncode == 0, done.stderr
    assert done.stderr == ""  # not a terminal: no progress drawn
    done = hcvis_process("deform", data("figure_cage.csv"), data("figure_mesh.vtp"), "--moved",
                         data("figure_moved.csv"), "--field", field_path, "-o", str(tmp_path / "o.vtp"),
                         env=STRICT)
    assert done.returncode == 0, done.stderr
    assert io.read_mesh(tmp_path / "o.vtp").n_points == hcvis.examples.load("figure").mesh.n_points
    done = hcvis_process("--version", env=STRICT)
    assert done.returncode == 0 and done.stdout.strip() == f"hcvis {hcvis.__version__}"


def test_subprocess_bad_input_is_one_line_and_status_2(hcvis_process, tmp_path):
    bad = tmp_path / "cage.csv"
    bad.write_text("0 0\n1 0\n1 nan\n")
    done = hcvis_process("compute", str(bad), "-o", str(tmp_path / "f.vti"), env=STRICT)
    assert done.returncode == 2
    assert done.stderr.strip().splitlines() == [
        f"hcvis compute: error: {bad} line 3: coordinate is not finite ('1 nan')"
    ]
    assert not (tmp_path / "f.vti").exists()


def test_3d_round_trip(run_cli, tmp_path):
    cube = pv.Cube().triangulate().clean()
    cube.point_data.clear()  # VTK's OBJ writer gets vt indices wrong after clean()
    cube.save(str(tmp_path / "cube.obj"))
    moved = cube.copy()
    linear = np.array([[1.2, 0.1, 0.0], [0.0, 0.9, 0.2], [0.1, 0.0, 1.1]])
    moved.points = np.asarray(cube.points, dtype=float) @ linear.T + [0.3, 0.0, -0.1]
    moved.save(str(tmp_path / "moved.vtp"))
    ball = pv.Sphere(radius=0.3)
    ball.save(str(tmp_path / "ball.vtp"))
    status, out, err = run_cli("compute", str(tmp_path / "cube.obj"), "--level", "4",
                           "-o", str(tmp_path / "cube.vti"))
    assert status == 0, err
    status, out, err = run_cli("deform", str(tmp_path / "cube.obj"), str(tmp_path / "ball.vtp"),
                           "--moved", str(tmp_path / "moved.vtp"), "--field", str(tmp_path / "cube.vti"),
                           "-o", str(tmp_path / "posed.vtp"))
    assert status == 0, err
    posed = io.read_mesh(tmp_path / "posed.vtp")
    expected = np.asarray(ball.points, dtype=float) @ linear.T + [0.3, 0.0, -0.1]
    np.testing.assert_allclose(posed.points, expected, atol=1e-9)
    status, out, err = run_cli("info", str(tmp_path / "cube.vti"))
    assert status == 0 and "3D, 8 vertices" in out


def test_progress_is_drawn_only_on_a_terminal(tmp_path):
    import pty

    main_fd, child_fd = pty.openpty()
    try:
        done = subprocess.run(
            [sys.executable, "-m", "hcvis", "compute", data("figure_cage.csv"), "--level", LEVEL,
             "-o", str(tmp_path / "f.vti")],
            stdout=subprocess.PIPE, stderr=child_fd, timeout=300,
        )
        os.close(child_fd)
        child_fd = -1
        chunks = []
        while True:
            try:
                chunk = os.read(main_fd, 4096)
            except OSError:  # the terminal's other end is closed
                break
            if not chunk:
                break
            chunks.append(chunk)
    finally:
        if child_fd >= 0:
            os.close(child_fd)
        os.close(main_fd)
    assert done.returncode == 0
    drawn = b"".join(chunks).decode()
    assert "[" in drawn and "#" in drawn  # a progress bar on the terminal
    assert b"#" not in done.stdout  # and nothing of it on stdout
    # --quiet: nothing, even on a terminal
    main_fd, child_fd = pty.openpty()
    done = subprocess.run(
        [sys.executable, "-m", "hcvis", "compute", data("figure_cage.csv"), "--level", LEVEL,
         "-o", str(tmp_path / "g.vti"), "--quiet"],
        stdout=subprocess.PIPE, stderr=child_fd, timeout=300,
    )
    os.close(child_fd)
    os.set_blocking(main_fd, False)
    try:
        quiet = os.read(main_fd, 4096)
    except OSError:
        quiet = b""
    os.close(main_fd)
    assert done.returncode == 0 and quiet == b"" and done.stdout == b""


def test_moved_cage_from_a_scene_file(run_cli, tmp_path):
    a, b = str(tmp_path / "a.vtp"), str(tmp_path / "b.vtp")
    common = ["deform", data("figure_cage.csv"), data("figure_mesh.vtp"), "--level", "4"]
    assert run_cli(*common, "--moved", data("figure.json"), "-o", a)[0] == 0
    assert run_cli(*common, "--moved", data("figure_moved.csv"), "-o", b)[0] == 0
    np.testing.assert_array_equal(io.read_mesh(a).points, io.read_mesh(b).points)
