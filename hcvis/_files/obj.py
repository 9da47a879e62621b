"""Wavefront OBJ, read and written faithfully.

Why a reader of our own: measured on a UV-seamed cube exported as Blender does (8 ``v``,
14 ``vt``, 6 ``vn``, 6 quads with ``f v/vt/vn`` corners), VTK's ``vtkOBJReader``
(``pyvista.read``) gives 24 points (one per corner: the bug of issue #10), trimesh
with ``process=False`` 24 as well, trimesh with ``maintain_order=True`` 8 points but
12 triangles and one UV per point (the seams are lost), and meshio refuses the file
(``len(points) = 8, but len(point_data["obj:vt"]) = 14``). None keeps the file's
records, so this module parses them itself, vectorised with numpy (a 1,000,000-vertex
OBJ with ``vt``/``vn`` in 3-5 s of CPU, about a third of it the kernel's page faults
for the large temporary arrays: ``benchmarks/results/bench_io.txt``), and is
memory-safe: the bytes never reach a C++ reader.

What a file's records become (:func:`parse_obj`):

* ``v`` records are the points, in file order and count (``w`` or vertex colours after
  ``x y z`` are kept in the source text);
* ``f`` records are the polygons (quads and n-gons are kept), their corners index ``v``
  (1-based, or negative: relative to the ``v`` records read so far);
* ``vt``/``vn`` records and the corners' ``vt``/``vn`` indices are kept as they are, so
  UV seams survive;
* ``l`` records are polylines; ``o``/``g``/``s``/``usemtl``/``mtllib``, comments and
  any other line are kept in the source text only.

:func:`write_obj` writes a mesh read from an OBJ back with the same records: every line
of the original file as it was, except the ``v`` lines (the new positions, shortest
round-trip decimals) and the ``vn`` lines (normals recomputed for the new shape, each
``vn`` record from the faces whose corners use it, so smooth groups stay smooth and
hard edges hard).
"""

from __future__ import annotations

import re
import warnings
from dataclasses import dataclass
from typing import Any, Callable, Sequence

import numpy as np
from numpy.typing import NDArray

from ..errors import FileFormatError

_Ints = NDArray[np.int64]
#: Per corner or per line: a count or a line number, computed only when needed.
_Lazy = Callable[[], _Ints]

__all__ = ["ObjRecords", "parse_obj", "obj_text", "recomputed_obj_normals", "polygon_normals"]

# field_data keys under which a mesh read from an OBJ keeps its records
SOURCE_KEY = "hcvis_obj_source"
TEXCOORDS_KEY = "hcvis_obj_vt"
NORMALS_KEY = "hcvis_obj_vn"
CORNER_VT_KEY = "hcvis_obj_corner_vt"
CORNER_VN_KEY = "hcvis_obj_corner_vn"
FACES_DIGEST_KEY = "hcvis_obj_faces"
OBJ_KEYS = (SOURCE_KEY, TEXCOORDS_KEY, NORMALS_KEY, CORNER_VT_KEY, CORNER_VN_KEY, FACES_DIGEST_KEY)


def faces_digest(offsets: NDArray[np.int64], corners: NDArray[np.int64]) -> str:
    """A digest of a mesh's polygons: the OBJ writer checks the faces are still the file's."""
    import hashlib

    h = hashlib.blake2b(digest_size=16)
    h.update(np.ascontiguousarray(offsets, dtype=np.int64).tobytes())
    h.update(np.ascontiguousarray(corners, dtype=np.int64).tobytes())
    return h.hexdigest()

_COMMENT = re.compile(rb"#[^\n]*")
_LEADING_SPACE = re.compile(rb"(?m)^[ \t\f\v]+")
# record kinds by the first bytes of a line
_V, _VT, _VN, _F, _L, _OTHER = 1, 2, 3, 4, 5, 0
_MAX_INDEX = 2**53  # indices are parsed as float64: exact up to here


@dataclass
class ObjRecords:
    """The geometry records of an OBJ file.

    Attributes
    ----------
    vertices : (N, 3) float
        The ``v`` records, in file order.
    texcoords : (K, 2) or (K, 3) float
        The ``vt`` records (``(0, 2)`` when there are none).
    normals : (L, 3) float
        The ``vn`` records (``(0, 3)`` when there are none).
    face_offsets : (F + 1,) int
        Face ``i``'s corners are ``corner_v[face_offsets[i]:face_offsets[i + 1]]``.
    corner_v, corner_vt, corner_vn : (C,) int
        0-based ``v``, ``vt`` and ``vn`` index of each face corner (``-1``: none given).
    lines : list of (k,) int arrays
        The ``l`` records (0-based ``v`` indices).
    """

    vertices: NDArray[np.float64]
    texcoords: NDArray[np.float64]
    normals: NDArray[np.float64]
    face_offsets: NDArray[np.int64]
    corner_v: NDArray[np.int64]
    corner_vt: NDArray[np.int64]
    corner_vn: NDArray[np.int64]
    lines: list[NDArray[np.int64]]

    @property
    def n_faces(self) -> int:
        return len(self.face_offsets) - 1


def _line_kinds(clean: bytes) -> tuple[NDArray[np.uint8], _Ints, _Ints, bytes]:
    """(kinds, starts, ends, text): the kind of every line of ``text`` and its start and
    end (exclusive, before ``\\n``) offsets; ``text`` is ``clean`` unindented."""
    buf = np.frombuffer(clean, dtype=np.uint8)
    ends = np.flatnonzero(buf == 10)
    if len(buf) == 0 or buf[-1] != 10:
        ends = np.append(ends, len(buf))
    starts = np.concatenate([[0], ends[:-1] + 1]).astype(np.int64)
    def at(offset: int) -> NDArray[Any]:  # the byte ``offset`` after each line's start (0 past the end)
        where = starts + offset
        inside = where < len(buf)
        return np.where(inside, buf[np.minimum(where, max(len(buf) - 1, 0))], 0) if len(buf) else where * 0

    c0, c1, c2 = at(0), at(1), at(2)
    # a keyword ends at white space, at the end of its line (bytes <= 32 either way)
    blank1, blank2 = c1 <= 32, c2 <= 32
    if np.any((c0 == 32) | (c0 == 9)):  # indented lines: unindent, same lines, and again
        return _line_kinds(_LEADING_SPACE.sub(b"", clean))  # same lines, same order
    kinds = np.zeros(len(starts), np.uint8)
    is_v = c0 == ord("v")
    kinds[is_v & blank1] = _V
    kinds[is_v & (c1 == ord("t")) & blank2] = _VT
    kinds[is_v & (c1 == ord("n")) & blank2] = _VN
    kinds[(c0 == ord("f")) & blank1] = _F
    kinds[(c0 == ord("l")) & blank1] = _L
    return kinds, starts, ends.astype(np.int64), clean


def _select(clean: bytes, starts: _Ints, ends: _Ints, skip: int) -> bytes:
    """The bytes of the selected lines, their keyword (``skip`` bytes) blanked, one a line.

    Records of one kind usually come in long runs of consecutive lines: each run is one
    slice of the file, so this costs two copies of the selected bytes (join, replace).
    """
    if len(starts) == 0:
        return b""
    # a run breaks where a line does not start right after the previous one's newline
    breaks = np.flatnonzero(starts[1:] != ends[:-1] + 1) + 1
    run_first = np.concatenate([[0], breaks]).tolist()
    run_last = np.concatenate([breaks - 1, [len(starts) - 1]]).tolist()
    view = memoryview(clean)  # slices of a memoryview copy nothing
    pieces = [view[int(starts[a]) : int(ends[b])] for a, b in zip(run_first, run_last)]
    chunk = b"\n".join([b"", *pieces, b""])  # one copy, a newline before every line
    keyword = clean[int(starts[0]) : int(starts[0]) + skip]
    blank = b" " * skip
    for sep in (b" ", b"\t", b"\f", b"\v"):  # what may follow a keyword (CR is a space now)
        if sep == b" " or sep in chunk:  # a one-byte search is fast, a replace copies
            chunk = chunk.replace(b"\n" + keyword + sep, b"\n" + blank + sep)
    return chunk[1:]


def _tokens_per_line(chunk: bytes, n_lines: int) -> NDArray[np.int64]:
    """Number of white-space separated tokens on each ``\\n``-terminated line of chunk."""
    buf = np.frombuffer(chunk, dtype=np.uint8)
    word = buf > 32
    starts = np.flatnonzero(word[1:] > word[:-1]) + 1
    if len(buf) and word[0]:
        starts = np.concatenate([[0], starts])
    newlines = np.flatnonzero(buf == 10)
    upto = np.searchsorted(starts, newlines)
    return np.diff(np.concatenate([[0], upto]))[:n_lines].astype(np.int64)


def _strip_comments(data: bytes) -> bytes:
    """Every ``#`` to the end of its line removed; lines stay where they were."""
    view = memoryview(data)  # slices copy nothing; the join makes the one copy
    pieces, at = [], 0
    while True:
        hash_at = data.find(b"#", at)
        if hash_at < 0:
            pieces.append(view[at:])
            return b"".join(pieces)
        pieces.append(view[at:hash_at])
        newline = data.find(b"\n", hash_at)
        if newline < 0:
            return b"".join(pieces)
        at = newline


def _numbers(
    chunk: bytes, count: int, path: str, what: str, line_numbers: _Ints, tokens: _Ints,
    dtype: type[np.float64] | type[np.int64] = np.float64,
) -> NDArray[Any]:
    """Parse ``count`` numbers from ``chunk`` (white space separated)."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        try:
            values = np.fromstring(chunk, dtype=dtype, sep=" ")  # noqa: NPY201
        except (ValueError, DeprecationWarning):
            values = None
    if values is None or len(values) != count:
        # find the first line that does not parse, for the message
        text = chunk.split(b"\n")
        for k, raw in enumerate(text[: len(line_numbers)]):
            try:
                [(int if dtype is np.int64 else float)(t) for t in raw.split()]
            except ValueError:
                raise FileFormatError(
                    f"{path} line {int(line_numbers[k])}: {what} holds something that is not "
                    f"a number ({_shown(raw)})"
                ) from None
        raise FileFormatError(f"{path}: {what} records could not be read as numbers")
    return values


def _shown(raw: bytes, limit: int = 60) -> str:
    from .text import quote

    return quote(raw.decode("utf-8", "replace").strip(), limit=limit)


def _float_records(
    path: str, clean: bytes, starts: _Ints, ends: _Ints, line_numbers: _Ints, *, skip: int, what: str,
    widths: tuple[int, ...],
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Rows of the records, as (n, max(widths)) float; also the tokens per line."""
    chunk = _select(clean, starts, ends, skip)
    tokens = _tokens_per_line(chunk, len(starts))
    bad = np.flatnonzero(~np.isin(tokens, widths))
    if bad.size:
        k = int(bad[0])
        raise FileFormatError(
            f"{path} line {int(line_numbers[k])}: a {what} record needs "
            f"{' or '.join(map(str, widths))} numbers, found {int(tokens[k])}"
        )
    values = _numbers(chunk, int(tokens.sum()), path, what, line_numbers, tokens)
    width = 2 if what == "'vt'" else 3
    if len(tokens) and np.all(tokens == tokens[0]) and tokens[0] >= width:
        rows = values.reshape(len(starts), int(tokens[0]))[:, :width]
    else:
        at = np.concatenate([[0], np.cumsum(tokens)[:-1]])
        take = at[:, None] + np.arange(width)
        present = np.arange(width) < tokens[:, None]
        rows = np.where(present, values[np.where(present, take, 0)], 0.0)
    bad_rows = np.flatnonzero(~np.isfinite(rows).all(axis=1))
    if bad_rows.size:
        k = int(bad_rows[0])
        raise FileFormatError(f"{path} line {int(line_numbers[k])}: {what} coordinate is not finite")
    return np.ascontiguousarray(rows, dtype=np.float64), tokens


_BOM = b"\xef\xbb\xbf"


def _normalised(data: bytes) -> bytes:
    """Comments removed, CR made a space, lines' leading white space removed: the same
    lines in the same order, so line numbers and record order are kept. A UTF-8 byte
    order mark becomes three spaces (#24: it made the first 'v' record unknown, and every
    index shifted)."""
    if data.startswith(_BOM):
        data = b"   " + data[len(_BOM):]
    if b"#" in data:
        data = _strip_comments(data)
    if b"\r" in data:
        data = data.replace(b"\r", b" ")
    return data


def parse_obj(path: str, data: bytes) -> ObjRecords:
    """Parse the bytes of an OBJ file (see the module's docstring).

    Raises
    ------
    hcvis.FileFormatError
        Naming the line: a record with the wrong number of values, a value that is not
        a number, an index of 0 or out of range, a face of fewer than 3 corners.
    """
    if b"\x00" in data:
        raise FileFormatError(f"{path}: not an OBJ file (it holds binary data)")
    clean = data
    if b"\\" in clean and (b"\\\r\n" in clean or b"\\\n" in clean):
        raise FileFormatError(
            f"{path}: line continuations (a line ending in '\\') are not supported; join "
            f"those lines"
        )
    clean = _normalised(clean)
    kinds, starts, ends, clean = _line_kinds(clean)
    line_numbers = np.arange(1, len(kinds) + 1)

    def records(kind: int) -> tuple[_Ints, _Ints, _Ints]:
        sel = kinds == kind
        return starts[sel], ends[sel], line_numbers[sel]

    vs, ve, vl = records(_V)
    if len(vs) == 0:
        raise FileFormatError(f"{path}: holds no vertex ('v') records")
    vertices, _ = _float_records(path, clean, vs, ve, vl, skip=1, what="'v'", widths=(3, 4, 6, 7))
    ts, te, tl = records(_VT)
    texcoords = np.zeros((0, 2))
    if len(ts):
        texcoords, _ = _float_records(path, clean, ts, te, tl, skip=2, what="'vt'", widths=(1, 2, 3))
    ns, ne, nl = records(_VN)
    normals = np.zeros((0, 3))
    if len(ns):
        normals, _ = _float_records(path, clean, ns, ne, nl, skip=2, what="'vn'", widths=(3,))

    # counts of v / vt / vn records before each line, for negative (relative) indices
    def before(kind: int) -> _Ints:
        return np.cumsum(kinds == kind) - (kinds == kind)

    fs, fe, fl = records(_F)
    offsets, corner_v, corner_vt, corner_vn = _faces(
        path, clean, fs, fe, fl, kinds, before,
        counts=(len(vertices), len(texcoords), len(normals)),
    )
    lines = _polylines(path, clean, kinds, starts, ends, before, len(vertices))
    return ObjRecords(vertices, texcoords, normals, offsets, corner_v, corner_vt, corner_vn, lines)


def _resolve(path: str, raw: _Ints, before: _Lazy, total: int, line_of: _Lazy, what: str) -> _Ints:
    """1-based or negative OBJ indices to 0-based ones, checked.

    ``before()`` and ``line_of()`` give, per corner, the number of records of this kind
    before its line and its line number: computed only for relative indices or errors.
    """
    if raw.size == 0:
        return raw.astype(np.int64)
    low, high = int(raw.min()), int(raw.max())
    if low > 0 and high <= total:  # the common case: 1-based indices, all in range
        return raw - 1
    idx = np.asarray(raw, dtype=np.int64)
    if max(abs(low), abs(high)) >= _MAX_INDEX:
        k = int(np.flatnonzero(np.abs(idx) >= _MAX_INDEX)[0]) if abs(low) < 2**62 else int(np.argmin(idx))
        raise FileFormatError(
            f"{path} line {int(line_of()[k])}: a {what} index out of any sensible range"
        )
    counts = before()
    out = np.where(idx > 0, idx - 1, counts + idx)
    bad = np.flatnonzero((idx == 0) | (out < 0) | (out >= total))
    if bad.size:
        k = int(bad[0])
        raise FileFormatError(
            f"{path} line {int(line_of()[k])}: {what} index {int(idx[k])} refers to no record "
            f"(there are {total}{'' if idx[k] > 0 else f', {int(counts[k])} before this line'})"
        )
    return out


def _faces(
    path: str, clean: bytes, fs: _Ints, fe: _Ints, fl: _Ints, kinds: NDArray[np.uint8],
    before_line: Callable[[int], _Ints], counts: tuple[int, int, int],
) -> tuple[_Ints, _Ints, _Ints, _Ints]:
    n_v, n_vt, n_vn = counts
    empty = np.zeros(0, np.int64)
    if len(fs) == 0:
        return np.zeros(1, np.int64), empty, empty, empty
    chunk = _select(clean, fs, fe, 1)
    # the corner form (v, v/vt, v//vn, v/vt/vn), from the first corner: one for all faces
    first = chunk[: chunk.find(b"\n")].split()
    if len(first) < 3:
        raise FileFormatError(
            f"{path} line {int(fl[0])}: a face needs at least 3 corners, found {len(first)}"
        )
    nslash, has_double = first[0].count(b"/"), b"//" in first[0]
    if nslash > 2:
        raise FileFormatError(f"{path} line {int(fl[0])}: a face corner has more than 3 parts")
    corners = _tokens_per_line(chunk, len(fs))  # before the slashes become spaces
    n_slashes = chunk.count(b"/")
    if has_double:
        chunk = chunk.replace(b"//", b" 0 ")  # v//vn: 0 stands for the missing vt
    if nslash:
        chunk = chunk.replace(b"/", b" ")
    width = nslash + 1
    tokens = corners
    if n_slashes != int(corners.sum()) * nslash:  # some corner of another form: which?
        per_line = [ln.count(b"/") for ln in _select(clean, fs, fe, 1).split(b"\n")]
        bad = np.flatnonzero(np.array(per_line[: len(fs)]) != corners * nslash)
        k = int(bad[0]) if bad.size else 0
        raise FileFormatError(
            f"{path} line {int(fl[k])}: its face corners are not all of one form "
            f"(v, v/vt, v//vn or v/vt/vn) like the first face's"
        )
    if corners.min() < 3:
        k = int(np.flatnonzero(corners < 3)[0])
        raise FileFormatError(
            f"{path} line {int(fl[k])}: a face needs at least 3 corners, found {int(corners[k])}"
        )
    total = int(tokens.sum())
    values = _numbers(chunk, total * width, path, "'f'", fl, tokens, dtype=np.int64)
    values = values.reshape(total, width)
    offsets = np.concatenate([[0], np.cumsum(tokens)]).astype(np.int64)

    def line_of() -> _Ints:
        return np.repeat(fl, tokens)

    def before(kind: int) -> _Lazy:
        return lambda: np.repeat(before_line(kind)[fl - 1], tokens)

    corner_v = _resolve(path, values[:, 0], before(_V), n_v, line_of, "vertex")
    corner_vt = np.full(total, -1, np.int64)
    corner_vn = np.full(total, -1, np.int64)
    if width >= 2 and not has_double:
        corner_vt = _resolve(path, values[:, 1], before(_VT), n_vt, line_of, "texture")
    if width == 3 or has_double:
        corner_vn = _resolve(path, values[:, -1], before(_VN), n_vn, line_of, "normal")
    return offsets, corner_v, corner_vt, corner_vn


def _polylines(
    path: str, clean: bytes, kinds: NDArray[np.uint8], starts: _Ints, ends: _Ints,
    v_before: Callable[[int], _Ints], n_v: int,
) -> list[_Ints]:
    out: list[_Ints] = []
    at = np.flatnonzero(kinds == _L)
    counts = v_before(_V) if len(at) else np.zeros(0, np.int64)
    for k in at.tolist():
        raw = clean[int(starts[k]) + 1 : int(ends[k])].split()
        try:
            values = np.array([int(t.split(b"/")[0]) for t in raw], dtype=np.int64)
        except ValueError:
            raise FileFormatError(
                f"{path} line {k + 1}: an 'l' record holds something that is not an index"
            ) from None
        except OverflowError:
            raise FileFormatError(f"{path} line {k + 1}: an 'l' index out of any sensible range") from None
        if len(values) < 2:
            raise FileFormatError(f"{path} line {k + 1}: a line needs at least 2 vertices")
        line_of = np.full(len(values), k + 1)
        count = int(counts[k])
        out.append(_resolve(path, values, lambda: np.full(len(values), count), n_v, lambda: line_of, "vertex"))
    return out


# ---------------------------------------------------------------------------------------
# normals and writing
# ---------------------------------------------------------------------------------------
def polygon_normals(points: NDArray[np.float64], offsets: _Ints, corners: _Ints) -> NDArray[np.float64]:
    """(F, 3) float: each polygon's area vector (Newell's method; length = twice the area).

    Parameters
    ----------
    points : (N, 3) float
    offsets : (F + 1,) int
    corners : (C,) int
    """
    sizes = np.diff(offsets)
    nxt = np.arange(len(corners)) + 1
    nxt[offsets[1:] - 1] = offsets[:-1]  # each polygon's last corner wraps to its first
    # centred on each polygon's first corner: the same vector, less rounding far from 0
    face = np.repeat(np.arange(len(sizes)), sizes)
    origin = points[corners[offsets[:-1]]][face]
    cross = np.cross(points[corners] - origin, points[corners[nxt]] - origin)
    return np.column_stack(
        [np.bincount(face, cross[:, k], minlength=len(sizes)) for k in range(3)]
    )


def point_normals(points: NDArray[np.float64], offsets: _Ints, corners: _Ints) -> NDArray[np.float64]:
    """(N, 3) float: unit vertex normals, area-weighted over the polygons around each point."""
    area = polygon_normals(points, offsets, corners)
    face = np.repeat(np.arange(len(offsets) - 1), np.diff(offsets))
    out = np.column_stack(
        [np.bincount(corners, area[face, k], minlength=len(points)) for k in range(3)]
    ).astype(np.float64, copy=False)
    return _unit(out)


def _unit(vectors: NDArray[np.float64], fallback: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
    norm = np.linalg.norm(vectors, axis=1)
    ok = norm > 0
    out = np.zeros_like(vectors) if fallback is None else np.array(fallback, dtype=np.float64)
    out[ok] = vectors[ok] / norm[ok, None]
    return out


def recomputed_obj_normals(
    points: NDArray[np.float64], offsets: _Ints, corner_v: _Ints, corner_vn: _Ints,
    rest_normals: NDArray[np.float64],
) -> NDArray[np.float64]:
    """(L, 3) float: every ``vn`` record recomputed for ``points``.

    Record ``j`` becomes the unit sum of the area vectors of the faces that have a
    corner using it: a ``vn`` shared around a vertex gives the smooth vertex normal, a
    ``vn`` of one face that face's normal. A record no face uses, or whose faces have
    no area, keeps its value.
    """
    if len(rest_normals) == 0:
        return np.zeros((0, 3))
    area = polygon_normals(points, offsets, corner_v)
    face = np.repeat(np.arange(len(offsets) - 1), np.diff(offsets))
    use = corner_vn >= 0
    summed = np.column_stack(
        [np.bincount(corner_vn[use], area[face[use], k], minlength=len(rest_normals)) for k in range(3)]
    ).astype(np.float64, copy=False)
    return _unit(summed, fallback=rest_normals)


def _format_rows(prefix: bytes, rows: NDArray[np.float64]) -> list[bytes]:
    """``prefix x y z`` lines with shortest round-trip decimals (exact on reading back)."""
    template = prefix.decode() + " " + " ".join(["{!r}"] * rows.shape[1])
    return [template.format(*row).encode() for row in rows.tolist()]


def obj_text(source: bytes, points: NDArray[np.float64], normals: NDArray[np.float64]) -> bytes:
    """``source`` with its ``v`` lines replaced by ``points`` and ``vn`` lines by ``normals``.

    Every other byte (comments, ``vt``, ``f``, ``o``/``g``/``usemtl``, CRLF line ends,
    values after ``x y z`` on a ``v`` line) stays as it was.
    """
    clean = _normalised(source)
    kinds, starts, ends, clean = _line_kinds(clean)
    lines = source.split(b"\n")  # one more than kinds when the file ends with a newline
    has_extras = b"#" in source or b"\r" in source
    for kind, prefix, values in ((_V, b"v", points), (_VN, b"vn", normals)):
        at = np.flatnonzero(kinds == kind)
        if len(at) != len(values):
            raise ValueError("the OBJ records do not match the mesh")
        if len(at) == 0:
            continue
        new_lines = _format_rows(prefix, values)
        # lines with more than the keyword and x y z, or with a comment or a CR, keep those
        tokens = _tokens_per_line(_select(clean, starts[at], ends[at], len(prefix)), len(at))
        plain = (tokens == 3) if not has_extras else np.zeros(len(at), bool)
        at_list = at.tolist()
        for k in np.flatnonzero(plain).tolist():
            lines[at_list[k]] = new_lines[k]
        for k in np.flatnonzero(~plain).tolist():
            i = at_list[k]
            old = lines[i]
            line = new_lines[k]
            body = old.split(b"#", 1)
            extra = body[0].split()[4:]
            if extra:
                line += b" " + b" ".join(extra)
            if len(body) > 1:
                line += b" #" + body[1].rstrip(b"\r")
            if old.endswith(b"\r"):
                line += b"\r"
            lines[i] = line
    text = b"\n".join(lines)
    if source.startswith(_BOM) and not text.startswith(_BOM):  # the first line was replaced
        text = _BOM + text
    return text


def plain_obj_text(
    points: NDArray[np.float64], offsets: _Ints, corners: _Ints, *,
    texcoords: NDArray[np.float64] | None = None, normals: NDArray[np.float64] | None = None,
    lines: Sequence[_Ints] = (),
) -> bytes:
    """An OBJ of a mesh that was not read from one: ``v`` (and ``vt``/``vn`` when the
    mesh has one per point) in point order, then one ``f`` per polygon in cell order.

    (VTK's ``vtkOBJWriter`` is not used: it can write ``vt`` indices past its ``vt``
    records, a file no strict reader accepts.)
    """
    out = [b"# written by hcvis"]
    out.extend(_format_rows(b"v", np.asarray(points, dtype=np.float64)))
    form = "{0}"
    if texcoords is not None:
        out.extend(_format_rows(b"vt", np.asarray(texcoords, dtype=np.float64)[:, :2]))
        form = "{0}/{0}"
    if normals is not None:
        out.extend(_format_rows(b"vn", np.asarray(normals, dtype=np.float64)))
        form = "{0}//{0}" if texcoords is None else "{0}/{0}/{0}"
    one_based = (np.asarray(corners, dtype=np.int64) + 1).tolist()
    bounds = np.asarray(offsets, dtype=np.int64).tolist()
    for a, b in zip(bounds[:-1], bounds[1:]):
        out.append(("f " + " ".join(form.format(i) for i in one_based[a:b])).encode())
    for line in lines:
        out.append(("l " + " ".join(str(int(i) + 1) for i in line)).encode())
    return b"\n".join(out) + b"\n"
