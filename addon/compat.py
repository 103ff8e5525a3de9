"""Differences between Blender versions (4.2 LTS to 5.x), isolated in one place."""

from __future__ import annotations

import bpy

from .errors import RenderError

VERSION = tuple(bpy.app.version)


#: Where Cycles samples voxel (i, j, k), in voxels past ``grid transform · (i, j, k)``:
#: Blender 5.0 samples the centre itself; 4.x samples half a voxel further along every axis
#: (measured on 4.3: an asymmetric slab renders centred, and shifting the object back by
#: half a voxel brings orthographic and perspective checks to RMSE 5e-6).
VOXEL_SAMPLE_OFFSET = 0.0 if VERSION >= (5, 0, 0) else 0.5


#: Blender 4.x reads inactive voxels as 0 instead of the grid background.
INACTIVE_READ_AS_ZERO = VERSION < (5, 0, 0)


def set_volume_integration(cycles, biased: bool, step_rate: float) -> None:
    """Ray marching (the integral) or null scattering (5.0+ only, stochastic)."""
    cycles.volume_step_rate = step_rate
    if hasattr(cycles, "volume_biased"):  # Blender 5.0 made null scattering the default
        cycles.volume_biased = biased
    elif not biased:
        raise RenderError(f"Blender {bpy.app.version_string} has no null-scattering volumes "
                          "(Blender 5.0 added them); use a biased preset such as 'check'")


def set_sampling_pattern(cycles, pattern: str) -> None:
    """Cycles' sample pattern, where this Blender offers it (new scenes default to
    Automatic, the factory startup file to Tabulated Sobol: name it, so that every scene
    renders alike)."""
    items = cycles.bl_rna.properties["sampling_pattern"].enum_items.keys()
    if pattern in items:
        cycles.sampling_pattern = pattern


def material_volume_settings(material) -> None:
    """Linear interpolation of grids, the integral's trilinear convention."""
    material.cycles.volume_interpolation = "LINEAR"


def node_tree(idblock):
    """The node tree of a material or world, switching nodes on where Blender < 5.0 has
    them off by default."""
    if VERSION < (5, 0, 0) and not idblock.use_nodes:
        idblock.use_nodes = True
    return idblock.node_tree
