"""The examples in the docstrings of the numerical core run and say what they show."""

from __future__ import annotations

import doctest

import pytest

import hcvis
import hcvis.cage
import hcvis.deform


@pytest.mark.parametrize("module", [hcvis, hcvis.cage, hcvis.deform], ids=lambda m: m.__name__)
def test_docstring_examples_run(module):
    result = doctest.testmod(module, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.attempted > 0 and result.failed == 0
