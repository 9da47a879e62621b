"""What a 3D picture must show, on a character-like model (tests/character.py).

A user brought a 15,000-vertex character and a 110-vertex cage: the picture looked down
at it from an oblique angle, the model filled a third of the frame, the slices were one
dark colour and a translucent cage hid the mesh. These tests check the camera's
direction and view-up, the model's extent on screen, the mesh's shading, the cage's
lines, where the slices cross, and the colours the rendered slices show.
"""

from __future__ import annotations

import numpy as np
import pytest
import pyvista as pv
from vtkmodules.vtkFiltersCore import vtkPolyDataNormals
from vtkmodules.vtkRenderingCore import vtkCoordinate

from character import character_cage, character_mesh, hand_vertex, raised_arm
from hcvis import HcvisInputError
from hcvis.field import LABEL_INSIDE
from hcvis.model import Model
from hcvis.scene import Scene
from hcvis.view import DEFAULT_UP, UP_AXES, ViewSettings
from hcvis.painters.scene3d import (
    MESH_OPACITY_OVER_FIELD,
    COLOUR_BAR_SHARE,
    FRAME_FILL,
    INFLUENCE_SHARE,
    SLICE_CUTOFF_SHARE,
    FRONT_VIEWS,
    front_view,
)

WIDTH, HEIGHT = 800, 600


@pytest.fixture(scope="module")
def character() -> Model:
    cage = character_cage()
    model = Model(cage, level=5)
    model.set_mesh(character_mesh())
    model.compute()
    return model


@pytest.fixture
def model(character):
    character.reset_moved()
    character.set_view(selected_vertex=hand_vertex(character.cage), up="y", isosurfaces=0)
    return character


@pytest.fixture
def plotter(make_plotter):
    return make_plotter(window_size=(WIDTH, HEIGHT))


@pytest.fixture
def draw(plotter):
    """``draw(model)``: a Scene on ``plotter``, detached after the test (the module's
    model must not keep calling painters of closed plotters)."""
    scenes = []

    def make(model: Model) -> Scene:
        scene = Scene(plotter, model)
        scenes.append(scene)
        return scene

    yield make
    for scene in scenes:
        scene.detach()


def screen_points(renderer, points: np.ndarray) -> np.ndarray:
    """(M, 2) display coordinates (pixels, origin bottom left) of world ``points``."""
    coordinate = vtkCoordinate()
    coordinate.SetCoordinateSystemToWorld()
    out = np.empty((len(points), 2))
    for k, point in enumerate(points):
        coordinate.SetValue(*point)
        out[k] = coordinate.GetComputedDoubleDisplayValue(renderer)
    return out


def drawn_points(model: Model) -> np.ndarray:
    return np.vstack([model.cage.vertices, model.current_vertices, model.deformed_points()])


@pytest.mark.parametrize("up", sorted(FRONT_VIEWS))
def test_front_view_looks_along_the_up_axis_convention(up, plotter):
    points = np.random.default_rng(0).normal(size=(200, 3)) * [1.0, 2.0, 0.5]
    front_view(plotter.renderer, points, up=up)
    camera = plotter.renderer.camera
    view_up, towards = FRONT_VIEWS[up]
    np.testing.assert_allclose(camera.direction, -np.asarray(towards), atol=1e-12)
    np.testing.assert_allclose(camera.up, view_up, atol=1e-12)
    assert not camera.parallel_projection


def test_every_up_axis_of_the_view_has_a_front_view():
    # one vocabulary: the view's up axes (and its default) are the camera's
    assert tuple(FRONT_VIEWS) == UP_AXES
    assert ViewSettings().up == DEFAULT_UP in FRONT_VIEWS


def test_the_conventions_are_the_usual_front_views():
    # OBJ/glTF: +Y up, the viewer on +Z; Z-up (Blender's front view): the viewer on -Y;
    # the screen's right is +X in both
    assert FRONT_VIEWS["y"] == ((0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
    assert FRONT_VIEWS["z"] == ((0.0, 0.0, 1.0), (0.0, -1.0, 0.0))
    for up in ("y", "z"):
        view_up, towards = FRONT_VIEWS[up]
        np.testing.assert_array_equal(np.cross(view_up, towards), [1.0, 0.0, 0.0])


def test_the_character_is_seen_from_the_front_with_y_up(model, plotter, draw):
    draw(model)
    camera = plotter.renderer.camera
    np.testing.assert_allclose(camera.direction, [0.0, 0.0, -1.0], atol=1e-12)
    np.testing.assert_allclose(camera.up, [0.0, 1.0, 0.0], atol=1e-12)
    # the camera is in front of the face (+Z side), centred on the model's box
    points = drawn_points(model)
    centre = 0.5 * (points.min(axis=0) + points.max(axis=0))
    np.testing.assert_allclose(camera.focal_point, centre, atol=1e-12)
    assert camera.position[2] > points[:, 2].max()


def test_the_up_setting_turns_the_camera_and_is_kept_in_scene_files(model, plotter, draw, tmp_path):
    from hcvis import io

    draw(model)
    model.set_view(up="z")  # the camera follows at once
    camera = plotter.renderer.camera
    np.testing.assert_allclose(camera.direction, [0.0, 1.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(camera.up, [0.0, 0.0, 1.0], atol=1e-12)
    model.set_view(isosurfaces=[0.1, 0.2])
    path = tmp_path / "scene.json"
    io.write_scene(str(path), model.to_scene_file())
    again = Model.from_scene_file(io.read_scene(str(path)))
    assert again.view.up == "z" and again.view.isosurfaces == [0.1, 0.2]
    with pytest.raises(HcvisInputError, match="x, y, z"):
        model.set_view(up="w")


@pytest.mark.parametrize("moved", [False, True])
def test_the_model_fills_the_frame_beside_the_colour_bar(model, plotter, draw, moved):
    if moved:
        model.set_moved(raised_arm(model.cage, 60.0))
    scene = draw(model)
    scene.render()
    xy = screen_points(plotter.renderer, drawn_points(model))
    usable = (1.0 - COLOUR_BAR_SHARE) * WIDTH
    # everything in the frame, left of the colour bar ...
    assert xy[:, 0].min() >= 0 and xy[:, 0].max() <= usable
    assert xy[:, 1].min() >= 0 and xy[:, 1].max() <= HEIGHT
    # ... and as large as it can be: the limiting side spans FRAME_FILL of the frame
    span = max(np.ptp(xy[:, 0]) / usable, np.ptp(xy[:, 1]) / HEIGHT)
    assert span == pytest.approx(FRAME_FILL, abs=0.03)
    # centred in the free part of the frame
    middle = 0.5 * (xy.min(axis=0) + xy.max(axis=0))
    assert abs(middle[0] - usable / 2) < 0.05 * usable
    assert abs(middle[1] - HEIGHT / 2) < 0.05 * HEIGHT


def test_the_mesh_is_opaque_and_smooth_shaded(model, plotter, draw):
    painter = draw(model).painter
    actor = painter.actors["mesh"]
    # a translucent skin (front faces) while the field inside it is shown, opaque without
    assert actor.visibility and actor.prop.opacity == MESH_OPACITY_OVER_FIELD < 1.0
    assert actor.prop.GetBackfaceCulling()
    model.set_view(show_field=False)
    try:
        assert actor.prop.opacity == 1.0 and not actor.prop.GetBackfaceCulling()
    finally:
        model.set_view(show_field=True)
    assert actor.prop.interpolation.name in ("PHONG", "GOURAUD")
    # point normals, made from the drawn (deformed) points at each draw
    source = actor.mapper.GetInputConnection(0, 0).GetProducer()
    assert isinstance(source, vtkPolyDataNormals)
    assert source.GetComputePointNormals() and source.GetInput() is painter.datasets["mesh"]
    model.set_moved(raised_arm(model.cage, 60.0))
    source.Update()
    normals = np.asarray(pv.wrap(source.GetOutput()).point_data["Normals"])
    assert len(normals) >= painter.datasets["mesh"].n_points
    # the head is a sphere: its normals point away from its (unmoved) centre
    drawn = pv.wrap(source.GetOutput())
    head = np.linalg.norm(np.asarray(drawn.points) - [0.0, 1.82, 0.0], axis=1) < 0.161
    radial = np.asarray(drawn.points)[head] - [0.0, 1.82, 0.0]
    radial /= np.linalg.norm(radial, axis=1, keepdims=True)
    cosine = np.abs(np.sum(normals[head] * radial, axis=1))
    assert head.sum() > 100 and np.median(cosine) > 0.99


def test_the_cage_is_thin_lines_and_hides_nothing(model, plotter, draw):
    painter = draw(model).painter
    cage = painter.actors["cage"]
    drawn = painter.datasets["cage"]
    assert cage.prop.line_width <= 1.0 and cage.prop.opacity == 1.0
    # lines only: no cage surface over the mesh, in any actor
    assert drawn.n_lines > 0 and drawn.GetNumberOfPolys() == 0
    for name, actor in painter.actors.items():
        dataset = painter.datasets.get(name)
        if dataset is not None and dataset.n_points == model.cage.n_vertices:
            assert dataset.GetNumberOfPolys() == 0, name


def test_a_quad_cage_is_drawn_with_its_own_edges_not_the_diagonals(plotter, draw):
    import os

    from hcvis import io

    path = os.path.join(os.path.dirname(__file__), "..", "data", "3d", "character_cage.obj")
    cage = io.read_cage(path)
    with open(path) as text:
        quads = [line.split()[1:] for line in text if line.startswith("f ")]
    file_edges = {tuple(sorted((int(a.split("/")[0]) - 1, int(b.split("/")[0]) - 1)))
                  for face in quads for a, b in zip(face, face[1:] + face[:1])}
    painter = draw(Model(cage)).painter
    lines = np.asarray(painter.datasets["cage"].lines).reshape(-1, 3)[:, 1:]
    assert {tuple(sorted(e)) for e in lines.tolist()} == file_edges
    assert len(cage.edges) > len(file_edges)  # the triangulation's diagonals are not drawn


def test_slices_cross_in_the_selected_vertex_region_and_follow_it(model, plotter, draw):
    painter = draw(model).painter
    field = model.field
    dims = tuple(field.grid.dimensions)
    labels = np.asarray(field.grid.point_data["label"]).reshape(dims, order="F")
    seen = []
    for vertex in (hand_vertex(model.cage), 0):
        model.select_vertex(vertex)
        origin = painter.slice_origin
        column = field.coordinate(vertex).reshape(dims, order="F")
        largest = column[labels == LABEL_INSIDE].max()
        k = tuple(np.round((origin - np.asarray(field.grid.origin)) / field.spacing).astype(int))
        assert labels[k] == LABEL_INSIDE and column[k] >= INFLUENCE_SHARE * largest
        # near the vertex (in the hand, in the foot), not in the middle of the body
        height = np.ptp(model.cage.vertices[:, 1])
        assert np.linalg.norm(origin - model.cage.vertices[vertex]) < 0.2 * height
        seen.append(origin)
    assert np.linalg.norm(seen[0] - seen[1]) > 1.0  # the hand, then the left foot


def colour_map_bins(pixels: np.ndarray, cmap: str, *, bins: int = 5, tolerance: int = 9):
    """How many pixels fall in each of ``bins`` equal parts of ``cmap``'s colours."""
    import matplotlib

    table = (np.asarray(matplotlib.colormaps[cmap](np.linspace(0, 1, 256)))[:, :3] * 255).astype(int)
    flat = pixels.reshape(-1, 3)
    counts = np.zeros(bins, dtype=int)
    for start in range(0, len(flat), 20000):
        chunk = flat[start : start + 20000]
        distance = np.abs(chunk[:, None, :] - table[None, :, :]).sum(axis=2)
        nearest = distance.argmin(axis=1)
        close = distance.min(axis=1) < tolerance
        np.add.at(counts, nearest[close] * bins // 256, 1)
    return counts


def test_the_rendered_slices_span_the_colour_map_and_leave_the_mesh_visible(model, plotter, draw, tmp_path):
    model.set_moved(raised_arm(model.cage))
    painter = draw(model).painter
    low, top = painter.colour_range()
    assert low == 0.0 and top < 1.0  # a local coordinate: its largest value sets the range
    plotter.render()
    pixels = np.asarray(plotter.screenshot(return_img=True))[..., :3].astype(int)
    left = pixels[:, : int((1 - COLOUR_BAR_SHARE) * WIDTH)]
    counts = colour_map_bins(left, model.view.cmap)
    # every fifth of the colour map is on the slices: not one dark colour
    assert (counts > 15).all(), counts
    # the slices show the region of influence only: the mesh's colour covers much more
    import matplotlib.colors

    mesh_rgb = np.array(matplotlib.colors.to_rgb("#d9cfbf")) * 255
    tinted = (np.abs(left - mesh_rgb).max(axis=2) < 60) & (left.std(axis=2) < 20)
    assert tinted.sum() > 3 * counts.sum()
    # points whose coordinate is under the cut-off are transparent in the slices' table
    lut = painter.actors["slices"].mapper.lookup_table
    alpha = np.asarray(lut.values)[:, 3]
    assert alpha[: int(SLICE_CUTOFF_SHARE * 256)].max() == 0 and alpha[int(0.1 * 256):].min() == 255
