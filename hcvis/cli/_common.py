"""What the sub-commands share: common options, messages, output checks, sizes, progress.

Every ``NAME_cmd`` module of :mod:`hcvis.cli` imports these from here (and
:mod:`hcvis.cli` re-exports them), so the package and its sub-command modules import
one way only.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import sys
import threading

from ..errors import HcvisInputError

__all__ = [
    "import_window",
    "add_common_options",
    "one_line",
    "os_error_text",
    "check_output",
    "check_not_input",
    "progress_printer",
    "parse_size",
    "say",
    "signals_raise",
]


def import_window():
    """The window module, :mod:`hcvis.window.main`.

    Raises
    ------
    hcvis.HcvisInputError
        When a package of the ``gui`` extra (PyQt6, pyvistaqt, qtpy) is missing, saying
        how to install it. Any other import error is a packaging error and propagates.
    """
    try:
        from ..window import main as app
    except ImportError as exc:
        missing = (exc.name or "").split(".")[0]
        if missing not in ("PyQt6", "pyvistaqt", "qtpy") and not type(exc).__module__.startswith("qtpy"):
            raise
        raise HcvisInputError(
            f"the window needs PyQt6 and pyvistaqt ({exc}): pip install 'hcvis[gui]'"
        ) from None
    return app


class Terminated(BaseException):
    """Raised in the main thread when SIGTERM or SIGHUP arrives during a command.

    A ``BaseException`` (like ``KeyboardInterrupt`` for SIGINT), so that it unwinds
    through every ``finally`` and ``except Exception``: a write in progress
    (:mod:`hcvis._files.atomic`) removes its temporary file and leaves the target as it was.
    """

    def __init__(self, signal_number: int) -> None:
        import signal

        super().__init__(signal_number)
        self.signal_number = int(signal_number)
        self.signal_name = signal.Signals(signal_number).name


@contextlib.contextmanager
def signals_raise(*, enabled: bool = True):
    """While the block runs, SIGTERM and SIGHUP raise :class:`Terminated`.

    A second signal while the first unwinds is ignored, so the clean-up finishes.
    """
    import signal

    if not enabled or threading.current_thread() is not threading.main_thread():
        yield
        return
    stopping: list[int] = []

    def handler(number, frame):
        if stopping:
            return
        stopping.append(number)
        raise Terminated(number)

    names = [s for s in ("SIGTERM", "SIGHUP") if hasattr(signal, s)]
    previous = {name: signal.signal(getattr(signal, name), handler) for name in names}
    try:
        yield
    finally:
        for name, old in previous.items():
            signal.signal(getattr(signal, name), old)


def add_common_options(parser: argparse.ArgumentParser) -> None:
    """Options every sub-command takes (``hcvis compute --quiet ...``)."""
    parser.add_argument(
        "-q", "--quiet", action="store_true", default=argparse.SUPPRESS,
        help="print nothing but errors",
    )


def one_line(text: str) -> str:
    """``text`` on one line: line breaks and tabs (a VTK message's, say) become spaces."""
    return " ".join(text.split())


def os_error_text(exc: BaseException) -> str:
    """``"out.vti: No space left on device"``: an OSError as one line, naming the file."""
    if isinstance(exc, OSError):
        reason = exc.strerror or str(exc) or type(exc).__name__
        if exc.filename:
            return f"{exc.filename}: {reason}"
        return reason
    return str(exc) or type(exc).__name__


def check_output(
    path: str,
    extensions: tuple[str, ...],
    what: str,
    *,
    inputs: dict[str, str | None] | None = None,
) -> None:
    """Fail before any work if ``path`` cannot be written as ``what``.

    Checks the extension (one of ``extensions``), that the folder exists, that ``path``
    is not a folder, a read-only file or anything but a regular file
    (:func:`hcvis._files.atomic.check_writable`), and that it is none of ``inputs``
    (:func:`check_not_input`).

    Raises
    ------
    hcvis.HcvisInputError
    """
    from .._files.atomic import check_writable

    ext = os.path.splitext(path)[1].lower()
    if ext not in extensions:
        raise HcvisInputError(
            f"{path}: {what} is written as {' or '.join(extensions)}, not {ext or 'no extension'}"
        )
    try:
        check_writable(path)
    except OSError as exc:
        raise HcvisInputError(os_error_text(exc)) from None
    check_not_input(path, inputs or {})


def check_not_input(output: str | None, inputs: dict[str, str | None]) -> None:
    """Refuse to write ``output`` over one of the command's input files.

    Parameters
    ----------
    output : str or None
        The file the command will write.
    inputs : dict
        What each input is called on the command line (``"CAGE"``, ``"--moved"``) to
        its path (``None`` for an option not given).

    Raises
    ------
    hcvis.HcvisInputError
        If ``output`` is the same file as an input (same path after following links,
        or the same file by device and inode, e.g. a hard link).
    """
    if output is None:
        return
    out_real = os.path.realpath(output)
    for name, path in inputs.items():
        if path is None or not os.path.exists(path):
            continue
        same = os.path.realpath(path) == out_real
        if not same and os.path.exists(output):
            with contextlib.suppress(OSError):
                same = os.path.samefile(path, output)
        if same:
            raise HcvisInputError(
                f"{output}: is the input {name} ({path}); refusing to write over an "
                "input, choose another output name"
            )


def progress_printer(args: argparse.Namespace):
    """A ``progress(fraction, stage)`` callback that draws on stderr if it is a terminal.

    Returns ``None`` (no progress) with ``--quiet`` or when stderr is not a terminal.
    """
    if getattr(args, "quiet", False) or not sys.stderr.isatty():
        return None

    def show(fraction: float, stage: str) -> None:
        width = 30
        filled = int(round(width * max(0.0, min(1.0, fraction))))
        sys.stderr.write(f"\r[{'#' * filled}{'.' * (width - filled)}] {stage:<40}")
        if fraction >= 1.0:
            sys.stderr.write("\n")
        sys.stderr.flush()

    return show


def parse_size(text: str, *, smallest: tuple[int, int] = (16, 16)) -> tuple[int, int]:
    """``--size`` for pictures and windows: ``"1200x900"`` -> (1200, 900).

    Raises
    ------
    hcvis.HcvisInputError
        If ``text`` is not WIDTHxHEIGHT or is outside ``smallest`` .. 8192x8192.
    """
    try:
        width, height = (int(part) for part in text.lower().split("x"))
    except ValueError:
        raise HcvisInputError(f"--size must look like 1200x900, got {text!r}") from None
    low_w, low_h = smallest
    if not (low_w <= width <= 8192 and low_h <= height <= 8192):
        raise HcvisInputError(
            f"--size must be between {low_w}x{low_h} and 8192x8192, got {text}"
        )
    return width, height


def say(args: argparse.Namespace, message: str) -> None:
    """Print a line on stdout unless ``--quiet``."""
    if not getattr(args, "quiet", False):
        print(message)

