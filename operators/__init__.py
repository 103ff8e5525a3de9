"""Operators: read properties, call the volplot library, report errors. No logic of their own.

One module per panel's worth of actions: importing (File ▸ Import, drag-and-drop, Add
menu), tuning (transfer function, clipping, look), checking (against the reference
caster), exporting (figures); settings holds the per-object properties they edit."""

import bpy
from bpy.props import EnumProperty, FloatProperty, IntProperty, PointerProperty, StringProperty

from . import checking, exporting, importing, settings, tuning


class VolplotSceneSettings(bpy.types.PropertyGroup):
    """What the Plot Expression box edits: the expression, its grid and first look."""

    expression: StringProperty(name="f(x, y, z)",
                               default="x**2 + y**2 + z**2 - x**4 - y**4 - z**4",
                               description="A function of x, y and z: numbers, + - * / **, "
                                           "sin, exp, sqrt, … (no Python code is run)")
    extent: FloatProperty(name="Half Width", default=1.0, min=1e-6,
                          description="The expression is sampled on [-w, w]^3")
    resolution: IntProperty(name="Voxels", default=64, min=2, max=1024,
                            description="Samples along each axis")
    cmap: StringProperty(name="Colormap", default="viridis", search=settings.cmap_search,
                         description=settings.CMAP_TIP)
    opacity: EnumProperty(name="Opacity", items=settings.OPACITY_ITEMS, default="default",
                          description=settings.OPACITY_TIP)
    opacity_from: FloatProperty(name="Transparent Below", default=0.0, min=0.0, max=100.0,
                                subtype="PERCENTAGE",
                                description="Percentile of the data below which the volume "
                                            "is transparent (0: none)")
    view: EnumProperty(name="View", items=tuning.VIEW_ITEMS, default="figure",
                       description=tuning.VIEW_TIP)


CLASSES = (*settings.CLASSES, VolplotSceneSettings, *importing.CLASSES, *tuning.CLASSES,
           *checking.CLASSES, *exporting.CLASSES)


def register_properties():
    """Attach the settings to scenes and objects."""
    bpy.types.Scene.volplot = PointerProperty(type=VolplotSceneSettings)
    settings.register()


def unregister_properties():
    """Remove the settings."""
    settings.unregister()
    del bpy.types.Scene.volplot


def register_menus():
    """Add the File ▸ Import and Add ▸ Volume Plot entries."""
    importing.register()


def unregister_menus():
    """Remove the menu entries."""
    importing.unregister()
