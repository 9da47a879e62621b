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


def pytest_sessionfinish(session: pytest.Session, exitstatus: int) -> None:
    """Close every plotter and window while the X server is still there.

    A render window or Qt window still open when the virtual X server goes away makes
    Xlib end the process with status 1 ("XIO: fatal IO error"), after every test passed.
    """
    import gc
    import sys

    if "pyvista" in sys.modules:
        import pyvista

        pyvista.close_all()
    widgets = sys.modules.get("PyQt6.QtWidgets")
    if widgets is not None and widgets.QApplication.instance() is not None:
        app = widgets.QApplication.instance()
        app.closeAllWindows()
        app.processEvents()
    gc.collect()
