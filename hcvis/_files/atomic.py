"""Atomic file writes: the whole file goes to a temporary file beside the target, is
flushed to disk, checked, and only then renamed over the target.

What every writer here guarantees:

* **All or nothing.** The bytes are written by this module (``os.write`` in a loop; a
  short write or ENOSPC is an error), their count is checked against what was meant,
  and the file is ``fsync``-ed before the rename. A full disk, a failing writer or an
  exception leaves the previous file as it was and no temporary file behind.
* **VTK writers never touch the disk.** :func:`atomic_write_vtk` lets the VTK writer
  write into an anonymous in-memory file (``memfd``), checks the writer's error code,
  then copies those bytes as above: a VTK writer that runs out of space part-way (and
  reports success, or crashes) cannot happen.
* **Signals.** ``KeyboardInterrupt`` and ``SystemExit`` (which the command line raises
  on SIGTERM, see :func:`hcvis.cli.main`) remove the temporary file like any error.
* **The user's path in every error.** ``OSError.filename`` is the path asked for, never
  the temporary file.
* **Long names.** The temporary name is short (``.hcvis-XXXXXXXX.tmp.EXT``), so a
  target name of up to the file system's limit (255 bytes) works.
* **Read-only targets are refused**, not replaced: a file without any write
  permission bit (``chmod 444``), a file the user may not write, a folder, a device.
  An existing file keeps its permission bits; a new one gets ``0666 & ~umask``.
  A symbolic link is followed: the file it points to is replaced, the link stays.
"""

from __future__ import annotations

import contextlib
import errno
import os
import secrets
import shutil
import stat
from typing import TYPE_CHECKING, Any, Iterable, Iterator

if TYPE_CHECKING:  # pragma: no cover
    import pyvista as pv

__all__ = [
    "atomic_path",
    "atomic_write_bytes",
    "atomic_write_chunks",
    "atomic_write_text",
    "atomic_write_vtk",
    "check_writable",
]

#: Bytes copied per write call.
_CHUNK = 1 << 20
#: Longest extension kept on the temporary name (VTK and PIL pick formats by it).
_MAX_TEMP_EXTENSION = 16


def _error(code: int, message: str, path: str) -> OSError:
    """``OSError(code, message, path)`` (``OSError`` picks the subclass from ``code``)."""
    return OSError(code, message, path)


def check_writable(path: str | os.PathLike[str]) -> str:
    """The file that writing ``path`` replaces (symlinks followed), or raise.

    Raises
    ------
    OSError
        ``IsADirectoryError`` for a folder, ``PermissionError`` for a read-only file
        (no write bit, or not writable by this user) or an unwritable folder,
        ``FileNotFoundError`` when the folder does not exist, ``OSError`` for
        anything that is not a regular file. ``filename`` is ``path``.
    """
    path = os.fspath(path)
    target = os.path.realpath(path) if os.path.islink(path) else os.path.abspath(path)
    folder = os.path.dirname(target)
    if not os.path.isdir(folder):
        raise _error(errno.ENOENT, f"the folder {folder} does not exist", path)
    try:
        st = os.stat(target)
    except FileNotFoundError:
        st = None
    if st is not None:
        if stat.S_ISDIR(st.st_mode):
            raise _error(errno.EISDIR, "is a folder", path)
        if not stat.S_ISREG(st.st_mode):
            raise _error(errno.EINVAL, "is not a regular file: refusing to replace it", path)
        if st.st_mode & 0o222 == 0 or not os.access(target, os.W_OK):
            raise _error(
                errno.EACCES,
                f"the file is read-only (mode {stat.S_IMODE(st.st_mode):04o}): make it "
                "writable or choose another name", path,
            )
    if not os.access(folder, os.W_OK | os.X_OK):
        raise _error(errno.EACCES, f"cannot write in the folder {folder}", path)
    return target


def _temp_name(target: str) -> str:
    ext = os.path.splitext(target)[1]
    if len(ext) > _MAX_TEMP_EXTENSION:
        ext = ""
    folder = os.path.dirname(target)
    return os.path.join(folder, f".hcvis-{secrets.token_hex(4)}.tmp{ext}")


def _open_temp(target: str, path: str) -> tuple[int, str]:
    """Create the temporary file beside ``target``: (fd, name)."""
    try:
        mode = stat.S_IMODE(os.stat(target).st_mode)
    except FileNotFoundError:
        mode = None
    for _ in range(100):
        tmp = _temp_name(target)
        try:
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_CLOEXEC, 0o666)
        except FileExistsError:
            continue
        except OSError as exc:
            raise _error(exc.errno or errno.EIO, exc.strerror or str(exc), path) from None
        if mode is not None:
            with contextlib.suppress(OSError):
                os.fchmod(fd, mode)
        return fd, tmp
    raise _error(errno.EEXIST, "could not make a temporary file beside it", path)


def _write_all(fd: int, data: bytes | memoryview) -> int:
    view = memoryview(data).cast("B")
    done = 0
    while done < len(view):
        n = os.write(fd, view[done : done + _CHUNK])
        if n <= 0:  # pragma: no cover - os.write raises instead on Linux
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        done += n
    return done


def _fsync_folder(folder: str) -> None:
    with contextlib.suppress(OSError):
        fd = os.open(folder, os.O_RDONLY | os.O_DIRECTORY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def atomic_write_chunks(path: str | os.PathLike[str], chunks: Iterable[bytes]) -> int:
    """Write the concatenation of ``chunks`` to ``path`` atomically; return its size.

    Raises
    ------
    OSError
        With ``filename`` = ``path`` (ENOSPC for a full disk, EACCES for a read-only
        target, ...); the previous file, if any, is untouched and no temporary file
        is left.
    """
    with _replacing(path) as (fd, _):
        size = 0
        for chunk in chunks:
            size += _write_all(fd, chunk)
        written = os.fstat(fd).st_size
        if written != size:
            raise OSError(errno.EIO, f"wrote {written} bytes of {size}")
    return size


@contextlib.contextmanager
def _replacing(path: str | os.PathLike[str]) -> Iterator[tuple[int, str]]:
    """``(fd, tmp)``: a new temporary file beside ``path``, open for writing.

    When the block ends it is ``fsync``-ed, closed and renamed over ``path``; on any
    exception it is removed instead, and an ``OSError`` is raised again naming ``path``.
    """
    path = os.fspath(path)
    target = check_writable(path)
    fd, tmp = _open_temp(target, path)
    try:
        try:
            yield fd, tmp
            os.fsync(fd)
        finally:
            os.close(fd)
        os.replace(tmp, target)
    except BaseException as exc:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        if isinstance(exc, OSError):
            raise _error(exc.errno or errno.EIO, _reason(exc), path) from None
        raise
    _fsync_folder(os.path.dirname(target))


def _reason(exc: OSError) -> str:
    reason = exc.strerror or str(exc) or type(exc).__name__
    if exc.errno in (errno.ENOSPC, errno.EDQUOT):
        reason += " (nothing was written; an earlier file of that name is unchanged)"
    return reason


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (see the module's notes)."""
    atomic_write_chunks(path, [data])


def atomic_write_text(path: str | os.PathLike[str], text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    atomic_write_bytes(path, text.encode("utf-8"))


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str]) -> Iterator[str]:
    """Yield a temporary path beside ``path``; on success rename it over ``path``.

    For writers that insist on a file name and that this module cannot feed from
    memory. Prefer :func:`atomic_write_bytes` (render into memory first): this one can
    check only that the writer raised nothing and left a non-empty file, which it
    ``fsync``-s before the rename. The temporary name keeps ``path``'s extension.
    On any exception the temporary file is removed and ``path`` is untouched.
    """
    with _replacing(path) as (_, tmp):
        yield tmp
        if os.path.getsize(tmp) == 0:
            raise OSError(errno.EIO, "nothing was written")


def _vtk_writer(dataset: "pv.DataSet", path: str) -> Any:
    """pyvista's writer for ``path``'s extension, set up as ``dataset.save`` does."""
    lower = path.lower()
    writers = getattr(type(dataset), "_WRITERS", None) or {}
    ext = max((e for e in writers if lower.endswith(e)), key=len, default=None)
    if ext is None:
        known = ", ".join(sorted(writers)) or "none"
        raise _error(errno.EINVAL, f"cannot write a {type(dataset).__name__} as "
                     f"{os.path.splitext(path)[1] or 'a file without extension'} "
                     f"(known: {known})", path)
    writer = writers[ext](path, dataset)
    for name, value in (("data_format", "binary"), ("compression", "zlib")):
        with contextlib.suppress(AttributeError, ValueError, TypeError):
            setattr(writer, name, value)
    return writer


def _memory_file() -> int | None:
    memfd_create = getattr(os, "memfd_create", None)
    if memfd_create is None:  # pragma: no cover - Linux has it
        return None
    try:
        return int(memfd_create("hcvis-write", getattr(os, "MFD_CLOEXEC", 0)))
    except OSError:  # pragma: no cover
        return None


def _read_chunks(fd: int, size: int) -> Iterator[bytes]:
    offset = 0
    while offset < size:
        chunk = os.pread(fd, min(_CHUNK, size - offset), offset)
        if not chunk:
            raise OSError(errno.EIO, "the in-memory copy ended early")
        offset += len(chunk)
        yield chunk


def atomic_write_vtk(dataset: "pv.DataSet", path: str | os.PathLike[str]) -> None:
    """Save a pyvista dataset atomically; the format follows ``path``'s extension.

    The VTK writer writes into memory; its error code and output size are checked;
    then the bytes go to ``path`` through :func:`atomic_write_chunks`.
    """
    path = os.fspath(path)
    check_writable(path)
    if hasattr(dataset, "_store_metadata"):
        dataset._store_metadata()  # what dataset.save does first (complex arrays)
    writer = _vtk_writer(dataset, path)
    fd = _memory_file()
    if fd is None:  # pragma: no cover - not Linux: the writer writes the temporary file
        with atomic_path(path) as tmp:
            writer.writer.SetFileName(tmp)
            _run_vtk_writer(writer, path)
        return
    link_folder = None
    try:
        name = f"/proc/self/fd/{fd}"
        if path.lower().endswith(".ply"):
            # VTK's PLY writer appends ".ply" to a name without it: give it a link
            link_folder = _link_folder()
            if link_folder is not None:
                os.symlink(name, os.path.join(link_folder, "out.ply"))
                name = os.path.join(link_folder, "out.ply")
        writer.writer.SetFileName(name)
        _run_vtk_writer(writer, path)
        size = os.fstat(fd).st_size
        if size == 0:
            raise _error(errno.EIO, "the VTK writer wrote nothing", path)
        atomic_write_chunks(path, _read_chunks(fd, size))
    finally:
        os.close(fd)
        if link_folder is not None:
            shutil.rmtree(link_folder, ignore_errors=True)


def _link_folder() -> str | None:
    """A private folder in memory (/dev/shm) or the temporary folder, for a link."""
    import tempfile

    for parent in ("/dev/shm", None):
        try:
            return tempfile.mkdtemp(prefix="hcvis-", dir=parent)
        except OSError:
            continue
    return None  # pragma: no cover


def _run_vtk_writer(writer: Any, path: str) -> None:
    from vtkmodules.vtkCommonCore import vtkCommand
    from vtkmodules.vtkCommonMisc import vtkErrorCode

    errors = []
    vtk_writer = writer.writer
    tag = vtk_writer.AddObserver(vtkCommand.ErrorEvent, lambda *_: errors.append(1))
    try:
        ok = vtk_writer.Write()
    finally:
        vtk_writer.RemoveObserver(tag)
    code = vtk_writer.GetErrorCode()
    if code or errors or ok == 0:
        detail = vtkErrorCode.GetStringFromErrorCode(code) if code else "an error"
        raise _error(errno.EIO, f"the VTK writer failed ({detail}); nothing was written", path)
