"""Whether the window can open here: a display to draw on, checked before Qt starts.

Qt aborts the whole process when it finds no display; :func:`display_problem` turns
that into a message the command line prints as one line. No Qt is imported here.
"""

from __future__ import annotations

import os
import sys

__all__ = ["display_problem"]


def display_problem() -> str | None:
    """Why the window cannot open here, or ``None`` if it can (checked before Qt starts).

    Qt aborts the whole process when it finds no display; this check turns that into
    a message the command line can print as one line.
    """
    if sys.platform in ("darwin", "win32"):
        return None
    platform = os.environ.get("QT_QPA_PLATFORM", "").split(":")[0]
    if platform in ("offscreen", "minimal"):
        return (
            f"QT_QPA_PLATFORM={platform} cannot draw the 3D view: unset it and run on a "
            "desktop, or under `xvfb-run -a hcvis gui ...`"
        )
    display = os.environ.get("DISPLAY", "")
    wayland = os.environ.get("WAYLAND_DISPLAY", "")
    hint = (
        "run it on a desktop, or under a virtual display: "
        "`xvfb-run -a hcvis gui ... --screenshot OUT.png`; "
        "`hcvis render` draws pictures without a window"
    )
    if not display and not wayland:
        return f"no display to open the window on (DISPLAY is not set): {hint}"
    if display and not wayland and platform in ("", "xcb"):
        host, _, number = display.partition(":")
        number = number.split(".")[0]
        if host in ("", "unix") and number.isdigit():
            if not os.path.exists(f"/tmp/.X11-unix/X{number}"):
                return f"no X server answers on DISPLAY={display}: {hint}"
    return None
