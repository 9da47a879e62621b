"""Open anything (issue #20 item 1): a mesh alone, --cage/--mesh, --moved, a posed 3D
scene drawn posed; what the command line opens is not an undo step (item 6)."""

from __future__ import annotations

import os

import numpy as np
import pytest
import pyvista as pv

import hcvis
import hcvis.io
from hcvis.cli.gui_cmd import MOST_CAGE_VERTICES, build_model

from character import character_cage, character_mesh, raised_arm
from shapes import l_prism

os.environ.setdefault("QT_API", "pyqt6")

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
AIRPLANE = os.path.join(ROOT, "data", "3d", "airplane.json")


@pytest.fixture(scope="module")
def character_files(tmp_path_factory):
    """(cage.obj, mesh.obj, posed.obj): the 116-vertex character cage, its 15k-vertex
    mesh and the cage with the right arm raised."""
    from hcvis.io import write_cage, write_mesh

    folder = tmp_path_factory.mktemp("character")
    cage = character_cage()
    paths = [str(folder / name) for name in ("cage.obj", "mesh.obj", "posed.obj")]
    write_cage(cage, paths[0])
    write_mesh(character_mesh(), paths[1])
    write_cage(hcvis.Cage(raised_arm(cage), cage.faces), paths[2])
    return paths


def test_one_big_mesh_opens_alone_without_being_checked_as_a_cage(character_files, monkeypatch):
    import hcvis.io

    _, mesh_path, _ = character_files
    checked = []
    monkeypatch.setattr(hcvis.io, "read_cage", lambda *a, **k: checked.append(a) or 1 / 0)
    model, scene_path = build_model([mesh_path])
    assert model.cage is None and model.mesh.n_points > MOST_CAGE_VERTICES
    assert model.mesh_path == os.path.abspath(mesh_path) and scene_path is None
    assert checked == []  # 15k vertices: a mesh, not a cage to validate for minutes
    assert not model.can_undo and not model.dirty


def test_one_file_that_is_not_a_valid_cage_opens_as_a_mesh(tmp_path):
    from hcvis.io import write_mesh

    open_box = pv.Box(level=1).triangulate()
    open_box = open_box.extract_cells(np.arange(open_box.n_cells - 2)).extract_surface(
        algorithm="dataset_surface")
    open_box.clear_data()
    path = str(tmp_path / "open.obj")
    write_mesh(open_box, path)  # not closed: no cage
    model, _ = build_model([path])
    assert model.cage is None and model.mesh.n_points == open_box.n_points


def test_a_valid_cage_opens_as_a_cage_and_mesh_says_otherwise(tmp_path):
    from hcvis.io import write_cage

    path = str(tmp_path / "prism.obj")
    write_cage(l_prism(), path)
    model, _ = build_model([path])
    assert model.cage == l_prism() and model.mesh is None
    model, _ = build_model([], mesh=path)
    assert model.cage is None and model.mesh.n_points == 12


def test_cage_and_mesh_by_name_and_a_pose(character_files):
    cage_path, mesh_path, posed_path = character_files
    for files, options in (([cage_path, mesh_path], {}), ([], {"cage": cage_path, "mesh": mesh_path}),
                           ([mesh_path], {"cage": cage_path})):
        model, _ = build_model(files, level=3, moved=posed_path, **options)
        assert model.cage == character_cage() and model.mesh.n_points == character_mesh().n_points
        np.testing.assert_allclose(model.moved_vertices, raised_arm(character_cage()), atol=1e-6)
        # what opened is where the model starts: one Ctrl+Z must not remove the mesh
        assert not model.can_undo and not model.dirty


def test_moved_needs_a_cage_and_the_same_vertices(character_files, run_cli):
    cage_path, mesh_path, posed_path = character_files
    with pytest.raises(hcvis.HcvisInputError, match="--moved needs a cage"):
        build_model([], mesh=mesh_path, moved=posed_path)
    status, _, err = run_cli("gui", cage_path, "--moved", mesh_path, "--screenshot",
                             os.path.join(os.path.dirname(cage_path), "x.png"))
    assert status == 2 and len(err.strip().splitlines()) == 1 and "Traceback" not in err


# -- in the window -----------------------------------------------------------------------------
def _open(qtbot, model, scene_path=None):
    from hcvis.app import MainWindow

    window = MainWindow(model, scene_path=scene_path)
    window.confirm_close = False
    qtbot.addWidget(window)
    window.resize(800, 600)
    window.show()
    qtbot.waitExposed(window)
    return window


@pytest.mark.gui
def test_undo_is_off_after_opening_a_cage_and_mesh_from_the_command_line(qtbot, character_files):
    cage_path, mesh_path, _ = character_files
    model, _ = build_model([cage_path, mesh_path], level=3)
    window = _open(qtbot, model)
    assert not window.actions_by_name["undo"].isEnabled()
    window.actions_by_name["undo"].trigger()
    assert model.mesh is not None and model.cage is not None
    window.shutdown()


@pytest.mark.gui
def test_a_3d_mesh_alone_opens_and_offers_make_cage(qtbot, character_files):
    _, mesh_path, _ = character_files
    model, _ = build_model([mesh_path])
    window = _open(qtbot, model)
    assert window.scene.painter is not None
    assert "Make cage around mesh" in window.status.field_label.full_text
    assert window.actions_by_name["make_cage"].isEnabled()
    assert not window.computing
    window.shutdown()


@pytest.mark.gui
def test_a_posed_3d_scene_opens_with_the_mesh_posed(qtbot):
    # The mesh was drawn at rest until the first drag (the 3D painter did not move it
    # when the field arrived): compare what is drawn with the Deformer's answer.
    model, scene_path = build_model([AIRPLANE], level=4)
    assert model.moved_vertices is not None and model.dim == 3
    window = _open(qtbot, model, scene_path)
    with qtbot.waitSignal(window.compute_finished, timeout=120_000) as blocker:
        assert window.compute()
    assert blocker.args == ["ok"]
    expected = model.deformer.deform(model.moved_vertices)
    drawn = np.asarray(window.scene.painter.datasets["mesh"].points)
    assert np.abs(expected - model.rest_points()).max() > 0.05  # the pose is not the rest
    np.testing.assert_allclose(drawn, expected, atol=1e-6)
    window.shutdown()


@pytest.mark.gui
def test_the_screenshot_of_a_posed_3d_scene_shows_the_posed_mesh(tmp_path):
    # --screenshot runs the window's own path (run): the mesh drawn when the picture is
    # taken is the Deformer's. In a child process: run() ends its QApplication's loop,
    # after which this process's windows would not become active any more.
    import subprocess
    import sys

    out = tmp_path / "airplane.png"
    code = f"""
import numpy as np
from hcvis.cli.gui_cmd import build_model
from hcvis.window import main
model, scene_path = build_model([{AIRPLANE!r}], level=4)
seen = {{}}
save = main.MainWindow.save_screenshot
def spy(window, path):
    drawn = np.array(window.scene.painter.datasets["mesh"].points)
    expected = window.model.deformer.deform(window.model.moved_vertices)
    seen["error"] = float(np.abs(drawn - expected).max())
    save(window, path)
main.MainWindow.save_screenshot = spy
status = main.run(model, screenshot={str(out)!r}, scene_path=scene_path, size=(640, 480))
print(status, seen["error"])
"""
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            cwd=ROOT, timeout=300)
    assert result.returncode == 0, result.stderr
    status, error = result.stdout.split()
    assert status == "0" and float(error) < 1e-6 and out.stat().st_size > 0


@pytest.mark.gui
def test_file_new_empties_the_window_and_undo_brings_the_scene_back(qtbot, character_files):
    cage_path, mesh_path, _ = character_files
    model, _ = build_model([cage_path, mesh_path], level=3)
    window = _open(qtbot, model)
    window.actions_by_name["new_scene"].trigger()
    assert model.cage is None and model.mesh is None and not model.dirty
    assert window.windowTitle() == "hcvis" and "new scene" in window.status_message()
    window.actions_by_name["undo"].trigger()
    assert model.cage == character_cage() and model.mesh is not None
    window.shutdown()


@pytest.mark.gui
def test_open_posed_cage_poses_the_cage_as_one_undo_step(qtbot, character_files, tmp_path,
                                                         monkeypatch):
    cage_path, mesh_path, posed_path = character_files
    model, _ = build_model([cage_path, mesh_path], level=3)
    window = _open(qtbot, model)
    assert window.files.open_posed(posed_path)
    np.testing.assert_allclose(model.moved_vertices, raised_arm(character_cage()), atol=1e-6)
    assert model.cage == character_cage()  # the rest cage stays: the mesh still fits it
    assert "posed" in window.status_message()
    window.actions_by_name["undo"].trigger()
    assert model.moved_vertices is None
    shown = []
    monkeypatch.setattr(window, "error_dialog", lambda title, text: shown.append(text))
    other = tmp_path / "other.obj"
    hcvis.io.write_cage(l_prism(), str(other))  # other vertices: refused, nothing changes
    assert not window.files.open_posed(str(other)) and shown and model.moved_vertices is None
    window.shutdown()


@pytest.mark.gui
def test_a_mesh_alone_does_not_offer_handles_to_drag(qtbot, character_files):
    _, mesh_path, _ = character_files
    model, _ = build_model([mesh_path])
    window = _open(qtbot, model)
    assert "drag a handle" not in window.status_message()  # there are none
    assert "Make cage around mesh" in window.status_message()
    window.shutdown()
