"""The layers stay apart: the numerical core needs no display and never imports Qt."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path


ROOT = Path(__file__).resolve().parents[1]


def test_import_hcvis_needs_no_qt_and_no_display():
    code = (
        "import sys, hcvis\n"
        "hcvis.harmonic_field([[0, 0], [1, 0], [0, 1]], level=3)\n"
        "bad = [m for m in sys.modules if m.split('.')[0] in ('PyQt6', 'pyvistaqt', 'qtpy')]\n"
        "bad += [m for m in ('hcvis.scene', 'hcvis.app') if m in sys.modules]\n"
        "print(bad)\n"
        "sys.exit(1 if bad else 0)\n"
    )
    env = {k: v for k, v in os.environ.items() if k != "DISPLAY"}
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert result.returncode == 0, result.stdout + result.stderr


def test_import_contracts_hold():
    lint = shutil.which("lint-imports")
    assert lint is not None, "import-linter is not installed (pip install 'hcvis[test]')"
    result = subprocess.run([lint], capture_output=True, text=True, cwd=ROOT)
    assert result.returncode == 0, result.stdout + result.stderr
