"""The layers stay apart: the numerical core needs no display and never imports Qt."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest


ROOT = Path(__file__).resolve().parents[1]


def test_import_hcvis_needs_no_qt_and_no_display():
    code = (
        "import sys, hcvis\n"
        "hcvis.harmonic_field([[0, 0], [1, 0], [0, 1]], level=3)\n"
        "bad = [m for m in sys.modules if m.split('.')[0] in ('PyQt6', 'pyvistaqt', 'qtpy')]\n"
        "bad += [m for m in ('hcvis.scene', 'hcvis.window.main') if m in sys.modules]\n"
        "print(bad)\n"
        "sys.exit(1 if bad else 0)\n"
    )
    env = {k: v for k, v in os.environ.items() if k != "DISPLAY"}
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert result.returncode == 0, result.stdout + result.stderr


def project_tool(name: str) -> str | None:
    """The console script ``name`` installed with the Python running the tests: in
    ``sys.executable``'s folder (a virtualenv's or pyenv's bin) or in this interpreter's
    scripts folder (``/usr/local/bin`` for a system Python's pip). Never looked up on
    PATH: with Debian's externally managed Python, install.sh puts the tools in
    ``.venv/bin``, which is not on PATH (issue #24)."""
    import sysconfig

    for folder in (os.path.dirname(sys.executable), sysconfig.get_path("scripts")):
        path = os.path.join(folder, name)
        if os.path.isfile(path) and os.access(path, os.X_OK):
            return path
    return None


def test_import_contracts_hold():
    lint = project_tool("lint-imports")
    assert lint is not None, (f"import-linter is not installed for {sys.executable} "
                              "(pip install 'hcvis[test]')")
    result = subprocess.run([lint], capture_output=True, text=True, cwd=ROOT)
    assert result.returncode == 0, result.stdout + result.stderr


def test_the_project_tools_are_found_with_none_of_them_on_path(tmp_path):
    """The contract test passes with PATH holding only the system folders, as under
    Debian 12's stock Python, whose install puts the tools in .venv/bin (issue #24: it
    failed with "import-linter is not installed")."""
    folders = {os.path.dirname(sys.executable)}
    stock_path = ":".join(p for p in ("/usr/sbin", "/usr/bin", "/sbin", "/bin") if p not in folders)
    env = dict(os.environ, PATH=stock_path)
    result = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-o", f"cache_dir={tmp_path}", "-p", "no:xvfb",
         f"{__file__}::test_import_contracts_hold"],
        capture_output=True, text=True, cwd=ROOT, env=env, timeout=300,
    )
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-2000:]


def _contracts() -> list[dict]:
    if sys.version_info < (3, 11):
        pytest.skip("reading pyproject.toml needs Python 3.11's tomllib")
    import tomllib

    with open(ROOT / "pyproject.toml", "rb") as fh:
        return tomllib.load(fh)["tool"]["importlinter"]["contracts"]


def _below_the_window() -> list[str]:
    """hcvis modules and packages that hold no Qt: the house's floors from the window's
    down, the window itself excepted (the web view sits beside it), in the order of the
    layers contract whose container is hcvis itself."""
    (layers,) = [c["layers"] for c in _contracts()
                 if c["type"] == "layers" and c["containers"] == ["hcvis"]]
    floors = [re.split(r"\s*[:|]\s*", floor.strip()) for floor in layers]
    window = next(i for i, floor in enumerate(floors) if "window" in floor)
    return [f"hcvis.{m}" for floor in floors[window:] for m in floor if m != "window"]


def _with_submodules(names: list[str]) -> list[str]:
    """``names`` and, for each that is a package, every module inside it."""
    found = []
    for name in names:
        found.append(name)
        folder = ROOT.joinpath(*name.split("."))
        if folder.is_dir():
            found += [f"{name}.{p.stem}" for p in sorted(folder.glob("*.py")) if p.stem != "__init__"]
    return found


def test_every_module_below_the_window_is_in_the_no_qt_contract():
    (qt,) = [c for c in _contracts() if c["type"] == "forbidden" and "qtpy" in c["forbidden_modules"]]
    # every floor from widgets down is in it (the web view, beside the window, is too)
    missing = sorted(set(_below_the_window()) - set(qt["source_modules"]))
    assert not missing, f"not in the no-Qt contract: {missing}"


def test_the_modules_below_the_window_load_no_qt():
    modules = _with_submodules(_below_the_window())
    assert {"hcvis.widgets", "hcvis.scene", "hcvis.field", "hcvis.painters.scene3d",
            "hcvis._engine.lattice", "hcvis.web.app", "hcvis.plotting"} <= set(modules)
    code = (
        "import importlib, sys\n"
        f"for name in {modules!r}:\n"
        "    importlib.import_module(name)\n"
        "bad = [m for m in sys.modules if m.split('.')[0] in ('PyQt6', 'pyvistaqt', 'qtpy')]\n"
        "print(bad)\n"
        "sys.exit(1 if bad else 0)\n"
    )
    env = {k: v for k, v in os.environ.items() if k != "DISPLAY"}
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                            cwd=ROOT)
    assert result.returncode == 0, result.stdout + result.stderr


# The one circle left on purpose (#13): field.py looks a coordinate family up lazily in
# mean_value.py or green.py, which return the field's own types.
ALLOWED_CIRCLE = {"hcvis.field", "hcvis.mean_value", "hcvis.green"}


def test_no_import_circle_but_the_family_lookup():
    grimp = pytest.importorskip("grimp", reason="grimp comes with import-linter (pip install 'hcvis[test]')")
    graph = grimp.build_graph("hcvis")
    # the core's .plot() methods import hcvis.plotting inside the method (pyvista's
    # convention): the house's contract names these lazy imports; no other way up
    (house,) = [c for c in _contracts() if c["type"] == "layers" and c["containers"] == ["hcvis"]]
    for lazy in house.get("ignore_imports", []):
        importer, imported = (part.strip() for part in lazy.split("->"))
        graph.remove_import(importer=importer, imported=imported)
    in_a_circle = set()
    for importer in graph.modules:
        for imported in graph.find_modules_directly_imported_by(importer):
            # hcvis/__init__.py and hcvis/cli/__init__.py import their own submodules.
            if imported.startswith("hcvis") and not importer.startswith(imported + ".") \
                    and not imported.startswith(importer + ".") \
                    and graph.chain_exists(importer=imported, imported=importer):
                in_a_circle |= {importer, imported}
    assert in_a_circle <= ALLOWED_CIRCLE, sorted(in_a_circle - ALLOWED_CIRCLE)
