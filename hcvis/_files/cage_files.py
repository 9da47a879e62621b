"""Cages, moved cages and point lists read and written: 2D as text, JSON or a VTK
polyline, 3D as JSON or a closed surface file, always in the file's vertex order.

A moved cage is matched to its rest cage vertex for vertex (and face for face, when the
file has faces); a polyline that VTK wrote as separate segments is chained back into one
loop.
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .atomic import atomic_write_text, atomic_write_vtk
from .mesh_files import fan_triangles, polygon_cells
from .mesh_io import MESH_EXTENSIONS, as_polydata, polygon_mesh, read_dataset, split_cells, write_mesh
from .point_files import (
    JSON_EXTENSIONS, TEXT_EXTENSIONS, check_extension, is_planar, parse_json_vertices,
    parse_text_points, points_json, points_text,
)
from .text import check_regular_file, shown_path
from ..cage import Cage
from ..errors import CageError, FileFormatError, HcvisInputError

if TYPE_CHECKING:  # pragma: no cover
    import pyvista as pv

#: Extensions that can hold a polyline (a 2D cage or mesh polygon) in VTK.
_POLYLINE_VTK = (".vtp", ".vtk")


def _polyline_order(path: str, poly: "pv.PolyData") -> NDArray[np.int64]:
    """Point ids of the one closed loop in ``poly`` (lines or a single polygon face)."""
    if poly.n_lines:
        cells = split_cells(np.asarray(poly.lines))
        if len(cells) == 1:
            ids = cells[0]
        elif all(len(c) == 2 for c in cells):
            ids = _chain_segments(path, cells)
        else:
            raise FileFormatError(
                f"{shown_path(path)}: holds {len(cells)} separate polylines; a 2D cage or mesh polygon "
                f"is one closed polyline"
            )
    elif _n_polys(poly) == 1:
        ids = split_cells(np.asarray(poly.faces))[0]
    elif _n_polys(poly) > 1:
        raise FileFormatError(
            f"{shown_path(path)}: holds {_n_polys(poly)} polygons in the z = 0 plane; a 2D cage is "
            f"one closed polyline (or one polygon)"
        )
    else:
        ids = np.arange(poly.n_points)  # bare points: take them in order
    ids = np.asarray(ids, dtype=np.int64)
    if len(ids) > 1 and ids[0] == ids[-1]:
        ids = ids[:-1]  # the closing repeat of the first point
    return ids


def _n_polys(poly: "pv.PolyData") -> int:
    """Number of polygon cells (not lines or vertices) of a PolyData."""
    return int(poly.GetNumberOfPolys())


def _chain_segments(path: str, segments: list[NDArray[np.int64]]) -> NDArray[np.int64]:
    """Join two-point line cells into one loop (VTK writers often split a polyline)."""
    nxt: dict[int, int] = {}
    for a, b in segments:
        if int(a) in nxt:
            raise FileFormatError(f"{shown_path(path)}: the line segments do not form one closed loop")
        nxt[int(a)] = int(b)
    start = int(segments[0][0])
    order = [start]
    while True:
        following = nxt.get(order[-1])
        if following is None:
            raise FileFormatError(f"{shown_path(path)}: the line segments do not form one closed loop")
        if following == start:
            break
        if len(order) > len(segments):
            raise FileFormatError(f"{shown_path(path)}: the line segments do not form one closed loop")
        order.append(following)
    if len(order) != len(segments):
        raise FileFormatError(f"{shown_path(path)}: the line segments form more than one loop")
    return np.array(order, dtype=np.int64)


def _vtk_vertices(
    path: str, *, allow_3d: bool, need_faces: bool = True
) -> tuple[NDArray[np.float64], NDArray[np.int64] | None]:
    """Vertices (and faces, in 3D) of a cage or moved cage stored in a VTK-read file."""
    data = as_polydata(read_dataset(path))
    points = np.asarray(data.points, dtype=np.float64)
    planar = is_planar(points)
    if data.n_lines or (planar and _n_polys(data) <= 1):
        ids = _polyline_order(path, data)
        if not planar:
            raise FileFormatError(
                f"{shown_path(path)}: the polyline is not in the z = 0 plane; a 2D cage has z = 0"
            )
        return points[ids, :2], None
    if not allow_3d:
        raise FileFormatError(f"{shown_path(path)}: expected a 2D polyline, found a surface")
    if _n_polys(data) == 0:
        if not need_faces:  # a moved cage given as its points only
            return points, None
        raise FileFormatError(
            f"{shown_path(path)}: holds no faces; a 3D cage is a closed triangle surface"
        )
    if data.GetNumberOfStrips():
        raise FileFormatError(
            f"{shown_path(path)}: holds triangle strips; save the cage with polygons"
        )
    return points, fan_triangles(*polygon_cells(data))


def _read_vertices(
    path: str | os.PathLike[str], *, what: str
) -> tuple[NDArray[np.float64], NDArray[np.int64] | None]:
    path = os.fspath(path)
    ext = check_extension(path, TEXT_EXTENSIONS + JSON_EXTENSIONS + MESH_EXTENSIONS, what)
    check_regular_file(path)
    if ext in TEXT_EXTENSIONS:
        return parse_text_points(path, columns=(2,) if what == "a cage" else (2, 3)), None
    if ext in JSON_EXTENSIONS:
        return parse_json_vertices(path, columns=(2, 3), moved=what == "points")
    return _vtk_vertices(path, allow_3d=True, need_faces=what == "a cage")


# ---------------------------------------------------------------------------------------
# public readers
# ---------------------------------------------------------------------------------------
def read_cage(path: str | os.PathLike[str]) -> Cage:
    """Read a cage from a file.

    Parameters
    ----------
    path : str or path-like
        2D: ``.csv``/``.txt`` (one ``x, y`` a line), ``.json`` (``{"vertices": ...}``)
        or a VTK polyline (``.vtp``, ``.vtk``). 3D: a closed surface in any of
        ``.vtp .vtk .vtu .obj .ply .stl`` (or ``.json`` with ``"faces"``).

    Returns
    -------
    Cage

    Raises
    ------
    hcvis.FileFormatError
        The file is missing, unreadable, empty, of an unknown format or ill-formed
        (the message names the file and, for text, the line).
    hcvis.CageError
        The file is well formed but the cage is invalid (message starts with the file).

    Examples
    --------
    >>> import hcvis.io
    >>> cage = hcvis.io.read_cage("data/figure_cage.csv")  # doctest: +SKIP
    """
    path = os.fspath(path)
    vertices, faces = _read_vertices(path, what="a cage")
    if faces is None and vertices.shape[1] == 3:
        if not is_planar(vertices):
            raise FileFormatError(
                f"{shown_path(path)}: 3D points without faces; a 2D cage has 2 coordinates (or z = 0)"
            )
        vertices = vertices[:, :2]
    try:
        return Cage(vertices, faces)
    except CageError as exc:
        raise CageError(f"{shown_path(path)}: {exc}") from None


def read_points(path: str | os.PathLike[str]) -> NDArray[np.float64]:
    """Read an ordered list of points, such as a moved cage, without checking it as a cage.

    A moved cage may fold over itself, so it is not validated here; its vertex count is
    checked against the rest cage by :meth:`hcvis.Cage.moved`. Of a scene file this
    reads the moved cage (the cage itself when the scene is at rest).

    Parameters
    ----------
    path : str or path-like
        Any format :func:`read_cage` reads.

    Returns
    -------
    (M, 2) or (M, 3) float64
        2D for text files with two numbers a line, for JSON with 2-element points and
        for VTK polylines in ``z = 0``; 3D otherwise.
    """
    path = os.fspath(path)
    vertices, _ = _read_vertices(path, what="points")
    return vertices


def read_moved_cage(path: str | os.PathLike[str], cage: Cage) -> NDArray[np.float64]:
    """Read a moved cage and match it to ``cage``, vertex for vertex.

    A moved cage is matched by vertex order: the file must hold as many vertices as the
    rest cage and, when it has faces (a 3D surface file, or JSON with ``"faces"``),
    the same faces, triangulated by the same rule (:func:`hcvis._files.mesh_files.fan_triangles`).

    Parameters
    ----------
    path : str or path-like
        Any format :func:`read_points` reads.
    cage : Cage
        The rest cage.

    Returns
    -------
    (N, dim) float64
        The moved vertex positions (checked by :meth:`hcvis.Cage.moved`).

    Raises
    ------
    hcvis.CageError
        The count, the dimension or the faces do not match the rest cage.
    """
    path = os.fspath(path)
    vertices, faces = _read_vertices(path, what="points")
    if cage.dim == 2 and vertices.shape[1] == 3 and is_planar(vertices):
        vertices = vertices[:, :2]
    if len(vertices) != cage.n_vertices or vertices.shape[1] != cage.dim:
        raise CageError(
            f"{shown_path(path)}: the moved cage has {len(vertices)} vertices of dimension "
            f"{vertices.shape[1]}, the rest cage {cage.n_vertices} of dimension {cage.dim}: "
            f"a moved cage is the rest cage's vertices, in the same order"
        )
    if faces is not None and cage.faces is not None:
        differ = _first_different_face(faces, np.asarray(cage.faces))
        if differ is not None:
            raise CageError(
                f"{shown_path(path)}: its faces are not the rest cage's ({differ}); a moved "
                f"cage keeps the rest cage's faces and moves only its vertices"
            )
    try:
        return cage.moved(vertices)
    except CageError as exc:
        raise CageError(f"{shown_path(path)}: {exc}") from None


def _first_different_face(faces: NDArray[np.int64], rest: NDArray[np.int64]) -> str | None:
    """None if ``faces`` and ``rest`` are the same triangles (any order, rotation or
    orientation: the rest cage may have been reoriented); else what differs."""
    if len(faces) != len(rest):
        return f"{len(faces)} triangles against {len(rest)}"
    a = np.unique(np.sort(faces, axis=1), axis=0)
    b = np.unique(np.sort(rest, axis=1), axis=0)
    if a.shape == b.shape and np.array_equal(a, b):
        return None
    missing = next((row for row in a if not (b == row).all(axis=1).any()), a[0])
    return f"triangle {tuple(int(i) for i in missing)} is not one of the rest cage's"


def write_points(points: ArrayLike, path: str | os.PathLike[str]) -> None:
    """Write an ordered point list (a cage or a moved cage), atomically.

    Parameters
    ----------
    points : (N, 2) or (N, 3) float
    path : str or path-like
        ``.csv``/``.txt`` (one point a line), ``.json`` or ``.vtp``/``.vtk``
        (a closed polyline).
    """
    path = os.fspath(path)
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] not in (2, 3):
        raise HcvisInputError(f"points must have shape (N, 2) or (N, 3), got {p.shape}")
    ext = check_extension(path, TEXT_EXTENSIONS + JSON_EXTENSIONS + _POLYLINE_VTK, "points")
    if ext in TEXT_EXTENSIONS:
        atomic_write_text(path, points_text(p, f"hcvis points: {len(p)}"))
    elif ext in JSON_EXTENSIONS:
        atomic_write_text(path, points_json(p))
    else:
        atomic_write_vtk(polygon_mesh(p), path)


def write_cage(cage: Cage, path: str | os.PathLike[str]) -> None:
    """Write a cage, atomically: 2D as :func:`write_points`, 3D as a triangle surface.

    Parameters
    ----------
    cage : Cage
    path : str or path-like
        2D: ``.csv .txt .json .vtp .vtk``; 3D: ``.json`` (vertices and faces) or
        ``.vtp .vtk .obj .ply .stl``.
    """
    import pyvista as pv

    path = os.fspath(path)
    if cage.dim == 2:
        write_points(cage.vertices, path)
        return
    ext = check_extension(path, JSON_EXTENSIONS + MESH_EXTENSIONS, "a 3D cage")
    if ext in JSON_EXTENSIONS:
        atomic_write_text(path, points_json(cage.vertices, cage.faces))
        return
    triangles = cage.faces
    assert triangles is not None  # a 3D cage
    faces = np.column_stack([np.full(len(triangles), 3), triangles]).ravel()
    write_mesh(pv.PolyData(np.asarray(cage.vertices), faces=faces), path)
