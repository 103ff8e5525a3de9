"""Operators of the transfer-function, clipping and look panels: value-range buttons, CT
presets, unit distance, clip planes, transfer-function files, camera and render presets."""

import bpy
from bpy.props import EnumProperty, IntProperty, StringProperty
from bpy_extras.io_utils import ExportHelper, ImportHelper

from .. import addon as volplot
from ..addon import data_summary, look, retune
from ..addon.node_tree import read_material
from ..addon.scene_settings import apply_settings
from ..addon.transfer import TransferFunction
from . import settings
from .common import active_plot, guarded, redraw

VIEW_ITEMS = [("figure", "Figure", "A three-quarter view from slightly above"),
              ("iso", "Iso", "From the (1, 1, 1) direction"),
              *((v, v, f"Look from {v}") for v in ("+x", "-x", "+y", "-y", "+z", "-z"))]
#: The tooltip of every view choice.
VIEW_TIP = "Where the camera looks from"
_PRESETS = [(p, p.capitalize(), f"The '{p}' render preset") for p in
            ("check", "preview", "publication", "unbiased")]


class _OnPlot:
    """Operators on the active volplot volume."""

    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        return active_plot(context) is not None


class VOLPLOT_OT_set_range(_OnPlot, bpy.types.Operator):
    """Set the value range from the data"""

    bl_idname = "volplot.set_range"
    bl_label = "Set Value Range"
    which: EnumProperty(name="Range", description="Which range of the data",
                        items=[("robust", "Robust", "1st to 99th percentile of the "
                                "non-background voxels"),
                               ("full", "Full", "The data's minimum to maximum")])

    def execute(self, context):
        obj = active_plot(context)
        summary = retune.summary(obj)
        lo, hi = (data_summary.robust_range if self.which == "robust"
                  else data_summary.full_range)(summary)
        s = obj.volplot_settings
        with settings.quiet():
            s.vmin, s.vmax = lo, hi
            if s.source != "colormap":
                s.source = "colormap"
        settings.apply(obj)
        return _done(self, obj)


class VOLPLOT_OT_ct_preset(_OnPlot, bpy.types.Operator):
    """Use a CT transfer function (values in Hounsfield units)"""

    bl_idname = "volplot.ct_preset"
    bl_label = "CT Preset"
    preset: EnumProperty(name="Preset", items=settings.CT_ITEMS,
                         description=settings.CT_TIP)

    def execute(self, context):
        obj = active_plot(context)
        with settings.quiet():
            obj.volplot_settings.preset = self.preset
            obj.volplot_settings.source = "preset"
        settings.apply(obj)
        return _done(self, obj)


class VOLPLOT_OT_auto_unit_distance(_OnPlot, bpy.types.Operator):
    """Set the unit distance so the opaque part is reached within a quarter of the visible
    data's thickness (volplot's default look)"""

    bl_idname = "volplot.auto_unit_distance"
    bl_label = "Auto Unit Distance"

    def execute(self, context):
        obj = active_plot(context)
        tf = read_material(obj.data.materials[0])[0]
        ud = look.visible_thickness(retune.plot_volume(obj), tf) / look.THICKNESS_DIVISOR
        obj.volplot_settings.unit_distance = ud  # rebuilds
        return _done(self, obj)


class VOLPLOT_OT_add_clip_plane(_OnPlot, bpy.types.Operator):
    """Add a clip plane through the volume's center: an empty whose +Z arrow points to
    the side kept; move or rotate it in the viewport"""

    bl_idname = "volplot.add_clip_plane"
    bl_label = "Add Clip Plane"
    axis: EnumProperty(name="Axis", description="The side of the volume kept",
                       items=[(a, a, f"Keep the side towards {a}") for a in
                              ("+X", "-X", "+Y", "-Y", "+Z", "-Z")], default="+X")

    def execute(self, context):
        from mathutils import Vector

        obj = active_plot(context)
        lo, hi = (Vector(c) for c in retune.summary(obj)["bounds"])
        empty = bpy.data.objects.new(f"{obj.name} clip", None)
        empty.empty_display_type = "SINGLE_ARROW"
        empty.empty_display_size = (hi - lo).length / 3
        empty.location = (lo + hi) / 2
        sign = -1.0 if self.axis[0] == "-" else 1.0
        axis = Vector([sign if "XYZ"[i] == self.axis[1] else 0.0 for i in range(3)])
        empty.rotation_mode = "QUATERNION"
        empty.rotation_quaternion = axis.to_track_quat("Z", "Y")
        empty["volplot_role"] = "clip plane"
        for collection in obj.users_collection:
            collection.objects.link(empty)
        obj.volplot_settings.clip_planes.add().empty = empty  # rebuilds
        return _done(self, obj)


class VOLPLOT_OT_remove_clip_plane(_OnPlot, bpy.types.Operator):
    """Remove a clip plane and its empty"""

    bl_idname = "volplot.remove_clip_plane"
    bl_label = "Remove Clip Plane"
    index: IntProperty(name="Index", description="Which clip plane (from 0)",
                       options={"HIDDEN", "SKIP_SAVE"})

    def execute(self, context):
        obj = active_plot(context)
        planes = obj.volplot_settings.clip_planes
        if not 0 <= self.index < len(planes):
            self.report({"ERROR"}, f"no clip plane {self.index}")
            return {"CANCELLED"}
        empty = planes[self.index].empty
        with settings.quiet():
            planes.remove(self.index)
        if empty is not None and empty.get("volplot_role") == "clip plane":
            bpy.data.objects.remove(empty)
        settings.apply(obj)
        return _done(self, obj)


class VOLPLOT_OT_save_transfer_function(_OnPlot, bpy.types.Operator, ExportHelper):
    """Save the active volume's transfer function (as its material holds it) to JSON"""

    bl_idname = "volplot.save_transfer_function"
    bl_label = "Save Transfer Function"
    bl_options = {"REGISTER"}
    filename_ext = ".json"
    filter_glob: StringProperty(default="*.json", options={"HIDDEN"})

    def execute(self, context):
        obj = active_plot(context)

        def run():
            tf, ud, _ = read_material(obj.data.materials[0])
            tf.replace(unit_distance=ud).to_json(self.filepath)
            self.report({"INFO"}, f"saved {self.filepath}")
            return {"FINISHED"}

        return guarded(self, run)


class VOLPLOT_OT_load_transfer_function(_OnPlot, bpy.types.Operator, ImportHelper):
    """Apply a transfer function saved as JSON to the active volume"""

    bl_idname = "volplot.load_transfer_function"
    bl_label = "Load Transfer Function"
    filter_glob: StringProperty(default="*.json", options={"HIDDEN"})

    def execute(self, context):
        obj = active_plot(context)

        def run():
            tf = TransferFunction.from_json(self.filepath)
            s = obj.volplot_settings
            retune.retune(obj, tf, unit_distance=tf.unit_distance or s.unit_distance,
                          clip_box=settings.clip_box(obj),
                          clip_planes=settings.clip_planes(obj), mode=s.mode)
            with settings.quiet():
                s.source = "custom"
                s.vmin, s.vmax = tf.vmin, tf.vmax
                s.unit_distance = tf.unit_distance or s.unit_distance
            return _done(self, obj)

        return guarded(self, run)


class VOLPLOT_OT_frame_camera(_OnPlot, bpy.types.Operator):
    """Point the plot's camera at the active volume from the chosen view"""

    bl_idname = "volplot.frame_camera"
    bl_label = "Frame Camera"
    view: EnumProperty(name="View", items=VIEW_ITEMS, default="figure",
                       description=VIEW_TIP)

    def execute(self, context):
        obj = active_plot(context)
        return guarded(self, lambda: (volplot.frame_object(obj, view=self.view,
                                                           scene=context.scene),
                                      {"FINISHED"})[1])


class VOLPLOT_OT_apply_preset(bpy.types.Operator):
    """Set the scene's Cycles and color management settings to a volplot render preset
    (this changes the scene's render settings; F12 then renders as volplot does)"""

    bl_idname = "volplot.apply_preset"
    bl_label = "Apply Render Preset"
    bl_options = {"REGISTER", "UNDO"}
    preset: EnumProperty(name="Preset", items=_PRESETS, default="preview",
                         description="The render preset")

    def execute(self, context):
        return guarded(self, lambda: (apply_settings(self.preset, context.scene),
                                      {"FINISHED"})[1])


def _done(op, obj):
    s = obj.volplot_settings
    redraw(bpy.context)
    if s.error:
        op.report({"ERROR"}, s.error)
        return {"CANCELLED"}
    return {"FINISHED"}


CLASSES = (VOLPLOT_OT_set_range, VOLPLOT_OT_ct_preset, VOLPLOT_OT_auto_unit_distance,
           VOLPLOT_OT_add_clip_plane, VOLPLOT_OT_remove_clip_plane,
           VOLPLOT_OT_save_transfer_function, VOLPLOT_OT_load_transfer_function,
           VOLPLOT_OT_frame_camera, VOLPLOT_OT_apply_preset)
