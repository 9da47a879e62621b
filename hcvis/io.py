"""Reading and writing cages, meshes, moved cages and scene files.

Formats (see ``DESIGN.md``):

* **2D cages, moved cages and mesh polygons**: ``.csv`` / ``.txt`` (one ``x, y`` per
  line, separated by a comma or white space, ``#`` starts a comment, one optional header
  line such as ``x, y``), ``.json`` (``{"vertices": [[x, y], ...]}``) and VTK polylines
  (``.vtp``, ``.vtk``; one closed polyline, or one polygon, in the ``z = 0`` plane).
* **3D cages and meshes**: whatever :func:`pyvista.read` reads among ``.vtp .vtk .vtu
  .obj .ply .stl``; a 3D cage's quads and polygons are triangulated.
* **Scene files**: JSON with ``"format": "hcvis-scene"`` and ``"version": 1``
  (:class:`SceneFile`, :func:`read_scene`, :func:`write_scene`). Never pickle.

Every error caused by a file is a :class:`hcvis.FileFormatError` (or a
:class:`hcvis.CageError` for a well-formed file holding an invalid cage) whose message
names the file and, for text formats, the line. Every write goes through
:mod:`hcvis._atomic`: a failed write leaves no file behind and never half a file.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import re
from dataclasses import dataclass, field as dataclass_field
from typing import TYPE_CHECKING, Any, Iterator

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _obj
from ._atomic import atomic_write_bytes, atomic_write_text, atomic_write_vtk
from ._meshfiles import (
    READ_NOTE_KEY, SURFACE_EXTENSIONS, fan_triangles, ply_bytes, polygon_cells, read_surface,
)
from ._text import check_regular_file, quote, read_capped, shown_path, shown_value
from ._vtkguard import read_vtk_file
from .cage import Cage
from .errors import CageError, FileFormatError, HcvisInputError

if TYPE_CHECKING:  # pragma: no cover
    import pyvista as pv

__all__ = [
    "TEXT_EXTENSIONS",
    "JSON_EXTENSIONS",
    "VTK_EXTENSIONS",
    "SCENE_FORMAT",
    "SCENE_VERSION",
    "SceneFile",
    "read_cage",
    "read_mesh",
    "read_points",
    "read_moved_cage",
    "read_note",
    "write_cage",
    "write_points",
    "write_mesh",
    "read_scene",
    "write_scene",
    "is_scene_file",
]

#: Plain-text point lists: one point per line.
TEXT_EXTENSIONS = (".csv", ".txt")
JSON_EXTENSIONS = (".json",)
#: Mesh formats: VTK's own (read by VTK after their headers are checked against the
#: file, :mod:`hcvis._vtkguard`) and the surface formats read without VTK
#: (:mod:`hcvis._meshfiles`).
VTK_EXTENSIONS = (".vtp", ".vtk", ".vtu", ".obj", ".ply", ".stl", ".off")
#: Extensions that can hold a polyline (a 2D cage or mesh polygon) in VTK.
_POLYLINE_VTK = (".vtp", ".vtk")

SCENE_FORMAT = "hcvis-scene"
SCENE_VERSION = 1

_SPLIT = re.compile(r"[,;\s]+")


# ---------------------------------------------------------------------------------------
# small helpers
# ---------------------------------------------------------------------------------------
def _ext(path: str) -> str:
    return os.path.splitext(path)[1].lower()


def _check_readable(path: str) -> None:
    """Raise FileFormatError unless ``path`` is an existing, readable, non-empty regular
    file (a folder, a FIFO or a device is named as such)."""
    check_regular_file(path)


def _check_extension(path: str, allowed: tuple[str, ...], what: str) -> str:
    ext = _ext(path)
    if ext not in allowed:
        shown = quote(ext, limit=20) if ext else "no extension"
        raise FileFormatError(
            f"{shown_path(path)}: unknown format ({shown}) for {what}; use one of "
            f"{', '.join(allowed)}"
        )
    return ext


def _read_text(path: str) -> str:
    """The text of ``path`` (UTF-8), refused before reading when larger than
    :data:`hcvis._text.MAX_TEXT_BYTES` or when it holds binary data."""
    data = read_capped(path)
    if b"\x00" in data:
        raise FileFormatError(f"{shown_path(path)}: not a text file (it holds binary data)")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = data[: exc.start].count(b"\n") + 1
        raise FileFormatError(
            f"{shown_path(path)} line {line}: not a text file (byte {exc.start} is not UTF-8)"
        ) from None


def _read_vtk(path: str) -> "pv.DataSet":
    """A mesh file read faithfully: the surface formats without VTK, VTK's own formats
    by VTK after their headers were checked. FileFormatError (one line) otherwise."""
    _check_readable(path)
    ext = _ext(path)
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


def _parse_text_points(path: str, *, columns: tuple[int, ...]) -> NDArray[np.float64]:
    """Parse a text point list; ``columns`` lists the allowed numbers per line."""
    text = _read_text(path)
    rows: list[list[float]] = []
    ncols: int | None = None
    expected = " or ".join(str(c) for c in columns)
    seen_data_line = False
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        tokens = [t for t in _SPLIT.split(line) if t]
        try:
            values = [float(t) for t in tokens]
        except ValueError:
            values = None
        if values is None:
            if not seen_data_line and not rows and not any(_is_number(t) for t in tokens):
                seen_data_line = True  # a header line such as "x, y"
                continue
            raise FileFormatError(
                f"{shown_path(path)} line {number}: expected {ncols or expected} numbers, got {quote(line)}"
            )
        seen_data_line = True
        if ncols is None:
            if len(values) not in columns:
                raise FileFormatError(
                    f"{shown_path(path)} line {number}: expected {expected} numbers, got {len(values)} "
                    f"({quote(line)})"
                )
            ncols = len(values)
        elif len(values) != ncols:
            raise FileFormatError(
                f"{shown_path(path)} line {number}: expected {ncols} numbers like the lines before, "
                f"got {len(values)} ({quote(line)})"
            )
        if not all(math.isfinite(v) for v in values):
            raise FileFormatError(f"{shown_path(path)} line {number}: coordinate is not finite ({quote(line)})")
        rows.append(values)
    if not rows:
        raise FileFormatError(f"{shown_path(path)}: holds no points (only comments or blank lines)")
    return np.array(rows, dtype=np.float64)


def _is_number(token: str) -> bool:
    try:
        float(token)
    except ValueError:
        return False
    return True


def _parse_int(text: str) -> int | float:
    """JSON integers: exact up to 18 digits, a float beyond (huge ones become inf and are
    refused as non-finite, never turned into a 5000-digit Python int)."""
    return int(text) if len(text.lstrip("-")) <= 18 else float(text)


def _load_json(path: str, text: str) -> Any:
    """``json.loads`` whose every failure is a one-line FileFormatError."""
    try:
        return json.loads(text, parse_int=_parse_int)
    except json.JSONDecodeError as exc:
        raise FileFormatError(
            f"{shown_path(path)} line {exc.lineno}: not valid JSON ({exc.msg})"
        ) from None
    except RecursionError:
        raise FileFormatError(f"{shown_path(path)}: JSON nested too deeply to read") from None
    except ValueError as exc:  # e.g. a number Python will not convert
        raise FileFormatError(
            f"{shown_path(path)}: not valid JSON ({quote(exc, limit=80)})"
        ) from None


def _parse_json_vertices(
    path: str, *, columns: tuple[int, ...], moved: bool = False
) -> tuple[NDArray[np.float64], NDArray[np.int64] | None]:
    """Vertices (and faces) of a JSON point list; of a scene file, its cage -- or, with
    ``moved``, its moved cage when it has one."""
    data = _load_json(path, _read_text(path))
    if isinstance(data, dict) and data.get("format") == SCENE_FORMAT:
        scene_cage = data.get("cage")
        if not isinstance(scene_cage, dict):
            raise FileFormatError(f"{shown_path(path)}: a scene file without a 'cage' object")
        if moved and data.get("moved_vertices") is not None:
            scene_cage = {"vertices": data["moved_vertices"]}
        data = scene_cage
    if not isinstance(data, dict) or "vertices" not in data:
        raise FileFormatError(
            f"{shown_path(path)}: expected a JSON object with a \"vertices\" list, "
            f'like {{"vertices": [[0, 0], [1, 0], [0, 1]]}}'
        )
    vertices = _json_array(path, data["vertices"], "vertices", columns=columns)
    faces = None
    if data.get("faces") is not None:
        faces = _json_faces(path, data["faces"])
    return vertices, faces


def _json_array(
    path: str, value: Any, key: str, *, columns: tuple[int, ...]
) -> NDArray[np.float64]:
    if not isinstance(value, list) or not value:
        raise FileFormatError(f"{shown_path(path)}: {key!r} must be a non-empty list of points")
    expected = " or ".join(str(c) for c in columns)
    width = None
    for k, row in enumerate(value):
        ok = isinstance(row, list) and all(
            isinstance(c, (int, float)) and not isinstance(c, bool) for c in row
        )
        if not ok or len(row) not in columns or (width is not None and len(row) != width):
            raise FileFormatError(
                f"{shown_path(path)}: {key} entry {k}: expected {width or expected} numbers, "
                f"got {shown_value(row)}"
            )
        width = len(row)
        if not all(math.isfinite(c) for c in row):
            raise FileFormatError(
                f"{shown_path(path)}: {key} entry {k}: coordinate is not finite "
                f"({shown_value(row)})"
            )
    return np.array(value, dtype=np.float64)


def _json_faces(path: str, value: Any) -> NDArray[np.int64]:
    if not isinstance(value, list) or not all(
        isinstance(f, list) and len(f) == 3
        and all(isinstance(i, int) and not isinstance(i, bool) and 0 <= i < 2**53 for i in f)
        for f in value
    ):
        raise FileFormatError(
            f"{shown_path(path)}: 'faces' must be a list of [i, j, k] vertex indices "
            f"(whole numbers from 0)"
        )
    return np.array(value, dtype=np.int64).reshape(-1, 3)


def _polyline_order(path: str, poly: "pv.PolyData") -> NDArray[np.int64]:
    """Point ids of the one closed loop in ``poly`` (lines or a single polygon face)."""
    if poly.n_lines:
        cells = _split_cells(np.asarray(poly.lines))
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
        ids = _split_cells(np.asarray(poly.faces))[0]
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


def _split_cells(flat: NDArray[np.int64]) -> list[NDArray[np.int64]]:
    cells = []
    i = 0
    while i < len(flat):
        n = int(flat[i])
        cells.append(flat[i + 1 : i + 1 + n])
        i += n + 1
    return cells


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


def _planar(points: NDArray[np.float64]) -> bool:
    """True if every point has z = 0 (to round-off)."""
    scale = max(1.0, float(np.abs(points).max()))
    return bool(np.all(np.abs(points[:, 2]) <= 1e-12 * scale))


def _as_polydata(data: "pv.DataSet") -> "pv.PolyData":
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
        poly.faces = pv.CellArray.from_arrays(offsets, original[corners])
    if surface.n_lines:
        from vtkmodules.util.numpy_support import vtk_to_numpy

        lines = surface.GetLines()
        poly.lines = pv.CellArray.from_arrays(
            vtk_to_numpy(lines.GetOffsetsArray()).astype(np.int64),
            original[vtk_to_numpy(lines.GetConnectivityArray()).astype(np.int64)],
        )
    return poly


def _vtk_vertices(
    path: str, *, allow_3d: bool, need_faces: bool = True
) -> tuple[NDArray[np.float64], NDArray[np.int64] | None]:
    """Vertices (and faces, in 3D) of a cage or moved cage stored in a VTK-read file."""
    import pyvista as pv

    data = _as_polydata(_read_vtk(path))
    points = np.asarray(data.points, dtype=np.float64)
    planar = _planar(points)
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
    ext = _check_extension(path, TEXT_EXTENSIONS + JSON_EXTENSIONS + VTK_EXTENSIONS, what)
    _check_readable(path)
    if ext in TEXT_EXTENSIONS:
        return _parse_text_points(path, columns=(2,) if what == "a cage" else (2, 3)), None
    if ext in JSON_EXTENSIONS:
        return _parse_json_vertices(path, columns=(2, 3), moved=what == "points")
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
        if not _planar(vertices):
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
    the same faces, triangulated by the same rule (:func:`hcvis._meshfiles.fan_triangles`).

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
    if cage.dim == 2 and vertices.shape[1] == 3 and _planar(vertices):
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


def read_mesh(path: str | os.PathLike[str]) -> "pv.DataSet":
    """Read a mesh to deform.

    Parameters
    ----------
    path : str or path-like
        2D: ``.csv``/``.txt``/``.json`` point lists become a closed polygon
        (:class:`pyvista.PolyData` with one closed polyline, ``z = 0``). Anything
        :func:`pyvista.read` reads among ``.vtp .vtk .vtu .obj .ply .stl`` comes back as
        read (a 2D mesh is one with all ``z = 0``).

    Returns
    -------
    pyvista.DataSet
        Points ``(M, 3)`` float.
    """
    import pyvista as pv

    path = os.fspath(path)
    ext = _check_extension(path, TEXT_EXTENSIONS + JSON_EXTENSIONS + VTK_EXTENSIONS, "a mesh")
    _check_readable(path)
    if ext in VTK_EXTENSIONS:
        return _read_vtk(path)
    if ext in TEXT_EXTENSIONS:
        points = _parse_text_points(path, columns=(2, 3))
    else:
        points, _faces = _parse_json_vertices(path, columns=(2, 3))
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


# ---------------------------------------------------------------------------------------
# writers
# ---------------------------------------------------------------------------------------
def _points_text(points: NDArray[np.float64], header: str) -> str:
    cols = points.shape[1]
    names = "x, y" if cols == 2 else "x, y, z"
    body = "\n".join(", ".join(repr(float(c)) for c in row) for row in points)
    return f"# {header}\n{names}\n{body}\n"


def _dump_json(value: Any, indent: str = "") -> str:
    """JSON with one key a line and one point (or cell) a line: readable and diffable."""
    inner = indent + "  "
    if isinstance(value, dict) and value:
        items = [f"{inner}{json.dumps(str(k))}: {_dump_json(v, inner)}" for k, v in value.items()]
        return "{\n" + ",\n".join(items) + "\n" + indent + "}"
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if isinstance(value, list) and value and all(isinstance(v, (list, dict)) for v in value):
        items = [inner + _dump_json(v, inner) for v in value]
        return "[\n" + ",\n".join(items) + "\n" + indent + "]"
    try:
        return json.dumps(value, allow_nan=False, default=_json_default)
    except (TypeError, ValueError) as exc:
        raise HcvisInputError(f"cannot be written as JSON: {exc}") from None


def _json_default(value: Any) -> Any:
    """numpy scalars and arrays as plain JSON values."""
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"{type(value).__name__} is not JSON serialisable")


def _points_json(points: NDArray[np.float64], faces: NDArray[np.int64] | None = None) -> str:
    data: dict[str, Any] = {"vertices": [[float(c) for c in row] for row in points]}
    if faces is not None:
        data["faces"] = [[int(i) for i in f] for f in faces]
    return _dump_json(data) + "\n"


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
    ext = _check_extension(path, TEXT_EXTENSIONS + JSON_EXTENSIONS + _POLYLINE_VTK, "points")
    if ext in TEXT_EXTENSIONS:
        atomic_write_text(path, _points_text(p, f"hcvis points: {len(p)}"))
    elif ext in JSON_EXTENSIONS:
        atomic_write_text(path, _points_json(p))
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
    ext = _check_extension(path, JSON_EXTENSIONS + VTK_EXTENSIONS, "a 3D cage")
    if ext in JSON_EXTENSIONS:
        atomic_write_text(path, _points_json(cage.vertices, cage.faces))
        return
    faces = np.column_stack([np.full(len(cage.faces), 3), cage.faces]).ravel()
    write_mesh(pv.PolyData(np.asarray(cage.vertices), faces=faces), path)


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
    them (:func:`hcvis._obj.obj_text`). Vertex and face order are kept in every format.

    Parameters
    ----------
    mesh : pyvista.DataSet
    path : str or path-like
        ``.vtp .vtk .vtu .stl`` through pyvista, ``.obj`` (faithfully, see above, or
        plainly for a mesh read from elsewhere), ``.ply`` (with the point and polygon
        arrays, :func:`hcvis._meshfiles.ply_bytes`), ``.off``, or
        ``.csv .txt .json`` for a polygon (its points in order; ``z`` is dropped when it
        is zero everywhere).
    """
    import pyvista as pv

    path = os.fspath(path)
    ext = _check_extension(path, TEXT_EXTENSIONS + JSON_EXTENSIONS + VTK_EXTENSIONS, "a mesh")
    if ext == ".obj":
        text = _faithful_obj(mesh)
        if text is not None:
            atomic_write_bytes(path, text)
            return
    mesh = _without_records(mesh)
    if ext in (".vtp", ".obj", ".ply", ".stl", ".off") and not isinstance(mesh, pv.PolyData):
        mesh = _as_polydata(mesh)
    if ext == ".vtu" and not isinstance(mesh, pv.UnstructuredGrid):
        mesh = mesh.cast_to_unstructured_grid()
    if ext == ".off":
        atomic_write_text(path, _off_text(mesh))
        return
    if ext == ".obj":
        atomic_write_bytes(path, _plain_obj(mesh))
        return
    if ext == ".ply":
        atomic_write_bytes(path, ply_bytes(mesh))
        return
    if ext in VTK_EXTENSIONS:
        atomic_write_vtk(mesh, path)
        return
    points = np.asarray(mesh.points, dtype=np.float64)
    if _planar(points):
        points = points[:, :2]
    if ext in TEXT_EXTENSIONS:
        atomic_write_text(path, _points_text(points, f"hcvis mesh: {len(points)} points"))
    else:
        atomic_write_text(path, _points_json(points))


# ---------------------------------------------------------------------------------------
# scene files
# ---------------------------------------------------------------------------------------
@dataclass
class SceneFile:
    """What a saved scene holds: the cage, the moved cage, the mesh and view settings.

    Attributes
    ----------
    cage : Cage
        The rest cage.
    moved_vertices : (N, dim) float or None
        Current handle positions; ``None`` means the rest cage.
    mesh : pyvista.DataSet or None
        The mesh to deform (read from ``mesh_path`` when that is given).
    mesh_path : str or None
        Where the mesh lives, relative to the scene file's folder (or absolute). When
        ``None`` the mesh (a :class:`pyvista.PolyData`) is stored inline.
    level : int
    family : str
    selected_vertex : int
    cmap : str
    isolines : int or list of float
        A number of isolines, or the isoline values.
    show_edges, show_labels : bool
    extra : dict
        Any other top-level keys of the file (for example the window's ``"view"``
        settings), written back as they are. Must be JSON-serialisable.
    """

    cage: Cage
    moved_vertices: NDArray[np.float64] | None = None
    mesh: "pv.DataSet | None" = None
    mesh_path: str | None = None
    level: int = 7
    family: str = "harmonic"
    selected_vertex: int = 0
    cmap: str = "viridis"
    isolines: int | list[float] = 10
    show_edges: bool = True
    show_labels: bool = False
    extra: dict[str, Any] = dataclass_field(default_factory=dict)


def is_scene_file(path: str | os.PathLike[str]) -> bool:
    """True if ``path`` is a JSON file whose ``"format"`` is ``"hcvis-scene"``."""
    path = os.fspath(path)
    if _ext(path) not in JSON_EXTENSIONS or not os.path.isfile(path):
        return False
    try:
        data = _load_json(path, _read_text(path))
    except HcvisInputError:
        return False
    return isinstance(data, dict) and data.get("format") == SCENE_FORMAT


def _inline_mesh(mesh: "pv.DataSet") -> dict[str, Any]:
    import pyvista as pv

    if not isinstance(mesh, pv.PolyData):
        raise HcvisInputError(
            f"a {type(mesh).__name__} mesh cannot be stored inside a scene file: "
            f"save it to a file and give mesh_path"
        )
    out: dict[str, Any] = {"points": np.asarray(mesh.points, dtype=np.float64).tolist()}
    for key, flat in (("verts", mesh.verts), ("lines", mesh.lines), ("faces", mesh.faces)):
        cells = _split_cells(np.asarray(flat))
        if cells:
            out[key] = [[int(i) for i in c] for c in cells]
    return out


def _mesh_from_inline(path: str, data: Any) -> "pv.PolyData":
    import pyvista as pv

    if not isinstance(data, dict) or "points" not in data:
        raise FileFormatError(f"{shown_path(path)}: 'mesh' must be an object with 'points' (or 'path')")
    points = _json_array(path, data["points"], "mesh points", columns=(2, 3))
    if points.shape[1] == 2:
        points = np.column_stack([points, np.zeros(len(points))])
    kwargs = {}
    for key in ("verts", "lines", "faces"):
        cells = data.get(key)
        if cells is None:
            continue
        if not isinstance(cells, list) or not all(
            isinstance(c, list) and c and all(isinstance(i, int) and not isinstance(i, bool) for i in c)
            for c in cells
        ):
            raise FileFormatError(f"{shown_path(path)}: mesh {key!r} must be a list of lists of point indices")
        flat = [i for c in cells for i in c]
        if flat and (min(flat) < 0 or max(flat) >= len(points)):
            raise FileFormatError(
                f"{shown_path(path)}: mesh {key!r} refers to a point that does not exist "
                f"(there are {len(points)})"
            )
        kwargs[key] = np.array([x for c in cells for x in (len(c), *c)], dtype=np.int64)
    return pv.PolyData(points, **kwargs)


def write_scene(path: str | os.PathLike[str], scene: SceneFile) -> None:
    """Write ``scene`` as JSON, atomically.

    The mesh is referenced by ``scene.mesh_path`` when that is set (written relative to
    the scene file's folder; the mesh file itself is not written) and stored inline
    otherwise.
    """
    path = os.fspath(path)
    _check_extension(path, JSON_EXTENSIONS, "a scene")
    cage = scene.cage
    cage_data: dict[str, Any] = {"vertices": np.asarray(cage.vertices).tolist()}
    if cage.faces is not None:
        cage_data["faces"] = np.asarray(cage.faces).tolist()
    moved = None if scene.moved_vertices is None else cage.moved(scene.moved_vertices).tolist()
    mesh_entry: dict[str, Any] | None = None
    if scene.mesh_path is not None:
        mesh_path = os.fspath(scene.mesh_path)
        if os.path.isabs(mesh_path):
            folder = os.path.dirname(os.path.abspath(path))
            with contextlib.suppress(ValueError):  # another drive on Windows
                mesh_path = os.path.relpath(mesh_path, folder)
        mesh_entry = {"path": mesh_path.replace(os.sep, "/")}
    elif scene.mesh is not None:
        mesh_entry = _inline_mesh(scene.mesh)
    isolines = scene.isolines
    if not isinstance(isolines, (int, np.integer)):
        isolines = [float(v) for v in isolines]  # type: ignore[union-attr]
    data = {
        "format": SCENE_FORMAT,
        "version": SCENE_VERSION,
        "cage": cage_data,
        "moved_vertices": moved,
        "mesh": mesh_entry,
        "level": int(scene.level),
        "family": str(scene.family),
        "selected_vertex": int(scene.selected_vertex),
        "cmap": str(scene.cmap),
        "isolines": isolines if isinstance(isolines, list) else int(isolines),
        "show_edges": bool(scene.show_edges),
        "show_labels": bool(scene.show_labels),
        **{k: v for k, v in scene.extra.items() if k not in _SCENE_KEYS},
    }
    atomic_write_text(path, _dump_json(data) + "\n")


_SCENE_KEYS = (
    "format", "version", "cage", "moved_vertices", "mesh", "level", "family",
    "selected_vertex", "cmap", "isolines", "show_edges", "show_labels",
)


def read_scene(path: str | os.PathLike[str]) -> SceneFile:
    """Read a scene file written by :func:`write_scene` (or by hand).

    Raises
    ------
    hcvis.FileFormatError
        The file is not an hcvis scene, a value has the wrong type, the moved cage
        does not match the cage, or the referenced mesh cannot be read.
    hcvis.CageError
        The stored cage is invalid.
    """
    path = os.fspath(path)
    _check_extension(path, JSON_EXTENSIONS, "a scene")
    _check_readable(path)
    data = _load_json(path, _read_text(path))
    if not isinstance(data, dict) or data.get("format") != SCENE_FORMAT:
        raise FileFormatError(f'{shown_path(path)}: not an hcvis scene file (no "format": "{SCENE_FORMAT}")')
    version = data.get("version")
    if version != SCENE_VERSION:
        raise FileFormatError(
            f"{shown_path(path)}: scene file version {shown_value(version)} is not supported (this hcvis reads "
            f"version {SCENE_VERSION})"
        )
    cage_data = data.get("cage")
    if not isinstance(cage_data, dict) or "vertices" not in cage_data:
        raise FileFormatError(f"{shown_path(path)}: 'cage' must be an object with 'vertices'")
    vertices = _json_array(path, cage_data["vertices"], "cage vertices", columns=(2, 3))
    faces = _json_faces(path, cage_data["faces"]) if cage_data.get("faces") is not None else None
    try:
        cage = Cage(vertices, faces)
    except CageError as exc:
        raise CageError(f"{shown_path(path)}: {exc}") from None

    moved = None
    if data.get("moved_vertices") is not None:
        moved = _json_array(path, data["moved_vertices"], "moved_vertices", columns=(2, 3))
        if moved.shape != cage.vertices.shape:
            raise FileFormatError(
                f"{shown_path(path)}: 'moved_vertices' has {len(moved)} points of dimension "
                f"{moved.shape[1]}, the cage {cage.n_vertices} of dimension {cage.dim}"
            )

    mesh = None
    mesh_path = None
    mesh_entry = data.get("mesh")
    if isinstance(mesh_entry, dict) and "path" in mesh_entry:
        mesh_path = mesh_entry["path"]
        if not isinstance(mesh_path, str) or not mesh_path:
            raise FileFormatError(f"{shown_path(path)}: mesh 'path' must be a file name")
        full = mesh_path if os.path.isabs(mesh_path) else os.path.join(
            os.path.dirname(os.path.abspath(path)), mesh_path
        )
        try:
            mesh = read_mesh(full)
        except FileFormatError as exc:
            raise FileFormatError(f"{shown_path(path)}: its mesh cannot be read: {exc}") from None
    elif mesh_entry is not None:
        mesh = _mesh_from_inline(path, mesh_entry)

    def get(key: str, kind: type | tuple[type, ...], default: Any) -> Any:
        value = data.get(key, default)
        if isinstance(value, bool) and kind is not bool:
            ok = False
        else:
            ok = isinstance(value, kind)
        if not ok:
            raise FileFormatError(f"{shown_path(path)}: {key!r} has the wrong type ({shown_value(value)})")
        return value

    level = get("level", int, 7)
    family = get("family", str, "harmonic")
    selected = get("selected_vertex", int, 0)
    if not 0 <= selected < cage.n_vertices:
        raise FileFormatError(
            f"{shown_path(path)}: 'selected_vertex' is {selected}, the cage has {cage.n_vertices} vertices"
        )
    cmap = get("cmap", str, "viridis")
    isolines = data.get("isolines", 10)
    if isinstance(isolines, bool) or not (
        isinstance(isolines, int)
        or (isinstance(isolines, list) and all(
            isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
            for v in isolines
        ))
    ):
        raise FileFormatError(
            f"{shown_path(path)}: 'isolines' must be a count or a list of values, got {shown_value(isolines)}"
        )
    if isinstance(isolines, list):
        isolines = [float(v) for v in isolines]
    show_edges = get("show_edges", bool, True)
    show_labels = get("show_labels", bool, False)
    extra = {k: v for k, v in data.items() if k not in _SCENE_KEYS}
    return SceneFile(
        cage=cage,
        moved_vertices=moved,
        mesh=mesh,
        mesh_path=mesh_path,
        level=level,
        family=family,
        selected_vertex=selected,
        cmap=cmap,
        isolines=isolines,
        show_edges=show_edges,
        show_labels=show_labels,
        extra=extra,
    )
