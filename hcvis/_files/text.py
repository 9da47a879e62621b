"""Quoting untrusted text in messages, and reading text files with a size cap.

Error messages quote what a file or a user gave: :func:`quote` bounds the quoted text
and escapes control characters (terminal escape sequences, new lines), so a message
is always one short, harmless line.
"""

from __future__ import annotations

import os
import stat

from ..errors import FileFormatError

__all__ = ["quote", "MAX_TEXT_BYTES", "read_capped"]

#: Text files (point lists, JSON, scenes, OBJ, OFF, ASCII PLY/STL) larger than this are
#: refused before they are read: 2 GiB holds a 20-million-vertex OBJ.
MAX_TEXT_BYTES = 2 * 1024**3


def quote(text: object, *, limit: int = 80) -> str:
    """``repr``-style quote of ``text``: control characters escaped, at most ``limit``
    characters (with ``...`` where it was cut)."""
    s = str(text)
    cut = len(s) > limit
    s = s[:limit]
    out = []
    for ch in s:
        code = ord(ch)
        if ch == "\\":
            out.append("\\\\")
        elif ch == "'":
            out.append("\\'")
        elif code < 32 or code == 127 or 0x80 <= code < 0xA0 or ch in "\u2028\u2029\u202e\u202d\u2066\u2067\u2068\u2069":
            out.append(f"\\x{code:02x}" if code < 256 else f"\\u{code:04x}")
        else:
            out.append(ch)
    return "'" + "".join(out) + ("..." if cut else "") + "'"


def shown_value(value: object, *, limit: int = 60) -> str:
    """``repr(value)`` bounded and escaped like :func:`quote`, without added quotes."""
    return quote(repr(value), limit=limit)[1:-1].replace("\\'", "'")


def shown_path(path: object) -> str:
    """A path as it may appear in a message: control characters escaped, bounded."""
    s = os.fspath(path) if isinstance(path, (str, os.PathLike)) else str(path)
    q = quote(s, limit=200)[1:-1]
    return q.replace("\\'", "'")


def check_regular_file(path: str) -> os.stat_result:
    """Raise FileFormatError unless ``path`` is an existing, readable, non-empty regular file."""
    shown = shown_path(path)
    try:
        info = os.stat(path)
    except FileNotFoundError:
        if os.path.lexists(path):
            raise FileFormatError(f"{shown}: a broken symbolic link (its target does not exist)") from None
        raise FileFormatError(f"{shown}: no such file") from None
    except OSError as exc:
        raise FileFormatError(f"{shown}: cannot be read ({exc.strerror})") from None
    if stat.S_ISDIR(info.st_mode):
        raise FileFormatError(f"{shown}: is a folder, not a file")
    if stat.S_ISFIFO(info.st_mode):
        raise FileFormatError(f"{shown}: is a named pipe (FIFO), not a regular file")
    if stat.S_ISSOCK(info.st_mode) or stat.S_ISCHR(info.st_mode) or stat.S_ISBLK(info.st_mode):
        raise FileFormatError(f"{shown}: is a device or socket, not a regular file")
    if not os.access(path, os.R_OK):
        raise FileFormatError(f"{shown}: cannot be read (permission denied)")
    if info.st_size == 0:
        raise FileFormatError(f"{shown}: the file is empty")
    return info


def read_capped(path: str, *, limit: int | None = None) -> bytes:
    """The bytes of a regular file, refused (before reading) when larger than ``limit``."""
    info = check_regular_file(path)
    cap = MAX_TEXT_BYTES if limit is None else limit
    if info.st_size > cap:
        raise FileFormatError(
            f"{shown_path(path)}: {info.st_size / 1e6:.0f} MB is larger than the "
            f"{cap / 1e6:.0f} MB this file type is read up to"
        )
    try:
        with open(path, "rb") as fh:
            # what the file holds, not the cap: read(cap + 1) asked for a 2 GiB buffer up
            # front, a MemoryError under a 2 GB address-space limit for a 210-byte CSV (#24)
            parts = [fh.read(info.st_size + 1)]
            size = len(parts[0])
            while size <= cap and len(parts[-1]):  # it grew while we read it
                parts.append(fh.read(min(cap + 1 - size, 1 << 24)))
                size += len(parts[-1])
            data = b"".join(parts) if len(parts) > 1 else parts[0]
    except OSError as exc:
        raise FileFormatError(f"{shown_path(path)}: cannot be read ({exc.strerror})") from None
    if len(data) > cap:  # it grew while we read it
        raise FileFormatError(f"{shown_path(path)}: larger than {cap / 1e6:.0f} MB")
    return data
