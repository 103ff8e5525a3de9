"""A scene's render settings for a plot (volplot.render_settings set on Blender's scene)
and the plain background world its renders use."""

from __future__ import annotations

import bpy

from . import compat
from .errors import SceneError
from .node_tree import build_tree
from .render_settings import RenderSettings, preset
from .scene_camera import camera_frame


def apply_settings(settings: RenderSettings | str, scene=None) -> RenderSettings:
    """Set everything the factory settings leave wrong for a plot (see render_settings).

    The resolution is the settings' own, else the one the scene camera was framed for
    (scaled down to ``max_side``). The device (CPU, CUDA, OptiX, HIP, Metal, oneAPI) is the
    user's and is left alone unless the settings name one; the world is not touched
    (renders use a world of their own, see :func:`use_background`). Renders call this
    inside :func:`volplot.scene_state.borrowed`, so the user's settings come back
    afterwards; the UI's Apply Render Preset keeps them.
    """
    settings = preset(settings)
    scene = scene or bpy.context.scene
    r = scene.render
    if r.engine != "CYCLES":  # setting it, even to itself, makes Cycles load every grid again
        r.engine = "CYCLES"
    c = scene.cycles
    if settings.device:
        c.device = settings.device
    c.samples = settings.samples  # per pixel (supersampled renders: over its k² centres)
    c.seed = settings.seed
    c.use_adaptive_sampling = settings.adaptive_threshold is not None
    if settings.adaptive_threshold is not None:  # figures: samples go where the noise is
        c.adaptive_threshold = settings.adaptive_threshold
        c.adaptive_min_samples = 0
    compat.set_denoising(c, settings.denoise)
    c.sample_clamp_direct = 0.0
    c.sample_clamp_indirect = 0.0
    c.pixel_filter_type = settings.pixel_filter
    c.filter_width = settings.filter_width
    c.film_exposure = 1.0  # a multiplier (the view exposure, in stops, is 0)
    c.volume_bounces = settings.volume_bounces  # 0 for emission–absorption plots
    c.transparent_max_bounces = 1024  # volume bounds count as transparent surfaces
    compat.set_volume_integration(c, settings.biased, settings.step_rate)
    compat.set_sampling_pattern(c, settings.sampling_pattern)
    view = scene.view_settings
    view.view_transform = "Standard"
    view.look = "None"
    view.exposure = 0.0
    view.gamma = 1.0
    view.use_curve_mapping = False
    if hasattr(view, "use_white_balance"):  # Blender 4.3+
        view.use_white_balance = False
    if scene.display_settings.display_device != "sRGB":  # as the engine: set only to change
        scene.display_settings.display_device = "sRGB"
    r.dither_intensity = 0.0  # 8-bit files are the exact rounding of the float image
    if settings.threads:
        r.threads_mode = "FIXED"
        r.threads = settings.threads
    else:
        r.threads_mode = "AUTO"
    w, h, aspect = camera_frame(scene)
    if settings.resolution:
        w, h = settings.resolution
    elif settings.max_side and max(w, h) > settings.max_side:
        scale = settings.max_side / max(w, h)
        w, h = max(1, round(w * scale)), max(1, round(h * scale))
    r.resolution_x, r.resolution_y = int(w), int(h)
    r.resolution_percentage = 100
    r.pixel_aspect_x, r.pixel_aspect_y = float(aspect), 1.0
    return settings


def use_background(scene, background, temporary: bool = True):
    """Point the scene at a world that is a plain background (linear RGB, or
    ``"transparent"``: black, with film transparency). The scene's own world is not edited;
    a ``temporary`` world is removed by :func:`volplot.scene_state.borrowed`. A temporary
    world already showing this background is kept: a new world makes Cycles load every
    grid again (volplot.cycles.render_series)."""
    transparent = isinstance(background, str)
    if transparent and background != "transparent":
        raise SceneError(f"background {background!r}: use an RGB triple or 'transparent'")
    colour = (0.0, 0.0, 0.0) if transparent else tuple(float(v) for v in background)
    key = [*colour, float(transparent)]
    world = scene.world
    if not (temporary and world is not None and world.get("volplot_temporary")
            and list(world.get("volplot_background", ())) == key):
        world = bpy.data.worlds.new("volplot background")
        if temporary:
            world["volplot_temporary"] = True
            world["volplot_background"] = key
        build_tree(compat.node_tree(world), [
            dict(name="background", type="ShaderNodeBackground",
                 label="Background (linear RGB)", loc=(0, 0),
                 inputs={"Color": (*colour, 1.0), "Strength": 1.0}),
            dict(name="output", type="ShaderNodeOutputWorld", label="Output", loc=(250, 0)),
        ], [("background", 0, "output", "Surface")])
        scene.world = world
    scene.render.film_transparent = transparent
    return world
