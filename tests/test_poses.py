"""Named poses in the model (the window's pose list and timeline) and in scene files."""

from __future__ import annotations

import json

import numpy as np
import pytest

import hcvis
import hcvis.io
from hcvis.model import Model

SQUARE = [[0, 0], [1, 0], [1, 1], [0, 1]]


@pytest.fixture
def model():
    model = Model(hcvis.Cage(SQUARE), level=4)
    return model


def _names(model):
    return [(p.name, p.time) for p in model.poses]


def test_keep_go_back_rename_delete_are_each_one_undo_step(model):
    events = []
    model.on("poses", lambda event: events.append(_names(event.model)))
    assert model.keep_pose() == 0                          # the rest cage, at 0 s
    model.move_vertex(2, (1.5, 1.5))
    assert model.keep_pose("raised", time=2.0) == 1
    model.move_vertex(2, (1.2, 0.8))
    assert model.keep_pose("half", time=1.0) == 1           # kept in time order
    assert _names(model) == [("pose 1", 0.0), ("half", 1.0), ("raised", 2.0)]
    model.go_to_pose(2)
    np.testing.assert_array_equal(model.moved_vertices[2], [1.5, 1.5])
    model.rename_pose(0, "rest")
    model.delete_pose(1)
    assert _names(model) == [("rest", 0.0), ("raised", 2.0)]
    model.undo()                                            # the delete
    assert _names(model) == [("rest", 0.0), ("half", 1.0), ("raised", 2.0)]
    model.undo()                                            # the rename
    assert model.poses[0].name == "pose 1"
    model.undo()                                            # going to the pose
    np.testing.assert_array_equal(model.moved_vertices[2], [1.2, 0.8])
    model.undo()                                            # keeping "half"
    assert _names(model) == [("pose 1", 0.0), ("raised", 2.0)]
    model.redo()
    assert _names(model) == [("pose 1", 0.0), ("half", 1.0), ("raised", 2.0)]
    assert events[-1] == _names(model)


def test_a_pose_keeps_its_own_copy_of_the_cage(model):
    model.move_vertex(1, (1.3, 0.0))
    model.keep_pose("a")
    model.move_vertex(1, (1.6, 0.0))
    np.testing.assert_array_equal(model.poses[0].vertices[1], [1.3, 0.0])
    with pytest.raises(ValueError):
        model.poses[0].vertices[0, 0] = 5.0  # read-only


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda m: m.keep_pose("pose 1"), "already a pose called"),
        (lambda m: m.keep_pose("  "), "needs a name"),
        (lambda m: m.keep_pose("x", time=0.0), "both be at 0 s"),
        (lambda m: m.keep_pose("x", time=-1), ">= 0"),
        (lambda m: m.rename_pose(5, "x"), "no pose 5"),
        (lambda m: m.keep_pose("a\nb"), "line breaks"),
    ],
)
def test_bad_pose_edits_change_nothing_and_say_why(model, call, message):
    model.keep_pose()
    before = _names(model)
    with pytest.raises(hcvis.HcvisInputError, match=message):
        call(model)
    assert _names(model) == before


def test_the_timeline_shows_the_interpolated_cage(model):
    model.keep_pose()
    model.move_vertex(2, (2.0, 2.0))
    model.keep_pose(time=4.0)
    model.show_time(1.0)
    np.testing.assert_allclose(model.moved_vertices[2], [1.25, 1.25])
    sequence = model.pose_sequence("catmull-rom")
    np.testing.assert_array_equal(sequence.times, [0.0, 4.0])


def test_poses_of_another_cage_go_with_it_and_come_back_on_undo(model):
    model.keep_pose()
    model.set_cage(hcvis.Cage([[0, 0], [1, 0], [0.5, 1]]))
    assert model.poses == ()
    model.undo()
    assert _names(model) == [("pose 1", 0.0)]


def test_a_scene_file_keeps_the_poses_and_their_times(model, tmp_path):
    model.keep_pose("rest")
    model.move_vertex(2, (1.5, 1.5))
    model.keep_pose("raised", time=2.5)
    assert model.dirty
    path = tmp_path / "scene.json"
    hcvis.io.write_scene(path, model.to_scene_file())
    model.mark_saved()
    again = Model.from_scene_file(hcvis.io.read_scene(path))
    assert _names(again) == [("rest", 0.0), ("raised", 2.5)]
    np.testing.assert_array_equal(again.poses[1].vertices, model.poses[1].vertices)
    assert not again.dirty and not again.can_undo
    again.rename_pose(1, "up")
    assert again.dirty  # a pose edit is a change to save
    again.undo()
    assert not again.dirty


@pytest.mark.parametrize(
    ("poses", "message"),
    [
        ("nope", "'poses' must be a list"),
        ([{"name": "a", "time": 0}], "must be an object with"),
        ([{"name": "a", "time": 1, "vertices": SQUARE}, {"name": "b", "time": 1, "vertices": SQUARE}],
         "after the pose before"),
        ([{"name": "a", "time": 0, "vertices": SQUARE[:3]}], "has 3 vertices"),
        ([{"name": 3, "time": 0, "vertices": SQUARE}], "'name' must be a text"),
    ],
)
def test_bad_poses_in_a_scene_file_are_one_line_errors(model, tmp_path, poses, message):
    path = tmp_path / "scene.json"
    hcvis.io.write_scene(path, model.to_scene_file())
    data = json.loads(path.read_text())
    data["poses"] = poses
    path.write_text(json.dumps(data))
    with pytest.raises(hcvis.FileFormatError, match=message) as caught:
        hcvis.io.read_scene(path)
    assert "\n" not in str(caught.value) and "scene.json" in str(caught.value)
