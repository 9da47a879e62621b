"""The window's public import path (DESIGN.md): ``hcvis.app.run``, ``hcvis.app.MainWindow``.

The window itself lives in :mod:`hcvis.window` (:mod:`hcvis.window.main` and its parts);
this module only re-exports what scripts and the command line use, so that
``import hcvis.app`` keeps working.
"""

from __future__ import annotations

from .window.main import MainWindow, SHORTCUTS, display_problem, example_model, run

__all__ = ["MainWindow", "SHORTCUTS", "display_problem", "example_model", "run"]
