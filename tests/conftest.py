"""Test configuration shared by every test module.

Rendering: VTK needs ``VTK_DEFAULT_OPENGL_WINDOW`` set before the first render window
(its automatic fallback segfaults without libX11). pytest-xvfb starts a virtual X
server when DISPLAY is unset, so Qt tests use xcb and VTK the X window; without a
display we render with EGL off screen. See ../shared/TESTING.md.
"""

from __future__ import annotations

import os

import pytest

os.environ.setdefault("QT_API", "pyqt6")


@pytest.hookimpl(trylast=True)  # after pytest-xvfb has set DISPLAY
def pytest_configure(config: pytest.Config) -> None:
    has_display = bool(os.environ.get("DISPLAY"))
    os.environ.setdefault("QT_QPA_PLATFORM", "xcb" if has_display else "offscreen")
    os.environ.setdefault(
        "VTK_DEFAULT_OPENGL_WINDOW",
        "vtkXOpenGLRenderWindow" if has_display else "vtkEGLRenderWindow",
    )
