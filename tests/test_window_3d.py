"""The window's 3D picture (pytest-qt under Xvfb): the front view with the up axis,
View > Up axis, View > Isosurfaces, and the character seen as in ``hcvis render``."""

from __future__ import annotations

import os

import numpy as np
import pytest
import pyvista as pv

from character import character_cage, character_mesh, hand_vertex
from hcvis.model import Model

pytestmark = pytest.mark.gui
os.environ.setdefault("QT_API", "pyqt6")

from qtpy import QtWidgets  # noqa: E402


@pytest.fixture(scope="module")
def character() -> Model:
    model = Model(character_cage(), level=4)
    model.set_mesh(character_mesh())
    model.compute()
    return model


@pytest.fixture
def window(qtbot, character):
    from hcvis.window.main import MainWindow

    character.set_view(up="y", isosurfaces=0, selected_vertex=hand_vertex(character.cage))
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
    win.shutdown()  # the shared model stops calling this window's painter


def test_the_window_looks_from_the_front_and_the_up_menu_turns_it(window):
    camera = window.plotter.renderer.camera
    np.testing.assert_allclose(camera.direction, [0.0, 0.0, -1.0], atol=1e-12)
    np.testing.assert_allclose(camera.up, [0.0, 1.0, 0.0], atol=1e-12)
    assert window.actions_by_name["up_y"].isChecked()
    window.actions_by_name["up_z"].trigger()
    assert window.model.view.up == "z" and window.actions_by_name["up_z"].isChecked()
    np.testing.assert_allclose(camera.direction, [0.0, 1.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(camera.up, [0.0, 0.0, 1.0], atol=1e-12)
    # the R key frames it the same way again
    camera.zoom(3.0)
    window.actions_by_name["reset_view"].trigger()
    np.testing.assert_allclose(camera.up, [0.0, 0.0, 1.0], atol=1e-12)


def test_the_isosurfaces_dialog_sets_them_and_refuses_bad_values(window, monkeypatch):
    answers = iter([("0.05, 0.1", True), ("0.5, 2", True), ("0", True)])
    monkeypatch.setattr(QtWidgets.QInputDialog, "getText",
                        lambda *args, **kwargs: next(answers))
    errors = []
    monkeypatch.setattr(QtWidgets.QMessageBox, "critical",
                        lambda parent, title, text: errors.append(text))
    painter = window.scene.painter
    window.actions_by_name["isosurfaces"].trigger()
    assert window.model.view.isosurfaces == [0.05, 0.1]
    assert painter.actors["isosurface"].visibility and not painter.actors["slices"].visibility
    np.testing.assert_allclose(np.unique(painter.datasets["isosurface"].point_data["h"]), [0.05, 0.1])
    window.actions_by_name["isosurfaces"].trigger()  # 2 is out of range: nothing changes
    assert errors and "between 0 and 1" in errors[-1]
    assert window.model.view.isosurfaces == [0.05, 0.1]
    window.actions_by_name["isosurfaces"].trigger()
    assert window.model.view.isosurfaces == 0 and painter.actors["slices"].visibility


def test_3d_only_entries_are_off_for_a_2d_cage(qtbot):
    import hcvis
    from hcvis.window.main import MainWindow

    model = Model(hcvis.Cage([[0, 0], [1, 0], [0, 1]]), level=4)
    win = MainWindow(model)
    win.confirm_close = False
    qtbot.addWidget(win)
    for name in ("isosurfaces", "up_x", "up_y", "up_z"):
        assert not win.actions_by_name[name].isEnabled()


def test_the_window_shows_the_character_like_the_off_screen_picture(window):
    from hcvis.scene import Scene

    width, height = window.plotter.renderer.GetSize()
    pl = pv.Plotter(off_screen=True, window_size=(width, height))
    scene = Scene(pl, window.model)
    try:
        here, there = window.plotter.renderer.camera, pl.renderer.camera
        np.testing.assert_allclose(here.position, there.position, atol=1e-9)
        np.testing.assert_allclose(here.focal_point, there.focal_point, atol=1e-9)
        np.testing.assert_allclose(here.GetWindowCenter(), there.GetWindowCenter(), atol=1e-12)
        mesh = window.scene.painter.actors["mesh"]
        # the same skin as off screen: translucent while the field inside it is shown
        assert mesh.prop.opacity == scene.painter.actors["mesh"].prop.opacity
        assert mesh.prop.interpolation.name == "PHONG"
    finally:
        scene.detach()
        pl.close()


def test_a_3d_mesh_opened_before_its_cage_is_drawn_and_turns_with_the_left_button(qtbot, tmp_path):
    # The window drew nothing for a 3D mesh opened with no cage (File > Open mesh, then
    # Cage > Make cage around mesh...), and its camera only panned.
    from qtpy.QtCore import QPoint, Qt

    from hcvis.window.main import MainWindow
    from hcvis.io import write_mesh
    from hcvis.painters.mesh_alone import MeshAlone

    path = tmp_path / "figure.vtp"
    write_mesh(character_mesh(), str(path))
    win = MainWindow(Model())
    win.confirm_close = False
    qtbot.addWidget(win)
    win.resize(900, 700)
    win.show()
    qtbot.waitExposed(win)
    assert win.open_mesh(str(path))
    assert isinstance(win.scene.painter, MeshAlone) and win.scene.painter.dim == 3
    # the status bar points to the Cage menu, not to drawing (2D only)
    assert win.status.field_label.full_text == "no cage: Cage > Make cage around mesh... makes one"
    win.plotter.render()
    image = win.plotter.screenshot(return_img=True)
    ink = np.abs(image[:, :, :3].astype(int) - 255).sum(axis=2) > 30
    rows, _ = np.nonzero(ink)
    assert ink.mean() > 0.05 and rows.max() - rows.min() > 0.8 * image.shape[0]
    camera = win.plotter.renderer.camera
    before = np.array(camera.direction)
    plotter = win.plotter
    start = QPoint(plotter.width() // 4, plotter.height() // 2)
    qtbot.mousePress(plotter, Qt.MouseButton.LeftButton, pos=start)
    for step in range(1, 6):
        qtbot.mouseMove(plotter, pos=start + QPoint(20 * step, 0))
    qtbot.mouseRelease(plotter, Qt.MouseButton.LeftButton, pos=start + QPoint(100, 0))
    assert np.degrees(np.arccos(np.clip(before @ np.array(camera.direction), -1, 1))) > 5
    assert win.slot_errors == [] and win.tools.errors == []
    win.shutdown()
