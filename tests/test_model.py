"""The model: events, undo/redo of drags, view settings, compute and binding."""

from __future__ import annotations

import numpy as np
import pytest

import hcvis
from hcvis.model import EVENTS, Model, ModelEvent, ViewSettings

SQUARE = [[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0]]
TRIANGLE = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]


def _recorder(model: Model) -> list[ModelEvent]:
    seen: list[ModelEvent] = []
    for name in EVENTS:
        model.on(name, seen.append)
    return seen


def test_new_model_is_empty_and_clean():
    model = Model()
    assert model.cage is None and model.mesh is None and model.field is None
    assert model.field_stale and model.deformer is None
    assert model.view == ViewSettings()
    assert not model.dirty and not model.can_undo and not model.can_redo
    assert model.deformed_points() is None


def test_set_cage_emits_cage_and_field_and_resets_moved():
    model = Model(hcvis.Cage(SQUARE))
    model.move_vertex(1, (3.0, 0.0))
    seen = _recorder(model)
    model.set_cage(hcvis.Cage(TRIANGLE))
    assert [e.type for e in seen] == ["cage", "field"]
    assert model.moved_vertices is None
    assert model.field_stale
    # a new cage is one undo step: the old cage comes back with its moved handles
    model.undo()
    assert model.cage == hcvis.Cage(SQUARE)
    np.testing.assert_array_equal(model.moved_vertices[1], (3.0, 0.0))


def test_set_cage_clamps_selected_vertex():
    model = Model(hcvis.Cage(SQUARE))
    model.select_vertex(3)
    seen = _recorder(model)
    model.set_cage(TRIANGLE)  # an array is checked and turned into a Cage
    assert model.view.selected_vertex == 0
    assert seen[-1].type == "view" and seen[-1].changed == {"selected_vertex"}


def test_bad_cage_is_refused_and_model_unchanged():
    model = Model(hcvis.Cage(SQUARE))
    with pytest.raises(hcvis.CageError, match="cross"):
        model.set_cage([[0, 0], [1, 1], [1, 0], [0, 1]])
    assert model.cage == hcvis.Cage(SQUARE)


def test_move_vertex_outside_drag_is_one_undo_step_each():
    model = Model(hcvis.Cage(SQUARE))
    seen = _recorder(model)
    model.move_vertex(2, (3.0, 3.0))
    model.move_vertex(0, np.array([-1.0, -1.0, 0.0]))  # z = 0 of a picked point is dropped
    assert [(e.type, e.index) for e in seen] == [("moved", 2), ("moved", 0)]
    np.testing.assert_array_equal(model.moved_vertices[[0, 2]], [[-1, -1], [3, 3]])
    assert model.is_moved and model.dirty
    model.undo()
    np.testing.assert_array_equal(model.moved_vertices[0], [0.0, 0.0])
    np.testing.assert_array_equal(model.moved_vertices[2], [3.0, 3.0])
    model.undo()
    assert model.moved_vertices is None and not model.can_undo
    model.redo()
    model.redo()
    np.testing.assert_array_equal(model.moved_vertices[[0, 2]], [[-1, -1], [3, 3]])
    assert not model.can_redo


def test_a_drag_is_one_undo_step():
    model = Model(hcvis.Cage(SQUARE))
    model.begin_drag()
    assert model.dragging
    for t in np.linspace(0.0, 1.0, 7):
        model.move_vertex(1, (2.0 + t, t))
    model.end_drag()
    assert not model.dragging
    np.testing.assert_allclose(model.moved_vertices[1], [3.0, 1.0])
    model.undo()
    assert model.moved_vertices is None
    assert not model.can_undo
    model.redo()
    np.testing.assert_allclose(model.moved_vertices[1], [3.0, 1.0])


def test_a_drag_that_moves_nothing_records_nothing():
    model = Model(hcvis.Cage(SQUARE))
    model.begin_drag()
    model.end_drag()
    assert not model.can_undo


def test_new_move_after_undo_drops_redo():
    model = Model(hcvis.Cage(SQUARE))
    model.move_vertex(0, (1.0, 1.0))
    model.undo()
    assert model.can_redo
    model.move_vertex(1, (5.0, 0.0))
    assert not model.can_redo


def test_set_moved_and_reset_are_undoable():
    model = Model(hcvis.Cage(SQUARE))
    moved = np.array(SQUARE) * 2
    model.set_moved(moved)
    np.testing.assert_array_equal(model.moved_vertices, moved)
    model.reset_moved()
    assert model.moved_vertices is None
    model.undo()
    np.testing.assert_array_equal(model.moved_vertices, moved)


def test_moving_badly_says_what_is_wrong():
    model = Model(hcvis.Cage(SQUARE))
    with pytest.raises(hcvis.HcvisInputError, match="vertex 9 does not exist"):
        model.move_vertex(9, (0, 0))
    with pytest.raises(hcvis.CageError, match="2 finite numbers"):
        model.move_vertex(1, (np.nan, 0))
    with pytest.raises(hcvis.CageError, match="match"):
        model.set_moved(np.zeros((3, 2)))
    assert model.moved_vertices is None and not model.can_undo
    with pytest.raises(hcvis.HcvisInputError, match="no cage"):
        Model().move_vertex(0, (0, 0))


def test_set_view_emits_only_what_changed():
    model = Model(hcvis.Cage(SQUARE))
    seen = _recorder(model)
    model.set_view(cmap="viridis", isolines=5, show_edges=False)
    assert len(seen) == 1 and seen[0].type == "view"
    assert seen[0].changed == {"isolines", "show_edges"}
    model.set_view(isolines=5)
    assert len(seen) == 1  # nothing changed, no event
    model.select_vertex(2)
    assert seen[-1].changed == {"selected_vertex"} and model.view.selected_vertex == 2


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"cmap": "not-a-colormap"}, "unknown colour map"),
        ({"mode": "rainbow"}, "unknown view mode"),
        ({"isolines": -1}, "0 to 1000"),
        ({"isolines": [0.5, float("nan")]}, "finite"),
        ({"isolines": "many"}, "count or a list"),
        ({"selected_vertex": 4}, "vertex 4 does not exist"),
        ({"selected_vertex": 1.5}, "whole number"),
        ({"show_edges": "yes"}, "True or False"),
        ({"colour": "red"}, "unknown view setting 'colour'"),
    ],
)
def test_bad_view_settings_are_refused_whole(changes, message):
    model = Model(hcvis.Cage(SQUARE))
    before = ViewSettings(**vars(model.view))
    with pytest.raises(hcvis.HcvisInputError, match=message):
        model.set_view(**{"show_mesh": False, **changes})  # the good one is not applied
    assert model.view == before


def test_isoline_values():
    assert np.allclose(ViewSettings(isolines=3).isoline_values(), [0.25, 0.5, 0.75])
    assert ViewSettings(isolines=0).isoline_values().size == 0
    assert np.allclose(ViewSettings(isolines=[0.1, 0.9]).isoline_values(), [0.1, 0.9])


def test_off_stops_callbacks_and_unknown_event_is_refused():
    model = Model(hcvis.Cage(SQUARE))
    seen: list[ModelEvent] = []
    model.on("moved", seen.append)
    model.off("moved", seen.append)
    model.off("moved", seen.append)  # twice is fine
    model.move_vertex(0, (0.5, 0.5))
    assert seen == []
    with pytest.raises(ValueError, match="unknown model event 'drag'"):
        model.on("drag", seen.append)


def test_level_and_family_are_checked():
    model = Model(hcvis.Cage(SQUARE), level=5)
    model.level = 6
    assert model.level == 6 and model.dirty
    with pytest.raises(hcvis.HcvisInputError, match="level must be between"):
        model.level = 40
    with pytest.raises(hcvis.HcvisInputError, match="unknown coordinate family"):
        model.family = "bilinear"
    assert model.level == 6 and model.family == "harmonic"


def test_deformed_points_without_field_are_rest_points():
    import pyvista as pv

    mesh = pv.PolyData(np.array([[0.5, 0.5, 0.0], [1.5, 1.0, 0.0]]))
    model = Model(hcvis.Cage(SQUARE), mesh)
    model.move_vertex(2, (4.0, 4.0))
    np.testing.assert_array_equal(model.deformed_points(), [[0.5, 0.5], [1.5, 1.0]])


# -- with a real field (needs the 2D engine) --------------------------------------------
def test_compute_sets_a_current_field_and_emits_field():
    model = Model(hcvis.Cage(SQUARE), level=4)
    seen = _recorder(model)
    field = model.compute()
    assert model.field is field and not model.field_stale
    assert field.level == 4 and field.cage == model.cage
    assert [e.type for e in seen] == ["field"]


def test_compute_that_is_cancelled_changes_nothing():
    model = Model(hcvis.Cage(SQUARE), level=4)

    def cancel(fraction: float, stage: str) -> None:
        raise hcvis.Cancelled()

    with pytest.raises(hcvis.Cancelled):
        model.compute(progress=cancel)
    assert model.field is None and model.field_stale


def test_editing_the_cage_marks_the_field_stale():
    model = Model(hcvis.Cage(SQUARE), level=4)
    model.compute()
    model.set_cage(hcvis.Cage(np.array(SQUARE) + 0.5))
    assert model.field_stale and model.field is not None and model.deformer is None


def test_set_field_without_cage_adopts_its_cage():
    field = hcvis.harmonic_field(hcvis.Cage(TRIANGLE), level=4)
    model = Model(level=7)
    seen = _recorder(model)
    model.set_field(field)
    assert model.cage == field.cage and not model.field_stale
    assert model.level == 4
    # the level followed the field's: the menus hear it (after the field, model whole)
    assert [e.type for e in seen] == ["cage", "field", "options"]
    assert seen[-1].changed == {"level"}


def test_the_level_and_the_family_emit_options_when_they_change():
    model = Model(hcvis.Cage(SQUARE), level=4)
    seen = _recorder(model)
    model.level = 4  # the same: no news
    model.family = "harmonic"
    assert seen == []
    model.level = 5
    model.family = "mean-value"
    assert [(e.type, e.changed) for e in seen] == [("options", {"level"}), ("options", {"family"})]
    with pytest.raises(hcvis.HcvisInputError):
        model.level = 99
    assert len(seen) == 2 and model.level == 5


def test_mesh_follows_the_cage_through_the_deformer():
    import pyvista as pv

    rng = np.random.default_rng(0)
    pts = np.c_[rng.uniform(0.2, 1.8, (50, 2)), np.zeros(50)]
    model = Model(hcvis.Cage(SQUARE), pv.PolyData(pts), level=5)
    model.compute()
    assert model.deformer is not None
    # moving the cage by a linear map moves every inside point by the same map
    shift = np.array([0.3, -0.2])
    model.set_moved(np.array(SQUARE) + shift)
    np.testing.assert_allclose(model.deformed_points(), pts[:, :2] + shift, atol=1e-9)


def test_scene_file_round_trip(tmp_path):
    import pyvista as pv

    from hcvis.io import read_scene, write_scene

    mesh = pv.PolyData(np.array([[0.5, 0.5, 0.0], [1.5, 1.0, 0.0], [1.0, 1.5, 0.0]]),
                       faces=[3, 0, 1, 2])
    model = Model(hcvis.Cage(SQUARE), mesh, level=5, family="mean-value")
    model.move_vertex(2, (2.5, 2.5))
    model.set_view(selected_vertex=2, cmap="plasma", isolines=[0.2, 0.4], show_edges=False,
                   show_labels=True, mode="dominant", show_mesh=False)
    path = tmp_path / "scene.json"
    write_scene(path, model.to_scene_file())
    again = Model.from_scene_file(read_scene(path))
    assert again.cage == model.cage
    np.testing.assert_array_equal(again.moved_vertices, model.moved_vertices)
    assert again.level == 5 and again.family == "mean-value"
    assert again.view == model.view
    np.testing.assert_allclose(again.mesh.points, mesh.points)
    assert not again.dirty and not again.can_undo


def test_dirty_follows_edits_and_mark_saved():
    model = Model(hcvis.Cage(SQUARE))
    assert not model.dirty
    model.set_view(cmap="plasma")
    assert model.dirty
    model.mark_saved()
    assert not model.dirty
    model.set_view(cmap="plasma")  # no change, still clean
    assert not model.dirty
    model.move_vertex(0, (0.1, 0.1))
    assert model.dirty
    model.mark_saved()
    model.undo()
    assert model.dirty


def test_view_setting_names_match_the_scene_file_round_trip():
    # every ViewSettings field is kept by a scene file: by its own key or in "extra"
    import dataclasses

    from hcvis.io import SceneFile
    from hcvis.model import EXTRA_VIEW_FIELDS as _EXTRA_VIEW_FIELDS

    own = {f.name for f in dataclasses.fields(SceneFile)}
    for name in (f.name for f in dataclasses.fields(ViewSettings)):
        assert name in own or name in _EXTRA_VIEW_FIELDS, name


def test_a_smaller_cage_never_shows_listeners_a_vertex_it_does_not_have():
    model = Model(hcvis.Cage([[0, 0], [2, 0], [2, 1], [1, 2], [0, 1]]))
    model.select_vertex(4)
    seen = []
    model.on("cage", lambda event: seen.append(model.view.selected_vertex))
    model.set_cage(hcvis.Cage([[0, 0], [1, 0], [0, 1]]))
    assert seen == [0] and model.view.selected_vertex == 0


def test_clear_history_forgets_undo_and_redo():
    model = Model(hcvis.Cage([[0, 0], [1, 0], [0, 1]]))
    model.move_vertex(1, [2.0, 0.0])
    model.move_vertex(1, [3.0, 0.0])
    model.undo()
    assert model.can_undo and model.can_redo
    model.clear_history()
    assert not model.can_undo and not model.can_redo


def test_deformed_mesh_is_the_deformers_copy_with_the_cells_kept():
    import pyvista as pv

    mesh = pv.PolyData(np.array([[0.5, 0.5, 0.0], [1.5, 1.0, 0.0], [1.0, 1.5, 0.0]]),
                       faces=[3, 0, 1, 2])
    model = Model(hcvis.Cage(SQUARE), mesh, level=5)
    np.testing.assert_array_equal(model.deformed_mesh().points, mesh.points)  # no field yet
    model.compute()
    model.move_vertex(2, (2.5, 2.5))
    out = model.deformed_mesh()
    np.testing.assert_array_equal(out.faces, mesh.faces)
    np.testing.assert_array_equal(out.points[:, :2], model.deformed_points())
    assert np.abs(out.points[:, :2] - mesh.points[:, :2]).max() > 0.1  # it moved
    assert out is not mesh and model.mesh.points[1, 0] == 1.5  # the model's mesh is kept
    assert Model().deformed_mesh() is None


def test_disconnect_unsubscribes_a_listener_from_every_event():
    class Listener:
        def __init__(self):
            self.seen = []

        def record(self, event):
            self.seen.append(event.type)

    model = Model(hcvis.Cage(SQUARE), level=4)
    one, other = Listener(), Listener()
    for name in ("cage", "moved", "view"):
        model.on(name, one.record)
        model.on(name, other.record)
    plain = []
    model.on("moved", plain.append)
    model.move_vertex(0, (0.1, 0.1))
    assert one.seen == other.seen == ["moved"] and len(plain) == 1
    model.disconnect(one)
    model.move_vertex(0, (0.2, 0.1))
    model.set_view(cmap="plasma")
    model.set_cage(hcvis.Cage(np.asarray(SQUARE) * 2.0))
    assert one.seen == ["moved"]  # nothing more
    assert other.seen == ["moved", "moved", "view", "cage"] and len(plain) == 2
    model.disconnect(plain.append.__self__)  # a callable itself (a bound method of a list)
    model.move_vertex(0, (0.3, 0.1))
    assert len(plain) == 2
    model.disconnect(one)  # nothing left of it: no error


def test_the_default_levels_are_the_named_ones():
    """A field computed by a call or command defaults to grid.DEFAULT_LEVEL; a model, a
    scene file and the pictures to grid.INTERACTIVE_LEVEL (one home for each)."""
    import inspect

    from hcvis.cli import build_parser
    from hcvis.grid import DEFAULT_LEVEL, INTERACTIVE_LEVEL
    from hcvis.io import SceneFile

    for function in (hcvis.harmonic_field, hcvis.coordinate_field):
        assert inspect.signature(function).parameters["level"].default == DEFAULT_LEVEL
    parser = build_parser()
    assert parser.parse_args(["compute", "cage.csv", "-o", "f.vti"]).level == DEFAULT_LEVEL
    assert parser.parse_args(["demo"]).level == DEFAULT_LEVEL
    assert DEFAULT_LEVEL == 8 and INTERACTIVE_LEVEL == 7  # what the README and --help say
    assert Model().level == INTERACTIVE_LEVEL
    assert SceneFile(cage=hcvis.Cage([[0, 0], [1, 0], [0, 1]])).level == INTERACTIVE_LEVEL


def test_undoing_a_cage_change_keeps_both_fields_and_binds_nothing_again(monkeypatch):
    # Undoing a cage change threw the computed field away ("press 5"), and the window
    # bound the mesh again on the interface thread (30-50 s on a 15k character).
    import pyvista as pv

    import hcvis.model

    square = hcvis.Cage(SQUARE)
    bigger = hcvis.Cage(np.array(SQUARE) * 1.1 - 0.1)
    ring = pv.PolyData(np.c_[np.random.default_rng(3).uniform(0.2, 1.8, (30, 2)), np.zeros(30)])
    model = Model(square, ring, level=4)
    model.compute()
    first, first_binding = model.field, model.deformer
    model.set_cage(bigger)
    model.compute()
    second, second_binding = model.field, model.deformer
    bound = []
    monkeypatch.setattr(hcvis.model, "Deformer", lambda *a, **k: bound.append(a) or 1 / 0)
    model.undo()
    assert model.cage == square and model.field is first and not model.field_stale
    assert model.deformer is first_binding
    model.redo()
    assert model.cage == bigger and model.field is second and model.deformer is second_binding
    model.undo()
    assert model.field is first and model.deformer is first_binding and bound == []
