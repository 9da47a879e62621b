"""What the status bar says: warnings turned into one-line messages for a user (no Qt).

Binding a mesh warns when some of its points are outside the cage; in the window that
is news for the status bar (:class:`warnings_to_messages`), said without the asides
that name the API (:func:`plain_message`).
"""

from __future__ import annotations

import re
import warnings
from typing import Any, Callable

__all__ = ["MessageCallback", "plain_message", "warnings_to_messages"]

#: ``on_message(text)``: receives one-line status messages.
MessageCallback = Callable[[str], None]


class warnings_to_messages:
    """Context manager: show warnings raised in the block as status messages.

    Binding a mesh warns when some of its points are outside the cage; in the window
    that is news for the status bar, not an error.
    """

    def __init__(self, on_message: MessageCallback) -> None:
        self.on_message = on_message

    def __enter__(self) -> None:
        self._catcher = warnings.catch_warnings(record=True)
        self._caught = self._catcher.__enter__()
        warnings.simplefilter("always")

    def __exit__(self, *exc: Any) -> None:
        self._catcher.__exit__(*exc)
        if exc[0] is None:
            for caught in self._caught:
                self.on_message(plain_message(str(caught.message)))


def plain_message(text: str) -> str:
    """``text`` without asides that name the API (``"(... in Deformer.outside)"``):
    what a status bar says to a user, not to a programmer."""
    return re.sub(r"\s*\([^()]*\b[A-Z]\w*\.[a-z_]\w*[^()]*\)", "", text)
