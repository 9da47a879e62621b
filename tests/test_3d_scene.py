"""The 3D scene (hcvis.painters.scene3d.Scene3D), drawn off screen.

Checks what the picture is made of, not only that it renders: the slices lie inside the
cage on the three planes through the slice origin, carry the selected vertex's
coordinate (the field's own values at their points), follow the selection and the
moved cage in place, the isosurface sits where the coordinate has its value, and the
rendered image shows the colour map's colours.
"""

from __future__ import annotations

import numpy as np
import pytest
import pyvista as pv

import hcvis
import hcvis.field as hcvis_labels
from hcvis import HcvisInputError
from hcvis._engine.surface import contains
from hcvis.model import Model
from hcvis.scene import Scene
from hcvis.painters.scene3d import INFLUENCE_SHARE, Scene3D

from shapes import l_prism


@pytest.fixture
def model() -> Model:
    cage = l_prism()
    mesh = pv.Box(bounds=(0.2, 1.8, 0.2, 0.8, 0.2, 0.8), level=3).triangulate()
    m = Model(cage, level=4)
    m.set_mesh(mesh)
    m.compute()
    return m


def test_scene_picks_the_3d_painter(model, plotter):
    scene = Scene(plotter, model)
    assert isinstance(scene.painter, Scene3D)
    for name in ("slices", "isolines", "cage", "handles", "selected", "mesh"):
        assert name in scene.actors
    assert "cage_edges" not in scene.actors  # the cage is its edges: no surface over the mesh
    assert scene.painter.datasets["slices"].n_points > 0
    assert scene.painter.datasets["isolines"].n_points > 0


def test_slices_are_the_fields_values_inside_the_cage(model, plotter):
    painter = Scene(plotter, model).painter
    painter.set_slice_origin([0.5, 0.5, 0.5])
    ds = painter.datasets["slices"]
    pts = np.asarray(ds.points)
    # every point on one of the three planes through the origin, inside or on the cage
    on_plane = np.isclose(pts, 0.5, atol=1e-9).any(axis=1)
    assert on_plane.all()
    assert contains(model.cage, pts, tol=1e-9).all()
    # all three planes are there
    for axis in range(3):
        assert np.isclose(pts[:, axis], 0.5).sum() > 20
    # the colours are vertex 0's coordinate (the field's values there)
    w = model.field.weights(pts)
    known = ~np.isnan(w[:, 0])
    np.testing.assert_allclose(ds.point_data["value"][known], w[known, 0], atol=1e-12)


def test_selection_changes_scalars_and_slices_follow_it(model, plotter):
    painter = Scene(plotter, model).painter
    assert painter.slices_follow_selection
    field = model.field
    dims = tuple(field.grid.dimensions)
    origins = []
    for vertex in (7, 2):
        model.select_vertex(vertex)
        origin = painter.slice_origin
        # the planes cross at a grid node inside vertex's region of influence ...
        ijk = (origin - np.asarray(field.grid.origin)) / field.spacing
        np.testing.assert_allclose(ijk, np.round(ijk), atol=1e-9)
        column = field.coordinate(vertex).reshape(dims, order="F")
        labels = np.asarray(field.grid.point_data["label"]).reshape(dims, order="F")
        largest = column[labels == hcvis_labels.LABEL_INSIDE].max()
        k = tuple(np.round(ijk).astype(int))
        assert labels[k] == hcvis_labels.LABEL_INSIDE
        assert column[k] >= INFLUENCE_SHARE * largest
        # ... at its deepest node: every neighbour is in the region too
        for axis in range(3):
            for step in (-1, 1):
                n = list(k)
                n[axis] += step
                assert column[tuple(n)] >= INFLUENCE_SHARE * largest
        # the three planes pass through it and carry vertex's coordinate
        ds = painter.datasets["slices"]
        pts = np.asarray(ds.points)
        for axis in range(3):
            assert np.isclose(pts[:, axis], origin[axis]).sum() > 20
        values = np.asarray(ds.point_data["value"])
        w = field.weights(pts)
        known = ~np.isnan(w[:, 0])
        np.testing.assert_allclose(values[known], w[known, vertex], atol=1e-12)
        assert values.max() >= INFLUENCE_SHARE * largest
        origins.append(origin)
    assert not np.allclose(origins[0], origins[1])  # they followed the selection
    # with a fixed origin, a new selection only changes scalars, in the same dataset
    painter.set_slice_origin([0.5, 0.5, 0.5])
    before = np.asarray(ds.points).copy()
    model.select_vertex(2)
    assert painter.datasets["slices"] is ds
    np.testing.assert_array_equal(np.asarray(ds.points), before)
    assert painter.actors["scalar_bar_title"].GetInput() == "vertex 2"


def test_moving_the_cage_carries_slices_and_mesh_in_place(model, plotter):
    painter = Scene(plotter, model).painter
    painter.set_slice_origin([0.5, 0.5, 0.5])
    ds = painter.datasets["slices"]
    rest = np.asarray(ds.points).copy()
    moved = model.cage.vertices.copy()
    moved[[1, 2, 7, 8]] += [0.5, 0.0, 0.3]  # stretch the x arm
    model.set_moved(moved)
    assert painter.datasets["slices"] is ds
    w = model.field.weights(rest)
    w = np.where(np.isnan(w), 0.0, w)
    got = np.asarray(ds.points)
    inside = ~np.isnan(model.field.weights(rest)[:, 0])
    np.testing.assert_allclose(got[inside], w[inside] @ moved, atol=1e-9)
    np.testing.assert_allclose(np.asarray(painter.datasets["cage"].points), moved)
    np.testing.assert_allclose(np.asarray(painter.datasets["mesh"].points), model.deformed_points(), atol=1e-12)
    assert painter.actors["rest_cage"].visibility
    model.set_view(deform_field=False)
    np.testing.assert_allclose(np.asarray(ds.points), rest)


def test_isosurfaces_sit_at_their_values_instead_of_the_slices(model, plotter):
    painter = Scene(plotter, model).painter
    model.select_vertex(0)
    model.set_view(isosurfaces=[0.2, 0.4])
    surface = painter.datasets["isosurface"]
    assert surface.n_points > 0 and painter.actors["isosurface"].visibility
    assert not painter.actors["slices"].visibility and not painter.actors["isolines"].visibility
    np.testing.assert_array_equal(painter.isosurface_values, [0.2, 0.4])
    h = np.asarray(surface.point_data["h"])
    np.testing.assert_allclose(np.unique(h), [0.2, 0.4])
    w = model.field.weights(np.asarray(surface.points))[:, 0]
    known = ~np.isnan(w)
    assert np.abs(w[known] - h[known]).max() < 0.05
    assert contains(model.cage, np.asarray(surface.points), tol=1e-6).all()
    # coloured by value through the view's colour map, on the colour range
    mapper = painter.actors["isosurface"].mapper
    assert mapper.scalar_visibility and mapper.GetArrayName() == "h"
    assert tuple(mapper.scalar_range) == painter.colour_range()
    # a count: evenly spread over the colour range
    model.set_view(isosurfaces=3)
    top = painter.colour_range()[1]
    np.testing.assert_allclose(painter.isosurface_values, [top / 4, top / 2, 3 * top / 4])
    np.testing.assert_allclose(np.unique(np.asarray(surface.point_data["h"])), painter.isosurface_values)
    # carried along by a moved cage
    moved = model.cage.vertices.copy()
    moved[[1, 2, 7, 8]] += [0.5, 0.0, 0.3]
    rest = np.asarray(surface.points).copy()
    model.set_moved(moved)
    w = model.field.weights(rest)
    inside = ~np.isnan(w[:, 0])
    np.testing.assert_allclose(np.asarray(surface.points)[inside], w[inside] @ moved, atol=1e-9)
    model.set_view(isosurfaces=0)
    assert surface.n_points == 0 and painter.actors["slices"].visibility
    with pytest.raises(HcvisInputError, match="between 0 and 1"):
        model.set_view(isosurfaces=[1.5])
    with pytest.raises(HcvisInputError, match="0 to 100"):
        model.set_view(isosurfaces=101)


def test_modes_and_bad_origin(model, plotter):
    painter = Scene(plotter, model).painter
    model.set_view(mode="dominant")
    values = np.asarray(painter.datasets["slices"].point_data["value"])
    assert values.min() >= 0 and values.max() <= model.cage.n_vertices - 1
    assert np.allclose(values, np.round(values))
    # drawn per triangle (no blended categories along region borders)
    cells = np.asarray(painter.datasets["slices"].cell_data["dominant"])
    assert cells.size == painter.datasets["slices"].n_cells and np.allclose(cells, np.round(cells))
    assert painter.actors["slices"].mapper.GetScalarModeAsString() == "UseCellFieldData"
    assert painter.datasets["isolines"].n_points == 0
    model.set_view(mode="pou-error")
    assert np.asarray(painter.datasets["slices"].point_data["value"]).max() < -8
    with pytest.raises(HcvisInputError, match="three"):
        painter.set_slice_origin([1, 2])


def test_picture_shows_the_colour_map(model, plotter, tmp_path):
    scene = Scene(plotter, model)
    model.select_vertex(7)
    path = tmp_path / "scene.png"
    scene.screenshot(path)
    import matplotlib.image

    img = (matplotlib.image.imread(path)[..., :3] * 255).astype(int)
    # viridis's bright yellow (its 1 end, at the selected vertex) and its dark purple
    yellowish = (img[..., 0] > 180) & (img[..., 1] > 180) & (img[..., 2] < 90)
    purple = (img[..., 0] > 50) & (img[..., 0] < 90) & (img[..., 1] < 40) & (img[..., 2] > 70)
    assert yellowish.sum() > 3 and purple.sum() > 100
    assert (img.std(axis=2) > 10).mean() > 0.05  # coloured pixels, not a blank picture


def test_detach_removes_every_actor(model, plotter):
    scene = Scene(plotter, model)
    n_before = len(plotter.renderer.actors)
    scene.detach()
    assert len(plotter.renderer.actors) < n_before
    model.select_vertex(3)  # no error: the painter no longer listens


def test_a_model_without_a_field_draws_the_cage_only(plotter):
    model = Model(l_prism(), level=4)
    scene = Scene(plotter, model)
    assert not scene.actors["slices"].visibility
    assert scene.actors["cage"].visibility
    scene.render()


def test_plane_widgets_move_the_slices(model, plotter):
    painter = Scene(plotter, model).painter
    painter.set_slice_origin([0.5, 0.5, 0.5])
    widgets = painter.enable_slice_widgets()
    assert len(widgets) == 3
    # drag the x widget to x = 1.5 (what a release after a drag does)
    widgets[0].SetOrigin(1.5, 0.5, 0.5)
    widgets[0].InvokeEvent("EndInteractionEvent")
    np.testing.assert_allclose(painter.slice_origin, [1.5, 0.5, 0.5])
    pts = np.asarray(painter.datasets["slices"].points)
    assert np.isclose(pts[:, 0], 1.5).sum() > 20
    # the other widgets follow a new origin
    painter.set_slice_origin([0.4, 0.6, 0.3])
    np.testing.assert_allclose(widgets[2].GetOrigin(), [0.4, 0.6, 0.3])
    painter.detach()
    assert not widgets[0].GetEnabled()


def test_labels_show_the_grid_nodes_of_the_slice_planes(model, plotter):
    painter = Scene(plotter, model).painter
    painter.set_slice_origin([0.5, 0.5, 0.5])
    assert not painter.actors["labels"].visibility
    model.set_view(show_labels=True)
    assert painter.actors["labels"].visibility
    cloud = painter.datasets["labels"]
    labels = np.asarray(cloud.point_data["label"])
    assert set(np.unique(labels)) == {hcvis_labels.LABEL_OUTSIDE, hcvis_labels.LABEL_BOUNDARY, hcvis_labels.LABEL_INSIDE}
    pts = np.asarray(cloud.points)
    inside = labels == hcvis_labels.LABEL_INSIDE
    assert contains(model.cage, pts[inside]).all()
    assert not contains(model.cage, pts[labels == hcvis_labels.LABEL_OUTSIDE]).any()


def test_a_volume_mesh_is_drawn_by_its_surface_and_follows(plotter):
    cage = l_prism()
    grid = pv.ImageData(dimensions=(6, 4, 4), spacing=(0.25, 0.22, 0.22), origin=(0.2, 0.15, 0.15))
    volume = grid.cast_to_unstructured_grid()
    model = Model(cage, level=4)
    model.set_mesh(volume)
    model.compute()
    painter = Scene(plotter, model).painter
    surface = painter.datasets["mesh"]
    assert 0 < surface.n_points < volume.n_points  # interior points are not drawn
    moved = cage.vertices.copy()
    moved[[1, 2, 7, 8]] += [0.4, 0.0, 0.0]
    model.set_moved(moved)
    ids = painter._mesh_point_ids
    np.testing.assert_allclose(np.asarray(surface.points), model.deformed_points()[ids], atol=1e-12)
    assert np.abs(np.asarray(surface.points) - np.asarray(volume.points)[ids]).max() > 0.05


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_a_drag_writes_the_deformed_points_into_the_drawn_mesh(model, plotter, dtype):
    """The deformer writes straight into the drawn points array (float64 whatever the
    mesh's own type), and every drag step shows what a fresh deformer gives."""
    mesh = model.mesh.copy()
    mesh.points = np.asarray(mesh.points, dtype=dtype)
    model.set_mesh(mesh)
    painter = Scene(plotter, model).painter
    drawn = painter.datasets["mesh"]
    assert drawn.points.dtype == np.float64
    start = model.cage.vertices[1].copy()
    model.begin_drag()
    for k in range(1, 6):
        model.move_vertex(1, start + [0.05 * k, 0.02 * k, 0.0])
        fresh = hcvis.Deformer(model.field, mesh).deform(model.current_vertices)
        np.testing.assert_allclose(np.asarray(drawn.points), fresh, rtol=0, atol=1e-12)
    model.end_drag()
    assert painter.datasets["mesh"] is drawn


def test_slices_follow_a_long_drag_as_a_fresh_product(model, plotter):
    """The slices follow a drag from their last points (no BLAS call a step); after more
    steps than the refresh interval they still equal weights @ cage."""
    painter = Scene(plotter, model).painter
    painter.set_slice_origin([0.5, 0.5, 0.5])
    ds = painter.datasets["slices"]
    start = model.cage.vertices[2].copy()
    model.begin_drag()
    for k in range(1, 80):
        model.move_vertex(2, start + 0.004 * k * np.array([1.0, 0.5, -0.3]))
        if k in (1, 63, 64, 65, 79):
            expected = painter._slice_weights @ np.asarray(model.current_vertices)
            np.testing.assert_allclose(np.asarray(ds.points), expected, rtol=0, atol=1e-12)
    model.end_drag()


def _ink(image, background=(255, 255, 255)):
    """(H, W) bool: pixels that are not the background."""
    return np.abs(image[:, :, :3].astype(int) - np.array(background)).sum(axis=2) > 30


def test_a_3d_mesh_with_no_cage_is_drawn_from_the_front_until_a_cage_comes(plotter):
    # The main window drew nothing for a mesh opened before its cage (the painter was
    # chosen from the cage alone); now the mesh alone is drawn as the 3D scene draws it.
    from character import character_cage, character_mesh

    from hcvis.painters.mesh_alone import MeshAlone

    model = Model()
    scene = Scene(plotter, model)
    assert scene.painter is None
    mesh = character_mesh()
    model.set_mesh(mesh)
    painter = scene.painter
    assert isinstance(painter, MeshAlone) and painter.dim == 3
    assert painter.datasets["mesh"].n_points == mesh.n_points
    camera = plotter.renderer.camera
    np.testing.assert_allclose(camera.direction, [0.0, 0.0, -1.0], atol=1e-12)  # up y: front
    np.testing.assert_allclose(camera.up, [0.0, 1.0, 0.0], atol=1e-12)
    image = plotter.screenshot(return_img=True)
    ink = _ink(image)
    rows, cols = np.nonzero(ink)
    # the figure (2 units tall, 1.6 wide) fills most of the frame's height, centred
    assert rows.max() - rows.min() > 0.8 * image.shape[0]
    assert abs(0.5 * (cols.min() + cols.max()) - image.shape[1] / 2) < 0.05 * image.shape[1]
    # shaded: a range of greys-browns, not one flat colour
    assert len(np.unique(image[ink][:, :3] // 8, axis=0)) > 20
    model.set_view(show_mesh=False)
    plotter.render()
    assert not _ink(plotter.screenshot(return_img=True)).any()
    model.set_view(show_mesh=True)
    model.set_cage(character_cage())  # the cage's painter takes over, the lone mesh goes
    assert isinstance(scene.painter, Scene3D)
    assert not painter.actors and painter.datasets["mesh"] is not scene.painter.datasets["mesh"]
    model.undo()  # no cage again: the mesh alone once more
    assert isinstance(scene.painter, MeshAlone)
    model.set_mesh(None)
    assert scene.painter is None
    scene.detach()
    assert len(plotter.renderer.actors) == 0


def test_a_flat_mesh_with_no_cage_is_drawn_from_above(plotter):
    from hcvis.painters.mesh_alone import MeshAlone

    model = Model()
    scene = Scene(plotter, model)
    model.set_mesh(pv.Plane(i_size=2.0, j_size=1.0, i_resolution=8, j_resolution=4).triangulate())
    assert isinstance(scene.painter, MeshAlone) and scene.painter.dim == 2
    camera = plotter.renderer.camera
    assert camera.parallel_projection
    np.testing.assert_allclose(camera.direction, [0.0, 0.0, -1.0], atol=1e-12)
    ink = _ink(plotter.screenshot(return_img=True))
    rows, cols = np.nonzero(ink)
    # the 2 x 1 plane seen straight down (framed as the 2D painter frames): centred,
    # its sides in the ratio 2 : 1, well inside the 400 x 300 frame
    width, height = cols.max() - cols.min() + 1, rows.max() - rows.min() + 1
    assert 0.4 * 400 < width < 0.95 * 400
    assert abs(width / height - 2.0) < 0.05
    assert abs(0.5 * (cols.min() + cols.max()) - 200) < 4 and abs(0.5 * (rows.min() + rows.max()) - 150) < 4


def test_slice_points_at_grid_nodes_read_the_stored_rows_with_the_same_values(monkeypatch):
    # Selecting a vertex re-cuts the slices and reads every coordinate at their points;
    # most points are grid nodes, whose rows are now read from the store, not evaluated.
    from character import character_cage

    from hcvis.painters import slices3d

    model = Model(character_cage(), level=5)
    model.compute()
    field = model.field
    origin, _ = slices3d.region_of_influence(field, 40)
    points = np.array(slices3d.cut_slices(field, origin).points, dtype=np.float64)
    expected = slices3d.weights_up_to_the_cage(field, points)
    evaluated = []
    weights = type(field).weights
    monkeypatch.setattr(type(field), "weights",
                        lambda self, p: evaluated.append(len(p)) or weights(self, p))
    got = slices3d.slice_weights(field, points)
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-14)
    assert not np.isnan(got).any()
    assert len(points) - sum(evaluated) > 0.25 * len(points)  # rows read from the store
