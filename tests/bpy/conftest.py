"""bpy-tier fixtures: an empty scene per test."""

import pytest


@pytest.fixture
def empty_scene():
    """Factory settings with no objects; returns the scene."""
    import bpy

    from volplot.scene import new_scene

    new_scene()
    return bpy.context.scene
