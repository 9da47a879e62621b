"""What a 3D picture shows (issue 20 items 3, 4, 5): vertex numbers, the field inside the
mesh, the cage's colour after a drag, the label planes; checked on the character
(tests/character.py) off screen, on the painter's datasets and in the rendered image."""

from __future__ import annotations

import numpy as np
import pytest
import pyvista as pv

from character import character_cage, character_mesh
from hcvis.model import Model
from hcvis.painters.scene3d import (
    COLORS_3D,
    LABEL_OUTSIDE_COLOUR,
    LABEL_POINT_SIZE,
    MESH_OPACITY_OVER_FIELD,
    NUMBER_FONT_SIZE,
)
from hcvis.scene import Scene


@pytest.fixture(scope="module")
def character() -> Model:
    model = Model(character_cage(), level=5)
    model.set_mesh(character_mesh())
    model.compute()
    return model


@pytest.fixture
def model(character):
    character.reset_moved()
    character.set_view(selected_vertex=0, show_vertex_numbers=False, show_field=True,
                       show_mesh=True, viewpoint="front", turn_to_selected=False,
                       show_labels=False)
    return character


@pytest.fixture
def plotter(make_plotter):
    return make_plotter(window_size=(800, 600))


def image(plotter) -> np.ndarray:
    plotter.render()
    return np.asarray(plotter.screenshot(return_img=True))[:, :, :3].astype(np.int64)


def test_vertex_numbers_label_the_vertices_facing_the_camera(model, plotter):
    scene = Scene(plotter, model)
    try:
        plain = image(plotter)
        model.set_view(show_vertex_numbers=True)
        numbered = image(plotter)
        painter = scene.painter
        labels = painter.datasets["numbers"]
        shown = [int(t) for t in labels.point_data["vertex_number"]]
        # the front of the cage (its vertices on the +Z side face the camera)
        cage = model.cage.vertices
        assert 0.3 * len(cage) < len(shown) < 0.7 * len(cage)
        # (the cage's four layers: z = +-0.24 the faces, +-0.08 the sides)
        assert np.mean(cage[shown, 2] > 0) > 0.8 and cage[shown, 2].min() > -0.1
        assert set(shown) == set(painter.visible_vertices().tolist())
        # each label sits beside its vertex, readable: text of NUMBER_FONT_SIZE points
        assert np.linalg.norm(np.asarray(labels.points) - cage[shown], axis=1).max() < 0.1
        mapper = painter.actors["numbers"].GetMapper()
        assert mapper.GetLabelTextProperty().GetFontSize() == NUMBER_FONT_SIZE >= 12
        # the picture changes (it was pixel-identical with --numbers before)
        assert (np.abs(numbered - plain).sum(axis=2) > 100).sum() > 30 * len(shown)
        # from the back, the back's vertices
        model.set_view(viewpoint="back")
        plotter.render()
        shown = [int(t) for t in painter.datasets["numbers"].point_data["vertex_number"]]
        assert np.mean(cage[shown, 2] < 0) > 0.8 and cage[shown, 2].max() < 0.1
        model.set_view(show_vertex_numbers=False)
        assert not painter.actors["numbers"].GetVisibility()
    finally:
        scene.detach()


def field_coloured(plotter) -> np.ndarray:
    """(H, W') bool: the pixels whose colour comes from the slices, left of the colour
    bar: the mesh's beige and its shades keep red >= green >= blue, the cage and the
    background are grey; the colour map's (viridis) colours, even seen through the
    skin, have more blue than green or more green than red."""
    pixels = image(plotter)[:, : int(0.85 * plotter.window_size[0])]
    r, g, b = pixels[..., 0], pixels[..., 1], pixels[..., 2]
    return (b > g + 12) | (g > r + 12)


def test_the_field_inside_the_mesh_shows_through_it(model, plotter):
    # a vertex at the torso: much of its region lies inside the mesh, under its skin
    cage = model.cage.vertices
    torso = int(np.argmin(np.linalg.norm(cage - [0.36, 1.1, 0.24], axis=1)))
    model.set_view(selected_vertex=torso)
    scene = Scene(plotter, model)
    try:
        model.set_view(show_field=False, show_cage=False)
        pixels = image(plotter)[:, : int(0.85 * plotter.window_size[0])]
        silhouette = pixels.min(axis=2) < 245  # where the mesh is drawn
        mesh = scene.painter.actors["mesh"]
        assert mesh.prop.opacity == 1.0  # nothing inside to show: opaque
        model.set_view(show_field=True)
        with_mesh = (field_coloured(plotter) & silhouette).sum()
        model.set_view(show_mesh=False)
        without_mesh = (field_coloured(plotter) & silhouette).sum()
        assert without_mesh > 1000  # the slices lie there, behind the skin
        assert with_mesh > 0.5 * without_mesh  # and most of them show through it
        assert mesh.prop.opacity == MESH_OPACITY_OVER_FIELD
    finally:
        model.set_view(show_field=True, show_mesh=True, show_cage=True)
        scene.detach()


def test_the_cage_keeps_its_colour_after_a_drag(model, plotter):
    scene = Scene(plotter, model)
    try:
        model.set_view(show_mesh=False, show_field=False)
        cage_colour = np.array(pv.Color(COLORS_3D["cage"]).int_rgb)
        before = (np.abs(image(plotter) - cage_colour).max(axis=2) < 40).sum()
        hand = int(np.argmax(model.cage.vertices[:, 0]))
        model.begin_drag()
        model.move_vertex(hand, model.cage.vertices[hand] + [0.0, 0.3, 0.0])
        model.end_drag()
        after = (np.abs(image(plotter) - cage_colour).max(axis=2) < 40).sum()
        assert after > 0.8 * before  # the unmoved edges kept the cage's colour
        # the rest cage shows the moved vertex's edges only
        rest_lines = scene.painter.datasets["rest_cage"].lines.reshape(-1, 3)[:, 1:]
        assert len(rest_lines) > 0 and np.all((rest_lines == hand).any(axis=1))
    finally:
        model.set_view(show_mesh=True, show_field=True)
        model.reset_moved()
        scene.detach()


def test_the_label_planes_are_small_light_points(model, plotter):
    scene = Scene(plotter, model)
    try:
        model.set_view(show_labels=True)
        labels = scene.painter.actors["labels"]
        assert labels.visibility and labels.prop.point_size == LABEL_POINT_SIZE <= 3
        rgb = [0.0, 0.0, 0.0]
        labels.mapper.lookup_table.GetColor(0.0, rgb)  # outside
        assert min(rgb) > 0.85
        np.testing.assert_allclose(rgb, pv.Color(LABEL_OUTSIDE_COLOUR).float_rgb, atol=1 / 255)
        # no grey sheets: hardly more pixels of the old outside grey (#b0b0b0) than
        # without the planes (the shaded mesh has a few)
        def grey() -> float:
            pixels = image(plotter)[:, : int(0.85 * 800)]
            return float((np.abs(pixels - 176).max(axis=2) < 12).mean())

        with_planes = grey()
        model.set_view(show_labels=False)
        assert with_planes < grey() + 0.005
    finally:
        model.set_view(show_labels=False)
        scene.detach()
