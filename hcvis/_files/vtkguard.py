"""Checks that keep untrusted bytes away from VTK's C++ readers.

VTK's readers trust a file's header: a ``.vtp`` claiming ``NumberOfPoints="9e11"``, a
``.vti`` whose ``WholeExtent`` was edited to millions or a legacy ``.vtk`` claiming
``POINTS 4000000000`` make them allocate or read past the data, and the process dies
(SIGSEGV, SIGABRT, "double free"): no Python ``except`` can catch that. So before a
reader sees a file, :func:`check_vtk_file` checks every size the header states against
the bytes that are really there:

* XML (``.vtp .vtu .vti``): the counts of each ``Piece`` (or its ``Extent``), each
  ``DataArray``'s type, components and encoding, and its data block: the length
  prefix (``header_type``) of raw and base64 blocks, and the block table of
  compressed ones, must agree with the array's declared size and fit in the file.
* legacy ``.vtk``: every count (``POINTS``, ``POLYGONS``, ``CELLS``, ``POINT_DATA``,
  ``DIMENSIONS`` ...) times its item size must fit in the file (twice that for ASCII,
  a digit and a separator per number).

:func:`read_vtk_file` then lets VTK read the file only in a child process with resource
limits (:mod:`hcvis._files.vtk_child`), since checks of sizes alone did not stop every
crash (polyhedron cells, XML nested 200,000 deep: issue #24), and :func:`check_cells`
checks the connectivity handed back (a polyline that names point 99 of 4) before
anything walks it.
"""

from __future__ import annotations

import base64
import os
import re
import struct
from typing import TYPE_CHECKING

import numpy as np

from .text import check_regular_file, quote, shown_path
from ..errors import FileFormatError

if TYPE_CHECKING:  # pragma: no cover
    import pyvista as pv

__all__ = ["check_vtk_file", "read_vtk_file", "check_cells", "VTK_XML", "VTK_LEGACY"]

VTK_XML = {".vtp": "PolyData", ".vtu": "UnstructuredGrid", ".vti": "ImageData"}
VTK_LEGACY = (".vtk",)

_TYPES = {
    "Int8": 1, "UInt8": 1, "Int16": 2, "UInt16": 2, "Int32": 4, "UInt32": 4,
    "Int64": 8, "UInt64": 8, "Float32": 4, "Float64": 8,
}
_MAX_COUNT = 2**40            # no real piece has this many points or cells
_ZLIB_RATIO = 1032            # deflate cannot expand data more than this
_TAG = re.compile(rb"<(/?)([A-Za-z]+)([^<>]*?)(/?)>")
_ATTR = re.compile(rb"""([A-Za-z_]+)\s*=\s*(?:"([^"]*)"|'([^']*)')""")


def _attrs(raw: bytes) -> dict[str, str]:
    """The attributes of an XML tag, in double or single quotes (both are XML)."""
    return {k.decode("ascii", "replace"): (dq or sq).decode("ascii", "replace")
            for k, dq, sq in _ATTR.findall(raw)}


def _bad(path: str, why: str) -> FileFormatError:
    ext = os.path.splitext(path)[1].lower()
    return FileFormatError(f"{shown_path(path)}: not a readable {ext} file ({why})")


def _int_attr(path: str, attrs: dict[str, str], key: str, default: int | None = None) -> int:
    raw = attrs.get(key)
    if raw is None:
        if default is None:
            raise _bad(path, f"no {key}")
        return default
    try:
        value = int(raw)
    except ValueError:
        raise _bad(path, f"{key} is {quote(raw, limit=30)}, not a whole number") from None
    if not 0 <= value <= _MAX_COUNT:
        raise _bad(path, f"{key} = {quote(raw, limit=30)} is out of range")
    return value


# ---------------------------------------------------------------------------------------
# XML
# ---------------------------------------------------------------------------------------
def _check_xml(path: str, data: bytes, kind: str) -> int:
    size = len(data)
    appended_at = data.find(b"<AppendedData")
    head = data if appended_at < 0 else data[:appended_at]
    appended = b""
    if appended_at >= 0:
        underscore = data.find(b"_", data.find(b">", appended_at))
        if underscore < 0:
            raise _bad(path, "AppendedData without its '_' marker")
        appended = data[underscore + 1 :]
        tail = appended.rfind(b"</AppendedData>")
        appended_encoding = _attrs(data[appended_at : data.find(b">", appended_at)]).get("encoding", "raw")
        if tail >= 0:
            appended = appended[:tail]
    root = None
    compressed = False
    header_bytes = 4
    n_points = n_cells = 0
    counts: dict[str, int] = {}
    section: list[str] = []
    pending: tuple[dict[str, str], int, int] | None = None  # DataArray awaiting content
    total_claimed = 0
    for match in _TAG.finditer(head):
        closing, name, raw_attrs, selfclose = (g.decode("ascii", "replace") for g in match.groups())
        if name in ("xml",):
            continue
        attrs = _attrs(match.group(3))
        if closing:
            if name in ("DataArray", "Array") and pending is not None:
                _check_inline(path, pending, head[pending[2] : match.start()], compressed, header_bytes)
                pending = None
            if section and section[-1] == name:
                section.pop()
            continue
        if name == "VTKFile":
            root = attrs
            if attrs.get("type") != kind:
                raise _bad(path, f"a {VTK_KIND_NAMES.get(kind, kind)} file must have type={kind!r}, not {quote(attrs.get('type', ''), limit=30)}")
            if attrs.get("header_type", "UInt32") not in ("UInt32", "UInt64"):
                raise _bad(path, f"header_type {quote(attrs.get('header_type', ''), limit=30)} is unknown")
            header_bytes = 8 if attrs.get("header_type") == "UInt64" else 4
            compressor = attrs.get("compressor")
            if compressor not in (None, "", "vtkZLibDataCompressor"):
                raise _bad(path, f"compressor {quote(compressor, limit=40)} is not supported (zlib only)")
            compressed = bool(compressor)
            if attrs.get("byte_order", "LittleEndian") != "LittleEndian":
                raise _bad(path, "big-endian VTK files are not supported")
        elif name == "Piece":
            if kind == "ImageData":
                extent = _extent(path, attrs.get("Extent", ""))
                dims = [extent[2 * k + 1] - extent[2 * k] + 1 for k in range(3)]
                n_points = dims[0] * dims[1] * dims[2]
                n_cells = int(np.prod([max(d - 1, 1) for d in dims]))
            else:
                n_points = _int_attr(path, attrs, "NumberOfPoints")
                n_cells = _int_attr(path, attrs, "NumberOfCells", 0)
                counts = {k: _int_attr(path, attrs, f"NumberOf{k}", 0) for k in ("Verts", "Lines", "Strips", "Polys")}
                if kind == "PolyData":
                    n_cells = sum(counts.values())
            if n_points > _MAX_COUNT or max(n_points, n_cells) > size * _ZLIB_RATIO:
                raise _bad(
                    path, f"its Piece claims {n_points} points and {n_cells} cells, more than "
                    f"a {size}-byte file can hold"
                )
        elif name == "ImageData" and kind == "ImageData":
            extent = _extent(path, attrs.get("WholeExtent", ""))
            dims = [extent[2 * k + 1] - extent[2 * k] + 1 for k in range(3)]
            if np.prod(np.array(dims, dtype=np.float64)) > _MAX_COUNT:
                raise _bad(path, f"WholeExtent claims {dims[0]} x {dims[1]} x {dims[2]} points")
        elif name == "Array" and attrs.get("type") == "String":
            # strings: at least one byte (the terminating NUL) a value
            strings = _int_attr(path, attrs, "NumberOfTuples", 0)
            values = strings * _int_attr(path, attrs, "NumberOfComponents", 1)
            where = section[-1] if section else ""
            declared = {"PointData": n_points, "CellData": n_cells}.get(where)
            if declared is not None and strings not in (0, declared):
                raise _bad(path, f"string array {quote(attrs.get('Name', ''), limit=40)} claims "
                                 f"{strings} values for {declared} {'points' if where == 'PointData' else 'cells'}")
            if values > size * (_ZLIB_RATIO if compressed else 1):
                raise _bad(path, f"string array {quote(attrs.get('Name', ''), limit=40)} claims "
                                 f"{values} values in a {size}-byte file")
        elif name in ("DataArray", "Array"):
            dtype = attrs.get("type", "")
            if dtype not in _TYPES:
                raise _bad(path, f"DataArray type {quote(dtype, limit=30)} is not supported")
            comps = _int_attr(path, attrs, "NumberOfComponents", 1)
            if not 1 <= comps <= 1 << 20:
                raise _bad(path, f"NumberOfComponents {comps} is out of range")
            where = section[-1] if section else ""
            array_name = attrs.get("Name", "")
            declared_tuples = _tuples(path, where, array_name, attrs, n_points, n_cells, counts)
            expected = -1 if declared_tuples is None else declared_tuples * comps * _TYPES[dtype]
            if expected > 0:
                total_claimed += expected
            fmt = attrs.get("format", "ascii")
            if fmt == "appended":
                offset = _int_attr(path, attrs, "offset", 0)
                _check_block(path, appended, offset, expected, compressed, header_bytes,
                             base64_encoded=appended_encoding == "base64")
            elif fmt in ("binary", "ascii"):
                if selfclose:
                    if expected > 0:
                        raise _bad(path, f"array {quote(array_name, limit=40)} has no data")
                else:
                    pending = (attrs | {"_expected": str(expected)}, expected, match.end())
            else:
                raise _bad(path, f"DataArray format {quote(fmt, limit=30)} is unknown")
            if not selfclose:
                section.append(name)
            continue
        if not selfclose and name != "DataArray":
            section.append(name)
    if root is None:
        raise _bad(path, "no <VTKFile> element")
    limit = size * (_ZLIB_RATIO if compressed else 1) + 1024
    if total_claimed > limit:
        raise _bad(path, f"its header claims {total_claimed} bytes of arrays in a {size}-byte file")
    return total_claimed


VTK_KIND_NAMES = {"PolyData": ".vtp", "UnstructuredGrid": ".vtu", "ImageData": ".vti"}


def _extent(path: str, raw: str) -> list[int]:
    try:
        values = [int(t) for t in raw.split()]
    except ValueError:
        raise _bad(path, f"extent {quote(raw, limit=60)} is not six whole numbers") from None
    if len(values) != 6 or any(values[2 * k + 1] < values[2 * k] for k in range(3)):
        raise _bad(path, f"extent {quote(raw, limit=60)} is not six whole numbers, low <= high")
    if any(abs(v) > 2**31 for v in values):
        raise _bad(path, f"extent {quote(raw, limit=60)} is out of range")
    dims = [values[2 * k + 1] - values[2 * k] + 1 for k in range(3)]
    if float(dims[0]) * dims[1] * dims[2] > _MAX_COUNT:
        raise _bad(path, f"extent claims {dims[0]} x {dims[1]} x {dims[2]} points")
    return values


def _tuples(
    path: str, where: str, name: str, attrs: dict[str, str], n_points: int | None,
    n_cells: int | None, counts: dict[str, int],
) -> int | None:
    """Declared number of tuples of an array (None when the header cannot tell)."""
    if where in ("PointData", "Points"):
        return n_points
    if where == "CellData":
        return n_cells
    if where == "FieldData":
        return _int_attr(path, attrs, "NumberOfTuples", 0) or None
    if where == "Cells":
        return n_cells if name in ("types", "offsets") else None
    if where in ("Verts", "Lines", "Strips", "Polys"):
        return counts.get(where, 0) if name == "offsets" else None
    return None


def _block_sizes(path: str, header: bytes, header_bytes: int, compressed: bool) -> tuple[int, int, int]:
    """(uncompressed size, stored size, header length) of a data block's header."""
    fmt = "<Q" if header_bytes == 8 else "<I"
    if not compressed:
        if len(header) < header_bytes:
            raise _bad(path, "a data block is cut short")
        (n,) = struct.unpack_from(fmt, header)
        return n, n, header_bytes
    if len(header) < 3 * header_bytes:
        raise _bad(path, "a compressed data block is cut short")
    n_blocks, block, last = struct.unpack_from("<" + fmt[1] * 3, header)
    if n_blocks > len(header):
        raise _bad(path, f"a compressed block table claims {n_blocks} blocks")
    need = (3 + n_blocks) * header_bytes
    if len(header) < need:
        raise _bad(path, "a compressed block table is cut short")
    sizes = struct.unpack_from("<" + fmt[1] * n_blocks, header, 3 * header_bytes)
    raw = 0 if n_blocks == 0 else (n_blocks - 1) * block + (last or block)
    return raw, int(sum(sizes)), need


def _check_sizes(
    path: str, raw: int, stored: int, available: int, expected: int, compressed: bool
) -> None:
    if stored > available:
        raise _bad(path, f"a data block claims {stored} bytes, {available} are there")
    if compressed and raw > stored * _ZLIB_RATIO + 64:
        raise _bad(path, f"a compressed data block claims to expand {stored} bytes to {raw}")
    if expected >= 0 and raw != expected:
        raise _bad(path, f"a data block holds {raw} bytes, its array needs {expected}")


def _check_block(path: str, appended: bytes, offset: int, expected: int, compressed: bool,
                 header_bytes: int, *, base64_encoded: bool) -> None:
    if offset >= len(appended):
        raise _bad(path, f"an array's offset {offset} is past the end of the appended data")
    block = appended[offset:]
    if base64_encoded:
        _check_base64(path, block, expected, compressed, header_bytes)
        return
    header = block[: (3 + min(len(block) // header_bytes, 1 << 24)) * header_bytes] if compressed else block[:header_bytes]
    raw, stored, used = _block_sizes(path, header if not compressed else block, header_bytes, compressed)
    _check_sizes(path, raw, stored, len(block) - used, expected, compressed)


def _b64(path: str, text: bytes) -> bytes:
    try:
        return base64.b64decode(text, validate=False)
    except (ValueError, TypeError):
        raise _bad(path, "a data block is not valid base64") from None


def _check_base64(
    path: str, text: bytes, expected: int, compressed: bool, header_bytes: int
) -> None:
    text = text.lstrip()
    if not compressed:
        head = _b64(path, text[: 4 * ((header_bytes + 2) // 3) + 4])
        raw, _, _ = _block_sizes(path, head, header_bytes, False)
        available = len(text.split(b"<", 1)[0].strip()) * 3 // 4
        _check_sizes(path, raw, raw, available, expected, False)
        return
    first = _b64(path, text[: 4 * ((3 * header_bytes + 2) // 3)])
    if len(first) < 3 * header_bytes:
        raise _bad(path, "a compressed data block is cut short")
    fmt = "<Q" if header_bytes == 8 else "<I"
    (n_blocks,) = struct.unpack_from(fmt, first)
    if n_blocks > len(text):
        raise _bad(path, f"a compressed block table claims {n_blocks} blocks")
    table_chars = 4 * (((3 + n_blocks) * header_bytes + 2) // 3)
    table = _b64(path, text[:table_chars])
    raw, stored, _ = _block_sizes(path, table, header_bytes, True)
    available = len(text.split(b"<", 1)[0].strip()) * 3 // 4
    _check_sizes(path, raw, stored, available, expected, True)


def _check_inline(
    path: str, pending: tuple[dict[str, str], int, int], content: bytes, compressed: bool,
    header_bytes: int,
) -> None:
    attrs, expected, _ = pending
    if attrs.get("format") == "binary":
        _check_base64(path, content, expected, compressed, header_bytes)
        return
    # ascii: at least a digit and a separator per number
    if expected > 0:
        numbers = expected // _TYPES[attrs["type"]]
        if 2 * numbers > len(content) + 1:
            raise _bad(path, f"array {quote(attrs.get('Name', ''), limit=40)} claims {numbers} numbers in {len(content)} bytes")


# ---------------------------------------------------------------------------------------
# legacy .vtk
# ---------------------------------------------------------------------------------------
_LEGACY_SIZES = {
    "bit": 1, "unsigned_char": 1, "char": 1, "unsigned_short": 2, "short": 2,
    "unsigned_int": 4, "int": 4, "unsigned_long": 8, "long": 8, "float": 4, "double": 8,
    "vtktypeint64": 8, "vtktypeuint64": 8, "vtkidtype": 8,
}
_LEGACY_KEY = re.compile(
    rb"(?m)^[ \t]*(POINTS|VERTICES|LINES|POLYGONS|TRIANGLE_STRIPS|CELLS|CELL_TYPES|POINT_DATA|"
    rb"CELL_DATA|DIMENSIONS|SCALARS|VECTORS|NORMALS|TEXTURE_COORDINATES|TENSORS|FIELD|"
    rb"OFFSETS|CONNECTIVITY|X_COORDINATES|Y_COORDINATES|Z_COORDINATES|LOOKUP_TABLE|"
    rb"COLOR_SCALARS)\b([^\n]*)"
)


def _check_legacy(path: str, data: bytes) -> None:
    lines = data[:4096].split(b"\n", 4)
    if len(lines) < 4 or not lines[0].startswith(b"# vtk DataFile"):
        raise _bad(path, "not a legacy VTK file (no '# vtk DataFile' first line)")
    mode = lines[2].strip().upper()
    if mode not in (b"ASCII", b"BINARY"):
        raise _bad(path, "the third line must say ASCII or BINARY")
    per_number = 1 if mode == b"BINARY" else 2
    size = len(data)
    n_points = None
    for match in _LEGACY_KEY.finditer(data):
        key = match.group(1).decode()
        words = match.group(2).decode("ascii", "replace").split()
        numbers = []
        for w in words:
            if re.fullmatch(r"[+-]?\d+", w):
                numbers.append(int(w))
        if key in ("SCALARS", "VECTORS", "NORMALS", "TEXTURE_COORDINATES", "TENSORS",
                   "LOOKUP_TABLE", "COLOR_SCALARS", "FIELD"):
            if any(n < 0 or n > _MAX_COUNT for n in numbers):
                raise _bad(path, f"{key} has a count out of range")
            continue
        if key in ("POINTS", "X_COORDINATES", "Y_COORDINATES", "Z_COORDINATES", "OFFSETS", "CONNECTIVITY"):
            if not numbers and key in ("OFFSETS", "CONNECTIVITY"):
                continue
            if not numbers:
                raise _bad(path, f"{key} without a count")
            item = _LEGACY_SIZES.get(words[-1].lower(), 4) if len(words) > 1 else 4
            width = 3 if key == "POINTS" else 1
            count = numbers[0]
            if key == "POINTS":
                n_points = count
        elif key == "DIMENSIONS":
            if len(numbers) != 3 or min(numbers) < 0:
                raise _bad(path, "DIMENSIONS needs three whole numbers")
            count, width, item = int(np.prod(np.array(numbers, dtype=np.float64))), 1, 0
            if count > _MAX_COUNT:
                raise _bad(path, f"DIMENSIONS claims {numbers[0]} x {numbers[1]} x {numbers[2]} points")
            continue
        elif key in ("POINT_DATA", "CELL_DATA", "CELL_TYPES"):
            if len(numbers) != 1:
                raise _bad(path, f"{key} needs one count")
            count, width, item = numbers[0], 1, (4 if key == "CELL_TYPES" else 1)
            if key == "CELL_TYPES" and 0 <= count <= size:
                _check_legacy_cell_types(path, data, match.end(), count, mode == b"BINARY")
            if key == "POINT_DATA" and n_points is not None and count != n_points:
                raise _bad(path, f"POINT_DATA {count} differs from POINTS {n_points}")
        else:  # VERTICES LINES POLYGONS TRIANGLE_STRIPS CELLS: n size
            if len(numbers) != 2:
                raise _bad(path, f"{key} needs two counts")
            count, width, item = numbers[1], 1, 4
            if numbers[0] > numbers[1] + 1:
                raise _bad(path, f"{key} claims {numbers[0]} cells in {numbers[1]} numbers")
        if not 0 <= count <= _MAX_COUNT:
            raise _bad(path, f"{key} {count} is out of range")
        least = count * width * (item if mode == b"BINARY" else per_number) if item else 0
        if least > size - match.end():
            raise _bad(path, f"{key} claims {count} items, more than the file's {size} bytes hold")


def _check_legacy_cell_types(path: str, data: bytes, at: int, count: int, binary: bool) -> None:
    """Refuse cell types VTK's reader cannot be trusted with (a polyhedron, 42, made the
    legacy reader loop for minutes on a 200-byte file) before it sees them."""
    from .vtk_child import supported_cell_type

    start = data.find(b"\n", at) + 1
    if binary:
        types = np.frombuffer(data, dtype=">i4", count=min(count, (len(data) - start) // 4), offset=start)
    else:
        words = data[start : start + 12 * count + 16].split()[:count]
        try:
            types = np.array([int(w) for w in words], dtype=np.int64)
        except ValueError:
            raise _bad(path, "CELL_TYPES holds something that is not a whole number") from None
    for t in np.unique(types):
        why = supported_cell_type(int(t))
        if why:
            raise _bad(path, why)


# ---------------------------------------------------------------------------------------
# entry points
# ---------------------------------------------------------------------------------------
def check_vtk_file(path: str, ext: str) -> int:
    """Raise FileFormatError if the header of the VTK file ``path`` does not fit its data;
    the bytes of arrays it claims (checked to fit), else the file's size."""
    check_regular_file(path)
    try:
        with open(path, "rb") as fh:
            data = fh.read()
    except OSError as exc:
        raise FileFormatError(f"{shown_path(path)}: cannot be read ({exc.strerror})") from None
    if ext in VTK_XML:
        if not data.lstrip()[:1] == b"<":
            raise _bad(path, "not XML")
        return max(len(data), _check_xml(path, data, VTK_XML[ext]))
    if ext in VTK_LEGACY:
        _check_legacy(path, data)
    return len(data)


def read_vtk_file(path: str, ext: str) -> "pv.DataSet":
    """Check ``path`` (:func:`check_vtk_file`), then read it with VTK in a child process
    with resource limits (:mod:`hcvis._files.vtk_child`): a crash of VTK's reader, a
    limit or a hang becomes an error, and VTK in this process sees only the arrays the
    child hands back.

    Raises FileFormatError (one line) for anything VTK cannot read.
    """
    from .vtk_child import read_in_child

    claimed = check_vtk_file(path, ext)
    data = read_in_child(path, ext, claimed)
    check_cells(path, data)
    return data


def check_cells(path: str, data: "pv.DataSet") -> None:
    """Raise FileFormatError if a cell of ``data`` names a point that does not exist."""
    import pyvista as pv
    from vtkmodules.util.numpy_support import vtk_to_numpy

    n = data.n_points
    arrays = []
    if isinstance(data, pv.PolyData):
        arrays = [data.GetVerts(), data.GetLines(), data.GetPolys(), data.GetStrips()]
    elif isinstance(data, pv.UnstructuredGrid):
        arrays = [data.GetCells()]
    for cells in arrays:
        if cells is None or cells.GetNumberOfCells() == 0:
            continue
        offsets = vtk_to_numpy(cells.GetOffsetsArray())
        conn = vtk_to_numpy(cells.GetConnectivityArray())
        if offsets[0] != 0 or np.any(np.diff(offsets) < 0) or offsets[-1] != len(conn):
            raise FileFormatError(f"{shown_path(path)}: its cell offsets are inconsistent")
        if conn.size and (conn.min() < 0 or conn.max() >= n):
            bad = int(conn[(conn < 0) | (conn >= n)][0])
            raise FileFormatError(
                f"{shown_path(path)}: a cell refers to point {bad}, but there are {n} points"
            )
