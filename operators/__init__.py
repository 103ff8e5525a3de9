"""Operators: read properties, call the volplot library, report errors. No logic of their own."""

import bpy
from bpy.props import EnumProperty, FloatProperty, IntProperty, PointerProperty, StringProperty
from bpy_extras.io_utils import ImportHelper

from .. import addon as volplot
from ..addon import readers
from ..addon.errors import VolplotError

_VIEWS = [(v, v, f"Look from {v}") for v in ("figure", "iso", "+x", "-x", "+y", "-y", "+z", "-z")]
_PRESETS = [(p, p.capitalize(), f"The '{p}' render preset") for p in
            ("check", "preview", "publication", "unbiased")]


class VolplotSettings(bpy.types.PropertyGroup):
    """What the panel edits: the source expression, grid size, colormap and view."""

    expression: StringProperty(name="f(x, y, z)",
                               default="x**2 + y**2 + z**2 - x**4 - y**4 - z**4")
    extent: FloatProperty(name="Half width", default=1.0, min=1e-6,
                          description="The expression is sampled on [-w, w]^3")
    resolution: IntProperty(name="Voxels", default=64, min=2, max=1024)
    cmap: StringProperty(name="Colormap", default="viridis")
    opacity: StringProperty(name="Opacity", default="linear",
                            description="Opacity preset name (linear, sigmoid, threshold, ...)")
    opacity_from: FloatProperty(name="Transparent below", default=0.0, min=0.0, max=100.0,
                                subtype="PERCENTAGE",
                                description="Percentile of the data below which the volume "
                                            "is transparent (0: none)")
    view: EnumProperty(name="View", items=_VIEWS, default="figure")
    preset: EnumProperty(name="Render preset", items=_PRESETS, default="preview")


def _settings(context):
    return context.scene.volplot


def _output_resolution(scene) -> tuple[int, int]:
    """The scene's output size (Output Properties, percentage applied): UI plots are framed
    for what F12 renders."""
    r = scene.render
    return (max(1, r.resolution_x * r.resolution_percentage // 100),
            max(1, r.resolution_y * r.resolution_percentage // 100))


class VOLPLOT_OT_add_expression(bpy.types.Operator):
    """Sample f(x, y, z) on a grid and add it as a volume plot"""

    bl_idname = "volplot.add_expression"
    bl_label = "Plot Expression"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        s = _settings(context)
        try:
            w = s.extent
            volplot.plot(s.expression, bounds=((-w, w),) * 3, shape=(s.resolution,) * 3,
                         cmap=s.cmap, opacity=s.opacity, view=s.view, scene=context.scene,
                         resolution=_output_resolution(context.scene),
                         opacity_from=f"{s.opacity_from}%" if s.opacity_from > 0 else None)
        except VolplotError as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        return {"FINISHED"}


class VOLPLOT_OT_frame_camera(bpy.types.Operator):
    """Point the scene camera at the active volume from the chosen view"""

    bl_idname = "volplot.frame_camera"
    bl_label = "Frame Volume"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        return context.active_object is not None and context.active_object.type == "VOLUME"

    def execute(self, context):
        try:
            volplot.frame_object(context.active_object, view=_settings(context).view,
                                 scene=context.scene)
        except VolplotError as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        return {"FINISHED"}


class VOLPLOT_OT_check_render(bpy.types.Operator):
    """Render the active volume with the check preset and the reference caster, and
    report how far apart they are"""

    bl_idname = "volplot.check_render"
    bl_label = "Check Against Reference"

    @classmethod
    def poll(cls, context):
        obj = context.active_object
        return obj is not None and obj.type == "VOLUME" and "volplot" in obj

    def execute(self, context):
        try:
            c = volplot.Plot.from_object(context.active_object, context.scene).check()
        except VolplotError as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        level = "INFO" if c.rmse <= 1e-3 else "WARNING"
        self.report({level}, f"Cycles vs reference caster: RMSE {c.rmse:.2e}, "
                             f"PSNR {c.psnr:.1f} dB, max error {c.max_abs:.2e}")
        return {"FINISHED"}


class VOLPLOT_OT_apply_preset(bpy.types.Operator):
    """Set Cycles for the chosen volplot render preset"""

    bl_idname = "volplot.apply_preset"
    bl_label = "Apply Render Preset"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        from ..addon.scene import apply_settings

        try:
            apply_settings(_settings(context).preset, context.scene)
        except VolplotError as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        return {"FINISHED"}


class VOLPLOT_OT_import_volume(bpy.types.Operator, ImportHelper):
    """Read a volume file (or a folder of DICOM or TIFF slices) and plot it, named after it"""

    bl_idname = "volplot.import_volume"
    bl_label = "Import Volume"
    bl_options = {"REGISTER", "UNDO"}

    filter_glob: StringProperty(default=";".join(f"*{s}" for s in readers.SUFFIXES),
                                options={"HIDDEN"})
    cmap: StringProperty(name="Colormap", default="viridis")
    opacity: StringProperty(name="Opacity", default="linear",
                            description="Opacity preset name (linear, sigmoid, flat, ...)")

    def execute(self, context):
        try:
            volume = readers.load(self.filepath)
            frames = len(volume) if isinstance(volume, list) else 1
            volplot.plot(volume, cmap=self.cmap, opacity=self.opacity, scene=context.scene,
                         resolution=_output_resolution(context.scene),
                         name=bpy.path.display_name_from_filepath(self.filepath),
                         frame=0 if frames > 1 else None)
        except VolplotError as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        if frames > 1:
            self.report({"INFO"}, f"{self.filepath} is a time series of {frames} frames; "
                                  "showing frame 0")
        return {"FINISHED"}


def _menu_import(self, context):
    self.layout.operator(VOLPLOT_OT_import_volume.bl_idname, text="Volume (volplot)")


CLASSES = (VolplotSettings, VOLPLOT_OT_add_expression, VOLPLOT_OT_frame_camera,
           VOLPLOT_OT_apply_preset, VOLPLOT_OT_check_render, VOLPLOT_OT_import_volume)


def register_properties():
    """Attach the settings to every scene."""
    bpy.types.Scene.volplot = PointerProperty(type=VolplotSettings)


def unregister_properties():
    """Remove the scene settings."""
    del bpy.types.Scene.volplot


def register_menus():
    """Add the File > Import entry."""
    bpy.types.TOPBAR_MT_file_import.append(_menu_import)


def unregister_menus():
    """Remove the File > Import entry."""
    bpy.types.TOPBAR_MT_file_import.remove(_menu_import)
