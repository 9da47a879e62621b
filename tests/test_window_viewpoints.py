"""The window's 3D viewpoints, vertex numbers and vertex selection by number (issue 20
items 2 and 4; pytest-qt under Xvfb): the keypad's keys as Blender's numpad, View >
Viewpoint, N, G."""

from __future__ import annotations

import os

import numpy as np
import pytest

from character import character_cage, character_mesh
from hcvis.model import Model
from hcvis.painters.camera3d import view_direction

pytestmark = pytest.mark.gui
os.environ.setdefault("QT_API", "pyqt6")

from qtpy import QtCore, QtWidgets  # noqa: E402


@pytest.fixture(scope="module")
def character() -> Model:
    model = Model(character_cage(), level=4)
    model.set_mesh(character_mesh())
    model.compute()
    return model


@pytest.fixture
def window(qtbot, character):
    from hcvis.window.main import MainWindow

    character.set_view(up="y", viewpoint="front", azimuth=0.0, elevation=0.0,
                       selected_vertex=0, show_vertex_numbers=False, turn_to_selected=True)
    character.dirty = False
    win = MainWindow(character)

    def before_close(w):
        w.confirm_close = False

    qtbot.addWidget(win, before_close_func=before_close)
    win.resize(900, 700)
    win.show()
    qtbot.waitExposed(win)
    win.reset_view()
    yield win
    win.shutdown()


def key(qtbot, window, key, modifiers=QtCore.Qt.KeyboardModifier.NoModifier):
    if not window.isActiveWindow():  # Xvfb has no window manager to keep it active
        window.activateWindow()
        qtbot.waitUntil(window.isActiveWindow, timeout=5000)
    qtbot.keyClick(window.plotter, key, modifiers)


def towards(window) -> np.ndarray:
    camera = window.plotter.renderer.camera
    return -np.asarray(camera.direction)


@pytest.mark.parametrize(("pressed", "ctrl", "viewpoint"), [
    (QtCore.Qt.Key.Key_3, False, "right"), (QtCore.Qt.Key.Key_1, True, "back"),
    (QtCore.Qt.Key.Key_7, False, "top"), (QtCore.Qt.Key.Key_9, False, "three-quarter"),
])
def test_the_keypad_turns_the_camera_as_blenders_numpad(window, qtbot, pressed, ctrl, viewpoint):
    modifiers = QtCore.Qt.KeyboardModifier.KeypadModifier
    if ctrl:
        modifiers |= QtCore.Qt.KeyboardModifier.ControlModifier
    key(qtbot, window, pressed, modifiers)
    assert window.model.view.viewpoint == viewpoint
    np.testing.assert_allclose(towards(window), view_direction("y", viewpoint)[0], atol=1e-9)
    # the same key again after the camera was turned by hand frames the view anew
    window.plotter.renderer.camera.Azimuth(40.0)
    key(qtbot, window, pressed, modifiers)
    np.testing.assert_allclose(towards(window), view_direction("y", viewpoint)[0], atol=1e-9)


def test_n_shows_the_vertex_numbers_and_g_selects_a_vertex_by_number(window, qtbot, monkeypatch):
    key(qtbot, window, QtCore.Qt.Key.Key_N)
    assert window.model.view.show_vertex_numbers
    assert window.actions_by_name["vertex_numbers"].isChecked()
    painter = window.scene.painter
    window.plotter.render()
    assert painter.datasets["numbers"].n_points > 10
    asked = []
    monkeypatch.setattr(QtWidgets.QInputDialog, "getInt",
                        lambda *a, **k: asked.append(a) or (42, True))
    key(qtbot, window, QtCore.Qt.Key.Key_G)
    assert asked and window.model.view.selected_vertex == 42
    assert "vertex 42 selected" in window.status_message()
    # turned to the vertex's side (the option is on by default)
    cage = window.model.cage.vertices
    side = cage[42] - 0.5 * (cage.min(axis=0) + cage.max(axis=0))
    side[1] = 0.0
    assert towards(window) @ (side / np.linalg.norm(side)) > 0.99
