"""mypy passes on hcvis/ with the configuration of pyproject.toml ([tool.mypy]): strict for
the numerical core and the files, mypy's default level for the window and the painters."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _has_mypy() -> bool:
    import importlib.util

    return importlib.util.find_spec("mypy") is not None


@pytest.mark.slow
def test_mypy_passes_on_the_package():
    # mypy of the Python running the tests (python -m mypy), never one found on PATH
    assert _has_mypy(), f"mypy is not installed for {sys.executable} (pip install 'hcvis[test]')"
    env = {k: v for k, v in os.environ.items() if k != "MYPYPATH"}
    result = subprocess.run([sys.executable, "-m", "mypy"], capture_output=True, text=True,
                            cwd=ROOT, env=env, timeout=1200)
    assert result.returncode == 0, result.stdout[-6000:] + result.stderr[-2000:]
    assert "Success: no issues found" in result.stdout


def test_the_strict_core_is_every_numerical_module_not_listed_as_lenient():
    """The configuration names the lenient modules; every other module of hcvis/ is checked
    strictly (so a new numerical module is strict from its first commit)."""
    if sys.version_info < (3, 11):
        pytest.skip("reading pyproject.toml needs Python 3.11's tomllib")
    import tomllib

    with open(ROOT / "pyproject.toml", "rb") as fh:
        mypy = tomllib.load(fh)["tool"]["mypy"]
    assert mypy["strict"] is True and mypy["files"] == ["hcvis"]
    lenient = {m for o in mypy["overrides"] if o.get("disallow_untyped_defs") is False
               for m in o["module"]}
    for core in ("hcvis._files.*", "hcvis._checks.*", "hcvis._autocage.*", "hcvis.cage",
                 "hcvis.field", "hcvis.deform", "hcvis.grid", "hcvis.io"):
        assert core not in lenient
    engine = [m for m in lenient if m.startswith("hcvis._engine.")]
    assert "hcvis._engine.*" not in lenient and len(engine) <= 4
