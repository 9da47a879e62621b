"""Meshes read and written in every format hcvis knows, faithfully.

:func:`read_mesh` and :func:`write_mesh` choose by extension: the surface formats
(``.obj .ply .stl .off``) through :mod:`hcvis._files.mesh_files` without VTK, VTK's own formats
through VTK after their headers are checked against the file (:mod:`hcvis._files.vtkguard`),
and text/JSON point lists (:mod:`hcvis._files.point_files`) as one closed polygon. A file's
vertices come back in file order and count; a mesh read from an OBJ is written back with
the file's own records.
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import obj as _obj
from .atomic import atomic_write_bytes, atomic_write_text, atomic_write_vtk
from .mesh_files import (
    READ_NOTE_KEY, SURFACE_EXTENSIONS, cell_array, ply_bytes, polygon_cells, read_surface,
)
from .point_files import (
    JSON_EXTENSIONS, TEXT_EXTENSIONS, check_extension, file_extension, is_planar,
    parse_json_vertices, parse_text_points, points_json, points_text,
)
from .text import check_regular_file, read_capped, shown_path
from .vtkguard import read_vtk_file
from ..errors import FileFormatError, HcvisInputError

if TYPE_CHECKING:  # pragma: no cover
    import pyvista as pv

#: VTK's own mesh formats: read by VTK after their headers are checked against the file
#: (:mod:`hcvis._files.vtkguard`), written by VTK's writers.
VTK_EXTENSIONS = (".vtp", ".vtk", ".vtu")
#: Every mesh format: VTK's own and the surface formats read without VTK
#: (:data:`hcvis._files.mesh_files.SURFACE_EXTENSIONS`: .obj .ply .stl .off).
MESH_EXTENSIONS = VTK_EXTENSIONS + SURFACE_EXTENSIONS


def read_dataset(path: str) -> "pv.DataSet":
    """A mesh file read faithfully: the surface formats without VTK, VTK's own formats
    by VTK after their headers were checked. FileFormatError (one line) otherwise."""
    check_regular_file(path)
    ext = file_extension(path)
    data: "pv.DataSet"
    if ext in SURFACE_EXTENSIONS:
        data = read_surface(path, read_capped(path), ext)
    else:
        data = read_vtk_file(path, ext)
    if data.n_points == 0:
        raise FileFormatError(f"{shown_path(path)}: holds no points (empty or not a {ext} file)")
    points = np.asarray(data.points)
    bad = np.flatnonzero(~np.isfinite(points).all(axis=1))
    if bad.size:
        raise FileFormatError(f"{shown_path(path)}: point {bad[0]} has a non-finite coordinate")
    return data


def read_note(mesh: "pv.DataSet") -> str | None:
    """What reading changed in a file's records, to tell the user; ``None`` for nothing.

    Only STL files are changed: their facet corners are merged into vertices by exact
    position, and the note gives the counts.
    """
    if READ_NOTE_KEY in mesh.field_data:
        return str(mesh.field_data[READ_NOTE_KEY][0])
    return None


def read_mesh(path: str | os.PathLike[str]) -> "pv.DataSet":
    """Read a mesh to deform.

    Parameters
    ----------
    path : str or path-like
        2D: ``.csv``/``.txt``/``.json`` point lists become a closed polygon
        (:class:`pyvista.PolyData` with one closed polyline, ``z = 0``). VTK's own
        formats (``.vtp .vtk .vtu``) are read by VTK once their headers were checked
        against the file; ``.obj .ply .stl .off`` without VTK, every vertex record kept in
        file order (STL's facet corners merged by position, :func:`read_note`). A 2D
        mesh is one with all ``z = 0``.

    Returns
    -------
    pyvista.DataSet
        Points ``(M, 3)`` float.
    """
    path = os.fspath(path)
    ext = check_extension(path, TEXT_EXTENSIONS + JSON_EXTENSIONS + MESH_EXTENSIONS, "a mesh")
    check_regular_file(path)
    if ext in MESH_EXTENSIONS:
        return read_dataset(path)
    if ext in TEXT_EXTENSIONS:
        points = parse_text_points(path, columns=(2, 3))
    else:
        points, _faces = parse_json_vertices(path, columns=(2, 3))
    return polygon_mesh(points)


def polygon_mesh(points: ArrayLike) -> "pv.PolyData":
    """A closed polygon as :class:`pyvista.PolyData`: the points and one closed polyline.

    Parameters
    ----------
    points : (K, 2) or (K, 3) float
        In order along the polygon; 2D points get ``z = 0``.
    """
    import pyvista as pv

    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] not in (2, 3):
        raise HcvisInputError(f"polygon points must have shape (K, 2) or (K, 3), got {p.shape}")
    if p.shape[1] == 2:
        p = np.column_stack([p, np.zeros(len(p))])
    k = len(p)
    lines = np.concatenate([[k + 1], np.arange(k), [0]]).astype(np.int64)
    return pv.PolyData(p, lines=lines)


def split_cells(flat: NDArray[np.int64]) -> list[NDArray[np.int64]]:
    """A VTK legacy cell array (``n, i0, ..., n, ...``) as one id array per cell."""
    cells = []
    i = 0
    while i < len(flat):
        n = int(flat[i])
        cells.append(flat[i + 1 : i + 1 + n])
        i += n + 1
    return cells


def as_polydata(data: "pv.DataSet") -> "pv.PolyData":
    """``data`` as PolyData with the same points in the same order (its surface's cells,
    mapped back to the original point ids, when it holds volume cells)."""
    import pyvista as pv

    if isinstance(data, pv.PolyData):
        return data
    surface = data.extract_surface(pass_pointid=True, algorithm=None)
    original = np.asarray(surface.point_data["vtkOriginalPointIds"], dtype=np.int64)
    offsets, corners = polygon_cells(surface)
    poly = pv.PolyData(np.asarray(data.points, dtype=np.float64))
    if len(offsets) > 1:
        poly.faces = cell_array(offsets, original[corners])
    if surface.n_lines:
        from vtkmodules.util.numpy_support import vtk_to_numpy

        lines = surface.GetLines()
        poly.lines = pv.CellArray.from_arrays(
            vtk_to_numpy(lines.GetOffsetsArray()).astype(np.int64),
            original[vtk_to_numpy(lines.GetConnectivityArray()).astype(np.int64)],
        )
    return poly


def _faithful_obj(mesh: "pv.DataSet") -> bytes | None:
    """The OBJ file ``mesh`` was read from, with its ``v`` lines set to the mesh's points
    and its ``vn`` lines recomputed for them; None when the mesh carries no OBJ records
    or its faces are no longer the file's."""
    import pyvista as pv

    fd = mesh.field_data
    if not isinstance(mesh, pv.PolyData) or any(
        k not in fd for k in (_obj.SOURCE_KEY, _obj.FACES_DIGEST_KEY)
    ):
        return None
    offsets, corners = polygon_cells(mesh)
    if _obj.faces_digest(offsets, corners) != str(fd[_obj.FACES_DIGEST_KEY][0]):
        return None
    points = np.asarray(mesh.points, dtype=np.float64)
    normals = np.zeros((0, 3))
    if _obj.NORMALS_KEY in fd and _obj.CORNER_VN_KEY in fd:
        normals = _obj.recomputed_obj_normals(
            points, offsets, corners, np.asarray(fd[_obj.CORNER_VN_KEY]),
            np.asarray(fd[_obj.NORMALS_KEY]),
        )
    elif _obj.NORMALS_KEY in fd:
        normals = np.asarray(fd[_obj.NORMALS_KEY])  # no face uses them: kept as they are
    try:
        return _obj.obj_text(np.asarray(fd[_obj.SOURCE_KEY]).tobytes(), points, normals)
    except ValueError:  # the records do not match the mesh any more
        return None


def _without_records(mesh: "pv.DataSet") -> "pv.DataSet":
    """``mesh`` without the OBJ records and notes reading put in its field data."""
    keys = [k for k in (*_obj.OBJ_KEYS, READ_NOTE_KEY) if k in mesh.field_data]
    if not keys:
        return mesh
    out = mesh.copy(deep=False)
    for k in keys:
        out.field_data.remove(k)
    return out


def _plain_obj(mesh: "pv.PolyData") -> bytes:
    from vtkmodules.util.numpy_support import vtk_to_numpy

    offsets, corners = polygon_cells(mesh)
    points = np.asarray(mesh.points, dtype=np.float64)
    pd = mesh.point_data
    tcoords = pd.active_texture_coordinates
    normals = pd.active_normals if pd.active_normals_name else (pd["Normals"] if "Normals" in pd else None)
    lines = []
    if mesh.n_lines:
        cells = mesh.GetLines()
        lo = vtk_to_numpy(cells.GetOffsetsArray())
        conn = vtk_to_numpy(cells.GetConnectivityArray())
        lines = [conn[a:b] for a, b in zip(lo[:-1], lo[1:])]
    return _obj.plain_obj_text(
        points, offsets, corners,
        texcoords=None if tcoords is None or len(tcoords) != len(points) else np.asarray(tcoords),
        normals=None if normals is None or np.shape(normals) != points.shape else np.asarray(normals),
        lines=lines,
    )


def _off_text(mesh: "pv.PolyData") -> str:
    offsets, corners = polygon_cells(mesh)
    points = np.asarray(mesh.points, dtype=np.float64)
    sizes = np.diff(offsets)
    out = [f"OFF\n{len(points)} {len(sizes)} 0"]
    out.extend(" ".join(repr(float(c)) for c in row) for row in points.tolist())
    for k, size in enumerate(sizes.tolist()):
        out.append(f"{size} " + " ".join(str(i) for i in corners[offsets[k] : offsets[k + 1]].tolist()))
    return "\n".join(out) + "\n"


def write_mesh(mesh: "pv.DataSet", path: str | os.PathLike[str]) -> None:
    """Write a mesh, atomically, in the format ``path``'s extension names.

    A mesh read from an OBJ and written to an OBJ keeps the file's records: every line
    as it was (``vt``, ``f`` corners, groups, materials, comments, CRLF) except the
    ``v`` lines, which take the mesh's points, and the ``vn`` lines, recomputed for
    them (:func:`hcvis._files.obj.obj_text`). Vertex and face order are kept in every format.

    Parameters
    ----------
    mesh : pyvista.DataSet
    path : str or path-like
        ``.vtp .vtk .vtu .stl`` through pyvista, ``.obj`` (faithfully, see above, or
        plainly for a mesh read from elsewhere), ``.ply`` (with the point and polygon
        arrays, :func:`hcvis._files.mesh_files.ply_bytes`), ``.off``, or
        ``.csv .txt .json`` for a polygon (its points in order; ``z`` is dropped when it
        is zero everywhere).
    """
    import pyvista as pv

    path = os.fspath(path)
    ext = check_extension(path, TEXT_EXTENSIONS + JSON_EXTENSIONS + MESH_EXTENSIONS, "a mesh")
    if ext == ".obj":
        text = _faithful_obj(mesh)
        if text is not None:
            atomic_write_bytes(path, text)
            return
    mesh = _without_records(mesh)
    if ext in (".vtp", ".obj", ".ply", ".stl", ".off") and not isinstance(mesh, pv.PolyData):
        mesh = as_polydata(mesh)
    if ext == ".vtu" and not isinstance(mesh, pv.UnstructuredGrid):
        mesh = mesh.cast_to_unstructured_grid()
    if ext in (".off", ".obj", ".ply"):
        surface = mesh if isinstance(mesh, pv.PolyData) else as_polydata(mesh)
        if ext == ".off":
            atomic_write_text(path, _off_text(surface))
        elif ext == ".obj":
            atomic_write_bytes(path, _plain_obj(surface))
        else:
            atomic_write_bytes(path, ply_bytes(surface))
        return
    if ext in VTK_EXTENSIONS or ext == ".stl":  # (STL through VTK's writer)
        atomic_write_vtk(mesh, path)
        return
    points = np.asarray(mesh.points, dtype=np.float64)
    if is_planar(points):
        points = points[:, :2]
    if ext in TEXT_EXTENSIONS:
        atomic_write_text(path, points_text(points, f"hcvis mesh: {len(points)} points"))
    else:
        atomic_write_text(path, points_json(points))

