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
