"""Point lists as text (``.csv``/``.txt``) and JSON: parsed with the file and line in
every error, written one point a line.

A text point list has one point a line (``x, y`` or ``x, y, z``, separated by commas,
semicolons or white space), ``#`` comments and one optional header line such as
``x, y``. A JSON point list is ``{"vertices": [[x, y], ...]}`` (with ``"faces"`` for a
3D cage); a scene file (``"format": "hcvis-scene"``) is read as its cage. Every file is
untrusted: text is read with a cap (:mod:`hcvis._files.text`), JSON integers never become huge
Python ints, and every failure is a one-line :class:`hcvis.FileFormatError`.
"""

from __future__ import annotations

import json
import math
import os
import re
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .text import quote, read_capped, shown_path, shown_value
from ..errors import FileFormatError, HcvisInputError

#: Plain-text point lists: one point per line.
TEXT_EXTENSIONS = (".csv", ".txt")
JSON_EXTENSIONS = (".json",)
#: The ``"format"`` of a scene file (:mod:`hcvis._files.scene_file`), whose cage a JSON point
#: list reader also accepts.
SCENE_FORMAT = "hcvis-scene"

_SPLIT = re.compile(r"[,;\s]+")


def file_extension(path: str) -> str:
    """``path``'s extension, lower case, with its dot (``""`` for none)."""
    return os.path.splitext(path)[1].lower()


def check_extension(path: str, allowed: tuple[str, ...], what: str) -> str:
    """``path``'s extension, or a FileFormatError naming ``what`` and the ``allowed`` ones."""
    ext = file_extension(path)
    if ext not in allowed:
        shown = quote(ext, limit=20) if ext else "no extension"
        raise FileFormatError(
            f"{shown_path(path)}: unknown format ({shown}) for {what}; use one of "
            f"{', '.join(allowed)}"
        )
    return ext


def read_text(path: str) -> str:
    """The text of ``path`` (UTF-8), refused before reading when larger than
    :data:`hcvis._files.text.MAX_TEXT_BYTES` or when it holds binary data."""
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


def parse_text_points(path: str, *, columns: tuple[int, ...]) -> NDArray[np.float64]:
    """Parse a text point list; ``columns`` lists the allowed numbers per line."""
    text = read_text(path)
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


def load_json(path: str, text: str) -> Any:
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


def parse_json_vertices(
    path: str, *, columns: tuple[int, ...], moved: bool = False
) -> tuple[NDArray[np.float64], NDArray[np.int64] | None]:
    """Vertices (and faces) of a JSON point list; of a scene file, its cage -- or, with
    ``moved``, its moved cage when it has one."""
    data = load_json(path, read_text(path))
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
    vertices = json_points(path, data["vertices"], "vertices", columns=columns)
    faces = None
    if data.get("faces") is not None:
        faces = json_faces(path, data["faces"])
    return vertices, faces


def json_points(
    path: str, value: Any, key: str, *, columns: tuple[int, ...]
) -> NDArray[np.float64]:
    """``value`` (the JSON entry ``key``) as a (K, c) float array, ``c`` one of ``columns``."""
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


def json_faces(path: str, value: Any) -> NDArray[np.int64]:
    """``value`` as (F, 3) vertex indices (whole numbers from 0; not checked against a cage)."""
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


def is_planar(points: NDArray[np.float64]) -> bool:
    """True if every point has z = 0 (to round-off)."""
    scale = max(1.0, float(np.abs(points).max()))
    return bool(np.all(np.abs(points[:, 2]) <= 1e-12 * scale))


def points_text(points: NDArray[np.float64], header: str) -> str:
    """(K, 2) or (K, 3) points as a text point list under a ``#`` comment ``header``."""
    cols = points.shape[1]
    names = "x, y" if cols == 2 else "x, y, z"
    body = "\n".join(", ".join(repr(float(c)) for c in row) for row in points)
    return f"# {header}\n{names}\n{body}\n"


def dump_json(value: Any, indent: str = "") -> str:
    """JSON with one key a line and one point (or cell) a line: readable and diffable."""
    inner = indent + "  "
    if isinstance(value, dict) and value:
        items = [f"{inner}{json.dumps(str(k))}: {dump_json(v, inner)}" for k, v in value.items()]
        return "{\n" + ",\n".join(items) + "\n" + indent + "}"
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if isinstance(value, list) and value and all(isinstance(v, (list, dict)) for v in value):
        items = [inner + dump_json(v, inner) for v in value]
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


def points_json(points: NDArray[np.float64], faces: NDArray[np.int64] | None = None) -> str:
    """A JSON point list (``{"vertices": ..., "faces": ...}``), one point a line."""
    data: dict[str, Any] = {"vertices": [[float(c) for c in row] for row in points]}
    if faces is not None:
        data["faces"] = [[int(i) for i in f] for f in faces]
    return dump_json(data) + "\n"
