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


@pytest.fixture(autouse=True)
def _free_render_windows_between_tests():
    """Collect garbage after every test that may have rendered.

    Scenes and models refer to each other (callbacks), so their VTK objects are freed
    by the garbage collector whenever it runs; freeing a closed window's objects in the
    middle of another window's render leaves that context not current ("Could not
    create shader object"). Collecting between tests keeps each test's windows its own.
    """
    yield
    import gc
    import sys

    if "vtkmodules.vtkRenderingCore" in sys.modules:
        gc.collect()
