"""volplot Blender extension: registers operators, panels and per-object settings.

The library lives in ``addon/``; once the extension is enabled, ``import volplot`` resolves
to it inside Blender, so scripts and the UI call the same code.
"""

import sys

from . import addon, operators, panels

_CLASSES = (*operators.CLASSES, *panels.CLASSES)
_register_classes, _unregister_classes = __import__("bpy").utils.register_classes_factory(
    _CLASSES)
_previous_module = None


def register():
    """Register classes and the File > Import entry; make ``import volplot`` give this
    extension's library."""
    global _previous_module
    _unregister_if_registered()
    _register_classes()
    operators.register_properties()
    operators.register_menus()
    if sys.modules.get("volplot") is not addon:
        _previous_module = sys.modules.get("volplot")
        sys.modules["volplot"] = addon


def unregister():
    """Remove everything register() added."""
    operators.unregister_menus()
    operators.unregister_properties()
    _unregister_classes()
    if sys.modules.get("volplot") is addon:
        if _previous_module is not None:
            sys.modules["volplot"] = _previous_module
        else:
            del sys.modules["volplot"]


def _unregister_if_registered():
    if all(getattr(cls, "is_registered", False) for cls in _CLASSES):
        unregister()
