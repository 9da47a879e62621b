"""The side-by-side view: harmonic left, mean value right, negative region outlined.

Pictures are checked by their pixels: the negative-region colour and the zero-line
colour appear on the mean value side of a concave cage and never on the harmonic side
(nor anywhere for a convex cage)."""

from __future__ import annotations

import numpy as np
import pytest
import pyvista as pv

import hcvis
from hcvis.cli import main
from hcvis.compare import NEGATIVE_COLOR, ZERO_LINE_COLOR, Comparison, render_comparison_png
from hcvis.model import Model

HORSESHOE = np.array(
    [[0, 0], [3, 0], [3, 3], [2, 3], [2, 1], [1, 1], [1, 3], [0, 3]], dtype=float
)
PENTAGON = np.array([[0.0, 1.0], [-0.95, 0.31], [-0.59, -0.81], [0.59, -0.81], [0.95, 0.31]])
SIZE = (800, 400)


def colour_pixels(image: np.ndarray, colour: str, *, tolerance: int = 10) -> np.ndarray:
    """(H, W) bool: pixels within ``tolerance`` of ``colour`` in every channel."""
    rgb = np.asarray(pv.Color(colour).int_rgb)
    return np.all(np.abs(image[..., :3].astype(int) - rgb) <= tolerance, axis=-1)


def halves(mask: np.ndarray) -> tuple[int, int]:
    width = mask.shape[1]
    return int(mask[:, : width // 2].sum()), int(mask[:, width // 2 :].sum())


def read_png(path) -> np.ndarray:
    """(H, W, channels) uint8, top row first, of a PNG file."""
    image = pv.read(path)
    width, height, _ = image.dimensions
    return np.asarray(image.active_scalars).reshape(height, width, -1)[::-1]


def snapshot(comparison: Comparison) -> np.ndarray:
    comparison.render()
    return np.asarray(comparison.plotter.screenshot(None, return_img=True))


@pytest.fixture
def plotter(make_plotter):
    return make_plotter(shape=(1, 2), window_size=SIZE, border=False)


def make_comparison(pl, vertices, *, vertex: int, mesh=None) -> tuple[Model, Comparison]:
    model = Model(hcvis.Cage(vertices), level=5)
    if mesh is not None:
        model.set_mesh(mesh)
    model.select_vertex(vertex)
    comparison = Comparison(pl, model)
    comparison.compute()
    return model, comparison


def line_mesh() -> pv.PolyData:
    """Horizontal polylines across the horseshoe's left arm and base (z = 0)."""
    points, lines = [], []
    for y in np.linspace(0.2, 2.8, 6):
        xs = np.linspace(0.15, 0.85, 12) if y > 1.0 else np.linspace(0.15, 2.85, 30)
        start = len(points)
        points.extend([x, y, 0.0] for x in xs)
        lines.extend([len(xs), *range(start, start + len(xs))])
    return pv.PolyData(np.array(points), lines=np.array(lines))


def test_negative_region_is_drawn_on_the_mean_value_side_only(plotter):
    _, comparison = make_comparison(plotter, HORSESHOE, vertex=3)
    image = snapshot(comparison)
    pink_left, pink_right = halves(colour_pixels(image, NEGATIVE_COLOR))
    assert pink_left == 0
    assert pink_right > 0.02 * image.shape[0] * image.shape[1] / 2  # a sizeable region
    zero_left, zero_right = halves(colour_pixels(image, ZERO_LINE_COLOR, tolerance=25))
    assert zero_left == 0 and zero_right > 20
    # both sides show the field's colour map (viridis yellow near vertex 3)
    yellow_left, yellow_right = halves(colour_pixels(image, "#fde725", tolerance=40))
    assert yellow_left > 0 and yellow_right > 0


def test_a_convex_cage_shows_no_negative_region(plotter):
    _, comparison = make_comparison(plotter, PENTAGON, vertex=0)
    image = snapshot(comparison)
    assert colour_pixels(image, NEGATIVE_COLOR).sum() == 0
    assert colour_pixels(image, ZERO_LINE_COLOR, tolerance=25).sum() == 0
    assert comparison.negative_fraction() == 0.0


def test_overlays_follow_the_selected_vertex(plotter):
    model, comparison = make_comparison(plotter, HORSESHOE, vertex=3)
    before = comparison.datasets["negative-mean-value"].n_cells
    share_before = comparison.negative_fraction()
    assert before > 0 and share_before > 0.3
    model.select_vertex(0)  # the outer corner: negative only in a small part, if at all
    assert comparison.models["mean-value"].view.selected_vertex == 0
    assert comparison.models["harmonic"].view.selected_vertex == 0
    assert comparison.negative_fraction() < share_before
    assert comparison.datasets["negative-mean-value"].n_cells != before


def test_both_sides_deform_the_mesh_for_the_same_moved_cage(plotter):
    model, comparison = make_comparison(plotter, HORSESHOE, vertex=3, mesh=line_mesh())
    moved = HORSESHOE.copy()
    moved[[2, 3], 0] += 1.0  # pull the right arm's top to the right
    model.set_moved(moved)
    harmonic, mean_value = comparison.models["harmonic"], comparison.models["mean-value"]
    np.testing.assert_array_equal(harmonic.moved_vertices, moved)
    np.testing.assert_array_equal(mean_value.moved_vertices, moved)
    rest = np.asarray(line_mesh().points)[:, :2]
    left_arm = (rest[:, 0] < 1.0) & (rest[:, 1] > 1.5)
    dx_harmonic = harmonic.deformed_points()[left_arm, 0] - rest[left_arm, 0]
    dx_mean_value = mean_value.deformed_points()[left_arm, 0] - rest[left_arm, 0]
    assert dx_harmonic.min() >= -1e-12  # never against the handle
    assert dx_mean_value.min() < -0.005  # mean value: the left arm moves left
    # the scenes draw what the models say
    drawn = {f: np.asarray(s.painter.datasets["mesh"].points)[:, :2]
             for f, s in comparison.scenes.items()}
    np.testing.assert_allclose(drawn["mean-value"], mean_value.deformed_points(), atol=1e-12)
    assert not np.allclose(drawn["harmonic"], drawn["mean-value"])
    # a single-vertex drag is followed too
    model.move_vertex(5, (1.2, 0.8))
    np.testing.assert_array_equal(mean_value.moved_vertices[5], [1.2, 0.8])


def test_the_source_field_is_reused_for_its_family(plotter):
    model = Model(hcvis.Cage(HORSESHOE), level=4)
    field = model.compute()
    comparison = Comparison(plotter, model)
    assert comparison.models["harmonic"].field is field
    assert comparison.fields["mean-value"] is None
    comparison.compute()
    assert comparison.models["harmonic"].field is field
    assert comparison.fields["mean-value"].family == "mean-value"


def test_a_plotter_with_one_renderer_is_refused():
    pl = pv.Plotter(off_screen=True)
    try:
        with pytest.raises(hcvis.HcvisInputError, match="two renderers"):
            Comparison(pl, Model(hcvis.Cage(HORSESHOE)))
    finally:
        pl.close()


def test_render_comparison_png_writes_the_picture(tmp_path):
    path = tmp_path / "compare.png"
    comparison = render_comparison_png(HORSESHOE, path, vertex=3, level=4, size=SIZE)
    image = read_png(path)
    assert image.shape[:2] == (SIZE[1], SIZE[0])
    pink_left, pink_right = halves(colour_pixels(image, NEGATIVE_COLOR))
    assert pink_left == 0 and pink_right > 0
    assert comparison.fields["harmonic"].level == 4


# -- the command line ---------------------------------------------------------------------
@pytest.fixture
def horseshoe_csv(tmp_path):
    path = tmp_path / "horseshoe.csv"
    path.write_text("x,y\n" + "\n".join(f"{x},{y}" for x, y in HORSESHOE) + "\n")
    return path


def test_cli_compare_writes_a_picture(tmp_path, horseshoe_csv, capsys):
    moved = HORSESHOE.copy()
    moved[[2, 3], 0] += 1.0
    moved_path = tmp_path / "moved.csv"
    moved_path.write_text("\n".join(f"{x} {y}" for x, y in moved) + "\n")
    out = tmp_path / "out.png"
    status = main(["compare", str(horseshoe_csv), "--moved", str(moved_path), "--vertex", "3",
                   "--level", "4", "--size", "640x320", "-o", str(out)])
    assert status == 0
    message = capsys.readouterr().out
    assert "mean value -0.0" in message and "harmonic 0.0000" in message
    image = read_png(out)
    assert image.shape[:2] == (320, 640)
    pink_left, pink_right = halves(colour_pixels(image, NEGATIVE_COLOR))
    assert pink_left == 0 and pink_right > 0


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--vertex", "8"], "--vertex 8"),
        (["--level", "0"], "level"),
        (["--size", "big"], "--size"),
        (["--moved", "{missing}"], "missing.csv"),
    ],
)
def test_cli_compare_bad_input_is_one_line_and_status_2(tmp_path, horseshoe_csv, capsys,
                                                        extra, message):
    out = tmp_path / "out.png"
    extra = [e.format(missing=tmp_path / "missing.csv") for e in extra]
    status = main(["compare", str(horseshoe_csv), *extra, "-o", str(out)])
    assert status == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1 and "Traceback" not in err
    assert not out.exists()


def test_cli_compare_refuses_an_unknown_cage(tmp_path, capsys):
    status = main(["compare", str(tmp_path / "nope.csv"), "-o", str(tmp_path / "o.png")])
    assert status == 2
    assert "nope.csv" in capsys.readouterr().err


def test_overlays_follow_the_moved_cage_with_the_field(plotter):
    from hcvis.mean_value import mean_value_coordinates

    model, comparison = make_comparison(plotter, HORSESHOE, vertex=3)
    negative = comparison.datasets["negative-mean-value"]
    rest = np.array(negative.points[:, :2])
    moved = HORSESHOE.copy()
    moved[[2, 3], 0] += 1.0
    model.set_view(deform_field=True)
    model.set_moved(moved)
    expected = mean_value_coordinates(model.cage, rest) @ moved
    np.testing.assert_allclose(negative.points[:, :2], expected, atol=1e-12)
    assert np.abs(negative.points[:, :2] - rest).max() > 0.01
    model.set_view(deform_field=False)  # the field back at rest: so are the overlays
    np.testing.assert_allclose(negative.points[:, :2], rest, atol=0)


@pytest.mark.gui
def test_the_view_works_in_a_qt_interactor(qtbot):
    """The window's widget: a QtInteractor with two renderers, drawn by the same code."""
    import pyvistaqt

    widget = pyvistaqt.QtInteractor(shape=(1, 2), auto_update=False)
    qtbot.addWidget(widget)
    widget.resize(*SIZE)
    widget.show()
    model = Model(hcvis.Cage(HORSESHOE), level=5)
    model.select_vertex(3)
    comparison = Comparison(widget, model)
    comparison.compute()
    model.move_vertex(2, (3.4, 3.2))  # a drag step reaches both sides
    assert comparison.models["harmonic"].moved_vertices[2].tolist() == [3.4, 3.2]
    widget.ren_win.Render()  # draw now (QtInteractor.render only schedules a redraw)
    image = np.asarray(widget.screenshot(None, return_img=True))
    pink_left, pink_right = halves(colour_pixels(image, NEGATIVE_COLOR))
    assert pink_left == 0 and pink_right > 0
    comparison.detach()
    assert "hcvis-negative-mean-value" not in widget.renderers[1].actors
    widget.close()
