"""Colouring the drawn mesh by what the deformation did (hcvis.painters.mesh_colouring)."""

from __future__ import annotations

import numpy as np
import pytest
import pyvista as pv

import hcvis
import hcvis.examples
from hcvis.distortion import add_distortion_arrays
from hcvis.errors import HcvisInputError
from hcvis.model import Model
from hcvis.painters.mesh_colouring import MAPS, OUTLIER_COLOURS, ROBUST_PERCENTILE, colouring_lut
from hcvis.scene import Scene


@pytest.fixture
def posed_model():
    example = hcvis.examples.load("figure")
    model = Model(example.cage, example.mesh, level=5)
    model.compute()
    model.set_moved(example.moved_vertices)
    model.set_view(show_field=False)  # no field colours around the mesh in the pictures
    return model


@pytest.fixture
def plotter(make_plotter):
    return make_plotter(window_size=(600, 500))


def _drawn(scene, name):
    drawn = scene.painter.datasets["mesh"]
    return np.asarray(
        drawn.point_data[name] if name in drawn.point_data else drawn.cell_data[name]
    )


@pytest.mark.parametrize("kind", ["displacement", "area_ratio", "angle_distortion"])
def test_the_mesh_shows_the_figure_hcvis_deform_writes(posed_model, plotter, kind):
    scene = Scene(plotter, posed_model)
    mapper = scene.painter.actors["mesh"].mapper
    assert not mapper.GetScalarVisibility()
    posed_model.set_view(mesh_colouring=kind)
    assert mapper.GetScalarVisibility()
    shown = _drawn(scene, mapper.GetArrayName())
    written = posed_model.deformer.deformed_mesh(posed_model.moved_vertices)
    if kind == "displacement":
        expected = np.linalg.norm(written.point_data["displacement"], axis=1)
    else:
        expected = written.cell_data[kind]
    np.testing.assert_allclose(shown, expected, rtol=1e-12, atol=1e-12, equal_nan=True)
    assert scene.mesh_colouring.scalar_bar.GetVisibility()
    lo, hi = mapper.GetScalarRange()
    finite = expected[np.isfinite(expected)]
    if kind == "area_ratio":
        # a robust range, symmetric about 1 on a log scale; the faces beyond it are few
        assert lo < 1.0 < hi and abs(np.log10(lo) + np.log10(hi)) < 1e-12
        outside = (finite < lo) | (finite > hi)
        assert outside.mean() <= 1.0 - ROBUST_PERCENTILE / 100.0 + 1.0 / len(finite)
    else:
        assert lo <= finite.min() and finite.max() <= hi * (1 + 1e-12)
    # the picture shows the colours of the map on the mesh
    scene.reset_camera()
    image = plotter.screenshot(return_img=True)
    rgb = [0.0, 0.0, 0.0]
    scene.mesh_colouring.scalar_bar.GetLookupTable().GetColor(float(finite.max()), rgb)
    width = image.shape[1]
    between_the_bars = image[:, int(0.15 * width) : int(0.85 * width), :3].astype(float)
    near = np.abs(between_the_bars - 255 * np.array(rgb)).max(axis=2) < 30
    assert near.sum() > 10  # the largest figure's colour is on the mesh


def test_the_colours_follow_a_drag_and_go_away_when_switched_off(posed_model, plotter):
    scene = Scene(plotter, posed_model)
    posed_model.set_view(mesh_colouring="displacement")
    before = _drawn(scene, "hcvis_mesh_colouring").copy()
    posed_model.begin_drag()
    posed_model.move_vertex(0, posed_model.current_vertices[0] + [0.3, 0.2])
    posed_model.end_drag()
    after = _drawn(scene, "hcvis_mesh_colouring")
    assert np.abs(after - before).max() > 0.01
    expected = np.linalg.norm(posed_model.deformed_points() - posed_model.rest_points(), axis=1)
    np.testing.assert_allclose(after, expected, rtol=0, atol=1e-12)
    posed_model.set_view(mesh_colouring="none")
    assert not scene.painter.actors["mesh"].mapper.GetScalarVisibility()
    assert not scene.mesh_colouring.scalar_bar.GetVisibility()


def test_a_3d_mesh_is_coloured_too(plotter):
    box = pv.Box(bounds=(-1, 1, -1, 1, -1, 1), level=1).triangulate()
    cage = hcvis.Cage(np.asarray(box.points), box.regular_faces)
    mesh = pv.Sphere(radius=0.6, theta_resolution=12, phi_resolution=12)
    model = Model(cage, mesh, level=4)
    model.compute()
    moved = cage.vertices.copy()
    moved[cage.vertices[:, 0] > 0.5] *= [1.5, 1.0, 1.0]  # stretch the +x side
    model.set_moved(moved)
    scene = Scene(plotter, model)
    model.set_view(mesh_colouring="area_ratio")
    shown = _drawn(scene, "hcvis_mesh_colouring")
    rest, posed = pv.PolyData(mesh.points.copy(), mesh.faces), mesh.copy()
    posed.points = model.deformed_points()
    add_distortion_arrays(posed, rest.points)
    np.testing.assert_allclose(shown, posed.cell_data["area_ratio"], rtol=1e-12)
    assert shown.max() > 1.1  # the stretched side grew


def test_a_bad_colouring_is_refused_and_kept_in_scene_files(posed_model, tmp_path):
    with pytest.raises(HcvisInputError, match="unknown mesh colouring"):
        posed_model.set_view(mesh_colouring="bogus")
    posed_model.set_view(mesh_colouring="angle_distortion")
    from hcvis.io import read_scene, write_scene

    path = tmp_path / "s.json"
    write_scene(path, posed_model.to_scene_file())
    again = Model.from_scene_file(read_scene(path))
    assert again.view.mesh_colouring == "angle_distortion"


def test_mesh_colouring_leaves_the_painters_shared_lookup_tables_unchanged(posed_model, plotter):
    """colormap_lut's tables are cached and shared by every painter: the area-ratio
    colouring (log scale, grey NaN) works on its own copy."""
    from hcvis.painters.base import colormap_lut

    scene = Scene(plotter, posed_model)
    posed_model.set_view(mesh_colouring="area_ratio")
    used = scene.painter.actors["mesh"].mapper.GetLookupTable()
    shared = colormap_lut("coolwarm", tuple(used.GetRange()))
    fresh = pv.LookupTable(cmap="coolwarm", n_values=256)
    assert used.GetScale() == 1  # VTK_SCALE_LOG10 on the colouring's table
    assert shared.GetScale() == fresh.GetScale() == 0  # linear, as colormap_lut made it
    assert shared.GetNanColor() == fresh.GetNanColor()


def lab_lightness(rgb: np.ndarray) -> np.ndarray:
    """CIELAB L* of sRGB colours (M, 3) in 0-1."""
    linear = np.where(rgb <= 0.04045, rgb / 12.92, ((rgb + 0.055) / 1.055) ** 2.4)
    y = linear @ np.array([0.2126, 0.7152, 0.0722])
    f = np.where(y > (6 / 29) ** 3, np.cbrt(y), y / (3 * (6 / 29) ** 2) + 4 / 29)
    return 116 * f - 16


def _table(lut) -> np.ndarray:
    return np.asarray(lut.values, dtype=np.float64)[:, :3] / 255.0


def test_each_colouring_has_a_map_of_its_own_never_the_coordinates():
    from hcvis.painters.base import colormap_lut

    coordinate = _table(colormap_lut("viridis", (0.0, 1.0)))
    tables = {kind: _table(colouring_lut(kind, (0.5, 2.0) if kind == "area_ratio" else (0.0, 1.0),
                                         avoid="viridis"))
              for kind in MAPS}
    for kind, table in tables.items():
        assert np.abs(table - coordinate).max() > 0.3, kind
        for other, other_table in tables.items():
            if other != kind:
                assert np.abs(table - other_table).max() > 0.3, (kind, other)
    # sequential maps: lightness falls steadily from a light start (nothing moved looks
    # like the plain mesh; never black), the steps even as in viridis's
    for kind in ("displacement", "angle_distortion"):
        lightness = lab_lightness(tables[kind])
        assert np.all(np.diff(lightness) < 0.5) and lightness[0] - lightness[-1] > 50, kind
        assert lightness[0] > 85 and lightness.min() > 10, kind
        steps = np.abs(np.diff(lightness[::16]))
        assert steps.std() / steps.mean() < 0.35, kind
    # the diverging area-ratio map: lightest in the middle (a ratio of 1), darker both ways
    lightness = lab_lightness(tables["area_ratio"])
    middle = lightness[118:138].max()
    assert middle > lightness[0] + 20 and middle > lightness[-1] + 20
    # the coordinate's map is never taken: picking the colouring's own map switches it
    for kind, (name, _, _) in MAPS.items():
        picked = _table(colormap_lut(name.removesuffix("_r"), (0.0, 1.0)))
        avoided = _table(colouring_lut(kind, (0.5, 2.0), avoid=name.removesuffix("_r")))
        assert min(np.abs(avoided - picked).max(), np.abs(avoided - picked[::-1]).max()) > 0.3, kind


def test_area_ratios_beyond_the_robust_range_take_the_outlier_colours(posed_model, plotter):
    scene = Scene(plotter, posed_model)
    posed_model.set_view(mesh_colouring="area_ratio")
    lut = scene.painter.actors["mesh"].mapper.GetLookupTable()
    lo, hi = scene.painter.actors["mesh"].mapper.GetScalarRange()
    for value, side in ((hi * 3.0, "above"), (lo / 3.0, "below")):
        rgb = [0.0, 0.0, 0.0]
        lut.GetColor(value, rgb)
        np.testing.assert_allclose(rgb, OUTLIER_COLOURS[side], atol=1 / 255)
    bar = scene.mesh_colouring.scalar_bar
    assert bar.GetDrawAboveRangeSwatch() and bar.GetDrawBelowRangeSwatch()


def test_without_a_moved_cage_the_mesh_keeps_its_colour_and_no_bar_is_shown(plotter):
    example = hcvis.examples.load("figure")
    model = Model(example.cage, example.mesh, level=5)
    model.compute()
    scene = Scene(plotter, model)
    for kind in MAPS:
        model.set_view(mesh_colouring=kind)
        assert scene.mesh_colouring.values() is None
        assert not scene.painter.actors["mesh"].mapper.GetScalarVisibility()
        assert not scene.mesh_colouring.scalar_bar.GetVisibility()
    model.set_moved(example.moved_vertices)
    assert scene.mesh_colouring.scalar_bar.GetVisibility()


def test_a_mesh_of_many_faces_opens_without_its_edges_and_a_scene_keeps_its_own(tmp_path):
    from hcvis.io import read_scene, write_scene
    from hcvis.view import EDGES_UP_TO_FACES

    cage = hcvis.Cage(np.asarray(pv.Box(bounds=(-1, 1, -1, 1, -1, 1)).triangulate().points),
                      pv.Box(bounds=(-1, 1, -1, 1, -1, 1)).triangulate().regular_faces)
    small = pv.Sphere(radius=0.5, theta_resolution=20, phi_resolution=20)
    large = pv.Sphere(radius=0.5, theta_resolution=80, phi_resolution=60)
    assert small.n_cells <= EDGES_UP_TO_FACES < large.n_cells
    model = Model(cage, small, level=3)
    assert model.view.show_edges
    model.set_mesh(large)
    assert not model.view.show_edges
    model.set_view(show_edges=True)  # the user turns them back on: saved and kept
    path = tmp_path / "scene.json"
    write_scene(path, model.to_scene_file())
    assert Model.from_scene_file(read_scene(path)).view.show_edges
