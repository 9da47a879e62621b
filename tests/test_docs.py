"""The examples in the docstrings of the numerical core run and say what they show."""

from __future__ import annotations

import doctest
import re

import pytest

import hcvis
import hcvis.cage
import hcvis.deform


@pytest.mark.parametrize("module", [hcvis, hcvis.cage, hcvis.deform], ids=lambda m: m.__name__)
def test_docstring_examples_run(module):
    result = doctest.testmod(module, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.attempted > 0 and result.failed == 0


def test_the_readmes_layout_names_every_module():
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    readme = (root / "README.md").read_text(encoding="utf-8")
    layout = readme.split("## Layout", 1)[1].split("```")[1]
    named = set(re.findall(r"[\w/]+\.py", layout)) | set(re.findall(r"(_?\w+)\.py", layout))
    missing = [p.name for p in sorted((root / "hcvis").glob("*.py"))
               if p.name not in named and p.stem not in named and p.name != "__init__.py"]
    assert not missing, f"README's Layout section does not name {missing}"
