"""The ``hcvis`` command line.

Each sub-command lives in its own module of this package with two functions:

* ``register(subparsers)`` adds its parser (``subparsers.add_parser(NAME, ...)``),
  calls :func:`add_common_options` on it and sets ``func=run`` as the parser default;
* ``run(args) -> int`` does the work and returns the exit status.

``main`` turns every :class:`hcvis.HcvisInputError`, ``OSError`` and argparse error
into one line on stderr and exit status 2: a user never sees a traceback for bad input.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
from typing import Sequence

from .. import __version__
from ..errors import Cancelled, HcvisInputError

# Sub-command modules, in the order --help lists them. A module that does not exist
# yet is skipped, so the command line works while commands are being added.
COMMANDS = ("gui", "demo", "compute", "deform", "render", "compare", "info")

EXIT_OK = 0
EXIT_FAILURE = 1
EXIT_USAGE = 2


class _Parser(argparse.ArgumentParser):
    """argparse that reports errors as one line and exit status 2 (its default)."""

    def error(self, message: str) -> "None":  # type: ignore[override]
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="hcvis",
        description="Harmonic coordinates for cage-based deformation: compute them, "
        "look at them, drag a cage and watch a mesh follow.",
    )
    parser.add_argument("--version", action="version", version=f"hcvis {__version__}")
    parser.add_argument(
        "-q", "--quiet", action="store_true", help="print nothing but errors"
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name in COMMANDS:
        try:
            module = importlib.import_module(f"{__name__}.{name}_cmd")
        except ModuleNotFoundError as exc:
            if exc.name == f"{__name__}.{name}_cmd":
                continue
            raise
        module.register(sub)
    return parser


def add_common_options(parser: argparse.ArgumentParser) -> None:
    """Options every sub-command takes (``hcvis compute --quiet ...``)."""
    parser.add_argument(
        "-q", "--quiet", action="store_true", default=argparse.SUPPRESS,
        help="print nothing but errors",
    )


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``hcvis`` console script; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if getattr(args, "func", None) is None:
        # `hcvis` alone opens the window (or explains why it cannot).
        if "gui" in parser._subparsers._group_actions[0].choices:  # type: ignore[union-attr]
            args = parser.parse_args(["gui", *(["--quiet"] if args.quiet else [])])
        else:
            parser.print_help()
            return EXIT_USAGE
    try:
        return int(args.func(args) or EXIT_OK)
    except HcvisInputError as exc:
        print(f"hcvis {args.command}: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except (OSError, MemoryError) as exc:
        detail = f"{exc.strerror}: {exc.filename}" if isinstance(exc, OSError) and exc.filename else str(exc)
        print(f"hcvis {args.command}: error: {detail or type(exc).__name__}", file=sys.stderr)
        return EXIT_USAGE
    except Cancelled:
        print(f"hcvis {args.command}: cancelled", file=sys.stderr)
        return EXIT_FAILURE
    except KeyboardInterrupt:
        print(f"hcvis {args.command}: interrupted", file=sys.stderr)
        return 130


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


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
