"""``hcvis render`` and ``hcvis demo`` as commands, with no display."""

from __future__ import annotations

import os

import numpy as np
import pytest
from PIL import Image

import hcvis
from hcvis import examples

DATA = os.path.join(os.path.dirname(__file__), "..", "data")
LEVEL = "5"


def data(name: str) -> str:
    return os.path.join(DATA, name)


def picture(path) -> np.ndarray:
    with Image.open(path) as image:
        return np.asarray(image.convert("RGB")).astype(int)


def viridis_fraction(pixels: np.ndarray, *, tolerance: int = 12) -> float:
    """Fraction of the pixels left of the scalar bar close to some viridis colour."""
    import matplotlib

    table = (np.asarray(matplotlib.colormaps["viridis"].colors) * 255).astype(int)[::4]
    width = pixels.shape[1]
    flat = pixels[:, : int(0.8 * width)].reshape(-1, 3)[::7]
    distance = np.abs(flat[:, None, :] - table[None, :, :]).sum(axis=2).min(axis=1)
    return float((distance < tolerance).mean())


# -- as a separate process with no display ------------------------------------------------
def test_render_a_scene_file_with_no_display(hcvis_process, tmp_path):
    out = tmp_path / "figure.png"
    done = hcvis_process("render", data("figure.json"), "--vertex", "5", "--level", LEVEL,
                         "--size", "400x300", "-o", str(out), cwd=tmp_path, display=False)
    assert done.returncode == 0, done.stderr
    assert "wrote" in done.stdout and "vertex 5 of 34" in done.stdout
    pixels = picture(out)
    assert pixels.shape == (300, 400, 3)
    # the colour map is there, under the mesh's light veil ...
    assert viridis_fraction(pixels, tolerance=60) > 0.1
    assert (pixels == 255).all(axis=2).mean() > 0.3  # ... and white outside the figure
    assert sorted(os.listdir(tmp_path)) == ["figure.png"]  # no temporary file left


def test_demo_with_no_display_writes_picture_and_field(hcvis_process, tmp_path):
    done = hcvis_process("demo", "--level", LEVEL, "--size", "400x300", cwd=tmp_path, display=False)
    assert done.returncode == 0, done.stderr
    picture_path = tmp_path / "hcvis-demo.png"
    field_path = tmp_path / "hcvis-demo.vti"
    assert str(picture_path) in done.stdout and str(field_path) in done.stdout
    assert picture(picture_path).shape == (300, 400, 3)
    assert viridis_fraction(picture(picture_path), tolerance=60) > 0.1
    field = hcvis.CoordinateField.load(field_path)
    assert field.cage == examples.load("figure").cage
    assert field.level == int(LEVEL)


# -- in this process ----------------------------------------------------------------------
def test_demo_no_window_into_a_folder(run_cli, tmp_path):
    status, out, err = run_cli("demo", "--no-window", "-o", str(tmp_path),
                           "--level", "4", "--size", "320x240")
    assert status == 0, err
    assert sorted(os.listdir(tmp_path)) == ["hcvis-demo.png", "hcvis-demo.vti"]
    assert "partition of unity" in out


def test_demo_opens_the_window_when_it_can(run_cli, monkeypatch, tmp_path):
    from hcvis.cli import demo_cmd

    opened = []

    class Window:  # what hcvis.window.main offers: run(model) -> exit status
        @staticmethod
        def run(model):
            opened.append(model)
            return 0

    monkeypatch.setattr(demo_cmd, "_window_module", lambda: Window)
    status, out, err = run_cli("demo", "-o", str(tmp_path))
    assert status == 0, err
    assert len(opened) == 1 and opened[0].cage.n_vertices == 34
    assert opened[0].mesh is not None
    assert os.listdir(tmp_path) == []  # the window writes nothing by itself
    opened.clear()
    status, out, err = run_cli("demo", "--no-window", "-o", str(tmp_path), "--level", "4",
                           "--size", "320x240")
    assert status == 0 and opened == []


def test_render_a_saved_field_without_recomputing(run_cli, tmp_path):
    field_path = str(tmp_path / "horseshoe.vti")
    assert run_cli("compute", data("horseshoe_cage.csv"), "--level", "4",
               "-o", field_path)[0] == 0
    first, second = tmp_path / "v0.png", tmp_path / "v7.png"
    status, out, err = run_cli("render", field_path, "--size", "320x240", "-o", str(first))
    assert status == 0, err
    assert "level 4" in out
    status, out, err = run_cli("render", field_path, "--vertex", "7", "--size", "320x240",
                           "--cmap", "magma", "--isolines", "0.2,0.4", "-o", str(second))
    assert status == 0, err
    a, b = picture(first), picture(second)
    assert (np.abs(a - b).sum(axis=2) > 30).mean() > 0.02  # another vertex, another picture


def test_render_moved_cage_and_other_modes(run_cli, tmp_path):
    rest, moved, dominant = (tmp_path / f"{n}.png" for n in ("rest", "moved", "dominant"))
    common = ["--level", "4", "--size", "320x240", "--vertex", "26"]
    assert run_cli("render", "figure", *common, "-o", str(rest))[0] == 0
    status, out, err = run_cli("render", "figure", *common, "--moved",
                           data("figure_moved.csv"), "-o", str(moved))
    assert status == 0, err
    assert "moved cage" in out
    assert (np.abs(picture(rest) - picture(moved)).sum(axis=2) > 30).mean() > 0.01
    status, out, err = run_cli("render", "figure", *common, "--mode", "dominant",
                           "--labels", "--no-edges", "--numbers", "-o", str(dominant))
    assert status == 0, err
    assert viridis_fraction(picture(dominant)) < viridis_fraction(picture(rest))


def test_scene_file_settings_are_used_and_rest_overrides_the_pose(run_cli, tmp_path):
    posed, rest = tmp_path / "posed.png", tmp_path / "rest.png"
    args = ["render", data("figure.json"), "--level", "4", "--size", "320x240"]
    assert run_cli(*args, "-o", str(posed))[0] == 0
    status, out, err = run_cli(*args, "--rest", "-o", str(rest))
    assert status == 0, err
    assert "moved cage" not in out
    assert (np.abs(picture(rest) - picture(posed)).sum(axis=2) > 30).mean() > 0.01


def mesh_box(pixels: np.ndarray) -> tuple[float, float]:
    """(width, height) in pixels of the 3D mesh (its warm grey, lit or shaded)."""
    left = pixels[:, : int(0.85 * pixels.shape[1])]
    r, g, b = left[..., 0], left[..., 1], left[..., 2]
    mesh = (r - b > 8) & (r - b < 45) & (r >= g) & (g >= b) & (r > 60) & (r < 250)
    rows, cols = np.nonzero(mesh)
    return float(np.ptp(cols)), float(np.ptp(rows))


def test_render_3d_up_axis_and_isosurfaces(run_cli, tmp_path):
    airplane = data(os.path.join("3d", "airplane.json"))
    common = ["render", airplane, "--level", "4", "--rest", "--size", "400x300"]
    front, top, iso = (tmp_path / f"{n}.png" for n in ("front", "top", "iso"))
    # the airplane's file is Z-up: from the front (Z up) it is wide and flat, with Y up
    # the camera is above it and sees its planform
    status, out, err = run_cli(*common, "--up", "z", "-o", str(front))
    assert status == 0, err
    assert run_cli(*common, "--up", "y", "-o", str(top))[0] == 0
    width, height = mesh_box(picture(front))
    assert height < 0.3 * width  # the wings across, the fuselage end on
    width, height = mesh_box(picture(top))
    assert height > 0.6 * width  # the wings across, the fuselage up the picture
    status, out, err = run_cli(*common, "--up", "z", "--isosurfaces", "0.1,0.3",
                           "-o", str(iso))
    assert status == 0, err
    assert "isosurfaces at 0.1, 0.3" in out
    assert (np.abs(picture(iso) - picture(front)).sum(axis=2) > 30).mean() > 0.003
    status, out, err = run_cli(*common, "--isosurfaces", "3", "-o", str(iso))
    assert status == 0 and "3 isosurfaces" in out, err


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["nothing-here"], "no such file, nor an example name"),
        (["figure", "--isosurfaces", "3"], "--isosurfaces is for 3D cages"),
        (["figure", "--up", "z"], "--up is for 3D cages"),
        (["AIRPLANE", "--isosurfaces", "0.2,1.5"], "strictly between 0 and 1, got 1.5"),
        (["AIRPLANE", "--isosurfaces", "some"], "--isosurfaces must be a count"),
        (["AIRPLANE", "--up", "w"], "invalid choice: 'w'"),
        (["figure", "--cmap", "rainbowz"], "unknown colour map 'rainbowz'"),
        (["figure", "--vertex", "40"], "cage vertex 40 does not exist"),
        (["figure", "--isolines", "many"], "--isolines must be a count"),
        (["figure", "--size", "big"], "--size must look like"),
        (["figure", "--size", "2x2"], "--size must be between"),
        (["figure", "--level", "40"], "level must be between"),
        (["figure", "--moved", "MOVED_BAD"], "the moved cage has"),
        (["CAGE_BAD"], "bad_cage.csv line 2"),
        (["figure", "--family", "bilinear"], "invalid choice: 'bilinear'"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(capsys, run_cli, tmp_path, argv, message):
    (tmp_path / "bad_cage.csv").write_text("0, 0\n1, x\n")
    (tmp_path / "few.csv").write_text("0, 0\n1, 0\n1, 1\n")
    argv = [a.replace("CAGE_BAD", str(tmp_path / "bad_cage.csv"))
             .replace("MOVED_BAD", str(tmp_path / "few.csv"))
             .replace("AIRPLANE", data(os.path.join("3d", "airplane.json"))) for a in argv]
    out_path = tmp_path / "out.png"
    try:
        status, out, err = run_cli("render", *argv, "-o", str(out_path))
    except SystemExit as exc:  # argparse's own errors
        status = exc.code
        err = capsys.readouterr().err
    assert status == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    assert message in lines[0], lines[0]
    assert not out_path.exists()


@pytest.mark.parametrize(
    ("output", "message"),
    [("out.jpg", "written as .png"), ("missing/out.png", "does not exist")],
)
def test_bad_output_fails_before_any_work(run_cli, tmp_path, output, message):
    status, out, err = run_cli("render", "figure", "-o", str(tmp_path / output))
    assert status == 2 and message in err and len(err.strip().splitlines()) == 1
    assert os.listdir(tmp_path) == []


def test_demo_into_a_missing_folder(run_cli, tmp_path):
    status, out, err = run_cli("demo", "--no-window", "-o", str(tmp_path / "nope"))
    assert status == 2 and "no such folder" in err


def test_render_colours_the_mesh_by_a_deformation_figure(run_cli, tmp_path):
    plain, coloured = tmp_path / "plain.png", tmp_path / "area.png"
    common = ["--level", "4", "--size", "320x240", "--moved", data("figure_moved.csv")]
    assert run_cli("render", "figure", *common, "-o", str(plain))[0] == 0
    status, out, err = run_cli("render", "figure", *common, "--mesh-colouring",
                           "area_ratio", "-o", str(coloured))
    assert status == 0, err
    changed = np.abs(picture(plain) - picture(coloured)).sum(axis=2) > 30
    assert changed.mean() > 0.01  # the mesh and the left colour bar
