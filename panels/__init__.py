"""Panels: draw only."""

import bpy


class VOLPLOT_PT_plot(bpy.types.Panel):
    """3D View ▸ Sidebar ▸ volplot: plot an expression, frame it, pick a render preset."""

    bl_idname = "VOLPLOT_PT_plot"
    bl_label = "Volume Plot"
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "volplot"

    def draw(self, context):
        s = context.scene.volplot
        col = self.layout.column()
        col.prop(s, "expression")
        row = col.row(align=True)
        row.prop(s, "extent")
        row.prop(s, "resolution")
        col.prop(s, "cmap")
        col.prop(s, "opacity")
        col.prop(s, "opacity_from")
        col.operator("volplot.add_expression", icon="VOLUME_DATA")
        col.separator()
        col.prop(s, "view")
        col.operator("volplot.frame_camera", icon="CAMERA_DATA")
        col.prop(s, "preset")
        col.operator("volplot.apply_preset", icon="SCENE")
        col.operator("volplot.check_render", icon="CHECKMARK")


CLASSES = (VOLPLOT_PT_plot,)
