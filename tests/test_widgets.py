"""Picking, drawing and handles on an off-screen plotter (no Qt): hcvis.widgets."""

from __future__ import annotations

import numpy as np
import pytest
import pyvista as pv

import hcvis
from hcvis.model import Model
from hcvis.widgets import (
    Tools,
    crossing_edges,
    display_to_world,
    polygon_problem,
    subdivided_polygon,
    world_to_display,
)

SQUARE = [[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [0.0, 1.0]]


@pytest.fixture
def plotter(make_plotter):
    pl = make_plotter(window_size=(600, 400))
    pl.add_mesh(pv.Plane(center=(1, 0.5, 0), i_size=2, j_size=1), color="gray")
    pl.view_xy()
    pl.enable_parallel_projection()
    pl.render()
    return pl


def _pixel_size(pl: pv.Plotter) -> float:
    """World length of one pixel (parallel projection)."""
    return 2.0 * pl.camera.parallel_scale / pl.window_size[1]


def _press(pl: pv.Plotter, xy, event: str = "LeftButtonPressEvent") -> None:
    iren = pl.iren.interactor
    iren.SetEventInformation(int(round(xy[0])), int(round(xy[1])))
    iren.InvokeEvent(event)


def _click_world(pl: pv.Plotter, point) -> None:
    xy = world_to_display(pl.renderer, point)
    _press(pl, xy)
    _press(pl, xy, "LeftButtonReleaseEvent")


# -- picking -------------------------------------------------------------------------
@pytest.mark.parametrize("parallel", [True, False])
@pytest.mark.parametrize("zoom, pan", [(1.0, (0.0, 0.0)), (4.0, (0.7, -0.3))])
def test_display_to_world_inverts_world_to_display_at_any_zoom_and_pan(plotter, parallel, zoom, pan):
    pl = plotter
    if not parallel:
        pl.disable_parallel_projection()
    pl.camera.zoom(zoom)
    fx, fy, _ = pl.camera.focal_point
    pl.camera.focal_point = (fx + pan[0], fy + pan[1], 0.0)
    px, py, pz = pl.camera.position
    pl.camera.position = (px + pan[0], py + pan[1], pz)
    pl.render()
    rng = np.random.default_rng(1)
    for point in rng.uniform([-0.5, -0.5], [2.5, 1.5], size=(12, 2)):
        xy = world_to_display(pl.renderer, point)
        back = display_to_world(pl.renderer, *xy)
        np.testing.assert_allclose(back[:2], point, atol=1e-9)
        assert back[2] == 0.0


def test_display_to_world_on_a_tilted_perspective_view_meets_the_plane(plotter):
    pl = plotter
    pl.disable_parallel_projection()
    pl.camera.elevation = -50.0
    pl.camera.azimuth = 30.0
    pl.render()
    point = np.array([1.3, 0.4, 0.0])
    back = display_to_world(pl.renderer, *world_to_display(pl.renderer, point))
    np.testing.assert_allclose(back, point, atol=1e-9)


def test_display_to_world_edge_on_view_gives_none(plotter):
    pl = plotter
    pl.view_xz()
    pl.render()
    assert display_to_world(pl.renderer, 300, 300) is None


# -- polygons --------------------------------------------------------------------------
def test_crossing_edges_of_a_bow_tie_are_its_two_crossing_edges():
    bow_tie = [[0, 0], [1, 1], [1, 0], [0, 1]]
    assert crossing_edges(bow_tie).tolist() == [0, 2]
    assert "cross" in polygon_problem(bow_tie)


def test_simple_polygons_have_no_crossing_edges():
    assert crossing_edges(SQUARE).size == 0
    t = np.linspace(0, 2 * np.pi, 40, endpoint=False)
    star = np.c_[np.cos(t), np.sin(t)] * (1 + 0.5 * (np.arange(40) % 2))[:, None]
    assert crossing_edges(star).size == 0
    assert polygon_problem(star) is None


def test_an_edge_doubling_back_over_its_neighbour_counts_as_crossing():
    folded = [[0, 0], [2, 0], [1, 0], [1, 1]]
    assert crossing_edges(folded).size > 0
    assert polygon_problem(folded) is not None


def test_polygon_problem_counts_missing_vertices():
    assert "3 vertices" in polygon_problem([[0, 0], [1, 0]])


def test_subdivided_polygon_keeps_the_drawn_vertices_every_k_points():
    poly = subdivided_polygon(SQUARE, 5)
    assert poly.n_points == 4 * 5
    np.testing.assert_allclose(poly.points[::5, :2], SQUARE)
    np.testing.assert_allclose(poly.points[:, 2], 0.0)
    # one closed line through all points
    assert poly.n_lines == 1 and poly.lines[0] == 4 * 5 + 1 and poly.lines[-1] == 0


# -- drawing by clicks -------------------------------------------------------------------
def test_clicks_draw_a_cage_at_their_world_points_and_do_not_move_the_camera(plotter):
    pl = plotter
    model = Model()
    tools = Tools(pl, model)
    tools.set_mode("cage")
    camera_before = pl.camera_position
    target = np.array([[0.2, 0.1], [1.8, 0.2], [1.7, 0.9], [0.3, 0.8]])
    for point in target:
        _click_world(pl, point)
    assert pl.camera_position == camera_before  # the left button did not pan
    np.testing.assert_allclose(tools.drawing.points, target, atol=_pixel_size(pl))
    assert model.cage is not None
    np.testing.assert_array_equal(model.cage.vertices, tools.drawing.points)
    assert tools.errors == []


def test_a_crossing_draft_is_highlighted_not_given_to_the_model_and_dropped_on_leaving(plotter):
    pl = plotter
    model = Model(hcvis.Cage(SQUARE))
    tools = Tools(pl, model)
    tools.set_mode("cage")
    for point in [[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]]:
        _click_world(pl, point)
    assert tools.drawing.crossing.tolist() == [0, 2]
    assert "cross" in tools.drawing.problem
    assert tools.drawing._crossing_actor.visibility
    # the model still has the last valid cage: the first three clicks
    assert model.cage.n_vertices == 3
    tools.drawing.remove_last()
    assert tools.drawing.problem is None
    _click_world(pl, [0.0, 1.0])
    assert "cross" in tools.drawing.problem
    # leaving the mode drops the invalid draft: what stays is the model's cage, whose
    # handles are the ones on screen (no handles of a cage hidden under a red draft)
    tools.set_mode("handles")
    assert tools.drawing.problem is None and not tools.drawing._draft_actor.visibility
    assert not tools.drawing._crossing_actor.visibility
    np.testing.assert_allclose(tools.handles.centers()[:, :2], model.cage.vertices)


def test_a_handle_drag_moves_the_vertex_and_is_one_undo_step(plotter):
    pl = plotter
    model = Model(hcvis.Cage(SQUARE), level=4)
    tools = Tools(pl, model)
    tools.set_mode("handles")
    start = world_to_display(pl.renderer, SQUARE[2])
    _press(pl, start)
    for k in range(1, 6):
        _press(pl, start + [6 * k, 3 * k], "MouseMoveEvent")
    _press(pl, start + [30, 15], "LeftButtonReleaseEvent")
    assert tools.errors == []
    expected = display_to_world(pl.renderer, *np.round(start + [30, 15]))[:2]
    np.testing.assert_allclose(model.moved_vertices[2], expected, atol=_pixel_size(pl))
    np.testing.assert_array_equal(model.moved_vertices[[0, 1, 3]], np.array(SQUARE)[[0, 1, 3]])
    assert model.view.selected_vertex == 2
    model.undo()
    assert model.moved_vertices is None and not model.can_undo
    np.testing.assert_allclose(tools.handles.centers()[2, :2], SQUARE[2])


def test_handles_are_off_while_drawing(plotter):
    model = Model(hcvis.Cage(SQUARE))
    tools = Tools(plotter, model)
    tools.set_mode("mesh")
    assert not any(w.GetEnabled() for w in tools.handles.widgets)
    tools.set_mode("handles")
    assert all(w.GetEnabled() for w in tools.handles.widgets)
    assert len(tools.handles.widgets) == 4


def test_the_tools_import_no_qt():
    """hcvis.widgets works on any plotter: importing it must not pull in Qt."""
    import subprocess
    import sys

    code = (
        "import sys, hcvis.widgets; "
        "print(sorted(m for m in ('PyQt6', 'qtpy', 'pyvistaqt') if m in sys.modules))"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "[]"
