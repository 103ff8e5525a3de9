"""The bad-input corpus's cases that need no Blender (tests/corpus)."""

import pytest
from corpus import cases_of, run


@pytest.mark.parametrize("c", cases_of("unit"))
def test_case(c, tmp_path):
    run(c, tmp_path)
