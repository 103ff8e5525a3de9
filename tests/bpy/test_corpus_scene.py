"""The bad-input corpus's cases that need Blender: plot/render/check parameters and the
command line's render, check, figure and animate (tests/corpus)."""

import pytest
from corpus import cases_of, run


@pytest.mark.parametrize("c", cases_of("bpy"))
def test_case(c, tmp_path, empty_scene):
    run(c, tmp_path)
