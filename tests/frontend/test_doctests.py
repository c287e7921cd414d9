"""The examples in the front-end module docstrings run as written."""
from __future__ import annotations

import doctest
import importlib

import pytest

MODULES = ["fapstream.phones", "fapstream.frontend", "fapstream.frontend.czech",
           "fapstream.frontend.numbers", "fapstream.frontend.english",
           "fapstream.adapters.espeak"]


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    result = doctest.testmod(importlib.import_module(name))
    assert result.failed == 0
