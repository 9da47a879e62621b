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


# -- 17: the comparison window keeps VTK's own keys out -------------------------------------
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
    _key(qtbot, window, Qt.Key.Key_3)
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
    window._sync_actions()
    assert window.windowTitle().endswith("*")
    _key(qtbot, window, Qt.Key.Key_Z, CTRL)
    assert not model.dirty and not window.windowTitle().endswith("*")
    _key(qtbot, window, Qt.Key.Key_Z, CTRL | Qt.KeyboardModifier.ShiftModifier)
    assert window.windowTitle().endswith("*")


# -- 23: messages --------------------------------------------------------------------------
# -- 24: binding in the worker --------------------------------------------------------------