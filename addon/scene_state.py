"""The user's scene settings, borrowed for the length of a render and given back.

volplot is a guest in the user's Blender: resolution, output path and format, colour
management, Cycles settings (the device among them) and the world belong to the user. A
render sets what it needs inside :func:`borrowed` and every setting it touched is restored
when the block ends, also when the render fails.

>>> import bpy
>>> scene = bpy.context.scene
>>> scene.render.resolution_x = 640
>>> with borrowed(scene):
...     scene.render.resolution_x = 32
>>> scene.render.resolution_x
640
"""

from __future__ import annotations

from contextlib import contextmanager

import bpy

from . import compat

#: The setting groups a render may change, as attribute paths from the scene.
STRUCTS = ("render", "render.image_settings", "render.image_settings.view_settings",
           "render.image_settings.display_settings", "cycles", "view_settings",
           "display_settings")
#: Pointers a render may change (restored as data-blocks, not copied).
POINTERS = ("world",)
_SCALARS = {"BOOLEAN", "INT", "FLOAT", "STRING", "ENUM"}
#: Settings whose reading makes noise where no render changes them: builds without
#: OpenImageDenoise (Debian's) hold a denoiser value their enum lacks, and Blender warns on
#: every read. Builds with it (where lit renders set the denoiser) borrow them too.
_UNTOUCHED = set() if compat.has_denoiser() else {("cycles", "denoiser"),
                                                  ("cycles", "preview_denoiser")}


def _resolve(scene, path: str):
    obj = scene
    for part in path.split("."):
        obj = getattr(obj, part, None)
        if obj is None:
            return None
    return obj


def _writable(struct):
    for prop in struct.bl_rna.properties:
        if prop.identifier == "rna_type" or prop.is_readonly or prop.type not in _SCALARS:
            continue
        yield prop


def snapshot(scene) -> dict:
    """Every writable scalar setting of :data:`STRUCTS` plus the :data:`POINTERS`, by path."""
    values = {}
    for path in STRUCTS:
        struct = _resolve(scene, path)
        if struct is None:  # not in this Blender version
            continue
        for prop in _writable(struct):
            if (path, prop.identifier) in _UNTOUCHED:
                continue
            value = getattr(struct, prop.identifier)
            if prop.type == "ENUM" and prop.is_enum_flag:
                value = set(value)
            elif getattr(prop, "array_length", 0):
                value = tuple(value)
            values[(path, prop.identifier)] = value
    for name in POINTERS:
        values[("", name)] = getattr(scene, name)
    return values


def restore(scene, values: dict) -> list[str]:
    """Set back every setting that differs from ``values``; returns the paths still
    different afterwards (none in practice: a setting whose allowed values depend on another,
    such as colour depth on file format, is set again after the others)."""
    different = []
    for _ in range(3):
        different = []
        for (path, name), value in values.items():
            struct = _resolve(scene, path) if path else scene
            try:
                if _current(struct, name, value) != value:
                    setattr(struct, name, value)
                    if _current(struct, name, value) != value:
                        different.append((path, name))
            except (TypeError, ValueError, AttributeError, ReferenceError):
                different.append((path, name))
        if not different:
            break
    return [f"{path}.{name}" if path else name for path, name in different]


def _current(struct, name: str, like):
    value = getattr(struct, name)
    if isinstance(like, tuple):
        return tuple(value)
    return set(value) if isinstance(like, set) else value


@contextmanager
def borrowed(scene):
    """Yield the scene; when the block ends (or raises), every setting in :data:`STRUCTS`
    and :data:`POINTERS` is as it was, and worlds made inside the block are removed."""
    values = snapshot(scene)
    worlds = set(bpy.data.worlds)
    try:
        yield scene
    finally:
        unrestored = restore(scene, values)
        for world in set(bpy.data.worlds) - worlds:
            if world.users == 0 or world.get("volplot_temporary"):
                bpy.data.worlds.remove(world)
        if unrestored:
            import warnings

            warnings.warn(f"volplot could not restore the scene settings {unrestored}",
                          stacklevel=3)


@contextmanager
def shown_alone(obj):
    """``obj`` the only object its scene renders while the block runs (a check compares
    one plot's integral: the default cube or another plot would be in Cycles' image but
    not in the reference); the others' render visibility comes back afterwards, also
    when the block raises. The scene camera is left as it is."""
    scene = obj.users_scene[0]
    others = [o for o in scene.objects
              if o is not obj and o is not scene.camera and not o.hide_render]
    try:
        for o in others:
            o.hide_render = True
        yield obj
    finally:
        for o in others:
            o.hide_render = False
