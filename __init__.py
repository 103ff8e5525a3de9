"""volplot Blender extension: registers operators, panels and per-object settings.

The library lives in ``addon/``; once the extension is enabled, ``import volplot`` resolves
to it inside Blender, so scripts and the UI call the same code.
"""

import sys

import bpy

from . import addon, operators, panels

_CLASSES = (*operators.CLASSES, *panels.CLASSES)
_register_classes, _unregister_classes = bpy.utils.register_classes_factory(_CLASSES)
_previous_module = None


def register():
    """Register classes and the File > Import entry; make ``import volplot`` give this
    extension's library."""
    global _previous_module
    _unregister_if_registered()
    _register_classes()
    operators.register_properties()
    operators.register_menus()
    bpy.app.handlers.depsgraph_update_post.append(_culling_guard)
    if sys.modules.get("volplot") is not addon:
        _previous_module = sys.modules.get("volplot")
        sys.modules["volplot"] = addon


def unregister():
    """Remove everything register() added."""
    if _culling_guard in bpy.app.handlers.depsgraph_update_post:
        bpy.app.handlers.depsgraph_update_post.remove(_culling_guard)
    operators.unregister_menus()
    operators.unregister_properties()
    _unregister_classes()
    if sys.modules.get("volplot") is addon:
        if _previous_module is not None:
            sys.modules["volplot"] = _previous_module
        else:
            del sys.modules["volplot"]


@bpy.app.handlers.persistent
def _culling_guard(scene, depsgraph):
    """After a material edit, stop Cycles reading grids culled for an older transfer
    function (addon/culling.py)."""
    from .addon.scene import culling_guard

    culling_guard(scene, depsgraph)


def _unregister_if_registered():
    if all(getattr(cls, "is_registered", False) for cls in _CLASSES):
        unregister()
