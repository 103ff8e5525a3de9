"""Panels: draw only. The 3D view's sidebar (tab "volplot") and Object properties ▸
volplot show the same sections (panels/drawing.py) for the active volplot volume."""

import bpy

from ..operators.settings import is_plot
from . import drawing, previews


class _Sidebar:
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "volplot"


class _OnPlot(_Sidebar):
    @classmethod
    def poll(cls, context):
        return is_plot(context.active_object)


class VOLPLOT_PT_plot(_Sidebar, bpy.types.Panel):
    """Import a file or plot an expression."""

    bl_idname = "VOLPLOT_PT_plot"
    bl_label = "New Plot"

    def draw(self, context):
        drawing.new_plot(self.layout, context)


class VOLPLOT_PT_transfer_function(_OnPlot, bpy.types.Panel):
    """The active volume's transfer function."""

    bl_idname = "VOLPLOT_PT_transfer_function"
    bl_label = "Transfer Function"

    def draw_header(self, context):
        self.layout.label(text=context.active_object.name)

    def draw(self, context):
        drawing.transfer_function(self.layout, context.active_object, context)


class VOLPLOT_PT_clipping(_OnPlot, bpy.types.Panel):
    """The active volume's clipping."""

    bl_idname = "VOLPLOT_PT_clipping"
    bl_label = "Clipping"

    def draw(self, context):
        drawing.clipping(self.layout, context.active_object)


class VOLPLOT_PT_look(_OnPlot, bpy.types.Panel):
    """Shading, background, camera and render preset."""

    bl_idname = "VOLPLOT_PT_look"
    bl_label = "Look"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        drawing.look(self.layout, context.active_object, context)


class VOLPLOT_PT_check_export(_OnPlot, bpy.types.Panel):
    """Check against the reference caster; export a figure."""

    bl_idname = "VOLPLOT_PT_check_export"
    bl_label = "Check & Export"

    def draw(self, context):
        drawing.check_export(self.layout, context.active_object)


class VOLPLOT_PT_object(bpy.types.Panel):
    """Object properties ▸ volplot: every section for this volume."""

    bl_idname = "VOLPLOT_PT_object"
    bl_label = "volplot"
    bl_space_type = "PROPERTIES"
    bl_region_type = "WINDOW"
    bl_context = "object"

    @classmethod
    def poll(cls, context):
        return is_plot(context.object)

    def draw(self, context):
        obj = context.object
        for key, title, draw, closed in (
                ("tf", "Transfer Function",
                 lambda lay, o: drawing.transfer_function(lay, o, context), False),
                ("clip", "Clipping", drawing.clipping, True),
                ("look", "Look", lambda lay, o: drawing.look(lay, o, context), True),
                ("check", "Check & Export", drawing.check_export, True)):
            header, body = self.layout.panel(f"volplot_{key}", default_closed=closed)
            header.label(text=title)
            if body is not None:
                draw(body, obj)


CLASSES = (drawing.VOLPLOT_UL_classes, VOLPLOT_PT_plot, VOLPLOT_PT_transfer_function,
           VOLPLOT_PT_clipping, VOLPLOT_PT_look, VOLPLOT_PT_check_export, VOLPLOT_PT_object)


def unregister():
    """Free the panels' preview images."""
    previews.clear()
