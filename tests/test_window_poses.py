"""The pose list and timeline (hcvis/window/poses.py) under pytest-qt: keep, go to, rename,
retime, delete, scrub and play, each one undo step; refused edits become dialogs."""

from __future__ import annotations

import os

import numpy as np
import pytest

import hcvis
import hcvis.io
from hcvis.model import Model

pytestmark = pytest.mark.gui
os.environ.setdefault("QT_API", "pyqt6")

from qtpy import QtCore, QtWidgets  # noqa: E402

SQUARE = [[0, 0], [1, 0], [1, 1], [0, 1]]


@pytest.fixture
def panel(qtbot):
    from hcvis.window.poses import PosePanel

    model = Model(hcvis.Cage(SQUARE), level=4)
    errors: list[tuple[str, str]] = []

    def guarded(slot):
        return slot

    host = QtWidgets.QMainWindow()
    panel = PosePanel(model, guarded=guarded, error_dialog=lambda t, m: errors.append((t, m)),
                      parent=host)
    host.addDockWidget(QtCore.Qt.DockWidgetArea.RightDockWidgetArea, panel)
    qtbot.addWidget(host)
    host.show()
    panel.errors = errors
    yield panel
    panel.close_panel()


def _rows(panel):
    return [panel.list.item(k).text() for k in range(panel.list.count())]


def test_keep_go_rename_delete_through_the_buttons(qtbot, panel):
    model = panel.model
    qtbot.mouseClick(panel.keep_button, QtCore.Qt.MouseButton.LeftButton)
    model.move_vertex(2, (1.5, 1.5))
    qtbot.mouseClick(panel.keep_button, QtCore.Qt.MouseButton.LeftButton)
    assert _rows(panel) == ["pose 1  (0 s)", "pose 2  (1 s)"]
    panel.list.setCurrentRow(0)
    qtbot.mouseClick(panel.go_button, QtCore.Qt.MouseButton.LeftButton)
    np.testing.assert_array_equal(model.current_vertices, SQUARE)
    panel.rename_selected("rest")
    panel.list.setCurrentRow(1)
    panel.time_box.setValue(2.5)
    assert _rows(panel) == ["rest  (0 s)", "pose 2  (2.5 s)"]
    qtbot.mouseClick(panel.delete_button, QtCore.Qt.MouseButton.LeftButton)
    assert _rows(panel) == ["rest  (0 s)"]
    for expected in (["rest  (0 s)", "pose 2  (2.5 s)"], ["rest  (0 s)", "pose 2  (1 s)"],
                     ["pose 1  (0 s)", "pose 2  (1 s)"]):
        model.undo()
        assert _rows(panel) == expected
    assert panel.errors == []


def test_renaming_in_the_list_to_a_taken_name_is_refused_with_a_dialog(qtbot, panel):
    panel.keep_pose()
    panel.keep_pose()
    item = panel.list.item(1)
    item.setText("pose 1")  # what editing the item in place does
    assert panel.errors and "already a pose called 'pose 1'" in panel.errors[-1][1]
    assert _rows(panel) == ["pose 1  (0 s)", "pose 2  (1 s)"]


def test_scrubbing_the_timeline_is_one_undo_step(qtbot, panel):
    model = panel.model
    panel.keep_pose()
    model.move_vertex(2, (2.0, 2.0))
    panel.keep_pose()
    model.reset_moved()
    steps_before = len(model._history._undo)
    panel.slider.sliderPressed.emit()
    for step in (100, 250, 500):
        panel.slider.setValue(step)
    panel.slider.sliderReleased.emit()
    np.testing.assert_allclose(model.moved_vertices[2], [1.5, 1.5])
    model.undo()  # the whole scrub at once
    assert model.moved_vertices is None
    assert len(model._history._undo) == steps_before


def test_play_runs_to_the_last_pose_and_stops(qtbot, panel):
    model = panel.model
    panel.keep_pose()
    model.move_vertex(2, (2.0, 2.0))
    panel.keep_pose(name="far")
    model.reset_moved()
    qtbot.mouseClick(panel.play_button, QtCore.Qt.MouseButton.LeftButton)
    assert panel.timer.isActive() and panel.play_button.text() == "Pause"
    qtbot.waitUntil(lambda: not panel.timer.isActive(), timeout=30000)  # an upper bound, not a speed check: under load 10 5 s ran out
    np.testing.assert_allclose(model.moved_vertices[2], [2.0, 2.0])
    assert panel.slider.value() == 1000
    model.undo()
    assert model.moved_vertices is None  # the play was one step


def test_play_with_one_pose_says_why_not(qtbot, panel):
    panel.keep_pose()
    panel.toggle_play()
    assert panel.errors[-1][0] == "Nothing to play" and not panel.timer.isActive()


def test_export_animation_writes_what_hcvis_animate_writes(qtbot, panel, tmp_path):
    pytest.importorskip("pygltflib")
    model = panel.model
    model.set_mesh(hcvis.io.polygon_mesh([[0.2, 0.2], [0.8, 0.2], [0.8, 0.8], [0.2, 0.8]]))
    model.compute()
    panel.keep_pose()
    model.move_vertex(2, (1.5, 1.5))
    panel.keep_pose()
    what = panel.export_animation(str(tmp_path / "walk.pvd"), fps=4)
    assert "5 frames" in what and sorted(os.listdir(tmp_path / "walk"))[-1] == "walk_0005.vtp"
    np.testing.assert_array_equal(model.moved_vertices[2], [1.5, 1.5])  # not moved by it
    model.reset_moved()
    with pytest.raises(hcvis.HcvisInputError, match="surface"):
        panel.export_animation(str(tmp_path / "walk.glb"))


def test_the_main_window_docks_the_panel_and_its_menu_rows_follow_the_poses(qtbot):
    from hcvis.window.main import MainWindow

    model = Model(hcvis.Cage(SQUARE), level=4)
    window = MainWindow(model)
    qtbot.addWidget(window, before_close_func=lambda w: setattr(w, "confirm_close", False))
    window.show()
    export = window.actions_by_name["export_animation"]
    keep = window.actions_by_name["keep_pose"]
    assert window.poses.isVisible() and keep.isEnabled() and not export.isEnabled()
    keep.trigger()
    assert [p.name for p in model.poses] == ["pose 1"] and window.poses.list.count() == 1
    assert export.isEnabled()
    window.actions_by_name["undo"].trigger()
    assert model.poses == () and not export.isEnabled()


def test_3d_poses_in_the_main_window_scrub_the_cage(qtbot):
    from character import character_cage, raised_arm

    from hcvis.window.main import MainWindow

    cage = character_cage()
    model = Model(cage, level=4)
    window = MainWindow(model)
    qtbot.addWidget(window, before_close_func=lambda w: setattr(w, "confirm_close", False))
    window.show()
    window.actions_by_name["keep_pose"].trigger()
    model.set_moved(raised_arm(cage, 40.0))
    window.actions_by_name["keep_pose"].trigger()
    panel = window.poses
    panel.slider.sliderPressed.emit()
    panel.slider.setValue(250)
    panel.slider.sliderReleased.emit()
    expected = 0.75 * np.asarray(cage.vertices) + 0.25 * raised_arm(cage, 40.0)
    np.testing.assert_allclose(model.moved_vertices, expected, atol=1e-12)
    panel.interpolation.setCurrentIndex(1)  # Catmull-Rom: with two poses the same motion
    panel.slider.setValue(500)
    np.testing.assert_allclose(model.moved_vertices,
                               0.5 * (np.asarray(cage.vertices) + raised_arm(cage, 40.0)),
                               atol=1e-12)


def test_cancelling_an_export_leaves_nothing(qtbot, panel, tmp_path, monkeypatch):
    from hcvis.errors import Cancelled

    model = panel.model
    model.set_mesh(hcvis.io.polygon_mesh([[0.2, 0.2], [0.8, 0.2], [0.8, 0.8], [0.2, 0.8]]))
    model.compute()
    panel.keep_pose()
    model.move_vertex(2, (1.5, 1.5))
    panel.keep_pose()
    calls = []

    def cancel_at_third(fraction, stage):
        calls.append(fraction)
        if len(calls) == 3:
            raise Cancelled("the export was cancelled")

    with pytest.raises(Cancelled):
        panel.export_animation(str(tmp_path / "walk.pvd"), fps=8, progress=cancel_at_third)
    assert os.listdir(tmp_path) == []
