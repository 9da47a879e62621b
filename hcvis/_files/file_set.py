"""Several files written as one: all of them, or none (the previous ones kept).

A frame sequence (``walk_0001.obj`` ... ``walk_0100.obj``) or a ParaView time series
(``walk.pvd`` and the folder ``walk/`` of ``.vtp`` frames) is many files. A failure part
way (a full disk at frame 60, a bad frame, a signal) must leave either nothing new or
the previous output as it was, never 60 new frames beside 40 old ones.

:func:`atomic_file_set` stages every file in a hidden folder beside the targets, each
written with :mod:`hcvis._files.atomic`'s checked writers; only when every one is written are
they renamed into place (renames in one folder of one file system: no data is copied
and none can run out of space). A staged folder replaces a previous folder of that
name whole: the old one is moved aside first and removed only after the new one is in.
On any exception the staging folder is removed and nothing in place has changed.
"""

from __future__ import annotations

import contextlib
import errno
import os
import re
import secrets
import shutil
from typing import Callable, Iterator

from .atomic import check_writable

__all__ = ["FileSet", "atomic_file_set"]


class FileSet:
    """The staging area of :func:`atomic_file_set`."""

    def __init__(self, folder: str, staging: str) -> None:
        self.folder = folder
        self.staging = staging
        self.entries: list[str] = []  # names directly in ``folder``, in order

    def path(self, name: str) -> str:
        """Where to write the file that will be ``folder/name`` (``name`` may be
        ``sub/file``: then the whole ``sub`` folder is one entry of the set)."""
        parts = name.replace(os.sep, "/").split("/")
        if any(p in ("", ".", "..") for p in parts):
            raise ValueError(f"not a plain relative name: {name!r}")
        top = parts[0]
        if top not in self.entries:
            self.entries.append(top)
        staged = os.path.join(self.staging, *parts)
        os.makedirs(os.path.dirname(staged), exist_ok=True)
        return staged

    def _commit(self, keep_folder: Callable[[str], bool] | None) -> None:
        moved_aside: list[tuple[str, str]] = []
        for top in self.entries:
            staged = os.path.join(self.staging, top)
            target = os.path.join(self.folder, top)
            if os.path.isdir(staged):
                if os.path.lexists(target):
                    if not os.path.isdir(target) or os.path.islink(target):
                        raise OSError(errno.EEXIST, "is in the way of the frames' folder", target)
                    aside = os.path.join(self.folder, f".hcvis-{secrets.token_hex(4)}.old")
                    os.rename(target, aside)
                    moved_aside.append((aside, target))
                os.rename(staged, target)
            else:
                os.replace(staged, target)
        for aside, _ in moved_aside:
            shutil.rmtree(aside, ignore_errors=True)


@contextlib.contextmanager
def atomic_file_set(folder: str) -> Iterator[FileSet]:
    """Stage files for ``folder``; on success move them all into place.

    >>> with atomic_file_set(out_folder) as files:          # doctest: +SKIP
    ...     for k, mesh in enumerate(frames):
    ...         write_mesh(mesh, files.path(f"walk_{k + 1:04d}.obj"))

    Raises
    ------
    OSError
        From any write (naming the file asked for), or when ``folder`` cannot be
        written; nothing in ``folder`` has changed then.
    """
    folder = os.path.abspath(folder)
    check_writable(os.path.join(folder, ".hcvis-check"))
    staging = os.path.join(folder, f".hcvis-{secrets.token_hex(4)}.staging")
    os.mkdir(staging)
    try:
        files = FileSet(folder, staging)
        yield files
        files._commit(None)
    finally:
        shutil.rmtree(staging, ignore_errors=True)


def numbered_name(stem: str, index: int, ext: str, width: int = 4) -> str:
    """``walk_0001.obj`` for frame index 0 (frames are numbered from 1)."""
    return f"{stem}_{index + 1:0{width}d}{ext}"


def stale_frames(folder: str, stem: str, ext: str, count: int) -> list[str]:
    """Files ``stem_NNNN.ext`` in ``folder`` numbered above ``count`` (an earlier,
    longer sequence's frames: removed once the new sequence is in place)."""
    pattern = re.compile(re.escape(stem) + r"_(\d{4,})" + re.escape(ext) + r"\Z", re.IGNORECASE)
    found = []
    with contextlib.suppress(OSError):
        for name in os.listdir(folder):
            match = pattern.match(name)
            if match and int(match.group(1)) > count:
                found.append(os.path.join(folder, name))
    return sorted(found)
