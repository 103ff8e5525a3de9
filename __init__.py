"""volplot Blender extension: registers operators, panels and per-object settings.

The library lives in ``addon/``; once the extension is enabled, ``import volplot`` resolves
to it inside Blender, so scripts and the UI call the same code.
"""

import bpy

from . import addon, operators, panels
from .addon import module_alias

_CLASSES = (*operators.CLASSES, *panels.CLASSES)
_register_classes, _unregister_classes = bpy.utils.register_classes_factory(_CLASSES)
_alias = None


def register():
    """Register classes and the File > Import entry; make ``import volplot`` give this
    extension's library (every ``volplot.*`` module is the library's own module object)."""
    global _alias
    _unregister_if_registered()
    _register_classes()
    operators.register_properties()
    operators.register_menus()
    bpy.app.handlers.depsgraph_update_post.append(_culling_guard)
    _alias = module_alias.install("volplot", addon)


def unregister():
    """Remove everything register() added."""
    global _alias
    if _culling_guard in bpy.app.handlers.depsgraph_update_post:
        bpy.app.handlers.depsgraph_update_post.remove(_culling_guard)
    operators.unregister_menus()
    operators.unregister_properties()
    panels.unregister()
    _unregister_classes()
    if _alias is not None:
        module_alias.uninstall(_alias)
        _alias = None


@bpy.app.handlers.persistent
def _culling_guard(scene, depsgraph):
    """After a material edit, stop Cycles reading grids culled for an older transfer
    function (addon/culling.py)."""
    from .addon.scene import culling_guard

    culling_guard(scene, depsgraph)


def _unregister_if_registered():
    if all(getattr(cls, "is_registered", False) for cls in _CLASSES):
        unregister()
