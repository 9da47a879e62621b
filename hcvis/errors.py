"""Exceptions that hcvis raises for bad input.

Every error a user can cause by what they give hcvis (a cage, a file, a command-line
argument) is a subclass of :class:`HcvisInputError`, itself a :class:`ValueError`.
The command line turns these into one line on stderr and exit status 2; the window
shows them in a dialog.
"""

from __future__ import annotations

__all__ = ["HcvisInputError", "CageError", "FileFormatError", "ResourceError", "Cancelled"]


class HcvisInputError(ValueError):
    """Base class of every error caused by what a user gave hcvis."""


class CageError(HcvisInputError):
    """The cage is not a valid closed polygon (2D) or closed triangle surface (3D).

    The message says what is wrong and where, for example
    ``"cage edges 3 and 7 cross at (0.4, 1.2)"``.
    """


class FileFormatError(HcvisInputError):
    """A file is missing, unreadable, empty or ill-formed.

    The message names the file and, for text formats, the line.
    """


class ResourceError(HcvisInputError):
    """A request would need more memory (or time) than this machine can give.

    Raised *before* the work starts, with an estimate and a way out
    (for example a lower ``level``).
    """


class Cancelled(Exception):
    """Raised by a progress callback to stop a long computation (not an input error).

    ``harmonic_field(cage, progress=cb)`` calls ``cb(fraction, stage)`` between stages
    and between blocks of right-hand sides; if ``cb`` raises ``Cancelled`` the
    computation stops and the exception propagates. Nothing is left half-made.
    """
