"""A window whose state is always right (issue #20 item 6), each defect as a pytest-qt
test under Xvfb that failed before its fix: Esc cancels a drawing, the level box refuses
what it cannot take, menu items are off where they cannot work, toggles do not make an
empty window unsaved, every key says something, no warning reaches the terminal."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import pyvista as pv

import hcvis
from hcvis.model import Model

from test_app import (  # noqa: F401 (make_window is a fixture)
    CAGE,
    QtCore,
    QtWidgets,
    _click,
    _drag,
    _key,
    _mesh,
    make_window,
)
from test_window_defects import _model_3d

pytestmark = pytest.mark.gui
Qt = QtCore.Qt


def test_escape_cancels_a_drawing_and_puts_the_cage_back(make_window, qtbot):
    window = make_window(computed=True)
    before = window.model.cage
    _key(qtbot, window, Qt.Key.Key_2)
    for point in ([0.0, 0.0], [1.0, 0.0], [0.5, 1.0]):  # a valid triangle: the model's cage
        _click(qtbot, window, point)
    assert window.model.cage.n_vertices == 3
    _key(qtbot, window, Qt.Key.Key_Escape)
    assert window.model.cage == before and window.tools.mode == "handles"
    drawing = window.tools.drawing
    assert not len(drawing.points) and not drawing._draft_actor.visibility
    assert "cancelled" in window.status_message()
    assert window.model.field is not None and not window.model.field_stale  # the field is back


def test_escape_with_nothing_to_cancel_says_so(make_window, qtbot):
    window = make_window(computed=True)
    window.show_message("-")
    _key(qtbot, window, Qt.Key.Key_Escape)
    assert "nothing to cancel" in window.status_message()


def test_a_dropped_drawing_offers_ctrl_z_only_when_undo_is_on(make_window, qtbot):
    window = make_window(computed=True)
    _key(qtbot, window, Qt.Key.Key_2)
    _click(qtbot, window, [0.0, 0.0])  # one vertex: no cage yet, the model unchanged
    _key(qtbot, window, Qt.Key.Key_3)
    assert "dropped" in window.status_message()
    assert not window.actions_by_name["undo"].isEnabled()
    assert "Ctrl+Z" not in window.status_message()


def _type_in_the_level_box(qtbot, text: str) -> None:
    """Type ``text`` into the level dialog once it is open, as a user does, and press Enter."""

    def type_it():
        dialog = QtWidgets.QApplication.activeModalWidget()
        assert isinstance(dialog, QtWidgets.QInputDialog)
        box = dialog.findChild(QtWidgets.QSpinBox)
        box.selectAll()
        qtbot.keyClicks(box, text)
        qtbot.keyClick(box, Qt.Key.Key_Return)

    QtCore.QTimer.singleShot(200, type_it)


@pytest.mark.parametrize("typed, level", [("25", None), ("6", 6)])
def test_the_level_box_refuses_a_level_out_of_range_instead_of_changing_it(make_window, qtbot,
                                                                          typed, level):
    # A spin box limited to 1..14 turned a typed 25 into 2 and computed level 2.
    window = make_window(computed=True)
    before = window.model.level
    _type_in_the_level_box(qtbot, typed)
    window.actions_by_name["level"].trigger()
    if level is None:
        assert window.model.level == before
        assert "25 refused" in window.status_message()
    else:
        assert window.model.level == level


@pytest.mark.parametrize("dim", [2, 3])
def test_compare_is_off_without_a_cage_and_up_axis_in_2d(make_window, dim):
    window = make_window(_model_3d() if dim == 3 else None, computed=True)
    named = window.actions_by_name
    assert named["compare"].isEnabled() and named["up_y"].isEnabled() == (dim == 3)
    window.files.new_scene()  # no cage: nothing to compare
    assert not any(named[name].isEnabled() for name in ("compare", "compare_green", "compare_three"))


def test_toggles_in_an_empty_window_do_not_make_it_unsaved(make_window, qtbot, monkeypatch):
    window = make_window(Model())
    asked = []
    monkeypatch.setattr(QtWidgets.QMessageBox, "question",
                        staticmethod(lambda *a, **k: asked.append(a)))
    for key in (Qt.Key.Key_4, Qt.Key.Key_6):
        _key(qtbot, window, key)
    assert not window.windowTitle().endswith("*") and not window.model.dirty
    window.confirm_close = True
    window.close()
    assert asked == [] and not window.isVisible()


@pytest.mark.parametrize("key", [Qt.Key.Key_BracketRight, Qt.Key.Key_BracketLeft,
                                 Qt.Key.Key_R, Qt.Key.Key_Backspace])
def test_every_key_says_something(make_window, qtbot, key):
    window = make_window(computed=True)
    window.show_message("-")
    _key(qtbot, window, key)
    assert window.status_message() not in ("-", "")


def test_a_drag_says_what_it_did(make_window, qtbot):
    window = make_window(computed=True)
    _key(qtbot, window, Qt.Key.Key_3)
    window.show_message("-")
    _drag(qtbot, window, CAGE[2], [(5 * k, -3 * k) for k in range(1, 6)])
    assert window.model.can_undo
    assert "moved vertex 2" in window.status_message() and "Ctrl+Z" in window.status_message()


def test_no_warning_reaches_the_terminal_on_undo(make_window, qtbot):
    # Undo put back a mesh partly outside the cage; binding it warned (a UserWarning
    # printed in the terminal; with pytest's error filter, an exception in the slot).
    window = make_window(computed=True)
    model = window.model
    partly_outside = _mesh()
    partly_outside.points = np.asarray(partly_outside.points) + [1.6, 0.0, 0.0]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        model.set_mesh(partly_outside)
    model.set_mesh(_mesh())
    window.actions_by_name["undo"].trigger()
    assert window.slot_errors == []
    assert model.mesh is partly_outside and "outside the cage" in window.status_message()


def test_a_mesh_that_does_not_fit_says_only_why(make_window, qtbot, tmp_path, monkeypatch):
    shown = []
    monkeypatch.setattr(QtWidgets.QMessageBox, "critical",
                        staticmethod(lambda parent, title, text, *a, **k: shown.append(text)))
    window = make_window(computed=True)
    path = str(tmp_path / "ball.vtp")
    pv.Sphere().save(path)
    window.show_message("-")
    assert not window.open_mesh(path)
    assert shown and "not flat" in shown[0]
    assert "opened mesh" not in window.status_message()
