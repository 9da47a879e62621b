"""Surface files read without VTK: OBJ, PLY, STL and OFF, faithfully and memory-safely.

Every reader returns a :class:`pyvista.PolyData` whose points are the file's vertex
records in file order and count, and whose polygons are its faces in file order
(quads and n-gons kept; :func:`fan_triangles` triangulates them the same way for a
rest cage and its moved cage). The bytes never reach a C++ reader: crafted headers
and mutated bodies end in :class:`hcvis.FileFormatError`, never in a crash.

* OBJ: :mod:`hcvis._files.obj` (see there why not trimesh, meshio or VTK).
* PLY: `plyfile <https://github.com/dranjan/python-plyfile>`_ (numpy, ASCII and
  binary, every element and property kept), after the header's counts are checked
  against the file's length.
* STL: numpy. STL stores no shared vertices, three corners per facet: corners at the
  exact same position become one vertex, numbered in the order of their first corner
  (the one rule by which a file's vertices are merged; the mesh's
  ``field_data["hcvis_read_note"]`` states the counts).
* OFF: numpy (``OFF``, ``COFF``, ``NOFF``, ``CNOFF``, ``STOFF`` headers; colours and
  normals after ``x y z`` are read as point data when present on every vertex).
"""

from __future__ import annotations

import re
from typing import TYPE_CHECKING, Any, Iterable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import obj as _obj
from .text import quote, shown_path
from ..errors import FileFormatError

if TYPE_CHECKING:  # pragma: no cover
    import pyvista as pv

__all__ = [
    "read_surface", "fan_triangles", "polygon_cells", "recompute_normals", "READ_NOTE_KEY",
    "SURFACE_EXTENSIONS",
]

SURFACE_EXTENSIONS = (".obj", ".ply", ".stl", ".off")
READ_NOTE_KEY = "hcvis_read_note"


def read_surface(path: str, data: bytes, ext: str) -> "pv.PolyData":
    """The mesh in ``data`` (the bytes of ``path``), read by its extension ``ext``."""
    reader = {".obj": _read_obj, ".ply": _read_ply, ".stl": _read_stl, ".off": _read_off}[ext]
    return reader(path, data)


# ---------------------------------------------------------------------------------------
# building PolyData
# ---------------------------------------------------------------------------------------
def _polydata(
    points: ArrayLike, offsets: NDArray[np.int64] | None = None,
    corners: NDArray[np.int64] | None = None,
    lines: "list[NDArray[np.int64]] | None" = None,
) -> "pv.PolyData":
    import pyvista as pv

    poly = pv.PolyData()  # PolyData(points) would add a vertex cell per point
    poly.points = np.ascontiguousarray(points, dtype=np.float64)
    if offsets is not None and len(offsets) > 1:
        poly.faces = cell_array(offsets, np.asarray(corners))
    if lines:
        line_offsets = np.concatenate([[0], np.cumsum([len(c) for c in lines])])
        poly.lines = cell_array(line_offsets, np.concatenate(lines))
    return poly


def cell_array(offsets: NDArray[Any], corners: NDArray[Any]) -> "pv.CellArray":
    """A ``pyvista.CellArray`` of cells ``corners[offsets[k]:offsets[k + 1]]`` (int64 copies)."""
    import pyvista as pv

    return pv.CellArray.from_arrays(
        np.ascontiguousarray(offsets, dtype=np.int64),  # type: ignore[arg-type]
        np.ascontiguousarray(corners, dtype=np.int64),  # type: ignore[arg-type]
    )  # (pyvista annotates NDArray[int], which an int64 array does not match)


def polygon_cells(poly: "pv.PolyData") -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """(offsets (F + 1,), corners (C,)) of the polygons of ``poly``, in cell order."""
    from vtkmodules.util.numpy_support import vtk_to_numpy

    cells = poly.GetPolys()
    offsets = vtk_to_numpy(cells.GetOffsetsArray()).astype(np.int64)
    corners = vtk_to_numpy(cells.GetConnectivityArray()).astype(np.int64)
    if len(offsets) == 0:
        offsets = np.zeros(1, np.int64)
    return offsets, corners


def recompute_normals(mesh: "pv.DataSet") -> None:
    """Recompute, in place, the ``Normals`` arrays a surface mesh carries for its points.

    Point normals become the unit area-weighted sums of the normals of the polygons
    around each point, cell normals the polygons' unit normals (orientation from each
    polygon's winding, counter-clockwise outward). Other arrays are left alone.
    """
    import pyvista as pv

    if not isinstance(mesh, pv.PolyData) or mesh.GetNumberOfPolys() == 0:
        return
    offsets, corners = polygon_cells(mesh)
    points = np.asarray(mesh.points, dtype=np.float64)
    n_other = mesh.n_verts + mesh.n_lines  # cells before the polygons in cell order
    pd, cd = mesh.point_data, mesh.cell_data
    name = pd.active_normals_name or ("Normals" if "Normals" in pd else None)
    if name is not None and np.asarray(pd[name]).shape == points.shape:
        pd[name] = _obj.point_normals(points, offsets, corners).astype(np.asarray(pd[name]).dtype)
    cname = cd.active_normals_name or ("Normals" if "Normals" in cd else None)
    if cname is not None and np.asarray(cd[cname]).shape == (mesh.n_cells, 3) and mesh.n_strips == 0:
        values = np.array(cd[cname])
        values[n_other:] = _obj._unit(_obj.polygon_normals(points, offsets, corners))
        cd[cname] = values


def fan_triangles(offsets: NDArray[np.int64], corners: NDArray[np.int64]) -> NDArray[np.int64]:
    """(T, 3) int: every polygon split into a fan from its first corner, in order.

    A polygon ``(a, b, c, d, ...)`` gives ``(a, b, c), (a, c, d), ...``. The rule uses
    the corners only, never positions, so a rest cage and its moved cage (same faces)
    always get the same triangles.
    """
    sizes = np.diff(offsets)
    n_tri = np.maximum(sizes - 2, 0)
    face = np.repeat(np.arange(len(sizes)), n_tri)
    k = np.arange(int(n_tri.sum())) - np.repeat(np.cumsum(n_tri) - n_tri, n_tri)
    first = offsets[:-1][face]
    return np.column_stack(
        [corners[first], corners[first + k + 1], corners[first + k + 2]]
    ).astype(np.int64)


def _check_indices(path: str, corners: NDArray[np.int64], n_points: int, what: str = "a face") -> None:
    if corners.size and (corners.min() < 0 or corners.max() >= n_points):
        bad = corners[(corners < 0) | (corners >= n_points)][0]
        raise FileFormatError(
            f"{shown_path(path)}: {what} refers to vertex {int(bad)}, but there are {n_points}"
        )


def _check_finite(path: str, points: NDArray[np.float64]) -> None:
    bad = np.flatnonzero(~np.isfinite(points).all(axis=1))
    if bad.size:
        raise FileFormatError(f"{shown_path(path)}: vertex {bad[0]} has a non-finite coordinate")


# ---------------------------------------------------------------------------------------
# OBJ
# ---------------------------------------------------------------------------------------
def _read_obj(path: str, data: bytes) -> "pv.PolyData":
    rec = _obj.parse_obj(shown_path(path), data)
    poly = _polydata(rec.vertices, rec.face_offsets, rec.corner_v, rec.lines)
    n = len(rec.vertices)
    # one texture coordinate / normal per vertex when the corners allow it (no seams)
    for corner_idx, values, name in (
        (rec.corner_vt, rec.texcoords, "Texture Coordinates"),
        (rec.corner_vn, rec.normals, "Normals"),
    ):
        per_vertex = _per_vertex(rec.corner_v, corner_idx, n)
        if per_vertex is not None:
            poly.point_data[name] = values[per_vertex]
    if "Texture Coordinates" in poly.point_data:
        poly.point_data.active_texture_coordinates_name = "Texture Coordinates"
    if "Normals" in poly.point_data:
        poly.point_data.active_normals_name = "Normals"
    fd = poly.field_data
    fd[_obj.SOURCE_KEY] = np.frombuffer(data, dtype=np.uint8)
    # field data holds no empty arrays: an absent key means no records
    records: tuple[tuple[str, NDArray[Any]], ...] = (
        (_obj.TEXCOORDS_KEY, rec.texcoords), (_obj.NORMALS_KEY, rec.normals),
        (_obj.CORNER_VT_KEY, rec.corner_vt), (_obj.CORNER_VN_KEY, rec.corner_vn))
    for key, record in records:
        if len(record):
            fd[key] = record
    fd[_obj.FACES_DIGEST_KEY] = np.array([_obj.faces_digest(*polygon_cells(poly))])
    return poly


def _per_vertex(
    corner_v: NDArray[np.int64], corner_idx: NDArray[np.int64], n_vertices: int
) -> NDArray[np.int64] | None:
    """Index of each vertex's one record, if every vertex is used by corners that all
    name the same record; else None (seams, or vertices no face uses)."""
    if corner_idx.size == 0 or np.any(corner_idx < 0):
        return None
    chosen = np.full(n_vertices, -1, np.int64)
    chosen[corner_v] = corner_idx
    if np.any(chosen < 0) or np.any(chosen[corner_v] != corner_idx):
        return None
    return chosen


# ---------------------------------------------------------------------------------------
# STL
# ---------------------------------------------------------------------------------------
_STL_VERTEX = re.compile(rb"vertex\s+(\S+)\s+(\S+)\s+(\S+)")


def _read_stl(path: str, data: bytes) -> "pv.PolyData":
    shown = shown_path(path)
    corners = None
    if len(data) >= 84:
        n = int(np.frombuffer(data[80:84], dtype="<u4")[0])
        if len(data) == 84 + 50 * n:
            facet = np.dtype([("normal", "<f4", 3), ("corners", "<f4", (3, 3)), ("attr", "<u2")])
            records = np.frombuffer(data, dtype=facet, count=n, offset=84)
            corners = records["corners"].reshape(-1, 3).astype(np.float64)
    if corners is None:
        head = data[:1000].lstrip()
        if not head[:5].lower() == b"solid" or b"\x00" in data:
            raise FileFormatError(
                f"{shown}: not an STL file (a binary STL of N facets is 84 + 50 N bytes; "
                f"an ASCII one starts with 'solid')"
            )
        found = _STL_VERTEX.findall(data)
        try:
            corners = np.array(found, dtype=np.float64).reshape(-1, 3)
        except ValueError:
            bad = next(v for v in found if not _all_numbers(v))
            raise FileFormatError(
                f"{shown}: a 'vertex' line holds something that is not a number "
                f"({quote(b' '.join(bad).decode('utf-8', 'replace'), limit=60)})"
            ) from None
        if len(corners) % 3:
            raise FileFormatError(f"{shown}: {len(corners)} vertex lines is not 3 per facet")
    if len(corners) == 0:
        raise FileFormatError(f"{shown}: holds no facets")
    _check_finite(path, corners)
    unique, first, inverse = np.unique(corners, axis=0, return_index=True, return_inverse=True)
    order = np.argsort(first, kind="stable")  # number vertices by their first corner
    rank = np.empty(len(order), np.int64)
    rank[order] = np.arange(len(order))
    faces = rank[inverse.ravel()]
    n_facets = len(corners) // 3
    poly = _polydata(unique[order], np.arange(0, 3 * n_facets + 1, 3), faces)
    poly.field_data[READ_NOTE_KEY] = np.array([
        f"{shown}: STL has no shared vertices: its {len(corners)} facet corners at "
        f"{len(unique)} distinct positions became {len(unique)} vertices "
        f"({n_facets} triangles)"
    ])
    return poly


def _all_numbers(values: Iterable[str | bytes]) -> bool:
    try:
        [float(v) for v in values]
    except ValueError:
        return False
    return True


# ---------------------------------------------------------------------------------------
# OFF
# ---------------------------------------------------------------------------------------
def _read_off(path: str, data: bytes) -> "pv.PolyData":
    shown = shown_path(path)
    if b"\x00" in data:
        raise FileFormatError(f"{shown}: not an OFF file (it holds binary data)")
    text = data.decode("utf-8", "replace")
    lines = [ln.split("#", 1)[0].split() for ln in text.splitlines()]
    numbered = [(k + 1, ln) for k, ln in enumerate(lines) if ln]
    if not numbered:
        raise FileFormatError(f"{shown}: holds nothing")
    lineno, first = numbered[0]
    keyword = first[0]
    if not re.fullmatch(r"(ST)?C?N?OFF", keyword):
        raise FileFormatError(
            f"{shown} line {lineno}: not an OFF file (it starts with {quote(keyword, limit=20)}, "
            f"not 'OFF')"
        )
    rest, at = first[1:], 1
    if not rest:
        if len(numbered) < 2:
            raise FileFormatError(f"{shown}: no counts after 'OFF'")
        lineno, rest = numbered[1]
        at = 2
    try:
        n_v, n_f = int(rest[0]), int(rest[1])
    except (IndexError, ValueError):
        raise FileFormatError(
            f"{shown} line {lineno}: expected the counts 'vertices faces edges'"
        ) from None
    remaining = len(numbered) - at
    if n_v < 1 or n_f < 0 or n_v + n_f > remaining:
        raise FileFormatError(
            f"{shown} line {lineno}: claims {n_v} vertices and {n_f} faces, the file has "
            f"{remaining} lines after it"
        )
    vertex_lines = numbered[at : at + n_v]
    face_lines = numbered[at + n_v : at + n_v + n_f]
    width = len(vertex_lines[0][1])
    try:
        if all(len(ln) == width for _, ln in vertex_lines):
            values = np.array([ln for _, ln in vertex_lines], dtype=np.float64)
        else:
            values = np.array([ln[:3] for _, ln in vertex_lines], dtype=np.float64)
    except ValueError:
        k, ln = next((k, ln) for k, ln in vertex_lines if not _all_numbers(ln) or len(ln) < 3)
        raise FileFormatError(f"{shown} line {k}: a vertex needs 3 numbers ({quote(' '.join(ln))})") from None
    if values.shape[1] < 3:
        raise FileFormatError(f"{shown}: a vertex needs 3 numbers, found {values.shape[1]}")
    points = values[:, :3]
    _check_finite(path, points)
    sizes, corners = [], []
    for k, ln in face_lines:
        try:
            m = int(ln[0])
            idx = [int(t) for t in ln[1 : 1 + m]]
        except ValueError:
            raise FileFormatError(f"{shown} line {k}: a face is 'n i1 ... in' ({quote(' '.join(ln))})") from None
        if m < 3 or len(idx) != m:
            raise FileFormatError(f"{shown} line {k}: a face needs n >= 3 and n indices")
        sizes.append(m)
        corners.extend(idx)
    huge = next((c for c in corners if not -(2**62) < c < 2**62), None)
    if huge is not None:  # np.array(..., int64) raised OverflowError for 2**63 (#24)
        raise FileFormatError(f"{shown}: a face refers to vertex {quote(str(huge), limit=30)}, "
                              f"but there are {len(points)} vertices")
    corner_arr = np.array(corners, dtype=np.int64)
    _check_indices(path, corner_arr, len(points))
    offsets = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
    poly = _polydata(points, offsets, corner_arr)
    extra = values[:, 3:]
    if "N" in keyword and extra.shape[1] >= 3:
        poly.point_data["Normals"] = extra[:, :3]
        extra = extra[:, 3:]
    if "C" in keyword and extra.shape[1] >= 3:
        poly.point_data["Colors"] = extra
    return poly


# ---------------------------------------------------------------------------------------
# PLY
# ---------------------------------------------------------------------------------------
_PLY_SIZES = {
    "char": 1, "uchar": 1, "int8": 1, "uint8": 1, "short": 2, "ushort": 2, "int16": 2,
    "uint16": 2, "int": 4, "uint": 4, "int32": 4, "uint32": 4, "float": 4, "float32": 4,
    "double": 8, "float64": 8,
}
_MAX_PLY_HEADER = 64 * 1024


def _check_ply_header(path: str, data: bytes) -> None:
    """Refuse a PLY whose header claims more records than the file can hold."""
    shown = shown_path(path)
    if not data.startswith(b"ply"):
        raise FileFormatError(f"{shown}: not a PLY file (it does not start with 'ply')")
    end = data.find(b"end_header", 0, _MAX_PLY_HEADER)
    if end < 0:
        raise FileFormatError(f"{shown}: no 'end_header' in the first {_MAX_PLY_HEADER} bytes")
    header = data[:end].decode("ascii", "replace").splitlines()
    body = len(data) - data.find(b"\n", end) - 1
    fmt = None
    elements: list[tuple[str, int, list[tuple[str, ...]]]] = []
    for line in header[1:]:
        words = line.split()
        if not words or words[0] in ("comment", "obj_info"):
            continue
        if words[0] == "format" and len(words) >= 2:
            fmt = words[1]
        elif words[0] == "element" and len(words) == 3:
            try:
                count = int(words[2])
            except ValueError:
                raise FileFormatError(f"{shown}: element count {quote(words[2], limit=30)} is not a number") from None
            if count < 0:
                raise FileFormatError(f"{shown}: element {quote(words[1], limit=30)} has a negative count")
            elements.append((words[1], count, []))
        elif words[0] == "property" and elements:
            elements[-1][2].append(tuple(words[1:]))
    if fmt not in ("ascii", "binary_little_endian", "binary_big_endian"):
        raise FileFormatError(f"{shown}: unknown PLY format {quote(str(fmt), limit=30)}")
    least = 0  # the fewest bytes the claimed records can take
    for name, count, props in elements:
        if fmt == "ascii":
            per = 2 * max(len(props), 1)  # a digit and a separator each
        else:
            per = 0
            for prop in props:
                if prop and prop[0] == "list" and len(prop) >= 3:
                    per += _PLY_SIZES.get(prop[1], 1)  # at least the list's length
                elif prop:
                    per += _PLY_SIZES.get(prop[0], 1)
        if not props:
            # an element of 10**12 records and no properties made plyfile loop for ever
            # (#24): no real file has one; count each record as a byte at least
            per = max(per, 1)
        least += per * count
    if least > body:
        counts = ", ".join(f"{count} {quote(name, limit=20)}" for name, count, _ in elements)
        raise FileFormatError(
            f"{shown}: the header claims {counts} records, which need at least {least} bytes; "
            f"the file has {body} after its header (truncated or corrupt)"
        )


def _read_ply(path: str, data: bytes) -> "pv.PolyData":
    import io

    from plyfile import PlyData

    shown = shown_path(path)
    _check_ply_header(path, data)
    try:
        ply = PlyData.read(io.BytesIO(data))
    except Exception as exc:  # plyfile raises PlyParseError, ValueError, ... on bad files
        raise FileFormatError(f"{shown}: not a readable PLY file ({quote(_short(exc), limit=120)})") from None
    if "vertex" not in ply:
        raise FileFormatError(f"{shown}: no 'vertex' element")
    vertex = ply["vertex"].data
    names = vertex.dtype.names or ()
    if not all(k in names for k in "xyz"):
        raise FileFormatError(f"{shown}: the vertices have no x, y, z properties")
    for k in "xyz":
        if vertex[k].dtype.kind not in "iuf":  # a list property (#24: a traceback)
            raise FileFormatError(f"{shown}: vertex property {k!r} must be a number, not a list")
    points = np.column_stack([np.asarray(vertex[k], dtype=np.float64) for k in "xyz"])
    if len(points) == 0:
        raise FileFormatError(f"{shown}: holds no vertices")
    _check_finite(path, points)
    offsets = corners = None
    if "face" in ply:
        face = ply["face"].data
        key = next((k for k in ("vertex_indices", "vertex_index") if k in (face.dtype.names or ())), None)
        if key is None:
            raise FileFormatError(f"{shown}: the faces have no vertex_indices property")
        lists = face[key]
        if lists.dtype != object:  # a scalar property (#24: a traceback)
            raise FileFormatError(f"{shown}: the face property {key!r} must be a list of vertex indices")
        if np.dtype(ply["face"].ply_property(key).val_dtype).kind == "f":
            # float indices were truncated silently (#24)
            raise FileFormatError(f"{shown}: the face property {key!r} holds floats; vertex indices are whole numbers")
        sizes = np.array([len(f) for f in lists], dtype=np.int64)
        if sizes.size and sizes.min() < 3:
            raise FileFormatError(f"{shown}: face {int(np.argmin(sizes))} has fewer than 3 corners")
        corners = np.concatenate([np.asarray(f, dtype=np.int64) for f in lists]) if len(lists) else np.zeros(0, np.int64)
        _check_indices(path, corners, len(points))
        offsets = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
    poly = _polydata(points, offsets, corners)
    if offsets is not None:
        face = ply["face"].data
        for k in face.dtype.names or ():
            if k not in ("vertex_indices", "vertex_index") and face[k].dtype.kind in "biuf":
                poly.cell_data[k] = np.asarray(face[k])
    used = {"x", "y", "z"}
    for group, name in ((("nx", "ny", "nz"), "Normals"), (("u", "v"), "Texture Coordinates"),
                        (("s", "t"), "Texture Coordinates"), (("texture_u", "texture_v"), "Texture Coordinates"),
                        (("red", "green", "blue"), "RGB")):
        if all(k in names for k in group) and name not in poly.point_data:
            poly.point_data[name] = np.column_stack([np.asarray(vertex[k]) for k in group])
            used.update(group)
    for k in names:
        if k not in used and vertex[k].dtype != object:
            poly.point_data[k] = np.asarray(vertex[k])
    if "Texture Coordinates" in poly.point_data:
        poly.point_data.active_texture_coordinates_name = "Texture Coordinates"
    return poly


def _short(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return text[0] if text else type(exc).__name__


def ply_bytes(mesh: "pv.PolyData") -> bytes:
    """A binary PLY of ``mesh`` with its point and polygon arrays (plyfile).

    Vertices and faces in the mesh's order; ``x y z`` as doubles (exact); ``Normals``
    as ``nx ny nz``, texture coordinates as ``s t``, ``RGB`` as ``red green blue``;
    every other numeric point array as a vertex property (``name`` or ``name_k`` per
    component) and every numeric cell array of a polygon-only mesh as a face property.
    """
    import io

    from plyfile import PlyData, PlyElement

    points = np.asarray(mesh.points, dtype=np.float64)
    columns: list[tuple[str, np.ndarray]] = [("x", points[:, 0]), ("y", points[:, 1]), ("z", points[:, 2])]
    pd = mesh.point_data
    tname = pd.active_texture_coordinates_name
    for name in pd.keys():
        values = np.asarray(pd[name])
        if values.dtype.kind not in "biuf" or len(values) != len(points):
            continue
        if name == "Normals" and values.shape[1:] == (3,):
            columns += [(k, values[:, i]) for i, k in enumerate(("nx", "ny", "nz"))]
        elif name == tname and values.ndim == 2 and values.shape[1] >= 2:
            columns += [("s", values[:, 0]), ("t", values[:, 1])]
        elif name == "RGB" and values.shape[1:] == (3,):
            columns += [(k, values[:, i].astype(np.uint8)) for i, k in enumerate(("red", "green", "blue"))]
        elif values.ndim == 1:
            columns.append((name, values))
        else:
            flat = values.reshape(len(values), -1)
            columns += [(f"{name}_{i}", flat[:, i]) for i in range(flat.shape[1])]
    safe = [(_ply_name(n), v) for n, v in columns]
    vertex = np.empty(len(points), dtype=[(n, v.dtype if v.dtype != bool else np.uint8) for n, v in safe])
    for n, v in safe:
        vertex[n] = v
    elements = [PlyElement.describe(vertex, "vertex")]
    offsets, corners = polygon_cells(mesh)
    if len(offsets) > 1:
        sizes = np.diff(offsets)
        face_fields = [("vertex_indices", object)]
        extra = []
        if mesh.n_cells == len(sizes):  # polygons only: the cell arrays are the faces'
            for name in mesh.cell_data.keys():
                values = np.asarray(mesh.cell_data[name])
                if values.dtype.kind in "biuf" and values.ndim == 1:
                    extra.append((_ply_name(name), values))
        face = np.empty(len(sizes), dtype=face_fields + [(n, v.dtype) for n, v in extra])
        face["vertex_indices"] = np.split(corners.astype(np.int32), offsets[1:-1])
        for n, v in extra:
            face[n] = v
        elements.append(PlyElement.describe(
            face, "face", val_types={"vertex_indices": "i4"}, len_types={"vertex_indices": "u1" if sizes.max() < 256 else "u4"}
        ))
    out = io.BytesIO()
    PlyData(elements, text=False, byte_order="<").write(out)
    return out.getvalue()


def _ply_name(name: str) -> str:
    """A PLY property name: no white space."""
    return re.sub(r"\s+", "_", str(name)) or "unnamed"
