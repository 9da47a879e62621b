"""Cage > Make cage around mesh... (pytest-qt under Xvfb): slider, live preview, take the
cage (undoable), compute as usual, scene files keep it; 2D and 3D."""

from __future__ import annotations

import os

import numpy as np
import pytest
import pyvista as pv

import hcvis
from hcvis._engine import polygon as _polygon
from hcvis.model import Model

pytestmark = pytest.mark.gui

os.environ.setdefault("QT_API", "pyqt6")
from qtpy import QtWidgets  # noqa: E402

DATA = os.path.join(os.path.dirname(__file__), "..", "data")


@pytest.fixture
def make_window(qtbot):
    from hcvis.window.main import MainWindow

    def before_close(window):
        window.confirm_close = False
        if window.computing:
            window.cancel_compute()
            window.wait_for_compute()

    def make(model: Model):
        window = MainWindow(model)
        qtbot.addWidget(window, before_close_func=before_close)
        window.resize(800, 600)
        window.show()
        qtbot.waitExposed(window)
        return window

    return make


def _open_dialog(window):
    window.actions_by_name["make_cage"].trigger()
    dialog = window.cage_dialog
    assert dialog.isVisible()
    dialog.wait()
    return dialog


def test_the_dialog_previews_a_cage_for_the_slider_and_the_window_takes_it(make_window, qtbot, tmp_path):
    mesh = pv.read(os.path.join(DATA, "figure_mesh.vtp"))
    window = make_window(Model(None, mesh, level=5))
    assert window.actions_by_name["make_cage"].text() == "&Make cage around mesh..."
    dialog = _open_dialog(window)
    assert dialog.cage is not None and 36 <= dialog.cage.n_vertices <= 44  # the default 40
    assert "cage" in dialog.plotter.renderer.actors  # the live preview
    assert "every mesh point inside" in dialog.status.text()
    dialog.set_vertices(24)
    assert dialog.busy  # a new cage is on its way, the old one is out of date
    dialog.wait()
    assert dialog.cage.n_vertices == 24
    points = np.asarray(mesh.points)[:, :2]
    assert _polygon.contains(dialog.cage, points).all()
    preview = dialog.plotter.renderer.actors["cage"].GetMapper().GetInput()
    np.testing.assert_allclose(np.asarray(preview.points)[:, :2], dialog.cage.vertices)
    taken = dialog.cage
    with qtbot.waitSignal(window.compute_finished, timeout=60_000) as blocker:
        dialog.accept()
    assert blocker.args == ["ok"]
    assert window.model.cage == taken and not window.model.field_stale
    assert len(window.model.deformer.outside) == 0  # the mesh is bound: drag as usual
    # undoable
    window.actions_by_name["undo"].trigger()
    assert window.model.cage is None
    window.actions_by_name["redo"].trigger()
    assert window.model.cage == taken
    # scene files keep the generated cage
    path = str(tmp_path / "scene.json")
    assert window.write_scene(path)
    reopened = hcvis.io.read_scene(path)
    np.testing.assert_array_equal(reopened.cage.vertices, taken.vertices)


def test_3d_make_cage_around_the_character_then_compute(make_window, qtbot):
    mesh = pv.read(os.path.join(DATA, "3d", "limbs_character.obj"))
    window = make_window(Model(None, mesh, level=5))
    dialog = _open_dialog(window)
    assert dialog.slider.value() == 200
    dialog.set_vertices(120)
    dialog.wait()
    assert dialog.cage.dim == 3 and 108 <= dialog.cage.n_vertices <= 132
    assert dialog.quality.all_inside and dialog.quality.min_angle > 10
    with qtbot.waitSignal(window.compute_finished, timeout=120_000):
        dialog.accept()
    assert window.model.cage.n_vertices == dialog.cage.n_vertices
    assert len(window.model.deformer.outside) == 0


def test_cancel_keeps_the_old_cage_and_no_mesh_says_so(make_window, monkeypatch):
    window = make_window(Model(hcvis.Cage([[0, 0], [3, 0], [0, 3]]), level=4))
    shown = []
    monkeypatch.setattr(window, "error_dialog", lambda title, text: shown.append((title, text)))
    window.actions_by_name["make_cage"].trigger()
    assert shown and "Open a mesh first" in shown[0][1]

    t = np.linspace(0, 2 * np.pi, 60, endpoint=False)
    ring = pv.PolyData(np.c_[1 + 0.5 * np.cos(t), 1 + 0.5 * np.sin(t), np.zeros_like(t)])
    window.model.set_mesh(ring)
    before = window.model.cage
    dialog = _open_dialog(window)
    dialog.reject()
    assert window.model.cage == before
    assert not dialog.isVisible()


def test_too_few_vertices_say_why_and_cannot_be_taken(make_window):
    mesh = pv.read(os.path.join(DATA, "3d", "airplane_mesh.vtp"))
    window = make_window(Model(None, mesh, level=4))
    dialog = _open_dialog(window)
    dialog.set_vertices(10)
    dialog.wait(timeout=300)
    assert dialog.cage is None
    assert "the smallest vertex count that worked is" in dialog.status.text()
    assert not dialog.buttons.button(QtWidgets.QDialogButtonBox.StandardButton.Ok).isEnabled()
    assert "cage" not in dialog.plotter.renderer.actors  # no bad cage is shown
    dialog.reject()
