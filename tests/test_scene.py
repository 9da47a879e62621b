"""The scene, rendered off-screen: what the picture says, in-place updates, image cache.

Pictures are checked by reading pixels back at known world positions (the camera is a
parallel projection looking down z): colour-map colours inside the cage, background
outside, isoline pixels where the field crosses an isoline value, the selected handle
highlighted. Image regression uses pytest-pyvista's cache (tests/image_cache; refresh
with ``pytest tests/test_scene.py --reset_image_cache`` after a deliberate change and
look at the new pictures).
"""

from __future__ import annotations

import gc

import numpy as np
import pytest
import pyvista as pv

import hcvis
from hcvis.model import Model
from hcvis.scene import COLORS, LABEL_COLORS, Scene, render_png

# An L-shaped cage: concave, with a notch where nothing may be painted.
L_CAGE = [[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [1.0, 1.0], [1.0, 2.0], [0.0, 2.0]]
SIZE = (480, 400)
WHITE = np.array([255, 255, 255])


@pytest.fixture(scope="module")
def l_field() -> hcvis.HarmonicField:
    return hcvis.harmonic_field(hcvis.Cage(L_CAGE), level=6)


def _model(field: hcvis.CoordinateField, **view) -> Model:
    model = Model(field.cage)
    model.set_field(field)
    if view:
        model.set_view(**view)
    return model


@pytest.fixture
def plotter(make_plotter):
    return make_plotter(window_size=SIZE)


@pytest.fixture(autouse=True)
def _collect_old_scenes():
    """Free each test's scenes and plotters before the next test renders.

    A scene and its model refer to each other (the model's callbacks), so they are
    freed by the garbage collector, whenever it runs; freeing VTK objects of a closed
    window in the middle of another window's render leaves that window's OpenGL
    context not current ("Could not create shader object"). Collect between tests.
    """
    yield
    gc.collect()


def _picture(pl: pv.Plotter) -> np.ndarray:
    """(H, W, 3) uint8 of the plotter as it is now."""
    pl.render()
    return np.asarray(pl.screenshot(return_img=True))[..., :3].astype(int)


def _pixels(pl: pv.Plotter, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Image (row, column) of world points (M, 2) on the z = 0 plane."""
    renderer = pl.renderer
    height = pl.window_size[1]
    rows, cols = [], []
    for x, y in np.atleast_2d(xy):
        renderer.SetWorldPoint(float(x), float(y), 0.0, 1.0)
        renderer.WorldToDisplay()
        dx, dy, _ = renderer.GetDisplayPoint()
        cols.append(int(round(dx)))
        rows.append(int(round(height - 1 - dy)))
    return np.array(rows), np.array(cols)


def _world(pl: pv.Plotter, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
    """World (x, y) of image pixels (inverse of :func:`_pixels`)."""
    renderer = pl.renderer
    height = pl.window_size[1]
    out = []
    for r, c in zip(rows, cols):
        renderer.SetDisplayPoint(float(c), float(height - 1 - r), 0.0)
        renderer.DisplayToWorld()
        x, y, z, w = renderer.GetWorldPoint()
        out.append((x / w, y / w))
    return np.array(out)


def _inside_l(xy: np.ndarray, margin: float) -> np.ndarray:
    """Points inside the L cage by at least ``margin``."""
    x, y = xy[:, 0], xy[:, 1]
    in_box = (x > margin) & (y > margin) & (x < 2 - margin) & (y < 2 - margin)
    notch = (x > 1 - margin) & (y > 1 - margin)
    return in_box & ~notch


def _sample_points(n: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    pts = rng.uniform(0, 2, (8 * n, 2))
    return pts[_inside_l(pts, 0.12)][:n]


# -- what the picture says -----------------------------------------------------------------
def test_colour_map_colours_inside_the_cage(plotter, l_field):
    model = _model(l_field, selected_vertex=0, isolines=0, cmap="viridis")
    Scene(plotter, model)
    image = _picture(plotter)
    points = _sample_points(60)
    rows, cols = _pixels(plotter, points)
    import matplotlib

    expected = np.round(255 * matplotlib.colormaps["viridis"](l_field.weights(points)[:, 0]))[:, :3]
    seen = image[rows, cols]
    # bilinear texture interpolation of colours vs. colour of the interpolated value
    assert np.abs(seen - expected.astype(int)).max() <= 12
    # and the field really varies: the picture is not one flat colour
    assert np.ptp(seen.sum(axis=1)) > 150


def test_nothing_is_painted_outside_the_cage(plotter, l_field):
    model = _model(l_field, isolines=5)
    Scene(plotter, model)
    image = _picture(plotter)
    # the notch of the L and the margin of the grid around the cage are background
    rng = np.random.default_rng(1)
    notch = rng.uniform(1.08, 1.95, (80, 2))
    below = np.c_[rng.uniform(0.0, 2.0, 40), rng.uniform(-0.1, -0.04, 40)]
    rows, cols = _pixels(plotter, np.vstack([notch, below]))
    assert (image[rows, cols] == WHITE).all()


def test_isolines_are_drawn_where_the_field_crosses_their_values(plotter, l_field):
    values = [0.25, 0.5]
    model = _model(l_field, selected_vertex=3, isolines=values, cmap="gray")
    scene = Scene(plotter, model)
    with_lines = _picture(plotter)
    model.set_view(isolines=0)
    without = _picture(plotter)
    changed = np.argwhere(np.abs(with_lines - without).sum(axis=2) > 60)
    assert len(changed) > 200, "no isoline pixels"
    xy = _world(plotter, changed[:, 0], changed[:, 1])
    keep = _inside_l(xy, 0.03)
    assert keep.sum() > 150
    h = l_field.weights(xy[keep])[:, 3]
    distance = np.min(np.abs(h[:, None] - np.array(values)[None, :]), axis=1)
    # within a couple of pixels of the line: |grad h| * pixel size is about 0.01 here
    assert np.quantile(distance, 0.95) < 0.03
    # both values have lines
    for value in values:
        assert (np.abs(h - value) < 0.02).sum() > 30
    assert scene.painter.datasets["isolines"].n_points == 0  # count 0 cleared them


def test_isolines_reach_the_cage(l_field):
    from hcvis.painters.field_cache import FieldCache, signed_depth

    cache = FieldCache(l_field)
    lines = cache.isolines(0, np.array([0.3, 0.6]), z=0.0)
    depth = signed_depth(np.asarray(lines.points)[:, :2], l_field.cage.vertices)
    assert depth.min() >= -1e-9  # clipped to the cage ...
    # ... and not cut short: each line ends on the cage (within a tiny fraction of a cell)
    assert np.sort(np.abs(depth))[:4].max() < 1e-3 * l_field.spacing


def test_selected_vertex_is_highlighted(plotter, l_field):
    model = _model(l_field, selected_vertex=2, isolines=0)
    Scene(plotter, model)
    red = np.array(pv.Color(COLORS["selected"]).int_rgb)

    def reddish(image, vertex):
        r, c = _pixels(plotter, l_field.cage.vertices[vertex])
        patch = image[r[0] - 3 : r[0] + 4, c[0] - 3 : c[0] + 4].reshape(-1, 3)
        return (np.abs(patch - red).sum(axis=1) < 60).sum()

    image = _picture(plotter)
    assert reddish(image, 2) > 20
    assert all(reddish(image, k) == 0 for k in (0, 1, 3, 4, 5))
    model.select_vertex(4)
    image = _picture(plotter)
    assert reddish(image, 4) > 20 and reddish(image, 2) == 0


def test_a_different_vertex_gives_a_different_picture(plotter, l_field):
    model = _model(l_field, selected_vertex=0)
    Scene(plotter, model)
    first = _picture(plotter)
    model.select_vertex(3)
    second = _picture(plotter)
    differs = np.abs(first - second).sum(axis=2) > 30
    assert differs.mean() > 0.1
    model.select_vertex(0)
    assert np.array_equal(_picture(plotter), first)


def test_dominant_vertex_view_colours_by_largest_coordinate(plotter, l_field):
    from hcvis.painters.base import vertex_colours

    model = _model(l_field, mode="dominant")
    scene = Scene(plotter, model)
    image = _picture(plotter)
    points = _sample_points(200, seed=3)
    weights = l_field.weights(points)
    top2 = np.sort(weights, axis=1)[:, -2:]
    clear = (top2[:, 1] - top2[:, 0]) > 0.05  # away from region borders
    rows, cols = _pixels(plotter, points[clear])
    palette = np.array([pv.Color(c).int_rgb for c in vertex_colours(l_field.n_vertices)])
    expected = palette[weights[clear].argmax(axis=1)]
    assert np.abs(image[rows, cols] - expected).max() <= 3
    assert not scene.actors["isolines"].visibility
    # back to one coordinate: the texture and its coordinates return to grid resolution
    import matplotlib

    model.set_view(mode="coordinate", isolines=0, selected_vertex=1)
    image = _picture(plotter)
    rows, cols = _pixels(plotter, points[:40])
    viridis = np.round(255 * matplotlib.colormaps["viridis"](weights[:40, 1]))[:, :3]
    assert np.abs(image[rows, cols] - viridis).max() <= 12


def test_partition_of_unity_view_shows_tiny_errors(plotter, l_field):
    model = _model(l_field, mode="pou-error")
    Scene(plotter, model)
    image = _picture(plotter)
    rows, cols = _pixels(plotter, _sample_points(40))
    import matplotlib

    top = np.round(255 * np.array(matplotlib.colormaps["magma"](15 / 16)[:3]))  # log10 = -1
    # errors around 1e-13: far from the colour of 0.1
    assert (np.abs(image[rows, cols] - top).sum(axis=1) > 200).all()


def test_grid_nodes_by_label(plotter, l_field):
    model = _model(l_field)
    scene = Scene(plotter, model)
    assert not scene.actors["labels"].visibility
    model.set_view(show_labels=True)
    labels = scene.painter.datasets["labels"]
    assert labels.n_points == l_field.grid.n_points
    assert scene.actors["labels"].visibility
    image = _picture(plotter)
    nodes = np.asarray(l_field.grid.points)[:, :2]
    for label, point in ((0, (1.6, 1.6)), (2, (0.5, 0.5))):
        node = nodes[np.argmin(np.linalg.norm(nodes - point, axis=1))]
        r, c = _pixels(plotter, node)
        colour = np.array(pv.Color(LABEL_COLORS[label]).int_rgb)
        assert np.abs(image[r[0], c[0]] - colour).sum() < 30


def test_moved_cage_moves_the_mesh_and_cage_in_place(plotter, l_field):
    points = np.c_[_sample_points(40), np.zeros(40)]
    mesh = pv.PolyData(points)
    model = Model(l_field.cage, mesh)
    model.set_field(l_field)
    scene = Scene(plotter, model)
    painter = scene.painter
    datasets = dict(painter.datasets)
    n_actors = len(plotter.renderer.actors)
    moved = np.array(L_CAGE)
    moved[4] += (0.5, 0.7)
    model.begin_drag()
    for t in np.linspace(0, 1, 5):
        model.move_vertex(4, np.array(L_CAGE[4]) + t * np.array([0.5, 0.7]))
    model.end_drag()
    np.testing.assert_allclose(painter.datasets["mesh"].points[:, :2], model.deformed_points())
    np.testing.assert_allclose(painter.datasets["cage"].points[:, :2], moved)
    np.testing.assert_allclose(painter.datasets["selected"].points[0, :2], moved[0])
    assert scene.actors["rest_cage"].visibility
    # nothing was rebuilt: the same datasets, the same number of actors
    assert all(painter.datasets[k] is v for k, v in datasets.items())
    assert len(plotter.renderer.actors) == n_actors
    model.undo()
    np.testing.assert_allclose(painter.datasets["mesh"].points[:, :2], points[:, :2])
    assert not scene.actors["rest_cage"].visibility


def test_a_field_computed_after_the_cage_moved_puts_the_mesh_where_it_belongs(plotter, l_field):
    points = np.c_[_sample_points(40), np.zeros(40)]
    model = Model(l_field.cage, pv.PolyData(points))
    scene = Scene(plotter, model)
    moved = np.array(L_CAGE)
    moved[4] += (0.5, 0.7)
    model.set_moved(moved)  # no field yet: nothing can follow
    np.testing.assert_allclose(scene.painter.datasets["mesh"].points[:, :2], points[:, :2])
    model.set_field(l_field)  # binding arrives: the mesh follows the moved cage
    expected = hcvis.Deformer(l_field, points).deform(moved)
    np.testing.assert_allclose(scene.painter.datasets["mesh"].points[:, :2], expected, atol=1e-12)


def test_the_field_follows_the_moved_cage(plotter, l_field):
    model = _model(l_field, selected_vertex=4, isolines=4)
    scene = Scene(plotter, model)
    surface = scene.painter.datasets["field"]
    rest = np.array(surface.points[:, :2])
    rest_lines = np.array(scene.painter.datasets["isolines"].points[:, :2])
    moved = np.array(L_CAGE)
    moved[4] += (0.3, 0.6)
    model.set_moved(moved)
    # every point of the field's surface and isolines goes where the deformation says
    expected = l_field.weights(rest) @ moved
    ok = ~np.isnan(expected[:, 0])
    assert ok.mean() > 0.9
    np.testing.assert_allclose(surface.points[ok, :2], expected[ok], atol=1e-9)
    lines = scene.painter.datasets["isolines"].points[:, :2]
    w = l_field.weights(rest_lines)
    good = ~np.isnan(w[:, 0])
    np.testing.assert_allclose(lines[good], w[good] @ moved, atol=1e-9)
    # the surface's outline lands on the moved cage: picture pixels near the moved
    # vertex are painted, none where the rest vertex was and the cage no longer is
    image = _picture(plotter)
    r, c = _pixels(plotter, moved[4] + (-0.05, -0.12))
    assert not (image[r[0], c[0]] == WHITE).all()
    model.set_view(deform_field=False)
    np.testing.assert_allclose(surface.points[:, :2], rest)
    np.testing.assert_allclose(scene.painter.datasets["isolines"].points[:, :2], rest_lines)
    model.set_view(deform_field=True)
    model.reset_moved()
    np.testing.assert_allclose(surface.points[:, :2], rest, atol=1e-9)


def test_view_changes_update_in_place(plotter, l_field):
    model = _model(l_field)
    scene = Scene(plotter, model)
    painter = scene.painter
    datasets = dict(painter.datasets)
    texture = painter._texture_image
    n_actors = len(plotter.renderer.actors)
    for k in range(l_field.n_vertices):
        model.set_view(selected_vertex=k, cmap=["viridis", "plasma"][k % 2], isolines=k + 1)
    model.set_view(mode="dominant")
    model.set_view(mode="pou-error", show_edges=False, show_cage=False)
    assert all(painter.datasets[k] is v for k, v in datasets.items())
    assert painter._texture_image is texture
    assert len(plotter.renderer.actors) == n_actors
    assert not scene.actors["cage"].visibility


def test_show_edges_hides_the_cage_and_mesh_edges_not_the_handles(plotter, l_field):
    import pyvista as pv

    ring = pv.PolyData(np.c_[_sample_points(30), np.zeros(30)]).delaunay_2d()
    model = Model(l_field.cage, ring)
    model.set_field(l_field)
    scene = Scene(plotter, model)
    mesh_prop = scene.actors["mesh"].prop
    assert scene.actors["cage"].visibility and mesh_prop.style == "Wireframe"
    model.set_view(show_edges=False)
    assert not scene.actors["cage"].visibility
    assert scene.actors["handles"].visibility and scene.actors["selected"].visibility
    assert mesh_prop.style == "Surface" and mesh_prop.opacity < 1


def test_stale_field_is_hidden_and_new_cage_redraws(plotter, l_field):
    model = _model(l_field)
    scene = Scene(plotter, model)
    assert scene.actors["field"].visibility
    model.set_cage(np.array(L_CAGE) * 1.5)
    assert model.field_stale
    assert not scene.actors["field"].visibility and not scene.actors["isolines"].visibility
    np.testing.assert_allclose(scene.painter.datasets["cage"].points[:, :2],
                               np.array(L_CAGE) * 1.5)
    model.compute()
    assert scene.actors["field"].visibility


def test_camera_keeps_still_for_a_cage_in_view_and_moves_for_one_out_of_it(plotter, l_field):
    model = _model(l_field)
    Scene(plotter, model)
    _picture(plotter)
    camera = plotter.renderer.camera
    before = (camera.focal_point, camera.parallel_scale)
    model.set_cage(np.array(L_CAGE) * 0.8 + 0.1)  # an edit inside the view
    assert (camera.focal_point, camera.parallel_scale) == before
    far = np.array(L_CAGE) * 10 + 50  # a new cage somewhere else
    model.set_cage(far)
    rows, cols = _pixels(plotter, far)
    assert ((rows >= 0) & (rows < SIZE[1]) & (cols >= 0) & (cols < SIZE[0])).all()
    assert camera.parallel_scale > 5 * before[1]


def test_vertex_numbers_sit_beside_the_vertices_and_follow_them(plotter, l_field):
    from hcvis.painters.field_cache import signed_depth

    model = _model(l_field, isolines=0)
    scene = Scene(plotter, model)
    without = _picture(plotter)
    assert not scene.actors["numbers"].GetVisibility()
    model.set_view(show_vertex_numbers=True)
    numbers = scene.painter.datasets["numbers"]
    assert list(numbers.point_data["vertex_number"]) == [str(k) for k in range(6)]
    positions = np.asarray(numbers.points)[:, :2]
    assert (signed_depth(positions, l_field.cage.vertices) < 0).all()  # outside the cage
    distance = np.linalg.norm(positions - l_field.cage.vertices, axis=1)
    assert (distance < 0.15).all()  # next to their vertex
    with_numbers = _picture(plotter)
    rows, cols = _pixels(plotter, positions)
    for r, c in zip(rows, cols):  # dark text pixels appear at each label
        before = without[r - 6 : r + 7, c - 6 : c + 7].sum(axis=2)
        after = with_numbers[r - 6 : r + 7, c - 6 : c + 7].sum(axis=2)
        assert (after < before - 200).sum() >= 3
    model.move_vertex(4, (1.2, 2.5))
    assert np.linalg.norm(numbers.points[4, :2] - (1.2, 2.5)) < 0.15


def test_scene_without_cage_then_with_one(plotter, l_field):
    model = Model()
    scene = Scene(plotter, model)
    assert scene.painter is None and scene.actors == {}
    model.set_cage(l_field.cage)
    assert scene.painter is not None and scene.painter.dim == 2
    scene.detach()
    assert len(plotter.renderer.actors) == 0


def test_render_png_writes_a_picture(tmp_path, l_field):
    model = _model(l_field)
    path = tmp_path / "l.png"
    render_png(model, path, size=(320, 240))
    from PIL import Image

    with Image.open(path) as picture:
        assert picture.size == (320, 240)
        pixels = np.asarray(picture)[..., :3]
    assert (pixels != 255).any(axis=2).mean() > 0.2  # not blank
    with pytest.raises(hcvis.HcvisInputError, match=".png"):
        render_png(model, tmp_path / "l.jpg")
    with pytest.raises(hcvis.HcvisInputError, match="16 to 8192"):
        render_png(model, tmp_path / "tiny.png", size=(4, 4))
    assert not (tmp_path / "tiny.png").exists()


# -- image regression ----------------------------------------------------------------------
@pytest.fixture
def image_cache(verify_image_cache):
    # software renderers differ slightly: fail above 500 (the plugin's default), and do
    # not warn below it (warnings are errors in this test suite)
    verify_image_cache.warning_value = verify_image_cache.error_value
    return verify_image_cache


def test_image_coordinate_field(image_cache, l_field):
    pl = pv.Plotter(off_screen=True, window_size=SIZE)
    Scene(pl, _model(l_field, selected_vertex=3, isolines=8, cmap="viridis"))
    pl.show()


def test_image_dominant_vertex(image_cache, l_field):
    pl = pv.Plotter(off_screen=True, window_size=SIZE)
    Scene(pl, _model(l_field, mode="dominant"))
    pl.show()


def test_image_deformed_mesh(image_cache, l_field):
    from hcvis.io import polygon_mesh

    ring = np.array([[0.3, 0.3], [1.7, 0.3], [1.7, 0.7], [0.7, 0.7], [0.7, 1.7], [0.3, 1.7]])
    model = Model(l_field.cage, polygon_mesh(ring))
    model.set_field(l_field)
    moved = np.array(L_CAGE)
    moved[2] += (0.4, 0.3)
    model.set_moved(moved)
    model.set_view(selected_vertex=2, isolines=6, cmap="plasma")
    pl = pv.Plotter(off_screen=True, window_size=SIZE)
    Scene(pl, model)
    pl.show()
