"""The examples in the docstrings of the numerical core run and say what they show."""

from __future__ import annotations

import doctest
import re

import pytest

import hcvis
import hcvis.animation
import hcvis.cage
import hcvis.deform


@pytest.mark.parametrize("module", [hcvis, hcvis.cage, hcvis.deform, hcvis.animation],
                         ids=lambda m: m.__name__)
def test_docstring_examples_run(module):
    result = doctest.testmod(module, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.attempted > 0 and result.failed == 0


def test_the_readmes_layout_names_every_module_and_package():
    """The Layout section is a map of the packages: it names every module at hcvis/'s top
    (``name.py``), every package (``name/``) and every module inside a package (by its
    name; the command line's by the NAME_cmd.py pattern)."""
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    readme = (root / "README.md").read_text(encoding="utf-8")
    layout = readme.split("## Layout", 1)[1].split("```")[1]
    named = set(re.findall(r"(_?\w+)\.py", layout)) | set(re.findall(r"(_?\w+)/", layout))
    top = [p.stem for p in sorted((root / "hcvis").glob("*.py")) if p.name != "__init__.py"]
    packages = [p.parent for p in sorted((root / "hcvis").glob("*/__init__.py"))]
    missing = [name for name in top + [p.name for p in packages] if name not in named]
    assert not missing, f"README's Layout section does not name {missing}"
    words = set(re.findall(r"\w+", layout))
    inner = [f"{package.name}/{p.stem}" for package in packages for p in sorted(package.glob("*.py"))
             if p.name != "__init__.py" and not (package.name == "cli" and p.stem.endswith("_cmd"))]
    missing = [name for name in inner if name.split("/")[1] not in words]
    assert not missing, f"README's Layout section does not name {missing}"


def test_the_window_docs_describe_every_menu():
    # docs/window.md's Menus section had no Cage menu after the menu was added
    from pathlib import Path

    from hcvis.window.actions import MENUS

    root = Path(__file__).resolve().parents[1]
    text = (root / "docs" / "window.md").read_text(encoding="utf-8")
    section = text.split("## Menus", 1)[1].split("\n## ", 1)[0]
    bullets = {m.group(1): m.group(2) for m in re.finditer(r"^\* \*\*(\w+)\*\*:(.*?)(?=^\* |\Z)",
                                                            section, re.M | re.S)}
    for path, title, _ in MENUS:
        name = title.replace("&", "").replace(" (3D)", "")
        top, _, sub = path.partition("/")
        assert top in bullets, f"docs/window.md's Menus section has no bullet for {top}"
        if sub:
            described = " ".join(bullets[top].lower().split())
            assert name.lower() in described, f"the {top} menu's bullet does not mention {name!r}"
