"""Faithful reading and writing of mesh files (issue #10 items 1, 2 and 6).

A file's vertices are its vertex records in file order and count; faces come back in
order; OBJ ``vt``/``vn`` records and face corners survive a read, a deformation and a
write; STL merges corners by exact position and says so.
"""

from __future__ import annotations

import struct

import numpy as np
import pytest
import pyvista as pv

import hcvis
from hcvis import io
from hcvis._files.mesh_files import fan_triangles, polygon_cells
from obj_samples import BLENDER_CUBE, RELATIVE_CUBE

CUBE_FACES = [[0, 4, 6, 2], [3, 2, 6, 7], [7, 6, 4, 5], [5, 1, 3, 7], [1, 0, 2, 3], [5, 4, 0, 1]]
CUBE_POINTS = np.array(
    [[1, 1, -1], [1, -1, -1], [1, 1, 1], [1, -1, 1], [-1, 1, -1], [-1, -1, -1], [-1, 1, 1], [-1, -1, 1]],
    dtype=float,
)


def _write(path, text: str, newline: str = "\n"):
    path.write_bytes(text.replace("\n", newline).encode())
    return path


def _faces(mesh) -> list[list[int]]:
    offsets, corners = polygon_cells(mesh)
    return [corners[a:b].tolist() for a, b in zip(offsets[:-1], offsets[1:])]


# ---------------------------------------------------------------------------------------
# OBJ reading
# ---------------------------------------------------------------------------------------
def test_uv_seamed_obj_keeps_its_8_vertices_and_6_quads(tmp_path):
    mesh = io.read_mesh(_write(tmp_path / "cube.obj", BLENDER_CUBE))
    assert mesh.n_points == 8 and mesh.n_cells == 6  # not 24 corners, no vertex cells
    np.testing.assert_array_equal(mesh.points, CUBE_POINTS)
    assert _faces(mesh) == CUBE_FACES


def test_uv_seamed_obj_is_a_closed_cage_of_12_fan_triangles(tmp_path):
    cage = io.read_cage(_write(tmp_path / "cube.obj", BLENDER_CUBE))
    assert cage.n_vertices == 8 and len(cage.faces) == 12
    np.testing.assert_array_equal(cage.vertices, CUBE_POINTS)


@pytest.mark.parametrize("newline", ["\n", "\r\n"])
def test_relative_indices_crlf_groups_and_comments(tmp_path, newline):
    mesh = io.read_mesh(_write(tmp_path / "rel.obj", RELATIVE_CUBE.replace("\r\n", "\n"), newline))
    np.testing.assert_array_equal(mesh.points, CUBE_POINTS)
    assert _faces(mesh) == CUBE_FACES


def test_ngons_and_corner_forms(tmp_path):
    text = "v 0 0 0\nv 1 0 0\nv 2 1 0\nv 1 2 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//1 4//1 5//1\n"
    mesh = io.read_mesh(_write(tmp_path / "pent.obj", text))
    assert _faces(mesh) == [[0, 1, 2, 3, 4]]
    np.testing.assert_array_equal(mesh.point_data["Normals"], np.tile([0, 0, 1.0], (5, 1)))
    offsets, corners = polygon_cells(mesh)
    np.testing.assert_array_equal(fan_triangles(offsets, corners), [[0, 1, 2], [0, 2, 3], [0, 3, 4]])


def test_uvs_become_point_data_when_there_are_no_seams(tmp_path):
    text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n"
    mesh = io.read_mesh(_write(tmp_path / "tri.obj", text))
    np.testing.assert_array_equal(mesh.active_texture_coordinates, [[0, 0], [1, 0], [0, 1]])
    seamed = io.read_mesh(_write(tmp_path / "cube.obj", BLENDER_CUBE))
    assert seamed.active_texture_coordinates is None  # 14 vt on 8 vertices: per corner only


@pytest.mark.parametrize(
    ("body", "message"),
    [
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n", "line 4: vertex index 4 refers to no record"),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", "line 4: vertex index 0"),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf -1 -2 -4\n", "line 4: vertex index -4"),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 1e30\n", "line 4"),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 " + "9" * 400 + "\n", "line 4"),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\n", "line 4: a face needs at least 3 corners"),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/1 3\n", "line 5: its face corners are not all of one form"),
        ("v 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "line 1: a 'v' record needs 3"),
        ("v 0 0 zero\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "line 1: 'v' holds something that is not a number"),
        ("v 0 0 nan\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "line 1: 'v' coordinate is not finite"),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/2 3/1\n", "line 5: texture index 2 refers to no record"),
        ("o nothing\n", "holds no vertex"),
    ],
)
def test_bad_obj_records_name_the_line(tmp_path, body, message):
    with pytest.raises(hcvis.FileFormatError, match=message) as info:
        io.read_mesh(_write(tmp_path / "bad.obj", body))
    assert "\n" not in str(info.value) and len(str(info.value)) < 300


# ---------------------------------------------------------------------------------------
# other formats
# ---------------------------------------------------------------------------------------
def _tri_corners():
    points = CUBE_POINTS
    tris = fan_triangles(np.arange(0, 25, 4), np.array(CUBE_FACES).ravel())
    return points[tris]  # (12, 3, 3)


def test_binary_stl_merges_corners_by_exact_position_and_says_so(tmp_path):
    corners = _tri_corners()
    data = b"\0" * 80 + struct.pack("<I", len(corners))
    for tri in corners:
        data += struct.pack("<3f", 0, 0, 0) + tri.astype("<f4").tobytes() + b"\0\0"
    (tmp_path / "cube.stl").write_bytes(data)
    mesh = io.read_mesh(tmp_path / "cube.stl")
    assert mesh.n_points == 8 and mesh.n_cells == 12
    # vertices numbered by their first corner, faces in facet order
    first = corners.reshape(-1, 3)[[0, 1, 2]]
    np.testing.assert_array_equal(mesh.points[:3], first)
    np.testing.assert_array_equal(mesh.points[np.array(_faces(mesh))], corners)
    assert "36 facet corners" in io.read_note(mesh) and "8 vertices" in io.read_note(mesh)


def test_ascii_stl_reads_like_binary(tmp_path):
    lines = ["solid cube"]
    for tri in _tri_corners():
        lines += ["facet normal 0 0 0", " outer loop"]
        lines += [f"  vertex {float(x)!r} {float(y)!r} {float(z)!r}" for x, y, z in tri]
        lines += [" endloop", "endfacet"]
    (tmp_path / "cube.stl").write_text("\n".join(lines + ["endsolid cube"]) + "\n")
    cage = io.read_cage(tmp_path / "cube.stl")
    assert cage.n_vertices == 8 and len(cage.faces) == 12


@pytest.mark.parametrize("binary", [False, True])
def test_ply_keeps_vertex_order_faces_and_properties(tmp_path, binary):
    from plyfile import PlyData, PlyElement

    vertex = np.array(
        [tuple(p) + (k / 10.0,) for k, p in enumerate(CUBE_POINTS)],
        dtype=[("x", "f8"), ("y", "f8"), ("z", "f8"), ("quality", "f4")],
    )
    face = np.array([(f,) for f in CUBE_FACES], dtype=[("vertex_indices", "i4", (4,))])
    PlyData([PlyElement.describe(vertex, "vertex"), PlyElement.describe(face, "face")],
            text=not binary).write(str(tmp_path / "cube.ply"))
    mesh = io.read_mesh(tmp_path / "cube.ply")
    np.testing.assert_array_equal(mesh.points, CUBE_POINTS)
    assert _faces(mesh) == CUBE_FACES
    np.testing.assert_allclose(mesh.point_data["quality"], np.arange(8) / 10.0, rtol=1e-6)


def test_off_reads_vertices_and_polygons_in_order(tmp_path):
    text = "OFF\n# a cube\n8 6 12\n" + "\n".join(" ".join(map(str, p)) for p in CUBE_POINTS)
    text += "\n" + "\n".join("4 " + " ".join(map(str, f)) for f in CUBE_FACES) + "\n"
    mesh = io.read_mesh(_write(tmp_path / "cube.off", text))
    np.testing.assert_array_equal(mesh.points, CUBE_POINTS)
    assert _faces(mesh) == CUBE_FACES
    io.write_mesh(mesh, tmp_path / "again.off")
    again = io.read_mesh(tmp_path / "again.off")
    np.testing.assert_array_equal(again.points, CUBE_POINTS)
    assert _faces(again) == CUBE_FACES


def test_vtu_cage_keeps_the_file_vertex_order(tmp_path):
    cells = np.array([[4, *f] for f in CUBE_FACES]).ravel()
    grid = pv.UnstructuredGrid(cells, np.full(6, pv.CellType.QUAD), CUBE_POINTS)
    grid.save(tmp_path / "cube.vtu")
    cage = io.read_cage(tmp_path / "cube.vtu")
    np.testing.assert_array_equal(cage.vertices, CUBE_POINTS)


# ---------------------------------------------------------------------------------------
# moved cages
# ---------------------------------------------------------------------------------------
def test_moved_quad_cage_matches_vertex_for_vertex(tmp_path):
    cage = io.read_cage(_write(tmp_path / "cube.obj", BLENDER_CUBE))
    posed = BLENDER_CUBE.replace("v 1.000000 1.000000 1.000000", "v 1.5 1.2 1.1")
    moved = io.read_moved_cage(_write(tmp_path / "posed.obj", posed), cage)
    expected = CUBE_POINTS.copy()
    expected[2] = [1.5, 1.2, 1.1]
    np.testing.assert_array_equal(moved, expected)


def test_moved_cage_with_other_count_or_faces_is_refused(tmp_path):
    cage = io.read_cage(_write(tmp_path / "cube.obj", BLENDER_CUBE))
    fewer = "\n".join(ln for ln in BLENDER_CUBE.splitlines() if not ln.startswith("f ")) + "\n"
    fewer = fewer.replace("v -1.000000 -1.000000 1.000000\n", "")
    with pytest.raises(hcvis.CageError, match="7 vertices .* the rest cage 8"):
        io.read_moved_cage(_write(tmp_path / "fewer.obj", fewer), cage)
    other = BLENDER_CUBE.replace("f 1/1/1 5/2/1 7/3/1 3/4/1", "f 1/1/1 3/4/1 7/3/1 5/2/1").replace(
        "f 4/5/2 3/4/2 7/6/2 8/7/2", "f 4/5/2 5/4/2 7/6/2 8/7/2")
    with pytest.raises(hcvis.CageError, match="faces are not the rest cage's"):
        io.read_moved_cage(_write(tmp_path / "other.obj", other), cage)


# ---------------------------------------------------------------------------------------
# writing
# ---------------------------------------------------------------------------------------
def _posed_cube(tmp_path, moved_points):
    mesh = io.read_mesh(_write(tmp_path / "cube.obj", BLENDER_CUBE))
    posed = mesh.copy(deep=True)
    posed.points = moved_points
    io.write_mesh(posed, tmp_path / "posed.obj")
    return (tmp_path / "posed.obj").read_text()


def test_posed_obj_keeps_every_record_but_v_and_vn(tmp_path):
    stretch = CUBE_POINTS * [2.0, 1.0, 1.0]
    text = _posed_cube(tmp_path, stretch)
    old, new = BLENDER_CUBE.splitlines(), text.splitlines()
    assert len(old) == len(new)
    for a, b in zip(old, new):
        if a.startswith("v "):
            assert b.startswith("v ")
        elif a.startswith("vn "):
            assert b.startswith("vn ")
        else:
            assert a == b  # comments, mtllib, o, vt, s, usemtl, f corners
    back = io.read_mesh(tmp_path / "posed.obj")
    np.testing.assert_array_equal(back.points, stretch)
    assert _faces(back) == CUBE_FACES


def test_posed_obj_normals_are_recomputed_per_record(tmp_path):
    # shear the cube: the +y face tilts; its vn record (1, shared by that face only) follows
    shear = CUBE_POINTS.copy()
    shear[:, 1] += 0.5 * shear[:, 0]
    text = _posed_cube(tmp_path, shear)
    vn = np.array([[float(t) for t in ln.split()[1:]] for ln in text.splitlines() if ln.startswith("vn ")])
    expected = np.array([-0.5, 1.0, 0.0]) / np.sqrt(1.25)
    np.testing.assert_allclose(vn[0], expected, atol=1e-15)
    np.testing.assert_allclose(np.linalg.norm(vn, axis=1), 1.0, atol=1e-15)


def test_crlf_and_trailing_comments_survive_writing(tmp_path):
    (tmp_path / "rel.obj").write_bytes(RELATIVE_CUBE.encode())
    mesh = io.read_mesh(tmp_path / "rel.obj")
    io.write_mesh(mesh, tmp_path / "out.obj")
    out = (tmp_path / "out.obj").read_bytes()
    assert out.count(b"\r\n") == RELATIVE_CUBE.count("\r\n")
    assert b"# last vertex" in out and b"f -8 -4 -2 -6\r\n" in out


def test_other_formats_do_not_carry_the_obj_records(tmp_path):
    mesh = io.read_mesh(_write(tmp_path / "cube.obj", BLENDER_CUBE))
    io.write_mesh(mesh, tmp_path / "cube.vtp")
    back = io.read_mesh(tmp_path / "cube.vtp")
    assert not [k for k in back.field_data.keys() if k.startswith("hcvis_obj")]
    np.testing.assert_array_equal(back.points, CUBE_POINTS)
    assert _faces(back) == CUBE_FACES


def test_obj_from_another_format_is_written_plainly_and_reads_back(tmp_path):
    sphere = pv.Sphere(theta_resolution=8, phi_resolution=6)
    sphere.point_data["Texture Coordinates"] = sphere.points[:, :2].copy()
    sphere.point_data.active_texture_coordinates_name = "Texture Coordinates"
    io.write_mesh(sphere, tmp_path / "s.obj")
    back = io.read_mesh(tmp_path / "s.obj")
    np.testing.assert_array_equal(back.points, sphere.points.astype(float))
    assert _faces(back) == _faces(sphere)
    np.testing.assert_allclose(back.active_texture_coordinates, sphere.points[:, :2], rtol=0, atol=0)


def test_round_trip_through_a_deformation_at_rest(tmp_path):
    """read, deform at rest, write, read again: same topology and UVs, positions 1e-12."""
    cage = hcvis.Cage(CUBE_POINTS * 2.0, fan_triangles(np.arange(0, 25, 4), np.array(CUBE_FACES).ravel()))
    field = hcvis.harmonic_field(cage, level=3)
    mesh = io.read_mesh(_write(tmp_path / "cube.obj", BLENDER_CUBE))
    deformer = hcvis.Deformer(field, mesh)
    posed = deformer.deformed_mesh(cage.vertices)
    io.write_mesh(posed, tmp_path / "posed.obj")
    back = io.read_mesh(tmp_path / "posed.obj")
    scale = np.abs(CUBE_POINTS).max()
    np.testing.assert_allclose(back.points, CUBE_POINTS, rtol=0, atol=1e-12 * scale)
    assert _faces(back) == CUBE_FACES
    for key in ("hcvis_obj_vt", "hcvis_obj_corner_vt", "hcvis_obj_corner_vn"):
        np.testing.assert_array_equal(back.field_data[key], mesh.field_data[key])
    vt_lines = [ln for ln in (tmp_path / "posed.obj").read_text().splitlines() if ln.startswith(("vt ", "f "))]
    assert vt_lines == [ln for ln in BLENDER_CUBE.splitlines() if ln.startswith(("vt ", "f "))]


def test_deformed_mesh_recomputes_point_normals(tmp_path):
    sphere = pv.Sphere(theta_resolution=12, phi_resolution=12).compute_normals()
    cage = hcvis.Cage(CUBE_POINTS, fan_triangles(np.arange(0, 25, 4), np.array(CUBE_FACES).ravel()))
    field = hcvis.harmonic_field(cage, level=3)
    deformer = hcvis.Deformer(field, sphere)
    posed = deformer.deformed_mesh(CUBE_POINTS * [3.0, 1.0, 1.0])  # stretched along x
    normals = posed.point_data["Normals"]
    np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0, atol=1e-6)
    # a stretched sphere's normals tilt away from x: n_x shrinks where x is large
    far = np.argmax(posed.points[:, 0] - 0 * posed.points[:, 1])
    assert abs(normals[far, 0]) > 0.9
    side = np.argmax(np.abs(sphere.points[:, 0]) * (np.abs(sphere.points[:, 1]) > 0.2))
    assert abs(normals[side, 0]) < abs(sphere.point_data["Normals"][side, 0])


def test_vertex_colours_after_xyz_are_kept_when_writing(tmp_path):
    text = "v 0 0 0 1 0 0\nv 1 0 0 0 1 0\nv 0 1 0 0 0 1\nf 1 2 3\n"
    mesh = io.read_mesh(_write(tmp_path / "c.obj", text))
    moved = mesh.copy(deep=True)
    moved.points = mesh.points + [0.5, 0, 0]
    io.write_mesh(moved, tmp_path / "out.obj")
    assert (tmp_path / "out.obj").read_text().splitlines()[:3] == [
        "v 0.5 0.0 0.0 1 0 0", "v 1.5 0.0 0.0 0 1 0", "v 0.5 1.0 0.0 0 0 1"]


def test_a_mesh_whose_faces_changed_is_written_as_it_now_is(tmp_path):
    mesh = io.read_mesh(_write(tmp_path / "cube.obj", BLENDER_CUBE))
    triangles = mesh.triangulate()
    io.write_mesh(triangles, tmp_path / "tri.obj")
    back = io.read_mesh(tmp_path / "tri.obj")
    assert back.n_points == 8 and back.n_cells == 12
    assert "usemtl" not in (tmp_path / "tri.obj").read_text()  # not the old file's records


def test_obj_polyline_is_a_2d_cage_in_its_order(tmp_path):
    text = "v 0 0 0\nv 2 0 0\nv 2 1 0\nv 0 1 0\nl 1 2 3 4 1\n"
    cage = io.read_cage(_write(tmp_path / "square.obj", text))
    np.testing.assert_array_equal(cage.vertices, [[0, 0], [2, 0], [2, 1], [0, 1]])
    rel = "v 0 0 0\nv 2 0 0\nv 2 1 0\nv 0 1 0\nl -4 -3 -2 -1 -4\n"
    np.testing.assert_array_equal(io.read_cage(_write(tmp_path / "rel.obj", rel)).vertices, cage.vertices)


def test_indented_records_and_tabs_read_and_write_back(tmp_path):
    text = "  v 0 0 0\n\tv 1 0 0\nv\t0 1 0\n   f 1 2 3\n"
    mesh = io.read_mesh(_write(tmp_path / "ind.obj", text))
    np.testing.assert_array_equal(mesh.points, [[0, 0, 0], [1, 0, 0], [0, 1, 0]])
    assert _faces(mesh) == [[0, 1, 2]]
    moved = mesh.copy(deep=True)
    moved.points = mesh.points * 2
    io.write_mesh(moved, tmp_path / "out.obj")
    assert (tmp_path / "out.obj").read_text().splitlines()[3] == "   f 1 2 3"
    np.testing.assert_array_equal(io.read_mesh(tmp_path / "out.obj").points, mesh.points * 2)


def test_ply_written_carries_point_and_face_arrays_and_exact_positions(tmp_path):
    mesh = io.read_mesh(_write(tmp_path / "cube.obj", BLENDER_CUBE))
    mesh.points = CUBE_POINTS + 1e-13 * np.arange(24).reshape(8, 3)
    mesh.point_data["displacement"] = np.linspace(0, 1, 8)
    mesh.cell_data["area_ratio"] = np.linspace(1, 2, 6)
    io.write_mesh(mesh, tmp_path / "out.ply")
    back = io.read_mesh(tmp_path / "out.ply")
    np.testing.assert_array_equal(back.points, mesh.points)
    assert _faces(back) == CUBE_FACES
    np.testing.assert_array_equal(back.point_data["displacement"], np.linspace(0, 1, 8))
    np.testing.assert_array_equal(back.cell_data["area_ratio"], np.linspace(1, 2, 6))


@pytest.mark.parametrize("ext", [".obj", ".ply", ".stl", ".off", ".vtp", ".json"])
def test_3d_cage_written_and_read_back_in_every_format(tmp_path, ext):
    cage = io.read_cage(_write(tmp_path / "cube.obj", BLENDER_CUBE))
    io.write_cage(cage, tmp_path / f"again{ext}")
    again = io.read_cage(tmp_path / f"again{ext}")
    if ext == ".stl":  # no shared vertices in STL: numbered by first corner, same triangles
        def triangles(c):
            return sorted(map(tuple, np.sort(c.vertices[c.faces].reshape(-1, 9), axis=1).tolist()))

        assert again.n_vertices == cage.n_vertices and triangles(again) == triangles(cage)
        return
    np.testing.assert_array_equal(again.vertices, cage.vertices)
    np.testing.assert_array_equal(again.faces, cage.faces)
