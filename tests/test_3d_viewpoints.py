"""Any viewpoint in 3D (issue 20 item 2): presets, azimuth and elevation, kept in scene
files, and the camera turning to the selected vertex's side.

A user could only look at a character from the front by its up axis (an armadillo whose
front faces -Z was always seen from its back). Checked on the camera of an off-screen
plotter, on the picture (the model fills the frame from every viewpoint) and through
scene files.
"""

from __future__ import annotations

import numpy as np
import pytest

from character import character_cage, character_mesh
from hcvis import HcvisInputError
from hcvis.model import Model
from hcvis.painters.camera3d import THREE_QUARTER, view_direction
from hcvis.scene import Scene
from hcvis.view import VIEWPOINTS

# (viewpoint, up axis) -> the direction from the model to the camera, the camera's up
EXPECTED = {
    ("front", "y"): ((0, 0, 1), (0, 1, 0)),
    ("back", "y"): ((0, 0, -1), (0, 1, 0)),
    ("right", "y"): ((1, 0, 0), (0, 1, 0)),
    ("left", "y"): ((-1, 0, 0), (0, 1, 0)),
    ("top", "y"): ((0, 1, 0), (0, 0, -1)),
    ("bottom", "y"): ((0, -1, 0), (0, 0, 1)),
    # Blender's Z-up front view looks from -Y; its right view from +X, its top from +Z
    ("front", "z"): ((0, -1, 0), (0, 0, 1)),
    ("right", "z"): ((1, 0, 0), (0, 0, 1)),
    ("top", "z"): ((0, 0, 1), (0, 1, 0)),
}


@pytest.fixture(scope="module")
def character() -> Model:
    model = Model(character_cage(), level=4)
    model.set_mesh(character_mesh())
    model.compute()
    return model


@pytest.fixture
def model(character):
    character.reset_moved()
    character.set_view(viewpoint="front", azimuth=0.0, elevation=0.0, up="y",
                       selected_vertex=0, turn_to_selected=True)
    return character


def camera_direction(plotter) -> tuple[np.ndarray, np.ndarray]:
    camera = plotter.renderer.camera
    towards = np.asarray(camera.position) - np.asarray(camera.focal_point)
    return towards / np.linalg.norm(towards), np.asarray(camera.up)


@pytest.mark.parametrize(("viewpoint", "up"), sorted(EXPECTED))
def test_each_viewpoint_looks_from_its_side_as_blender_names_it(viewpoint, up):
    towards, view_up = view_direction(up, viewpoint)
    expected_towards, expected_up = EXPECTED[(viewpoint, up)]
    np.testing.assert_allclose(towards, expected_towards, atol=1e-12)
    np.testing.assert_allclose(view_up, expected_up, atol=1e-12)


def test_azimuth_turns_right_and_elevation_raises_the_camera_and_three_quarter_is_both():
    towards, up = view_direction("y", "front", azimuth=90.0)
    np.testing.assert_allclose(towards, [1, 0, 0], atol=1e-12)
    towards, up = view_direction("y", "front", elevation=90.0)
    np.testing.assert_allclose(towards, [0, 1, 0], atol=1e-12)
    np.testing.assert_allclose(up, [0, 0, -1], atol=1e-12)
    towards, up = view_direction("y", "three-quarter")
    azimuth, elevation = np.radians(THREE_QUARTER)
    np.testing.assert_allclose(towards, [np.cos(elevation) * np.sin(azimuth), np.sin(elevation),
                                         np.cos(elevation) * np.cos(azimuth)], atol=1e-12)
    assert abs(towards @ up) < 1e-12 and up[1] > 0.8


@pytest.mark.parametrize("viewpoint", VIEWPOINTS)
def test_the_scene_looks_from_the_views_viewpoint_and_fills_the_frame(model, make_plotter, viewpoint):
    plotter = make_plotter(window_size=(640, 480))
    model.set_view(viewpoint=viewpoint, azimuth=20.0, elevation=-10.0)
    scene = Scene(plotter, model)
    try:
        towards, view_up = camera_direction(plotter)
        expected_towards, expected_up = view_direction("y", viewpoint, azimuth=20.0, elevation=-10.0)
        np.testing.assert_allclose(towards, expected_towards, atol=1e-9)
        np.testing.assert_allclose(view_up, expected_up, atol=1e-9)
        ink = np.asarray(plotter.screenshot(return_img=True))[:, :, :3].min(axis=2) < 200
        rows, cols = np.nonzero(ink[:, : int(0.85 * 640)])
        # the model spans most of the frame's height or of its width left of the bar
        assert (rows.max() - rows.min()) > 0.7 * 480 or (cols.max() - cols.min()) > 0.6 * 640
    finally:
        scene.detach()


def test_a_change_of_viewpoint_turns_the_camera_and_scene_files_keep_it(model, plotter, tmp_path):
    from hcvis.io import read_scene, write_scene

    scene = Scene(plotter, model)
    try:
        model.set_view(viewpoint="back", azimuth=-30.0, elevation=15.0)
        np.testing.assert_allclose(camera_direction(plotter)[0],
                                   view_direction("y", "back", azimuth=-30.0, elevation=15.0)[0],
                                   atol=1e-9)
    finally:
        scene.detach()
    path = tmp_path / "scene.json"
    write_scene(path, model.to_scene_file())
    again = Model.from_scene_file(read_scene(path))
    assert (again.view.viewpoint, again.view.azimuth, again.view.elevation) == ("back", -30.0, 15.0)


def test_bad_viewpoints_and_angles_are_refused(model):
    for setting, match in (({"viewpoint": "side"}, "unknown viewpoint"),
                           ({"elevation": 95}, "elevation is -90 to 90"),
                           ({"azimuth": float("nan")}, "finite"),
                           ({"azimuth": "left"}, "number of degrees")):
        with pytest.raises(HcvisInputError, match=match):
            model.set_view(**setting)
    model.set_view(azimuth=370.0)
    assert model.view.azimuth == 10.0


def test_selecting_a_vertex_turns_the_camera_to_its_side_keeping_the_up_axis(model, plotter):
    cage = model.cage.vertices
    scene = Scene(plotter, model)
    try:
        centre = 0.5 * (cage.min(axis=0) + cage.max(axis=0))
        # a vertex at the back of the character (-Z), and one on its right hand (+X)
        back = int(np.argmin(cage[:, 2] - 0.01 * np.abs(cage[:, 0])))
        hand = int(np.argmax(cage[:, 0]))
        for index in (back, hand):
            model.select_vertex(index)
            towards, view_up = camera_direction(plotter)
            side = cage[index] - centre
            side[1] = 0.0
            assert towards @ (side / np.linalg.norm(side)) > 0.999  # faces the viewer
            assert abs(towards[1]) < 1e-9  # the height kept (the front has none)
            np.testing.assert_allclose(view_up, [0, 1, 0], atol=1e-9)
        model.set_view(turn_to_selected=False)
        before = camera_direction(plotter)[0]
        model.select_vertex(back)
        np.testing.assert_allclose(camera_direction(plotter)[0], before, atol=1e-12)
    finally:
        scene.detach()
