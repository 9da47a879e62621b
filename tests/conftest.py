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


@pytest.fixture
def make_plotter():
    """``make_plotter(**options)``: an off-screen :class:`pyvista.Plotter` (``options``
    as for ``pv.Plotter``: ``window_size``, ``shape``, ...), closed after the test."""
    import pyvista as pv

    plotters = []

    def make(**options):
        pl = pv.Plotter(off_screen=True, **options)
        plotters.append(pl)
        return pl

    yield make
    for pl in plotters:
        pl.close()


@pytest.fixture
def plotter(make_plotter):
    """An off-screen 400 x 300 plotter, closed after the test (a module that needs
    another size overrides this fixture with ``make_plotter(window_size=...)``)."""
    return make_plotter(window_size=(400, 300))


@pytest.fixture
def run_cli(capsys):
    """``run_cli(*argv) -> (status, out, err)``: hcvis's command line in this process
    (:func:`hcvis.cli.main`), with what that call printed on stdout and stderr."""
    from hcvis.cli import main

    def run(*argv):
        capsys.readouterr()  # only this call's output
        status = main([str(a) for a in argv])
        out, err = capsys.readouterr()
        return status, out, err

    return run


def _no_display_env() -> dict[str, str]:
    """The environment of a machine with no display: no DISPLAY, no VTK window choice."""
    return {k: v for k, v in os.environ.items()
            if k not in ("DISPLAY", "WAYLAND_DISPLAY", "VTK_DEFAULT_OPENGL_WINDOW")}


@pytest.fixture
def hcvis_process():
    """``hcvis_process(*argv, cwd=None, env=None, display=True, timeout=300)``:
    ``python -m hcvis ARGV`` as a real process (a CompletedProcess with text output).

    ``cwd`` defaults to the checkout (so ``-m hcvis`` runs this checkout's code);
    ``env`` is added to this process's environment, without the display when
    ``display`` is False.
    """
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]

    def run(*argv, cwd=None, env=None, display=True, timeout=300):
        environment = dict(os.environ) if display else _no_display_env()
        environment.update(env or {})
        return subprocess.run([sys.executable, "-m", "hcvis", *map(str, argv)],
                              capture_output=True, text=True, cwd=cwd or root,
                              env=environment, timeout=timeout)

    return run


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
