"""``hcvis render`` in 3D (issue 20): --view, --azimuth, --elevation, --numbers, mesh
colouring that needs a moved cage, and warnings of one line."""

from __future__ import annotations

import os

import numpy as np
import pytest

from hcvis.io import read_scene

HERE = os.path.dirname(os.path.abspath(__file__))
AIRPLANE = os.path.join(HERE, "..", "data", "3d", "airplane.json")


def _png(path) -> np.ndarray:
    from vtkmodules.util.numpy_support import vtk_to_numpy
    from vtkmodules.vtkIOImage import vtkPNGReader

    reader = vtkPNGReader()
    reader.SetFileName(str(path))
    reader.Update()
    image = reader.GetOutput()
    width, height, _ = image.GetDimensions()
    return vtk_to_numpy(image.GetPointData().GetScalars()).reshape(height, width, -1)[::-1]


def test_render_looks_from_the_view_asked_for(run_cli, tmp_path):
    common = ["render", AIRPLANE, "--level", "4", "--size", "320x240"]
    images = {}
    for name, extra in (("front", []), ("top", ["--view", "top"]),
                        ("turned", ["--view", "front", "--azimuth", "60", "--elevation", "20"])):
        out = tmp_path / f"{name}.png"
        status, _, err = run_cli(*common, *extra, "-o", out)
        assert status == 0, err
        images[name] = _png(out)[:, :, :3].astype(float)
    for a, b in (("front", "top"), ("front", "turned"), ("top", "turned")):
        assert (np.abs(images[a] - images[b]).sum(axis=2) > 60).mean() > 0.02, (a, b)


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["AIRPLANE", "--elevation", "95"], "the elevation is -90 to 90 degrees, got 95"),
        (["AIRPLANE", "--view", "sideways"], "invalid choice: 'sideways'"),
        (["figure", "--view", "top"], "--view is for 3D cages"),
        (["figure", "--azimuth", "10"], "--azimuth is for 3D cages"),
        (["AIRPLANE", "--rest", "--mesh-colouring", "displacement"], "the cage has not moved"),
    ],
)
def test_bad_view_options_are_one_line_and_exit_2(capsys, run_cli, tmp_path, argv, message):
    argv = [a.replace("AIRPLANE", AIRPLANE) for a in argv]
    try:
        status, out, err = run_cli("render", *argv, "--level", "3", "-o", tmp_path / "x.png")
    except SystemExit as exc:
        status, err = exc.code, capsys.readouterr().err
    assert status == 2
    assert message in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert not (tmp_path / "x.png").exists()


def test_a_mesh_outside_the_cage_is_one_warning_line(run_cli, tmp_path):
    import pyvista as pv

    scene = read_scene(AIRPLANE)
    lower, upper = scene.cage.bounds
    far = pv.Sphere(radius=0.1 * float((upper - lower).max()), center=upper + (upper - lower))
    mesh = pv.wrap(scene.mesh).merge(far)
    path = tmp_path / "mesh_with_far_part.vtp"
    mesh.save(path)
    status, out, err = run_cli("render", AIRPLANE, "--mesh", path, "--level", "3",
                               "--size", "200x150", "-o", tmp_path / "x.png")
    assert status == 0, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("hcvis render: warning: "), err
    assert "UserWarning" not in err and ".py" not in err
