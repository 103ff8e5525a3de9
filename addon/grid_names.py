"""The names volplot gives grids in the files Blender reads: a grid named like one of
Blender's or Cycles' own attributes is renamed, and named back when read."""

from __future__ import annotations

#: Grid names that Blender or Cycles take for attributes of their own (standard mesh and
#: volume attributes; "v" and "vel" as velocity): an Attribute node reading a grid of that
#: name gets 0, and the plot renders black without a word. Measured on the bpy 5.0.1 wheel
#: (tests/bpy/test_scene.py renders each); volplot writes such grids as NAME_grid.
RESERVED_GRID_NAMES = frozenset({
    "v", "vel", "N", "uv", "generated", "undeformed", "undisplaced", "pointiness", "tangent",
    "tangent_sign", "vertex_color", "motion_P", "motion_N", "particle", "curve_intercept",
    "curve_length", "curve_random", "point_random", "random_per_island", "ptex_face_id",
    "ptex_uv", "shadow_transparency"})
_RENAMED = "{}_grid"


def blender_grid_name(name: str) -> str:
    """The name volplot gives a grid in Blender's file (RESERVED_GRID_NAMES renamed)."""
    return _RENAMED.format(name) if name in RESERVED_GRID_NAMES else name


def user_grid_name(name: str) -> str:
    """The inverse of blender_grid_name."""
    base = name.removesuffix(_RENAMED.format(""))
    return base if base != name and base in RESERVED_GRID_NAMES else name
