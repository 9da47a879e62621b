"""Files: cages, meshes, moved cages and scene files; every error names file and line."""

from __future__ import annotations

import json
import os

import numpy as np
import pytest
import pyvista as pv

import hcvis
import hcvis.examples
from hcvis import io

SQUARE = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [0.0, 1.0]])


def _write(path, text: str | bytes):
    mode = "wb" if isinstance(text, bytes) else "w"
    with open(path, mode) as fh:
        fh.write(text)
    return str(path)


def _leftovers(folder) -> list[str]:
    return sorted(name for name in os.listdir(folder) if name.startswith("."))


# -- reading text -----------------------------------------------------------------------
@pytest.mark.parametrize(
    "text",
    [
        "0, 0\n2, 0\n2, 1\n0, 1\n",
        "x, y\n0 0\n2 0\n2 1\n0 1\n",
        "# a square\n\n0,0   # first\n2,0\n\t2\t1\n0 ,1\n",
        "x y\n0;0\n2;0\n2;1\n0;1",
        "\ufeff0, 0\n2, 0\n2, 1\n0, 1\n",  # UTF-8 byte-order mark
    ],
)
def test_text_cage_variants(tmp_path, text):
    cage = io.read_cage(_write(tmp_path / "cage.csv", text))
    np.testing.assert_array_equal(cage.vertices, SQUARE)


def test_txt_extension_reads_the_same(tmp_path):
    cage = io.read_cage(_write(tmp_path / "cage.txt", "0 0\n2 0\n2 1\n0 1\n"))
    assert cage.n_vertices == 4


def test_bad_line_is_named(tmp_path):
    path = _write(tmp_path / "cage.csv", "x, y\n0, 0\n2, 0\na, b\n0, 1\n")
    with pytest.raises(hcvis.FileFormatError, match=r"cage\.csv line 4: expected 2 numbers, got 'a, b'"):
        io.read_cage(path)


def test_wrong_number_of_columns_is_named(tmp_path):
    path = _write(tmp_path / "cage.csv", "0, 0\n2, 0, 5\n2, 1\n")
    with pytest.raises(hcvis.FileFormatError, match=r"line 2: expected 2 numbers"):
        io.read_cage(path)


@pytest.mark.parametrize("value", ["nan", "inf", "-inf", "NaN"])
def test_non_finite_coordinate_is_named(tmp_path, value):
    path = _write(tmp_path / "cage.csv", f"0, 0\n2, 0\n2, {value}\n0, 1\n")
    with pytest.raises(hcvis.FileFormatError, match=r"line 3: coordinate is not finite"):
        io.read_cage(path)


def test_missing_file(tmp_path):
    with pytest.raises(hcvis.FileFormatError, match=r"nope\.csv: no such file"):
        io.read_cage(tmp_path / "nope.csv")


def test_folder_is_not_a_file(tmp_path):
    (tmp_path / "d.csv").mkdir()
    with pytest.raises(hcvis.FileFormatError, match="is a folder"):
        io.read_cage(tmp_path / "d.csv")


@pytest.mark.parametrize("text", ["", "# only a comment\n\n", "x, y\n"])
def test_empty_file(tmp_path, text):
    path = _write(tmp_path / "cage.csv", text)
    with pytest.raises(hcvis.FileFormatError, match="empty|no points"):
        io.read_cage(path)


@pytest.mark.parametrize("name", ["cage.csv", "cage.json", "cage.vtp", "cage.vtk", "cage.obj"])
def test_garbage_bytes(tmp_path, name):
    path = _write(tmp_path / name, bytes(range(256)) * 3)
    with pytest.raises(hcvis.FileFormatError, match=name.replace(".", r"\.")):
        io.read_cage(path)


def test_unknown_format(tmp_path):
    path = _write(tmp_path / "cage.xyz", "0 0\n1 0\n0 1\n")
    with pytest.raises(hcvis.FileFormatError, match=r"cage\.xyz: unknown format \('\.xyz'\)"):
        io.read_cage(path)


def test_invalid_cages_raise_cage_error_naming_the_file(tmp_path):
    few = _write(tmp_path / "few.csv", "0 0\n1 0\n")
    with pytest.raises(hcvis.CageError, match=r"few\.csv: a 2D cage needs at least 3 vertices"):
        io.read_cage(few)
    bow = _write(tmp_path / "bow.csv", "0 0\n1 1\n1 0\n0 1\n")
    with pytest.raises(hcvis.CageError, match=r"bow\.csv: cage edges .* cross"):
        io.read_cage(bow)


# -- JSON ---------------------------------------------------------------------------------
def test_json_cage(tmp_path):
    path = _write(tmp_path / "c.json", json.dumps({"vertices": SQUARE.tolist()}))
    np.testing.assert_array_equal(io.read_cage(path).vertices, SQUARE)


@pytest.mark.parametrize(
    "text, message",
    [
        ('{"vertices": [[0, 0], [1, 0]', r"line 1: not valid JSON"),
        ('{\n"vertices":\n [[0, 0], [1, 0], [0, 1]],\n}', r"line 4: not valid JSON"),
        ('[[0, 0], [1, 0], [0, 1]]', r'"vertices" list'),
        ('{"vertices": [[0, 0], [1, "a"], [0, 1]]}', r"vertices entry 1: expected"),
        ('{"vertices": [[0, 0], [1, NaN], [0, 1]]}', r"vertices entry 1: coordinate is not finite"),
        ('{"vertices": []}', r"non-empty list"),
    ],
)
def test_bad_json(tmp_path, text, message):
    path = _write(tmp_path / "c.json", text)
    with pytest.raises(hcvis.FileFormatError, match=message):
        io.read_cage(path)


# -- VTK ----------------------------------------------------------------------------------
@pytest.mark.parametrize("ext", [".vtp", ".vtk"])
def test_vtk_polyline_cage_round_trip(tmp_path, ext):
    cage = hcvis.Cage(SQUARE)
    path = tmp_path / f"c{ext}"
    io.write_cage(cage, path)
    assert io.read_cage(path) == cage


def test_vtk_polyline_made_of_segments(tmp_path):
    points = np.column_stack([SQUARE, np.zeros(4)])
    lines = np.array([[2, 1, 2], [2, 0, 1], [2, 3, 0], [2, 2, 3]]).ravel()
    path = str(tmp_path / "seg.vtp")
    pv.PolyData(points, lines=lines).save(path)
    np.testing.assert_array_equal(io.read_cage(path).vertices, SQUARE[[1, 2, 3, 0]])


def test_vtk_polygon_face_cage(tmp_path):
    points = np.column_stack([SQUARE, np.zeros(4)])
    path = str(tmp_path / "face.vtp")
    pv.PolyData(points, faces=[4, 0, 1, 2, 3]).save(path)
    np.testing.assert_array_equal(io.read_cage(path).vertices, SQUARE)


def test_polyline_off_the_plane_is_refused(tmp_path):
    points = np.column_stack([SQUARE, [0, 0, 1, 0]])
    path = str(tmp_path / "tilted.vtp")
    pv.PolyData(points, lines=[5, 0, 1, 2, 3, 0]).save(path)
    with pytest.raises(hcvis.FileFormatError, match="not in the z = 0 plane"):
        io.read_cage(path)


@pytest.mark.parametrize("ext", [".obj", ".ply", ".stl", ".vtp"])
def test_3d_cage_from_surface_files(tmp_path, ext):
    surface = pv.Cube().triangulate().clean()
    # VTK's OBJ writer writes vt indices past its vt records for this mesh (8 points,
    # 6 vt lines), a file the faithful reader refuses: save it without texture coords
    surface.point_data.clear()
    path = str(tmp_path / f"cube{ext}")
    surface.save(path)
    cage = io.read_cage(path)
    assert cage.dim == 3 and cage.n_vertices == 8 and len(cage.faces) == 12


def test_3d_quads_are_triangulated(tmp_path):
    path = str(tmp_path / "cube.obj")
    quads = pv.Cube().clean()  # six quads
    quads.point_data.clear()  # (VTK's OBJ writer gets its vt indices wrong after clean)
    quads.save(path)
    cage = io.read_cage(path)
    assert len(cage.faces) == 12


def test_3d_cage_json_round_trip(tmp_path):
    surface = pv.Cube().triangulate().clean()
    faces = np.asarray(surface.faces).reshape(-1, 4)[:, 1:]
    cage = hcvis.Cage(np.asarray(surface.points), faces)
    io.write_cage(cage, tmp_path / "cube.json")
    assert io.read_cage(tmp_path / "cube.json") == cage


# -- points and meshes --------------------------------------------------------------------
def test_read_points_does_not_validate_a_folded_moved_cage(tmp_path):
    path = _write(tmp_path / "moved.csv", "0 0\n1 1\n1 0\n0 1\n")  # crossing
    np.testing.assert_array_equal(io.read_points(path), [[0, 0], [1, 1], [1, 0], [0, 1]])


def test_read_points_3d_text(tmp_path):
    path = _write(tmp_path / "p.txt", "0 0 0\n1 0 0\n0 1 0.5\n")
    assert io.read_points(path).shape == (3, 3)


def test_text_mesh_is_a_closed_polygon(tmp_path):
    mesh = io.read_mesh(_write(tmp_path / "m.csv", "0 0\n1 0\n1 1\n"))
    assert isinstance(mesh, pv.PolyData)
    np.testing.assert_array_equal(mesh.lines, [4, 0, 1, 2, 0])
    np.testing.assert_array_equal(mesh.points[:, 2], 0.0)


@pytest.mark.parametrize("ext", [".vtp", ".vtk", ".vtu", ".csv", ".json", ".txt"])
def test_write_mesh_round_trip(tmp_path, ext):
    mesh = hcvis.examples.load("simple").mesh
    path = tmp_path / f"m{ext}"
    io.write_mesh(mesh, path)
    back = io.read_mesh(path)
    np.testing.assert_allclose(back.points, mesh.points, rtol=0, atol=0)
    if ext in (".vtp", ".vtk"):
        np.testing.assert_array_equal(back.faces, mesh.faces)
        np.testing.assert_array_equal(back.lines, mesh.lines)
    assert _leftovers(tmp_path) == []


def test_write_points_is_exact_and_atomic(tmp_path):
    rng = np.random.default_rng(0)
    points = rng.normal(size=(20, 2))
    for ext in (".csv", ".txt", ".json", ".vtp"):
        io.write_points(points, tmp_path / f"p{ext}")
        np.testing.assert_array_equal(io.read_points(tmp_path / f"p{ext}"), points)
    assert _leftovers(tmp_path) == []


def test_failed_write_leaves_no_file(tmp_path):
    with pytest.raises(hcvis.HcvisInputError):
        io.write_points(np.zeros((3, 4)), tmp_path / "p.csv")
    with pytest.raises(hcvis.FileFormatError, match="unknown format"):
        io.write_mesh(hcvis.examples.load("simple").mesh, tmp_path / "m.docx")
    assert os.listdir(tmp_path) == []


def test_failed_write_keeps_the_old_file(tmp_path, monkeypatch):
    path = tmp_path / "p.csv"
    io.write_points(SQUARE, path)
    before = path.read_bytes()

    def broken(points, header):
        raise RuntimeError("disk on fire")

    import hcvis._files.cage_files

    monkeypatch.setattr(hcvis._files.cage_files, "points_text", broken)  # what write_points calls
    with pytest.raises(RuntimeError):
        io.write_points(SQUARE * 2, path)
    assert path.read_bytes() == before
    assert _leftovers(tmp_path) == []


# -- scene files --------------------------------------------------------------------------
def _scene(**changes):
    example = hcvis.examples.load("simple")
    base = dict(cage=example.cage, moved_vertices=example.moved_vertices, mesh=example.mesh,
                mesh_path=None, level=6, family="harmonic", selected_vertex=3, cmap="plasma",
                isolines=[0.1, 0.5], show_edges=False, show_labels=True)
    base.update(changes)
    return io.SceneFile(**base)


def test_scene_round_trip_inline_mesh(tmp_path):
    scene = _scene()
    io.write_scene(tmp_path / "s.json", scene)
    back = io.read_scene(tmp_path / "s.json")
    assert back.cage == scene.cage
    np.testing.assert_array_equal(back.moved_vertices, scene.moved_vertices)
    np.testing.assert_array_equal(back.mesh.points, scene.mesh.points)
    np.testing.assert_array_equal(back.mesh.faces, scene.mesh.faces)
    np.testing.assert_array_equal(back.mesh.lines, scene.mesh.lines)
    assert back.mesh_path is None
    assert (back.level, back.family, back.selected_vertex, back.cmap) == (6, "harmonic", 3, "plasma")
    assert back.isolines == [0.1, 0.5] and back.show_edges is False and back.show_labels is True
    data = json.loads((tmp_path / "s.json").read_text())
    assert data["format"] == "hcvis-scene" and data["version"] == 1


def test_scene_mesh_by_relative_path(tmp_path):
    (tmp_path / "meshes").mkdir()
    mesh = hcvis.examples.load("simple").mesh
    io.write_mesh(mesh, tmp_path / "meshes" / "m.vtp")
    scene = _scene(mesh=mesh, mesh_path=str(tmp_path / "meshes" / "m.vtp"), moved_vertices=None)
    io.write_scene(tmp_path / "s.json", scene)
    assert json.loads((tmp_path / "s.json").read_text())["mesh"] == {"path": "meshes/m.vtp"}
    # the scene and its mesh move together
    os.rename(tmp_path, tmp_path.with_name(tmp_path.name + "_moved"))
    moved_folder = tmp_path.with_name(tmp_path.name + "_moved")
    back = io.read_scene(moved_folder / "s.json")
    assert back.mesh_path == "meshes/m.vtp" and back.moved_vertices is None
    np.testing.assert_array_equal(back.mesh.points, mesh.points)


def test_scene_files_in_data_read(tmp_path):
    data = os.path.join(os.path.dirname(__file__), "..", "data")
    for name in hcvis.examples.names():
        scene = io.read_scene(os.path.join(data, f"{name}.json"))
        assert scene.cage == hcvis.examples.load(name).cage
        assert scene.mesh is not None and scene.moved_vertices is not None


def test_scene_keeps_extra_settings(tmp_path):
    io.write_scene(tmp_path / "s.json", _scene(extra={"view": {"mode": "dominant"}}))
    assert io.read_scene(tmp_path / "s.json").extra == {"view": {"mode": "dominant"}}


@pytest.mark.parametrize(
    "change, message",
    [
        ({"format": "other"}, "not an hcvis scene file"),
        ({"version": 2}, "version 2 is not supported"),
        ({"level": "seven"}, "'level' has the wrong type"),
        ({"show_edges": 1}, "'show_edges' has the wrong type"),
        ({"selected_vertex": 9}, "'selected_vertex' is 9, the cage has 5"),
        ({"moved_vertices": [[0, 0], [1, 0]]}, "'moved_vertices' has 2 points"),
        ({"isolines": "many"}, "'isolines' must be a count or a list"),
        ({"mesh": {"path": "missing.vtp"}}, "its mesh cannot be read: .*no such file"),
        ({"mesh": {"points": [[0, 0]], "lines": [[0, 5]]}}, "refers to a point that does not exist"),
        ({"cage": {"vertices": [[0, 0], [1, 1], [1, 0], [0, 1]]}}, "cage edges .* cross"),
    ],
)
def test_bad_scene_files(tmp_path, change, message):
    io.write_scene(tmp_path / "s.json", _scene())
    data = json.loads((tmp_path / "s.json").read_text())
    data.update(change)
    (tmp_path / "s.json").write_text(json.dumps(data))
    with pytest.raises(hcvis.HcvisInputError, match=message):
        io.read_scene(tmp_path / "s.json")


def test_scene_never_uses_pickle():
    from pathlib import Path

    import hcvis._files.cage_files, hcvis._files.mesh_io, hcvis._files.point_files, hcvis._files.scene_file

    for module in (io, hcvis._files.point_files, hcvis._files.cage_files, hcvis._files.mesh_io, hcvis._files.scene_file):
        source = Path(module.__file__).read_text()
        assert "pickle" not in source.replace("Never pickle", ""), module.__name__
        assert "eval(" not in source, module.__name__


def test_is_scene_file(tmp_path):
    io.write_scene(tmp_path / "s.json", _scene())
    _write(tmp_path / "c.json", json.dumps({"vertices": SQUARE.tolist()}))
    assert io.is_scene_file(tmp_path / "s.json")
    assert not io.is_scene_file(tmp_path / "c.json")
    assert not io.is_scene_file(tmp_path / "none.json")


def test_scene_extra_with_numpy_values_and_a_bad_value(tmp_path):
    io.write_scene(tmp_path / "s.json", _scene(extra={"view": {"opacity": np.float64(0.5),
                                                               "ids": np.arange(3)}}))
    assert io.read_scene(tmp_path / "s.json").extra == {"view": {"opacity": 0.5, "ids": [0, 1, 2]}}
    with pytest.raises(hcvis.HcvisInputError, match="cannot be written as JSON"):
        io.write_scene(tmp_path / "t.json", _scene(extra={"view": {"thing": object()}}))
    with pytest.raises(hcvis.HcvisInputError, match="cannot be written as JSON"):
        io.write_scene(tmp_path / "t.json", _scene(isolines=[0.5, float("nan")]))
    assert not (tmp_path / "t.json").exists() and _leftovers(tmp_path) == []


def test_points_of_a_scene_file_are_its_moved_cage(tmp_path):
    scene = _scene()
    io.write_scene(tmp_path / "s.json", scene)
    np.testing.assert_array_equal(io.read_points(tmp_path / "s.json"), scene.moved_vertices)
    assert io.read_cage(tmp_path / "s.json") == scene.cage
    io.write_scene(tmp_path / "rest.json", _scene(moved_vertices=None))
    np.testing.assert_array_equal(io.read_points(tmp_path / "rest.json"), scene.cage.vertices)
