"""The window's defects of issue #11 (items 15-24), each as a pytest-qt test under Xvfb.

Every test drives the window as a user does (keys, mouse presses and moves on the view,
menu actions) and checks what the user would see: the cells drawn, the pixels on screen,
the status bar, the title, the dialogs.
"""

from __future__ import annotations

import os
import subprocess
import sys
import threading

import numpy as np
import pytest
import pyvista as pv

import hcvis
from hcvis.model import Model
from hcvis.widgets import world_to_display

from test_3d_scene import l_prism
from test_app import (  # noqa: F401 (make_window is a fixture)
    QtCore,
    QtGui,
    QtWidgets,
    CAGE,
    LEVEL,
    _click,
    _key,
    _mesh,
    _picture,
    _qt_pos,
    _qt_xy,
    make_window,
)

pytestmark = pytest.mark.gui

Qt = QtCore.Qt
CTRL = Qt.KeyboardModifier.ControlModifier


@pytest.fixture
def dialogs(monkeypatch):
    """Error dialogs shown, as (title, text), instead of blocking the test."""
    shown: list[tuple[str, str]] = []
    monkeypatch.setattr(
        QtWidgets.QMessageBox, "critical",
        staticmethod(lambda parent, title, text, *a, **k: shown.append((title, text))),
    )
    return shown


def _model_3d(level: int = 3) -> Model:
    mesh = pv.Box(bounds=(0.2, 1.8, 0.2, 0.8, 0.2, 0.8), level=2).triangulate()
    model = Model(l_prism(), mesh, level=level)
    model.compute()
    model.mark_saved()
    return model


def _edges(poly: pv.PolyData) -> set[tuple[int, int]]:
    """The undirected edges a PolyData's line cells draw."""
    edges = set()
    lines = np.asarray(poly.lines)
    at = 0
    while at < len(lines):
        count = int(lines[at])
        ids = lines[at + 1 : at + 1 + count]
        edges |= {tuple(sorted((int(a), int(b)))) for a, b in zip(ids[:-1], ids[1:])}
        at += count + 1
    return edges


def _dark(rgb) -> bool:
    return int(np.asarray(rgb, dtype=int).sum()) < 3 * 90




# -- 15: the cage outline is closed ------------------------------------------------------
def test_the_2d_cage_rest_cage_and_comparison_outlines_are_closed(make_window, qtbot):
    model = Model(hcvis.Cage(CAGE), level=LEVEL)  # no mesh: nothing but the outline
    model.compute()
    model.mark_saved()
    window = make_window(model)
    n = len(CAGE)
    ring = {tuple(sorted((i, (i + 1) % n))) for i in range(n)}
    painter = window.scene.painter
    for name in ("cage", "rest_cage"):
        assert _edges(painter.datasets[name]) == ring, name
    # what is on screen: pixels along the closing edge (n-1 -> 0) are the cage's colour
    model.set_view(show_field=False)
    picture = _picture(window)
    for t in (0.3, 0.5, 0.7):
        x, y = _qt_xy(window, (1 - t) * CAGE[n - 1] + t * CAGE[0])
        patch = picture[y - 1 : y + 2, x - 1 : x + 2].reshape(-1, 3)
        assert any(_dark(p) for p in patch), (t, patch)
    # the grey rest cage, once vertex 0 has moved away from its closing edge
    model.move_vertex(0, (0.3, -0.4))
    assert _edges(painter.datasets["rest_cage"]) == ring
    assert painter.actors["rest_cage"].visibility
    picture = _picture(window)
    x, y = _qt_xy(window, 0.5 * CAGE[n - 1] + 0.5 * CAGE[0])
    patch = picture[y - 1 : y + 2, x - 1 : x + 2].reshape(-1, 3).astype(int)
    grey = np.abs(patch - 0x9A).max(axis=1) < 40
    assert grey.any() or any(_dark(p) for p in patch), patch
    # the side-by-side window draws its outlines with the same ring
    model.reset_moved()
    window.actions_by_name["compare"].trigger()
    comparison = window.comparison_window.comparison
    for scene in comparison.scenes.values():
        assert _edges(scene.painter.datasets["cage"]) == ring


# -- 16: no exception of a slot aborts the window ------------------------------------------
def test_hcvis_gui_with_a_2d_cage_and_a_3d_mesh_fails_with_one_line(tmp_path):
    cage = tmp_path / "cage2d.csv"
    cage.write_text("0 0\n2 0\n2 2\n0 2\n")
    ball = tmp_path / "ball3d.vtp"
    pv.Sphere(radius=0.5, center=(1, 1, 0)).save(str(ball))
    result = subprocess.run(
        [sys.executable, "-m", "hcvis", "gui", str(cage), str(ball),
         "--screenshot", str(tmp_path / "out.png")],
        capture_output=True, text=True, timeout=120,
    )
    assert result.returncode == 2, result.stderr
    assert result.stderr.count("\n") == 1 and "not flat" in result.stderr
    assert not (tmp_path / "out.png").exists()


def test_a_screenshot_to_an_unwritable_place_shows_a_dialog(make_window, monkeypatch, dialogs, tmp_path):
    window = make_window(computed=True)
    target = str(tmp_path / "no such folder" / "shot.png")
    monkeypatch.setattr(
        QtWidgets.QFileDialog, "getSaveFileName", staticmethod(lambda *a, **k: (target, ""))
    )
    window.actions_by_name["screenshot"].trigger()
    assert len(dialogs) == 1 and dialogs[0][1].startswith(target)  # the user's path
    assert window.isVisible() and not os.path.exists(target)


def test_any_exception_in_a_slot_becomes_a_dialog(make_window, monkeypatch, dialogs):
    window = make_window(computed=True)

    def broken() -> None:
        raise RuntimeError("a bug in a slot")

    monkeypatch.setattr(window, "reset_view", broken)
    window.actions_by_name["reset_view"].trigger()
    boxes = [box for box in window.findChildren(QtWidgets.QMessageBox) if box.isVisible()]
    assert len(boxes) == 1 and "a bug in a slot" in boxes[0].text()
    assert window.isVisible() and len(window.slot_errors) == 1
    boxes[0].close()
    window.slot_errors.clear()  # seen


def test_a_2d_cage_opened_after_a_3d_scene_replaces_the_mesh_that_does_not_fit(make_window, qtbot, dialogs, tmp_path):
    window = make_window(_model_3d())
    path = tmp_path / "square.csv"
    path.write_text("0 0\n2 0\n2 2\n0 2\n")
    with qtbot.waitSignal(window.compute_finished, timeout=60_000):
        assert window.open_cage(str(path))
        assert "mesh was removed" in window.status_message()
    assert window.model.dim == 2 and window.model.mesh is None
    assert dialogs == []
    window.model_undo()  # one step brings back the 3D cage and its mesh
    assert window.model.dim == 3 and window.model.mesh is not None


def test_a_non_flat_mesh_then_a_drawn_2d_cage_is_refused_with_a_message(make_window, qtbot, dialogs, tmp_path):
    window = make_window(Model(level=LEVEL))
    ball = tmp_path / "ball.vtp"
    pv.Sphere(radius=0.5, center=(1.0, 0.6, 0.0)).save(str(ball))
    assert window.open_mesh(str(ball))
    window.plotter.camera.parallel_scale = 1.2
    window.plotter.camera.focal_point = (0.8, 0.6, 0.0)
    window.plotter.camera.position = (0.8, 0.6, 10.0)
    _key(qtbot, window, Qt.Key.Key_2)
    for point in ([0.0, 0.0], [1.8, 0.1], [1.0, 1.4]):
        _click(qtbot, window, point)
    assert window.model.cage is None  # the cage does not fit the mesh
    assert "not flat" in window.status_message()
    assert window.tools.errors == [] and window.isVisible()


# -- 17: the comparison window keeps VTK's own keys out -------------------------------------
def test_the_comparison_window_blocks_vtks_own_keys(make_window, qtbot):
    window = make_window(computed=True)
    window.actions_by_name["compare"].trigger()
    side = window.comparison_window
    qtbot.waitExposed(side)
    side.activateWindow()
    qtbot.waitUntil(side.isActiveWindow, timeout=5000)
    plotter = side.plotter
    cameras = [r.camera.position for r in plotter.renderers]
    styles = [a.GetProperty().GetRepresentation() for r in plotter.renderers
              for a in r.GetActors()]
    for key in (Qt.Key.Key_3, Qt.Key.Key_W, Qt.Key.Key_V, Qt.Key.Key_S):
        qtbot.keyClick(plotter, key)
    assert not plotter.render_window.GetStereoRender()
    assert [r.camera.position for r in plotter.renderers] == cameras
    assert [a.GetProperty().GetRepresentation() for r in plotter.renderers
            for a in r.GetActors()] == styles
    assert side.isVisible()


# -- 18: a 3D handle stays under the cursor ------------------------------------------------
def test_a_dragged_3d_handle_stays_under_the_cursor(make_window, qtbot):
    window = make_window(_model_3d())
    _key(qtbot, window, Qt.Key.Key_3)
    plotter = window.plotter
    renderer = plotter.renderer
    index = 7
    start = world_to_display(renderer, window.model.cage.vertices[index])
    press = np.round(start)
    qtbot.mousePress(plotter, Qt.MouseButton.LeftButton, pos=_qt_pos(window, press))
    grab = start - press  # where on the handle it was pressed, under half a pixel
    for k in range(1, 13):
        cursor = press + np.array([9.0 * k, 5.0 * k])
        qtbot.mouseMove(plotter, pos=_qt_pos(window, cursor))
        center = window.tools.handles.centers()[index]
        seen = world_to_display(renderer, center)
        assert np.abs(seen - (cursor + grab)).max() <= 1.0, (k, seen, cursor)
    qtbot.mouseRelease(plotter, Qt.MouseButton.LeftButton, pos=_qt_pos(window, cursor))
    np.testing.assert_allclose(window.model.moved_vertices[index], center, atol=1e-12)
    assert window.tools.errors == []


# -- 19: handles sized in pixels, the selection visible ------------------------------------
def _radius_pixels(window, widget) -> float:
    camera = window.plotter.camera
    height = window.plotter.renderer.GetSize()[1]
    if camera.GetParallelProjection():
        per_pixel = 2.0 * camera.GetParallelScale() / height
    else:
        depth = np.dot(np.subtract(widget.GetCenter(), camera.position),
                       camera.GetDirectionOfProjection())
        per_pixel = 2.0 * depth * np.tan(np.radians(camera.view_angle) / 2) / height
    return widget.GetRadius() / per_pixel


@pytest.mark.parametrize("zoom", [1.0, 5.0])
def test_2d_handles_keep_their_size_in_pixels_at_any_zoom(make_window, zoom):
    window = make_window(computed=True)
    window.plotter.camera.zoom(zoom)
    window.plotter.render()
    selected = window.model.view.selected_vertex
    sizes = [_radius_pixels(window, w) for i, w in enumerate(window.tools.handles.widgets)
             if i != selected]
    np.testing.assert_allclose(sizes, window.tools.handles.radius_pixels, rtol=1e-6)


def test_handles_of_a_small_cage_in_a_large_view_stay_visible(make_window):
    small = CAGE * 0.01
    mesh = pv.Plane(center=(5, 5, 0), i_size=10, j_size=10).triangulate()  # the view's size
    model = Model(hcvis.Cage(small), level=LEVEL)
    model.compute()
    window = make_window(model)
    window.plotter.reset_camera(bounds=mesh.bounds)
    window.plotter.render()
    for widget in window.tools.handles.widgets:
        assert _radius_pixels(window, widget) >= window.tools.handles.radius_pixels * 0.999


def test_3d_handles_are_sized_in_pixels_at_their_depth(make_window):
    window = make_window(_model_3d())
    window.plotter.render()
    handles = window.tools.handles
    selected = window.model.view.selected_vertex
    sizes = [_radius_pixels(window, w) for i, w in enumerate(handles.widgets) if i != selected]
    np.testing.assert_allclose(sizes, handles.radius_pixels, rtol=1e-6)


@pytest.mark.parametrize("dim", [2, 3])
def test_the_selected_handle_shows_its_colour_over_the_selection_marker(make_window, qtbot, dim):
    window = make_window(_model_3d() if dim == 3 else None, computed=True)
    for key in (Qt.Key.Key_1, Qt.Key.Key_3):  # handles switched off and on again
        _key(qtbot, window, key)
    model = window.model
    model.select_vertex(2)
    picture = _picture(window).astype(int)
    x, y = _qt_xy(window, model.cage.vertices[2])
    r, g, b = picture[y, x]
    assert r > 150 and g > 110 and b < 110, (r, g, b)  # gold, not the red marker
    # the others are the light blue handles, not the dark vertex dots
    for index in (0, 3):
        x, y = _qt_xy(window, model.cage.vertices[index])
        r, g, b = picture[y, x]
        assert b > r and b > 120, (index, r, g, b)


# -- 20: drawing is undoable -----------------------------------------------------------------
def test_key_1_and_one_click_replace_the_mesh_and_ctrl_z_brings_it_back(make_window, qtbot):
    window = make_window(computed=True)
    mesh = window.model.mesh
    _key(qtbot, window, Qt.Key.Key_1)
    _click(qtbot, window, [1.0, 0.8])
    assert window.model.mesh is not mesh and window.model.mesh.n_points == 1
    _key(qtbot, window, Qt.Key.Key_Z, CTRL)
    assert window.model.mesh is mesh and window.model.deformer is not None
    assert window.tools.drawing.points.shape == (0, 2)


def test_a_drawn_cage_is_one_undo_step_and_keeps_the_history(make_window, qtbot):
    window = make_window(computed=True)
    model = window.model
    field = model.field
    model.move_vertex(2, (2.6, 1.2))
    moved = model.moved_vertices.copy()
    _key(qtbot, window, Qt.Key.Key_2)
    for point in ([0.2, 0.2], [1.5, 0.2], [1.4, 1.2], [0.3, 1.0]):
        _click(qtbot, window, point)
    _key(qtbot, window, Qt.Key.Key_3)
    assert model.cage.n_vertices == 4 and model.field_stale
    _key(qtbot, window, Qt.Key.Key_Z, CTRL)  # the whole drawing at once
    assert model.cage == hcvis.Cage(CAGE) and not model.field_stale and model.field is field
    np.testing.assert_array_equal(model.moved_vertices, moved)
    _key(qtbot, window, Qt.Key.Key_Z, CTRL)  # the move before it
    assert model.moved_vertices is None


# -- 21: a leftover draft does not block computing ------------------------------------------
def test_a_two_click_draft_left_behind_does_not_block_computing(make_window, qtbot):
    window = make_window(computed=True)
    _key(qtbot, window, Qt.Key.Key_2)
    for point in ([0.2, 0.2], [1.5, 0.2]):
        _click(qtbot, window, point)
    _key(qtbot, window, Qt.Key.Key_3)
    window.set_level(4)
    with qtbot.waitSignal(window.compute_finished, timeout=60_000) as blocker:
        _key(qtbot, window, Qt.Key.Key_5)
        assert window.computing, window.status_message()
    assert blocker.args == ["ok"] and window.model.cage == hcvis.Cage(CAGE)


def test_a_crossing_draft_leaves_no_handles_of_a_hidden_cage(make_window, qtbot):
    window = make_window(computed=True)
    _key(qtbot, window, Qt.Key.Key_2)
    for point in ([0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]):  # a bow tie
        _click(qtbot, window, point)
    _key(qtbot, window, Qt.Key.Key_3)
    drawing = window.tools.drawing
    assert not drawing._draft_actor.visibility and not drawing._crossing_actor.visibility
    # the handles on screen are those of the cage on screen
    np.testing.assert_allclose(window.tools.handles.centers()[:, :2],
                               window.model.current_vertices)
    assert window.scene.painter.actors["cage"].visibility
    assert "dropped" in window.status_message()


# -- 22: pressing a handle is not an edit ------------------------------------------------------
def test_pressing_a_handle_without_moving_records_nothing(make_window, qtbot):
    window = make_window(computed=True)
    _key(qtbot, window, Qt.Key.Key_3)
    pos = _qt_pos(window, world_to_display(window.plotter.renderer, CAGE[2]))
    qtbot.mousePress(window.plotter, Qt.MouseButton.LeftButton, pos=pos)
    qtbot.mouseRelease(window.plotter, Qt.MouseButton.LeftButton, pos=pos)
    model = window.model
    assert model.view.selected_vertex == 2  # it was pressed
    assert not model.can_undo and model.moved_vertices is None
    assert not window.actions_by_name["reset_cage"].isEnabled()
    assert not window.windowTitle().endswith("*")


def test_undoing_back_to_the_saved_state_clears_the_star(make_window, qtbot):
    window = make_window(computed=True)
    model = window.model
    model.move_vertex(1, (2.3, -0.2))
    window.refresh()
    assert window.windowTitle().endswith("*")
    _key(qtbot, window, Qt.Key.Key_Z, CTRL)
    assert not model.dirty and not window.windowTitle().endswith("*")
    _key(qtbot, window, Qt.Key.Key_Z, CTRL | Qt.KeyboardModifier.ShiftModifier)
    assert window.windowTitle().endswith("*")



# -- 23: messages --------------------------------------------------------------------------
@pytest.mark.parametrize("key", [Qt.Key.Key_1, Qt.Key.Key_2])
def test_keys_1_and_2_in_3d_say_why_nothing_is_drawn(make_window, qtbot, key):
    window = make_window(_model_3d())
    _key(qtbot, window, key)
    assert window.tools.mode == "handles"
    assert "3D" in window.status_message() and "draw" in window.status_message()


def test_the_status_does_not_offer_key_5_while_5_is_refused(make_window, qtbot):
    window = make_window(computed=True)
    _key(qtbot, window, Qt.Key.Key_2)
    for point in ([0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]):  # valid, then crossing
        _click(qtbot, window, point)
    assert window.model.field_stale
    assert not window.compute()
    assert "press 5" not in window.status.field_label.text()


def test_after_a_family_change_the_status_names_the_family(make_window):
    window = make_window(computed=True)
    window.actions_by_name["family_mean-value"].trigger()
    assert window.model.family == "mean-value"
    QtWidgets.QApplication.processEvents()  # the status bar lays itself out
    assert "mean-value" in window.status.field_label.text()  # as shown, not cut off


def test_status_messages_speak_to_users_not_programmers(make_window, qtbot):
    window = make_window(computed=True)
    _key(qtbot, window, Qt.Key.Key_1)
    for point in ([1.0, 0.8], [5.0, 0.8], [1.0, 1.0]):  # a point outside the cage
        _click(qtbot, window, point)
    messages = window.status_message()
    assert "outside the cage" in messages
    assert "Deformer" not in messages and "." not in messages.split("outside")[-1][:-1]


def test_the_two_status_texts_do_not_overlap_in_a_640_px_window(make_window, qtbot):
    window = make_window(computed=True)
    window.resize(640, 480)
    qtbot.wait(50)
    window.show_message("a long message " * 12)
    QtWidgets.QApplication.processEvents()
    message, field = window.status.message_label, window.status.field_label
    assert message.isVisible() and field.isVisible()
    assert not message.geometry().intersects(field.geometry())
    for label in (message, field):
        assert label.fontMetrics().horizontalAdvance(label.text()) <= label.width()
    assert window.status_message().startswith("a long message")


def test_grid_labels_have_a_legend(make_window, qtbot):
    window = make_window(computed=True)
    _key(qtbot, window, Qt.Key.Key_6)
    legend = window.scene.painter.actors["labels_legend"]
    assert legend.GetVisibility()
    names = [legend.GetEntryString(i) for i in range(legend.GetNumberOfEntries())]
    assert names == ["outside", "next to the cage", "inside"]
    _key(qtbot, window, Qt.Key.Key_6)
    assert not legend.GetVisibility()


@pytest.mark.parametrize("dim, top", [(2, 14), (3, 9)])
def test_the_level_dialog_accepts_what_the_command_line_accepts(make_window, monkeypatch, dim, top):
    window = make_window(_model_3d() if dim == 3 else None, computed=True)
    asked = {}
    answer = {"level": top}

    def get_int(parent, title, label, value, low, high, *args, **kwargs):
        asked.update(label=label)
        return answer["level"], True

    monkeypatch.setattr(QtWidgets.QInputDialog, "getInt", staticmethod(get_int))
    window.actions_by_name["level"].trigger()
    assert f"1 to {top}" in asked["label"] and window.model.level == top
    answer["level"] = top + 1  # typed: refused, said, nothing changes (issue 20 item 6)
    window.actions_by_name["level"].trigger()
    assert window.model.level == top and f"{top + 1} refused" in window.status_message()


def test_every_shortcut_is_in_the_f1_list(make_window, monkeypatch):
    window = make_window(computed=True)
    shown = []
    monkeypatch.setattr(QtWidgets.QMessageBox, "information",
                        staticmethod(lambda parent, title, text, *a, **k: shown.append(text)))
    window.show_keys()
    assert "Ctrl+Shift+S" in shown[0]
    for action in window.findChildren(QtGui.QAction):
        key = action.shortcut().toString()
        if key:
            assert key in shown[0], key


# -- 24: binding in the worker --------------------------------------------------------------
def test_binding_the_mesh_runs_in_the_worker_with_progress(make_window, qtbot, monkeypatch):
    import hcvis.deform

    window = make_window()
    threads = []
    original = hcvis.deform.Deformer.__init__

    def spy(self, *args, **kwargs):
        threads.append(threading.current_thread())
        original(self, *args, **kwargs)

    monkeypatch.setattr(hcvis.deform.Deformer, "__init__", spy)
    stages = []
    window._worker_stage_spy = stages
    with qtbot.waitSignal(window.compute_finished, timeout=60_000) as blocker:
        assert window.compute()
        window.computation.worker.progressed.connect(lambda fraction, stage: stages.append(stage))
    assert blocker.args == ["ok"]
    assert threads and all(t is not threading.main_thread() for t in threads)
    assert window.model.deformer is not None and window.model.deformer.mesh is window.model.mesh
    assert any("binding" in stage for stage in stages)


@pytest.mark.parametrize("dim", [2, 3])
def test_the_first_view_is_framed_at_the_windows_real_size_as_the_r_key_frames_it(qtbot, dim):
    # The window framed its first view in __init__, before it was laid out: in 3D the
    # camera stood too far (the model filled less of the frame), in 2D the picture sat
    # off centre, until the user pressed R.
    from hcvis.window.main import MainWindow, example_model

    model = _model_3d() if dim == 3 else example_model("figure", level=5)
    window = MainWindow(model)
    window.confirm_close = False
    qtbot.addWidget(window)
    window.resize(900, 700)
    window.show()
    qtbot.waitExposed(window)
    qtbot.wait(50)  # the events of showing
    camera = window.plotter.renderer.camera
    first = [np.array(camera.position), np.array(camera.focal_point), camera.parallel_scale]
    window.reset_view()  # what R does
    np.testing.assert_allclose(camera.position, first[0], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(camera.focal_point, first[1], rtol=1e-12, atol=1e-12)
    assert camera.parallel_scale == pytest.approx(first[2], rel=1e-12)
    window.shutdown()
