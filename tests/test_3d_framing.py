"""Framing leaves room for every colour bar and legend shown (issue 20 item 5): at any
window size down to 640 px, from any viewpoint, every drawn point (the rest and moved
cage, the deformed mesh) projects inside the frame and outside the rectangles of the
colour bars, their titles and the labels' legend, as they are drawn."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import ndimage

from character import character_cage, character_mesh, raised_arm
from hcvis.model import Model
from hcvis.scene import Scene


@pytest.fixture(scope="module")
def character() -> Model:
    model = Model(character_cage(), level=4)
    model.set_mesh(character_mesh())
    model.compute()
    model.set_moved(raised_arm(model.cage, 60.0))
    return model


def overlay_rectangles(plotter, scene) -> list[tuple[int, int, int, int]]:
    """(x0, y0, x1, y1) pixel boxes (y from the bottom) of what is drawn over the
    picture: rendered with every 3D actor hidden (the labels' actor transparent, as its
    legend follows its visibility), each connected group of ink one box."""
    renderer = plotter.renderer
    hidden = []
    for actor in renderer.GetActors():
        if actor is scene.painter.actors["labels"]:
            hidden.append((actor, "opacity", actor.GetProperty().GetOpacity()))
            actor.GetProperty().SetOpacity(0.0)
        elif actor.GetVisibility():
            hidden.append((actor, "visibility", 1))
            actor.SetVisibility(False)
    plotter.render()
    pixels = np.asarray(plotter.screenshot(return_img=True))[::-1, :, :3]
    for actor, what, value in hidden:
        if what == "opacity":
            actor.GetProperty().SetOpacity(value)
        else:
            actor.SetVisibility(True)
    plotter.render()
    ink = ndimage.binary_dilation(pixels.min(axis=2) < 250, iterations=4)
    boxes = []
    for rows, cols in ndimage.find_objects(ndimage.label(ink)[0]):
        boxes.append((cols.start, rows.start, cols.stop, rows.stop))
    return boxes


def projected(renderer, points: np.ndarray) -> np.ndarray:
    """(M, 2) pixel positions (x, y from the bottom) of world ``points`` (M, 3)."""
    width, height = renderer.GetSize()
    matrix = renderer.GetActiveCamera().GetCompositeProjectionTransformMatrix(
        width / height, -1.0, 1.0)
    m = np.array([[matrix.GetElement(i, j) for j in range(4)] for i in range(4)])
    h = np.c_[points, np.ones(len(points))] @ m.T
    ndc = h[:, :2] / h[:, 3:4]
    return np.c_[(ndc[:, 0] + 1) * width / 2, (ndc[:, 1] + 1) * height / 2]


@pytest.mark.parametrize("size", [(640, 480), (640, 900), (800, 600), (1200, 800)])
@pytest.mark.parametrize("viewpoint", ["front", "three-quarter", "right"])
def test_no_point_lies_under_a_colour_bar_or_legend(character, make_plotter, size, viewpoint):
    model = character
    model.set_view(mesh_colouring="area_ratio", show_labels=True, viewpoint=viewpoint)
    plotter = make_plotter(window_size=size)
    scene = Scene(plotter, model)
    try:
        plotter.render()
        boxes = overlay_rectangles(plotter, scene)
        assert len(boxes) >= 4  # two bars, their titles, the legend (some may touch)
        points = np.vstack([model.cage.vertices, model.current_vertices, model.deformed_points()])
        xy = projected(plotter.renderer, points)
        width, height = size
        assert xy[:, 0].min() >= 0 and xy[:, 0].max() <= width
        assert xy[:, 1].min() >= 0 and xy[:, 1].max() <= height
        for x0, y0, x1, y1 in boxes:
            under = (xy[:, 0] >= x0) & (xy[:, 0] <= x1) & (xy[:, 1] >= y0) & (xy[:, 1] <= y1)
            assert not under.any(), (size, viewpoint, (x0, y0, x1, y1), int(under.sum()))
    finally:
        scene.detach()
        model.set_view(mesh_colouring="none", show_labels=False, viewpoint="front")
