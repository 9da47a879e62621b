"""The window (pytest-qt under Xvfb): keys, drawing by clicks, compute, drag, undo, files."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest
import pyvista as pv

import hcvis
import hcvis.examples
from hcvis.model import Model
from hcvis.widgets import display_to_world, world_to_display

pytestmark = pytest.mark.gui

os.environ.setdefault("QT_API", "pyqt6")
from qtpy import QtCore, QtGui, QtWidgets  # noqa: E402

Qt = QtCore.Qt

LEVEL = 5
CAGE = np.array([[0.0, 0.0], [2.0, 0.0], [2.4, 1.0], [1.0, 1.6], [-0.3, 1.0]])


def _mesh() -> pv.PolyData:
    """A closed polyline inside CAGE plus a few inside points."""
    t = np.linspace(0, 2 * np.pi, 40, endpoint=False)
    xy = np.c_[1.0 + 0.7 * np.cos(t), 0.8 + 0.45 * np.sin(t)]
    poly = pv.PolyData(np.c_[xy, np.zeros(len(xy))])
    poly.lines = np.r_[len(xy) + 1, np.arange(len(xy)), 0]
    return poly


@pytest.fixture
def make_window(qtbot):
    from hcvis.window.main import MainWindow

    def before_close(window):
        window.confirm_close = False  # tests that check the question patch it
        # no slot failed behind the test's back (the guard shows those in a dialog)
        assert window.slot_errors == [], window.slot_errors
        if window.computing:
            window.cancel_compute()
            window.wait_for_compute()

    def make(model: Model | None = None, *, computed: bool = False):
        if model is None:
            model = Model(hcvis.Cage(CAGE), _mesh(), level=LEVEL)
            if computed:
                model.compute()
            model.dirty = False
        window = MainWindow(model)
        qtbot.addWidget(window, before_close_func=before_close)
        window.resize(800, 600)
        window.show()
        qtbot.waitExposed(window)
        window.activateWindow()  # window shortcuts (keys 1-6) need an active window
        qtbot.waitUntil(window.isActiveWindow, timeout=5000)
        window.reset_view()
        return window

    return make


def _qt_pos(window, xy):
    """Qt widget position of VTK display position ``xy`` (Qt's y points down)."""
    plotter = window.plotter
    return QtCore.QPoint(int(round(xy[0])), int(round(plotter.height() - 1 - xy[1])))


def _vtk_xy(window, pos):
    return np.array([pos.x(), window.plotter.height() - 1 - pos.y()], dtype=float)


def _click(qtbot, window, world_point):
    pos = _qt_pos(window, world_to_display(window.plotter.renderer, world_point))
    qtbot.mouseClick(window.plotter, Qt.MouseButton.LeftButton, pos=pos)
    return pos


def _picture(window) -> np.ndarray:
    """(height, width, 3) uint8: what the view shows now (as Qt draws it)."""
    window.plotter.render()
    QtWidgets.QApplication.processEvents()
    image = window.plotter.grabFramebuffer().convertToFormat(QtGui.QImage.Format.Format_RGB888)
    height, width = image.height(), image.width()
    data = np.frombuffer(image.constBits().asstring(image.sizeInBytes()), dtype=np.uint8)
    return data.reshape(height, image.bytesPerLine())[:, : 3 * width].reshape(height, width, 3)


def _qt_xy(window, world) -> tuple[int, int]:
    pos = _qt_pos(window, world_to_display(window.plotter.renderer, world))
    return pos.x(), pos.y()


def _key(qtbot, window, key, modifier=Qt.KeyboardModifier.NoModifier):
    if not window.isActiveWindow():  # Xvfb has no window manager to keep it active
        window.activateWindow()
        qtbot.waitUntil(window.isActiveWindow, timeout=5000)
    qtbot.keyClick(window.plotter, key, modifier)


def _pixel(window) -> float:
    return 2.0 * window.plotter.camera.parallel_scale / window.plotter.height()


def _zoom_and_pan(window, zoom: float, pan: tuple[float, float]) -> None:
    camera = window.plotter.camera
    camera.zoom(zoom)
    fx, fy, fz = camera.focal_point
    px, py, pz = camera.position
    camera.focal_point = (fx + pan[0], fy + pan[1], fz)
    camera.position = (px + pan[0], py + pan[1], pz)
    window.plotter.render()


def _drag(qtbot, window, start_world, offsets):
    """Press on ``start_world``, move through display ``offsets`` (pixels), release."""
    plotter = window.plotter
    start = world_to_display(plotter.renderer, start_world)
    qtbot.mousePress(plotter, Qt.MouseButton.LeftButton, pos=_qt_pos(window, start))
    pos = None
    for offset in offsets:
        pos = _qt_pos(window, start + np.asarray(offset, dtype=float))
        qtbot.mouseMove(plotter, pos=pos)
    qtbot.mouseRelease(plotter, Qt.MouseButton.LeftButton, pos=pos)
    return display_to_world(plotter.renderer, *_vtk_xy(window, pos))[:2]


# -- drawing by clicks -------------------------------------------------------------------
@pytest.mark.parametrize("zoom, pan", [(1.0, (0.0, 0.0)), (3.0, (0.4, 0.25))])
def test_a_cage_and_a_mesh_drawn_by_clicks_land_at_their_world_points(make_window, qtbot, zoom, pan):
    window = make_window(Model(level=LEVEL))
    window.reset_view()
    window.plotter.camera.parallel_scale = 1.2
    window.plotter.camera.focal_point = (0.8, 0.6, 0.0)
    window.plotter.camera.position = (0.8, 0.6, 10.0)
    _zoom_and_pan(window, zoom, pan)
    tolerance = 1.01 * _pixel(window)  # a click lands on a whole pixel

    _key(qtbot, window, Qt.Key.Key_2)
    assert window.tools.mode == "cage"
    cage_points = np.array([[0.5, 0.3], [1.3, 0.35], [1.4, 0.9], [0.9, 1.1], [0.45, 0.8]])
    for point in cage_points:
        _click(qtbot, window, point)
    np.testing.assert_allclose(window.tools.drawing.points, cage_points, atol=tolerance)
    assert window.model.cage.n_vertices == 5
    np.testing.assert_allclose(window.model.cage.vertices, cage_points, atol=tolerance)

    _key(qtbot, window, Qt.Key.Key_1)
    assert window.tools.mode == "mesh"
    mesh_points = np.array([[0.7, 0.5], [1.2, 0.5], [1.0, 0.85]])
    for point in mesh_points:
        _click(qtbot, window, point)
    k = window.tools.drawing.mesh_subdivisions
    drawn = np.asarray(window.model.mesh.points)
    np.testing.assert_allclose(drawn[::k, :2], mesh_points, atol=tolerance)
    np.testing.assert_allclose(drawn[:, 2], 0.0)
    assert window.tools.errors == []


def test_crossing_edges_are_highlighted_and_computing_is_refused(make_window, qtbot):
    window = make_window(computed=True)
    _key(qtbot, window, Qt.Key.Key_2)
    for point in [[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]]:  # a bow tie
        _click(qtbot, window, point)
    assert window.tools.drawing.crossing.tolist() == [0, 2]
    assert window.tools.drawing._crossing_actor.visibility
    _key(qtbot, window, Qt.Key.Key_5)
    assert not window.computing
    message = window.status_message()
    assert message.startswith("cannot compute") and "cross" in message


def test_editing_the_rest_cage_after_computing_marks_the_field_stale(make_window, qtbot):
    window = make_window(computed=True)
    assert "level 5" in window.status.field_label.text()
    _key(qtbot, window, Qt.Key.Key_2)
    for point in [[0.2, 0.2], [1.5, 0.2], [1.0, 1.2]]:
        _click(qtbot, window, point)
    assert window.model.field_stale
    assert "stale" in window.status.field_label.text()


# -- keys ------------------------------------------------------------------------------
def test_key_5_computes_off_the_interface_thread(make_window, qtbot):
    window = make_window()
    assert window.model.field is None
    with qtbot.waitSignal(window.compute_finished, timeout=60_000) as blocker:
        _key(qtbot, window, Qt.Key.Key_5)
        assert window.computing
    assert blocker.args == ["ok"]
    assert window.model.field is not None and not window.model.field_stale
    assert window.model.field.level == LEVEL
    assert window.model.deformer is not None
    assert "harmonic, level 5" in window.status.field_label.text()
    assert not window.status.progress_bar.isVisible()


def test_the_window_answers_while_computing_and_cancel_stops_it(make_window, qtbot):
    window = make_window()
    window.set_level(10)  # long enough to still be running when we cancel
    with qtbot.waitSignal(window.compute_finished, timeout=120_000) as blocker:
        assert window.compute()
        assert window.status.progress_bar.isVisible() and window.status.cancel_button.isVisible()
        edges = window.model.view.show_edges
        _key(qtbot, window, Qt.Key.Key_4)  # the interface still answers
        assert window.model.view.show_edges is (not edges)
        qtbot.mouseClick(window.status.cancel_button, Qt.MouseButton.LeftButton)
    assert blocker.args == ["cancelled"]
    assert window.model.field is None and not window.computing
    assert "cancelled" in window.status_message()


def test_keys_1_to_6_do_what_they_say(make_window, qtbot):
    window = make_window(computed=True)
    tools, view, scene = window.tools, window.model.view, window.scene

    _key(qtbot, window, Qt.Key.Key_1)
    assert tools.mode == "mesh" and tools.drawing.kind == "mesh"
    assert not any(w.GetEnabled() for w in tools.handles.widgets)
    _key(qtbot, window, Qt.Key.Key_2)
    assert tools.mode == "cage" and tools.drawing.kind == "cage"
    _key(qtbot, window, Qt.Key.Key_3)
    assert tools.mode == "handles" and tools.drawing.kind is None
    assert len(tools.handles.widgets) == len(CAGE)
    assert all(w.GetEnabled() for w in tools.handles.widgets)
    assert window.actions_by_name["mode_handles"].isChecked()

    edges = view.show_edges
    _key(qtbot, window, Qt.Key.Key_4)
    assert view.show_edges is (not edges)
    assert window.actions_by_name["edges"].isChecked() is (not edges)
    _key(qtbot, window, Qt.Key.Key_4)
    assert view.show_edges is edges

    assert not view.show_labels
    _key(qtbot, window, Qt.Key.Key_6)
    assert view.show_labels
    labels = scene.painter.actors["labels"]
    assert labels.visibility and scene.painter.datasets["labels"].n_points > 0
    _key(qtbot, window, Qt.Key.Key_6)
    assert not view.show_labels and not labels.visibility

    field = window.model.field
    window.set_level(4)
    with qtbot.waitSignal(window.compute_finished, timeout=60_000):
        _key(qtbot, window, Qt.Key.Key_5)
    assert window.model.field is not field and window.model.field.level == 4


# -- handles ---------------------------------------------------------------------------
def test_one_actions_table_makes_the_menus_toolbar_keys_and_help(make_window, monkeypatch):
    from hcvis.window.actions import ACTIONS, MENUS, key_help

    window = make_window()
    named = window.actions_by_name
    assert list(named) == [spec.id for spec in ACTIONS]

    def menu_actions(menu):
        for action in menu.actions():
            if action.menu() is not None:
                yield from menu_actions(action.menu())
            elif not action.isSeparator():
                yield action

    in_menus = [a for top in window.menuBar().actions() for a in menu_actions(top.menu())]
    toolbar = window.findChild(QtWidgets.QToolBar).actions()
    for spec in ACTIONS:
        action = named[spec.id]
        assert action.shortcut().toString() == (spec.shortcut or "")
        assert action.isCheckable() is spec.checkable
        assert in_menus.count(action) == len(spec.menus), spec.id
        assert (action in toolbar) is (spec.toolbar is not None), spec.id
        assert spec.menus or spec.shortcut, f"{spec.id} can be reached neither by menu nor key"
    titles = [top.text() for top in window.menuBar().actions()]
    assert titles == [title for path, title, _ in MENUS if "/" not in path]
    shown = []
    monkeypatch.setattr(QtWidgets.QMessageBox, "information",
                        staticmethod(lambda parent, title, text: shown.append(text)))
    named["keys"].trigger()
    assert len(shown) == 1
    for key, what in key_help():
        assert f"<b>{key}</b>" in shown[0] and what in shown[0]
    # a menu choice reaches the model
    named["view_dominant"].trigger()
    assert window.model.view.mode == "dominant"
    named["show_cage"].trigger()
    assert window.model.view.show_cage is False


def test_a_dragged_handle_moves_the_mesh_exactly_where_the_deformer_says(make_window, qtbot):
    window = make_window(computed=True)
    model = window.model
    _key(qtbot, window, Qt.Key.Key_3)
    index = 2
    model.select_vertex(index)  # so that only the drag changes the picture
    before = _picture(window)
    end = _drag(qtbot, window, CAGE[index], [(5 * k, -3 * k) for k in range(1, 9)])
    after = _picture(window)
    # the picture on screen followed: pixels changed around the old and new handle
    changed = np.abs(after.astype(int) - before.astype(int)).sum(axis=2) > 60
    for world in (CAGE[index], end):
        x, y = _qt_xy(window, world)
        assert changed[y - 6 : y + 7, x - 6 : x + 7].any()
    x, y = _qt_xy(window, CAGE[0])  # far from the moved vertex: as it was
    assert not changed[y - 6 : y + 7, x - 6 : x + 7].any()
    assert window.tools.errors == []
    assert model.view.selected_vertex == index  # pressing the handle selected it
    np.testing.assert_allclose(model.moved_vertices[index], end, atol=1.01 * _pixel(window))
    others = [i for i in range(len(CAGE)) if i != index]
    np.testing.assert_array_equal(model.moved_vertices[others], CAGE[others])
    expected = hcvis.Deformer(model.field, _mesh()).deform(model.moved_vertices)
    drawn = np.asarray(window.scene.painter.datasets["mesh"].points)[:, :2]
    np.testing.assert_allclose(drawn, expected[:, :2], atol=1e-12)
    assert not np.allclose(drawn, _mesh().points[:, :2])  # it really moved
    # the whole drag is one undo step
    assert model.can_undo
    _key(qtbot, window, Qt.Key.Key_Z, Qt.KeyboardModifier.ControlModifier)
    assert model.moved_vertices is None and not model.can_undo
    drawn = np.asarray(window.scene.painter.datasets["mesh"].points)[:, :2]
    np.testing.assert_allclose(drawn, _mesh().points[:, :2], atol=1e-12)


def test_undo_and_redo_restore_positions(make_window, qtbot):
    window = make_window(computed=True)
    model = window.model
    _key(qtbot, window, Qt.Key.Key_3)
    _drag(qtbot, window, CAGE[1], [(4 * k, 4 * k) for k in range(1, 6)])
    after_first = model.moved_vertices.copy()
    _drag(qtbot, window, CAGE[3], [(-4 * k, 2 * k) for k in range(1, 6)])
    after_second = model.moved_vertices.copy()
    assert not np.array_equal(after_first, after_second)
    handles = window.tools.handles

    _key(qtbot, window, Qt.Key.Key_Z, Qt.KeyboardModifier.ControlModifier)
    np.testing.assert_array_equal(model.moved_vertices, after_first)
    np.testing.assert_allclose(handles.centers()[:, :2], after_first)
    _key(qtbot, window, Qt.Key.Key_Z, Qt.KeyboardModifier.ControlModifier)
    assert model.moved_vertices is None
    np.testing.assert_allclose(handles.centers()[:, :2], CAGE)
    redo = Qt.KeyboardModifier.ControlModifier | Qt.KeyboardModifier.ShiftModifier
    _key(qtbot, window, Qt.Key.Key_Z, redo)
    np.testing.assert_array_equal(model.moved_vertices, after_first)
    _key(qtbot, window, Qt.Key.Key_Z, redo)
    np.testing.assert_array_equal(model.moved_vertices, after_second)
    np.testing.assert_allclose(handles.centers()[:, :2], after_second)
    window.actions_by_name["reset_cage"].trigger()
    np.testing.assert_allclose(handles.centers()[:, :2], CAGE)


def test_the_r_key_frames_the_view_as_an_off_screen_picture_does(make_window):
    from hcvis.scene import Scene

    window = make_window(computed=True)
    window.model.move_vertex(2, (2.7, 1.3))
    window.plotter.camera.zoom(3.0)
    window.actions_by_name["reset_view"].trigger()
    width, height = window.plotter.renderer.GetSize()
    pl = pv.Plotter(off_screen=True, window_size=(width, height))
    scene = Scene(pl, window.model)
    try:
        assert pl.renderer.GetSize() == (width, height)
        here, there = window.plotter.camera, pl.renderer.camera
        np.testing.assert_allclose(here.focal_point, there.focal_point, atol=1e-12)
        np.testing.assert_allclose(here.position, there.position, atol=1e-12)
        assert here.parallel_projection and there.parallel_projection
        assert here.parallel_scale == pytest.approx(there.parallel_scale, rel=1e-12)
    finally:
        scene.detach()
        pl.close()


# -- files -----------------------------------------------------------------------------
def test_a_saved_scene_opens_as_it_was(make_window, qtbot, tmp_path):
    window = make_window(computed=True)
    model = window.model
    model.move_vertex(2, (2.7, 1.3))
    model.set_view(selected_vertex=3, cmap="plasma", isolines=4, show_edges=False)
    path = str(tmp_path / "scene.json")
    assert window.write_scene(path)
    with open(path) as fh:
        assert json.load(fh)["format"] == "hcvis-scene"
    assert not model.dirty

    other = make_window(Model(hcvis.Cage([[0, 0], [1, 0], [0, 1]]), level=4))
    with qtbot.waitSignal(other.compute_finished, timeout=60_000) as blocker:
        assert other.open_scene(path)
    assert blocker.args == ["ok"]
    opened = other.model
    assert opened.cage == model.cage
    np.testing.assert_array_equal(opened.moved_vertices, model.moved_vertices)
    assert opened.view.selected_vertex == 3 and opened.view.cmap == "plasma"
    assert opened.view.isolines == 4 and opened.view.show_edges is False
    assert opened.level == LEVEL and not opened.dirty and not opened.can_undo
    np.testing.assert_allclose(opened.deformed_points(), model.deformed_points(), atol=1e-12)
    assert other.scene_path == os.path.abspath(path)


def test_file_open_restores_every_saved_setting(make_window, qtbot, tmp_path):
    # issue #13 bug 1: File > Open ignored extra["view"] (mode, layers, deform_field,
    # vertex numbers); the window now opens a scene file the way `hcvis gui` does
    import dataclasses

    from hcvis.model import ViewSettings

    window = make_window(computed=True)
    model = window.model
    model.family = "mean-value"
    model.level = LEVEL + 1
    model.move_vertex(2, (2.7, 1.3))
    not_default = {
        "selected_vertex": 3, "cmap": "plasma", "isolines": [0.25, 0.5], "show_edges": False,
        "show_labels": True, "show_mesh": False, "mode": "dominant", "show_cage": False,
        "show_field": False, "deform_field": False, "show_vertex_numbers": True,
        "up": "z", "isosurfaces": [0.3], "mesh_colouring": "area_ratio",
        "viewpoint": "three-quarter", "azimuth": 25.0, "elevation": -12.5,
        "turn_to_selected": False,
    }
    fields = {f.name for f in dataclasses.fields(ViewSettings)}
    assert set(not_default) == fields  # a new view setting must be added here
    default = ViewSettings()
    assert all(getattr(default, name) != value for name, value in not_default.items())
    model.set_view(**not_default)
    path = str(tmp_path / "every_setting.json")
    assert window.write_scene(path)

    other = make_window(Model(hcvis.Cage([[0, 0], [1, 0], [0, 1]]), level=4))
    assert other.open_scene(path, compute=False)
    assert other.model.view == model.view
    assert other.model.family == "mean-value" and other.model.level == LEVEL + 1
    np.testing.assert_array_equal(other.model.moved_vertices, model.moved_vertices)
    assert not other.model.dirty and not other.model.can_undo
    # the menus follow the opened settings
    named = other.actions_by_name
    assert named["view_dominant"].isChecked() and named["cmap_plasma"].isChecked()
    assert not named["show_mesh"].isChecked() and not named["show_field"].isChecked()
    assert named["labels"].isChecked() and not named["edges"].isChecked()


def test_a_scene_file_with_a_bad_view_setting_changes_nothing(make_window, tmp_path):
    window = make_window(computed=True)
    path = str(tmp_path / "scene.json")
    assert window.write_scene(path)
    with open(path) as fh:
        data = json.load(fh)
    data["view"] = {"mode": "sideways"}
    with open(path, "w") as fh:
        json.dump(data, fh)
    other = make_window(Model(hcvis.Cage([[0, 0], [1, 0], [0, 1]]), level=4))
    before = other.model.cage
    other.error_dialog = lambda title, text: setattr(other, "last_error", text)
    assert not other.open_scene(path, compute=False)
    assert "sideways" in other.last_error
    assert other.model.cage == before


@pytest.mark.parametrize(
    "what, name, content",
    [
        ("cage", "bad_cage.csv", "0 0\n1 0\nnot numbers\n"),
        ("cage", "crossing.csv", "0 0\n1 1\n1 0\n0 1\n"),
        ("mesh", "bad_mesh.vtp", "this is not VTK\n"),
        ("scene", "bad_scene.json", '{"format": "hcvis-scene", "version": 1, "cage": 3}\n'),
        ("scene", "garbage.json", "{not json"),
    ],
)
def test_a_bad_file_shows_a_dialog_and_changes_nothing(make_window, tmp_path, monkeypatch, what, name, content):
    window = make_window(computed=True)
    model = window.model
    model.move_vertex(1, (2.2, -0.1))
    before = (model.cage, model.moved_vertices.copy(), model.mesh, model.field, model.dirty)
    shown = []
    monkeypatch.setattr(
        QtWidgets.QMessageBox, "critical",
        staticmethod(lambda parent, title, text, *a, **k: shown.append((title, text))),
    )
    path = tmp_path / name
    path.write_text(content)
    opener = {"cage": window.open_cage, "mesh": window.open_mesh, "scene": window.open_scene}[what]
    assert opener(str(path)) is False
    assert len(shown) == 1
    title, text = shown[0]
    assert what in title and name in text
    assert model.cage is before[0] and model.mesh is before[2] and model.field is before[3]
    np.testing.assert_array_equal(model.moved_vertices, before[1])
    assert model.dirty == before[4] and not window.computing


def test_opening_a_cage_computes_straight_away_and_shows_vertex_0(make_window, qtbot, tmp_path):
    window = make_window(computed=True)
    window.model.select_vertex(3)
    path = tmp_path / "triangle.csv"
    path.write_text("# x, y\n0, 0\n3, 0\n0, 2\n")
    with qtbot.waitSignal(window.compute_finished, timeout=60_000) as blocker:
        assert window.open_cage(str(path))
    assert blocker.args == ["ok"]
    model = window.model
    assert model.cage.n_vertices == 3 and model.view.selected_vertex == 0
    assert not model.field_stale and model.field.cage == model.cage


def test_closing_with_unsaved_changes_asks_first(make_window, monkeypatch):
    window = make_window(computed=True)
    window.model.move_vertex(0, (0.1, -0.2))
    answers = []
    Buttons = QtWidgets.QMessageBox.StandardButton

    def question(parent, title, text, *args, **kwargs):
        answers.append(title)
        return answer

    monkeypatch.setattr(QtWidgets.QMessageBox, "question", staticmethod(question))
    answer = Buttons.Cancel
    assert not window.close()
    assert window.isVisible() and answers == ["Unsaved changes"]
    answer = Buttons.Discard
    assert window.close()
    assert len(answers) == 2


def test_export_field_mesh_and_screenshot(make_window, tmp_path):
    window = make_window(computed=True)
    window.model.move_vertex(2, (2.6, 1.2))
    assert window.export_field(str(tmp_path / "field.vti"))
    loaded = hcvis.CoordinateField.load(str(tmp_path / "field.vti"))
    assert loaded.cage == window.model.cage
    assert window.export_deformed_mesh(str(tmp_path / "deformed.vtp"))
    deformed = pv.read(str(tmp_path / "deformed.vtp"))
    np.testing.assert_allclose(deformed.points[:, :2], window.model.deformed_points(), atol=1e-6)
    window.save_screenshot(str(tmp_path / "window.png"))
    image = np.asarray(pv.read(str(tmp_path / "window.png")).active_scalars)
    assert image.shape[0] == window.width() * window.height()
    assert len(np.unique(image.reshape(len(image), -1), axis=0)) > 50  # not blank


# -- the command line ----------------------------------------------------------------------
def _hcvis(*args, env=None):
    return subprocess.run(
        [sys.executable, "-m", "hcvis", *args], capture_output=True, text=True,
        env=env, timeout=120,
    )


def test_shutdown_detaches_the_scene_so_the_model_stops_calling_its_painter(make_window):
    # issue #13 bug 2: shutdown looked for scene.close, which Scene does not have
    window = make_window(computed=True)
    model, scene, painter = window.model, window.scene, window.scene.painter
    cage_points = np.array(painter.datasets["cage"].points)
    window.shutdown()
    assert scene.painter is None
    bound = [c for callbacks in model._callbacks.values() for c in callbacks]
    owners = {id(getattr(c, "__self__", None)) for c in bound}
    for listener in (window, scene, painter, window.tools, window.tools.handles):
        assert id(listener) not in owners
    model.move_vertex(2, (2.7, 1.3))  # no dead painter is called
    np.testing.assert_array_equal(painter.datasets["cage"].points, cage_points)


def test_hcvis_gui_without_a_display_fails_with_one_line(tmp_path):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY", "QT_QPA_PLATFORM")}
    for args in (["gui"], []):  # `hcvis` alone opens the window too
        result = _hcvis(*args, env=env)
        assert result.returncode == 2
        assert result.stderr.count("\n") == 1 and "display" in result.stderr
        assert "Traceback" not in result.stderr


def test_hcvis_gui_with_a_bad_file_fails_with_one_line(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("1 2 3 4\n")
    result = _hcvis("gui", str(bad), "--screenshot", str(tmp_path / "out.png"))
    assert result.returncode == 2 and result.stderr.count("\n") == 1
    assert "bad.csv" in result.stderr and not (tmp_path / "out.png").exists()


def test_hcvis_gui_screenshot_saves_a_picture_of_the_computed_window(tmp_path):
    cage = tmp_path / "cage.csv"
    cage.write_text("\n".join(f"{x} {y}" for x, y in CAGE) + "\n")
    out = tmp_path / "window.png"
    result = _hcvis("gui", str(cage), "--level", "5", "--size", "640x480", "--screenshot", str(out))
    assert result.returncode == 0, result.stderr
    image = pv.read(str(out))
    assert tuple(image.dimensions[:2]) == (640, 480)
    rgb = np.asarray(image.active_scalars)[:, :3].astype(int)
    # viridis' dark end (vertex 0's field is near 0 over most of the cage) is on screen
    dark_purple = (np.abs(rgb - [68, 1, 84]).sum(axis=1) < 40).sum()
    assert dark_purple > 2000


def test_vtk_and_pyvista_key_bindings_do_not_act_behind_the_models_back(make_window, qtbot):
    window = make_window(computed=True)
    camera = window.plotter.camera_position
    widgets_on = [w.GetEnabled() for w in window.tools.handles.widgets]
    for key in (Qt.Key.Key_V, Qt.Key.Key_W, Qt.Key.Key_I, Qt.Key.Key_3, Qt.Key.Key_Q):
        _key(qtbot, window, key)
    assert window.isVisible() and window.plotter.camera_position == camera
    assert [w.GetEnabled() for w in window.tools.handles.widgets] == widgets_on
    assert window.tools.mode == "handles"


def test_dropped_files_open_through_the_model_not_as_raw_actors(make_window, qtbot, tmp_path):
    window = make_window(computed=True)
    assert not window.plotter.acceptDrops() and window.acceptDrops()
    cage = tmp_path / "square.csv"
    cage.write_text("0 0\n2 0\n2 2\n0 2\n")
    mesh = tmp_path / "mesh.csv"
    mesh.write_text("0.5 0.5\n1.5 0.5\n1.5 1.5\n0.5 1.5\n")
    def named_actors():  # (the handle widgets' actors are unnamed, and rebuilt)
        return {name for name in window.plotter.actors if "Addr=" not in name}

    actors_before = named_actors()
    with qtbot.waitSignal(window.compute_finished, timeout=60_000) as blocker:
        assert window.open_files([str(cage), str(mesh)])
    assert blocker.args == ["ok"]
    assert window.model.cage.n_vertices == 4 and window.model.mesh.n_points == 4
    assert window.model.deformer is not None
    assert named_actors() == actors_before


def test_families_side_by_side_follow_the_main_windows_drag(make_window, qtbot):
    horseshoe = hcvis.examples.load("horseshoe")
    model = Model(horseshoe.cage, horseshoe.mesh, level=LEVEL)
    model.compute()
    model.dirty = False
    window = make_window(model)
    window.actions_by_name["compare"].trigger()
    side_by_side = window.comparison_window
    qtbot.waitExposed(side_by_side)
    comparison = side_by_side.comparison
    fields = comparison.fields
    assert fields["harmonic"] is model.field  # the main window's field is reused
    assert fields["mean-value"].family == "mean-value" and fields["mean-value"].level == LEVEL
    model.select_vertex(13)
    assert comparison.negative_fraction() > 0.1  # concave: mean value goes negative
    # drag a handle in the main window: both sides follow, each with its own family
    window.activateWindow()
    qtbot.waitUntil(window.isActiveWindow, timeout=5000)
    _key(qtbot, window, Qt.Key.Key_3)
    index = 13
    end = _drag(qtbot, window, horseshoe.cage.vertices[index], [(4 * k, 3 * k) for k in range(1, 6)])
    qtbot.wait(50)
    np.testing.assert_allclose(model.moved_vertices[index], end, atol=1.01 * _pixel(window))
    mesh_points = np.asarray(horseshoe.mesh.points)[:, :2]
    drawn = {}
    for family, side in comparison.models.items():
        np.testing.assert_array_equal(side.moved_vertices, model.moved_vertices)
        expected = hcvis.Deformer(side.field, mesh_points).deform(model.moved_vertices)
        drawn[family] = np.asarray(comparison.scenes[family].painter.datasets["mesh"].points)[:, :2]
        np.testing.assert_allclose(drawn[family], expected, atol=1e-9)
    assert not np.allclose(drawn["harmonic"], drawn["mean-value"])  # the two meshes differ
    window.confirm_close = False  # the drag left unsaved changes: do not ask
    window.close()
    assert side_by_side.closed


def test_families_side_by_side_need_a_2d_cage(make_window, monkeypatch):
    window = make_window(Model())
    assert window.open_comparison() is None  # no cage yet: a hint, no window
    assert getattr(window, "comparison_window", None) is None
