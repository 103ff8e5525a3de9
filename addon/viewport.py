"""Show a plot in Blender's 3D views: the object active and selected, the views looking
through its camera in rendered shading with Cycles at the preview preset, and view clip
ranges that hold the data whatever its size (a brain at 1 unit per mm is 200 units
across).

Only what the plot needs changes, and :func:`show` returns what it changed so the UI
can say so. With ``exact_colors`` the scene's view transform becomes Standard, so the
views show the colormap's own colours (AgX and Filmic tone-map them: a washed-out plot);
the UI asks first (the import dialog's "Exact Colors"). volplot's renders and figures
use Standard whatever the scene says (volplot.scene_state).
"""

from __future__ import annotations

import numpy as np

from .render_settings import preset


def _set(changes: list, owner, attr: str, value, label: str) -> None:
    old = getattr(owner, attr)
    if old != value:
        setattr(owner, attr, value)
        changes.append(f"{label} {_fmt(old)} → {_fmt(value)}")


def _fmt(v) -> str:
    """4 significant digits, or an enum's identifier as words (BLENDER_EEVEE_NEXT → Eevee)."""
    if isinstance(v, float):
        return f"{v:.4g}"
    if isinstance(v, str) and v.isupper():
        return v.removeprefix("BLENDER_").removesuffix("_NEXT").replace("_", " ").title()
    return str(v)


def show(obj, context, exact_colors: bool = False) -> list[str]:
    """Make ``obj`` active and selected and the 3D views of ``context.screen`` show it;
    returns the settings changed, as "what old → new" strings."""
    changes: list[str] = []
    layer = context.view_layer
    for other in layer.objects:
        if other.select_get():
            other.select_set(False)
    obj.select_set(True)
    layer.objects.active = obj
    scene = context.scene
    reach = _reach(obj, scene)
    if "EEVEE" in scene.render.engine and scene.eevee.volumetric_end < reach:
        # the user's engine: its volume range must hold the data when they switch back
        _set(changes, scene.eevee, "volumetric_end", float(2.0 * reach), "EEVEE volume end")
    _set(changes, scene.render, "engine", "CYCLES", "render engine")
    view = preset("preview")
    _set(changes, scene.cycles, "preview_samples", view.samples, "viewport samples")
    _set(changes, scene.cycles, "use_preview_denoising", False, "viewport denoising")
    _set(changes, scene.cycles, "volume_preview_step_rate", float(view.step_rate),
         "viewport volume step rate")
    if exact_colors:
        _set(changes, scene.view_settings, "view_transform", "Standard", "view transform")
        _set(changes, scene.view_settings, "look", "None", "look")
    for area in (context.screen.areas if context.screen else ()):
        if area.type != "VIEW_3D":
            continue
        space = area.spaces.active
        _set(changes, space.shading, "type", "RENDERED", "viewport shading")
        if space.clip_end < 2.0 * reach:
            _set(changes, space, "clip_end", float(4.0 * reach), "view clip end")
        if space.clip_start > reach * 1e-3:
            _set(changes, space, "clip_start", float(reach * 1e-4), "view clip start")
        if scene.camera is not None:
            _set(changes, space.region_3d, "view_perspective", "CAMERA", "view")
        area.tag_redraw()
    return sorted(set(changes), key=changes.index)


def _reach(obj, scene) -> float:
    """How far from the camera (or the origin) the data's farthest corner lies."""
    from itertools import product

    from .retune import summary

    lo, hi = summary(obj)["bounds"]
    corners = np.array(list(product(*zip(lo, hi))), float)
    eye = (np.array(scene.camera.matrix_world.translation) if scene.camera is not None
           else np.zeros(3))
    return float(max(np.linalg.norm(corners - eye, axis=1).max(), 1e-6))
