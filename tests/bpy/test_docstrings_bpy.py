"""The examples of the modules that need Blender run and print what they say."""

import doctest
import importlib

import pytest

MODULES = ["scene", "cycles", "plotting", "scene_state"]


@pytest.mark.parametrize("name", MODULES)
def test_examples(name, empty_scene):
    module = importlib.import_module(f"volplot.{name}")
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0
    assert result.attempted > 0
