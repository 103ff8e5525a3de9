"""Every example in the library's docstrings runs and prints what it says (no-bpy modules)."""

import doctest
import importlib

import pytest

MODULES = ["volume", "vdb", "expression", "gridfunc", "transfer", "datastats", "colormaps",
           "colorspace", "opacity", "presets", "ramp_fit", "material", "camera", "caster",
           "caster.raycaster",
           "metrics", "pixel_filter", "render_settings", "vtk_peer", "readers", "atomic",
           "file_checks", "module_alias", "provenance", "provenance.inputs",
           "provenance.recipe", "framing", "quiet", "figure.colorbar",
           "figure.overlays", "figure.layout", "look", "frames.jobs", "progress", "figure.deep"]


@pytest.mark.parametrize("name", MODULES)
def test_examples(name):
    module = importlib.import_module(f"volplot.{name}")
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0
    assert result.attempted > 0, f"volplot.{name} has no runnable example"
