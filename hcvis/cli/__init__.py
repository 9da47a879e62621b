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
import sys
from typing import Sequence

from .. import __version__
from ..errors import Cancelled, HcvisInputError
from ._common import Terminated, one_line, os_error_text, signals_raise

# Sub-commands, in the order --help lists them (module NAME_cmd of this package each).
COMMANDS = ("gui", "demo", "compute", "deform", "animate", "render", "compare", "info", "cage",
            "serve")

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
    from ..cli import (animate_cmd, cage_cmd, compare_cmd, compute_cmd, deform_cmd, demo_cmd,
                       gui_cmd, info_cmd, render_cmd, serve_cmd)

    modules = {"gui": gui_cmd, "demo": demo_cmd, "compute": compute_cmd, "deform": deform_cmd,
               "animate": animate_cmd, "render": render_cmd, "compare": compare_cmd, "info": info_cmd,
               "cage": cage_cmd, "serve": serve_cmd}
    for name in COMMANDS:
        modules[name].register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``hcvis`` console script; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if getattr(args, "func", None) is None:
        # `hcvis` alone opens the window (or explains why it cannot).
        args = parser.parse_args(["gui", *(["--quiet"] if args.quiet else [])])
    try:
        with signals_raise(enabled=args.command not in _WINDOW_COMMANDS):
            return int(args.func(args) or EXIT_OK)
    except HcvisInputError as exc:
        print(f"hcvis {args.command}: error: {one_line(str(exc))}", file=sys.stderr)
        return EXIT_USAGE
    except (OSError, MemoryError) as exc:
        print(f"hcvis {args.command}: error: {one_line(os_error_text(exc))}", file=sys.stderr)
        return EXIT_USAGE
    except Cancelled:
        print(f"hcvis {args.command}: cancelled", file=sys.stderr)
        return EXIT_FAILURE
    except KeyboardInterrupt:
        print(f"hcvis {args.command}: interrupted", file=sys.stderr)
        return 130
    except Terminated as exc:
        print(f"hcvis {args.command}: stopped by signal {exc.signal_name}; "
              "nothing was left half-written", file=sys.stderr)
        return 128 + exc.signal_number


#: Commands that may run the Qt window: its event loop runs no Python between events,
#: so a Python signal handler would delay SIGTERM there; they keep the default action.
_WINDOW_COMMANDS = ("gui", "demo")


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
