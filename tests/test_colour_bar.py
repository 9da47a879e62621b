"""The colour bar (#11.23): fixed font sizes, a title clear of the top tick, labels on a
backdrop that keeps them readable over the model and on any background."""

from __future__ import annotations

import numpy as np
import pytest
import pyvista as pv

from hcvis import Cage
from hcvis.model import Model
from hcvis.painters.base import (
    COLOUR_BAR_BOX,
    COLOUR_BAR_FONT_SIZES,
    colour_bar_ticks,
)
from hcvis.scene import Scene

L_SHAPE = [[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2]]


@pytest.fixture(scope="module")
def model_2d() -> Model:
    model = Model(Cage(L_SHAPE), level=5)
    model.compute()
    return model


@pytest.fixture(scope="module")
def model_3d() -> Model:
    sphere = pv.Icosphere(nsub=1)
    model = Model(Cage(sphere.points, sphere.regular_faces), level=4)
    model.compute()
    return model


def render(model: Model, size: tuple[int, int], *, background: str | None = None):
    pl = pv.Plotter(off_screen=True, window_size=size)
    scene = Scene(pl, model)
    if background is not None:
        pl.set_background(background)
    pl.render()
    image = np.asarray(pl.screenshot(return_img=True))[..., :3].astype(int)
    return pl, scene, image


@pytest.mark.parametrize("which", ["model_2d", "model_3d"])
def test_font_sizes_are_fixed_whatever_the_window(which, request):
    model = request.getfixturevalue(which)
    for size in ((320, 240), (1400, 1000), (640, 900)):
        pl, scene, _ = render(model, size)
        try:
            bar = scene.actors["scalar_bar"]
            title = scene.actors["scalar_bar_title"]
            assert bar.GetLabelTextProperty().GetFontSize() == COLOUR_BAR_FONT_SIZES["labels"]
            assert bar.GetAnnotationTextProperty().GetFontSize() == COLOUR_BAR_FONT_SIZES["labels"]
            assert title.GetTextProperty().GetFontSize() == COLOUR_BAR_FONT_SIZES["title"]
            assert bar.GetUnconstrainedFontSize()  # not scaled to the bar's size
            assert title.GetTextScaleMode() == title.TEXT_SCALE_MODE_NONE
            scene.reset_camera()  # framing again does not change them
            assert title.GetTextProperty().GetFontSize() == COLOUR_BAR_FONT_SIZES["title"]
            assert bar.GetLabelTextProperty().GetFontSize() == COLOUR_BAR_FONT_SIZES["labels"]
        finally:
            scene.detach()
            pl.close()


def text_bands(image: np.ndarray, left: int) -> list[tuple[int, int]]:
    """(first, last) rows, top to bottom, of the runs of rows holding dark text pixels
    right of column ``left``."""
    dark = (image[:, left:].max(axis=2) < 110).any(axis=1)
    bands, start = [], None
    for row, on in enumerate(dark):
        if on and start is None:
            start = row
        if not on and start is not None:
            bands.append((start, row - 1))
            start = None
    if start is not None:
        bands.append((start, len(dark) - 1))
    return bands


@pytest.mark.parametrize("which", ["model_2d", "model_3d"])
@pytest.mark.parametrize("size", [(400, 300), (1200, 900)])
def test_the_title_sits_above_the_box_clear_of_the_top_label(which, size, request):
    model = request.getfixturevalue(which)
    pl, scene, image = render(model, size)
    try:
        width, height = size
        title = scene.actors["scalar_bar_title"]
        box = np.zeros(4)
        title.GetBoundingBox(pl.renderer, box)  # xmin, xmax, ymin, ymax from its anchor
        anchor = title.GetPositionCoordinate().GetComputedDisplayValue(pl.renderer)
        box += [anchor[0], anchor[0], anchor[1], anchor[1]]
        box_top = (COLOUR_BAR_BOX["bottom"] + COLOUR_BAR_BOX["height"]) * height
        assert box[2] >= box_top + 3 and box[3] <= height  # above the box, in the frame
        assert box[1] <= width
        # in the picture: the title's text, a gap, then the top label's text
        left = int(COLOUR_BAR_BOX["left"] * width) - 20
        bands = text_bands(image, left)
        assert len(bands) >= 3, bands
        (title_top, title_bottom), (label_top, _) = bands[0], bands[1]
        assert label_top - title_bottom >= 4, bands
        assert height - 1 - title_bottom > box_top - 2  # the first band is the title
    finally:
        scene.detach()
        pl.close()


@pytest.mark.parametrize("background", ["black", "#3060a0"])
def test_labels_stay_readable_on_a_dark_background_and_over_content(model_3d, background):
    width, height = 600, 450
    pl, scene, image = render(model_3d, (width, height), background=background)
    try:
        # the model under the bar too: zoomed in, it covers the whole frame
        pl.camera.zoom(6.0)
        pl.render()
        image = np.asarray(pl.screenshot(return_img=True))[..., :3].astype(int)
        bar = scene.actors["scalar_bar"]
        assert bar.GetDrawBackground() and bar.GetBackgroundProperty().GetOpacity() >= 0.8
        title = scene.actors["scalar_bar_title"].GetTextProperty()
        assert title.GetBackgroundOpacity() >= 0.8
        # the labels' column of the box: a light backdrop with dark text on it
        x0 = int((COLOUR_BAR_BOX["left"] + 0.5 * COLOUR_BAR_BOX["width"]) * width)
        x1 = int((COLOUR_BAR_BOX["left"] + COLOUR_BAR_BOX["width"]) * width) - 3
        y0 = height - int((COLOUR_BAR_BOX["bottom"] + COLOUR_BAR_BOX["height"]) * height) + 3
        y1 = height - int(COLOUR_BAR_BOX["bottom"] * height) - 3
        column = image[y0:y1, x0:x1]
        luminance = column.mean(axis=2)
        assert np.median(luminance) > 190
        assert (luminance < 110).sum() > 40  # the label text
    finally:
        scene.detach()
        pl.close()


def test_ticks_are_round_values_over_the_range():
    np.testing.assert_allclose(colour_bar_ticks(0.0, 1.0), [0, 0.2, 0.4, 0.6, 0.8, 1.0])
    np.testing.assert_allclose(colour_bar_ticks(0.0, 0.5), [0, 0.1, 0.2, 0.3, 0.4, 0.5])
    np.testing.assert_allclose(colour_bar_ticks(0.0, 0.25), [0, 0.05, 0.1, 0.15, 0.2, 0.25])
    np.testing.assert_allclose(colour_bar_ticks(-16.0, 0.0), [-15, -10, -5, 0])
    assert not np.signbit(colour_bar_ticks(0.0, 1.0)[0])  # "0", not "-0"
    for low, high in ((0.0, 0.3), (0.0, 0.02), (-3.0, 7.5)):
        ticks = colour_bar_ticks(low, high)
        assert 2 <= len(ticks) <= 6
        assert ticks[0] >= low - 1e-12 and ticks[-1] <= high + 1e-12


def test_the_3d_bar_shows_the_colour_range_ticks(model_3d):
    pl, scene, _ = render(model_3d, (400, 300))
    try:
        bar = scene.actors["scalar_bar"]
        low, high = scene.painter.colour_range()
        labels = bar.GetCustomLabels()
        got = [labels.GetValue(k) for k in range(labels.GetNumberOfTuples())]
        assert bar.GetUseCustomLabels()
        np.testing.assert_allclose(got, colour_bar_ticks(low, high))
        assert scene.actors["scalar_bar_title"].GetInput() == f"vertex {model_3d.view.selected_vertex}"
    finally:
        scene.detach()
        pl.close()
