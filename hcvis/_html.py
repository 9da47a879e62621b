"""Rich representations for notebooks: the small HTML tables of ``_repr_html_``.

Cage, the coordinate fields and Deformer show themselves as a titled two-column table
(as pyvista's datasets do); the text is escaped here, so the callers pass plain text.
"""

from __future__ import annotations

import html
from typing import Iterable

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["format_bytes", "format_point", "html_table"]


def format_bytes(n_bytes: float) -> str:
    """``1536`` -> ``'1.5 KiB'``: a size in bytes for people."""
    size = float(n_bytes)
    for unit in ("B", "KiB", "MiB", "GiB"):
        if size < 1024 or unit == "GiB":
            return f"{size:.0f} {unit}" if unit == "B" else f"{size:.1f} {unit}"
        size /= 1024
    raise AssertionError("unreachable")  # pragma: no cover


def format_point(point: ArrayLike) -> str:
    """``(0.5, 1.25)``: a point with 4 significant digits a coordinate."""
    return "(" + ", ".join(f"{float(c):.4g}" for c in np.asarray(point).reshape(-1)) + ")"


def html_table(title: str, rows: Iterable[tuple[str, str]]) -> str:
    """A table headed ``title`` with one ``name | value`` row per pair (all escaped)."""
    body = "".join(
        f"<tr><td style='text-align:left'>{html.escape(name)}</td>"
        f"<td style='text-align:left'>{html.escape(value)}</td></tr>"
        for name, value in rows
    )
    return (
        "<table style='border-collapse:collapse'>"
        f"<tr><th colspan='2' style='text-align:left'>{html.escape(title)}</th></tr>"
        f"{body}</table>"
    )
