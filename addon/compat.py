"""Differences between Blender versions (4.2 LTS to 5.x), isolated in one place."""

from __future__ import annotations

import bpy

from .errors import RenderError

VERSION = tuple(bpy.app.version)


#: Where Cycles samples voxel (i, j, k), in voxels past ``grid transform · (i, j, k)``:
#: Blender 5.0 samples the centre itself; 4.x samples half a voxel further along every axis
#: (measured on Debian's 4.3 and on the bpy 4.2.23 wheel, which differ in build: a slab
#: against one face of its grid is 0.09 RMSE off in axis views without the shift, 9e-4
#: with it). A version difference.
VOXEL_SAMPLE_OFFSET = 0.0 if VERSION >= (5, 0, 0) else 0.5


#: Debian's 4.3 (built without NanoVDB) reads inactive voxels as 0 instead of the grid
#: background; the bpy 4.2.23 wheel (with NanoVDB) reads the background, so this is a build
#: difference. The one-voxel ring volplot writes for it is right on both (CT air at
#: −1000 HU: check RMSE 1.1e-3 with and without it on 4.2), so every 4.x gets it.
INACTIVE_READ_AS_ZERO = VERSION < (5, 0, 0)


def set_volume_integration(cycles, biased: bool, step_rate: float) -> None:
    """Ray marching (the integral) or null scattering (5.0+ only, stochastic)."""
    cycles.volume_step_rate = step_rate
    if hasattr(cycles, "volume_biased"):  # Blender 5.0 made null scattering the default
        cycles.volume_biased = biased
    elif not biased:
        raise RenderError(f"Blender {bpy.app.version_string} has no null-scattering volumes "
                          "(Blender 5.0 added them); use a biased preset such as 'check'")


def has_denoiser() -> bool:
    """Whether this build's Cycles has OpenImageDenoise (the bpy wheel has; Debian's 4.3
    has not, a build difference)."""
    import _cycles

    return bool(getattr(_cycles, "with_openimagedenoise", False))


def set_denoising(cycles, denoise: bool) -> None:
    """OpenImageDenoise with albedo and normal guides, or no denoising."""
    cycles.use_denoising = denoise
    if not denoise:
        return
    if not has_denoiser():
        raise RenderError(f"this Blender ({bpy.app.version_string}) was built without "
                          "OpenImageDenoise, so it cannot denoise: render with denoise=False "
                          "and more samples")
    cycles.denoiser = "OPENIMAGEDENOISE"
    cycles.denoising_input_passes = "RGB_ALBEDO_NORMAL"
    cycles.denoising_prefilter = "ACCURATE"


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
