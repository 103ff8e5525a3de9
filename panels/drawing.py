"""What the volplot panels draw, shared by the 3D view's sidebar and Object properties."""

import json
import textwrap

import bpy

from ..addon import retune
from ..operators.checking import CHECK_KEY
from ..operators.settings import CT_ITEMS
from .previews import histogram_icon, swatch_icon

#: Pixels an average character of Blender's interface font takes at UI scale 1.
CHAR_PIXELS = 7.0


def message(layout, text: str, icon: str = "NONE", width: float | None = None) -> list[str]:
    """``text`` as labels wrapped to the region's width (a label is one line, cut where
    the region ends), the icon on the first; returns the lines."""
    region = bpy.context.region
    if width is None:
        width = region.width if region is not None else 300
    scale = bpy.context.preferences.system.ui_scale or 1.0
    lines = textwrap.wrap(text, max(16, int((width - 40) / (CHAR_PIXELS * scale)))) or [""]
    col = layout.column(align=True)
    for k, line in enumerate(lines):
        col.label(text=line, icon=icon if k == 0 else ("BLANK1" if icon != "NONE" else "NONE"))
    return lines


def _split(layout):
    layout.use_property_split = True
    layout.use_property_decorate = False
    return layout


class VOLPLOT_UL_classes(bpy.types.UIList):
    """A label map's classes: shown, color, name, value."""

    def draw_item(self, context, layout, data, item, icon, active_data, active_propname):
        row = layout.row(align=True)
        row.prop(item, "visible", text="", emboss=False,
                 icon="HIDE_OFF" if item.visible else "HIDE_ON")
        row.prop(item, "color", text="")
        row.prop(item, "name", text="", emboss=False)
        row.label(text=str(item.value))


def _units(obj) -> str:
    return retune.summary(obj).get("units") or "units"


def _looks_like_ct(obj) -> bool:
    """Values reach down to air in Hounsfield units (about −1000)."""
    return retune.summary(obj)["min"] <= -500


def transfer_function(layout, obj, context):
    """Source, histogram, colormap, range, opacity, unit distance, presets, label classes."""
    s = obj.volplot_settings
    if s.error:
        box = layout.box()
        box.alert = True
        message(box, s.error, "ERROR")
    elif s.warning:
        message(layout.box(), s.warning, "INFO")
    layout.row().prop(s, "source", expand=True)
    unit = 20.0 * (context.preferences.system.ui_scale or 1.0)
    width = context.region.width if context.region else 300
    layout.template_icon(icon_value=histogram_icon(obj), scale=max(6.0, (width - 30) / unit))
    col = _split(layout.column())
    if s.source == "labels":
        layout.template_list("VOLPLOT_UL_classes", "", s, "classes", s, "active_class", rows=4)
        _split(layout.column()).prop(s, "label_alpha")
    elif s.source == "custom":
        message(col, "Ramps edited by hand: kept as they are. A colormap or preset "
                     "replaces them.", "NODETREE")
    elif s.source == "preset":
        col.prop(s, "preset")
        col.prop(s, "strength")
    if s.source in ("colormap", "custom"):
        row = col.row(align=True)
        row.prop(s, "cmap", icon_value=swatch_icon(s.cmap + ("_r" if s.reverse else "")))
        row.template_icon_view(s, "cmap_pick", show_labels=True, scale=1.0, scale_popup=3.0)
        row.prop(s, "reverse", text="", icon="ARROW_LEFTRIGHT")
        row = layout.row(align=True)  # inline labels: "Min 0.0" "Max 1.0"
        row.prop(s, "vmin")
        row.prop(s, "vmax")
        row = layout.row(align=True)
        row.operator("volplot.set_range", text="Robust Range").which = "robust"
        row.operator("volplot.set_range", text="Full Range").which = "full"
        col = _split(layout.column())
        col.prop(s, "scale")
        if s.scale == "symlog":
            col.prop(s, "linthresh")
        col.prop(s, "opacity")
        col.prop(s, "strength")
        col.prop(s, "below", text="Threshold")  # "Transparent Below" is cut in the sidebar
        if s.below == "value":
            col.prop(s, "below_value")
        elif s.below == "percentile":
            col.prop(s, "below_percentile")
    row = col.row(align=True)
    row.prop(s, "unit_distance", text=f"Unit Dist. ({_units(obj)})")
    row.operator("volplot.auto_unit_distance", text="", icon="FILE_REFRESH")
    header, body = layout.panel(f"volplot_ct_{int(_looks_like_ct(obj))}",
                                default_closed=not _looks_like_ct(obj))
    header.label(text="CT Presets (Hounsfield Units)")
    if body is not None:
        grid = body.grid_flow(columns=3, align=True)
        for key, label, _ in CT_ITEMS:
            grid.operator("volplot.ct_preset", text=label,
                          depress=s.source == "preset" and s.preset == key).preset = key
    row = layout.row(align=True)
    row.operator("volplot.load_transfer_function", text="Load…", icon="IMPORT")
    row.operator("volplot.save_transfer_function", text="Save…", icon="EXPORT")


def clipping(layout, obj):
    """The clip box (fractions of the grid per axis) and the clip planes."""
    s = obj.volplot_settings
    col = _split(layout.column())
    col.prop(s, "use_clip_box")
    sub = col.column()
    sub.enabled = s.use_clip_box
    sub.prop(s, "clip_min")
    sub.prop(s, "clip_max")
    for i, item in enumerate(s.clip_planes):
        row = layout.row(align=True)
        row.label(text=item.empty.name if item.empty else "(empty deleted)",
                  icon="EMPTY_SINGLE_ARROW")
        row.operator("volplot.remove_clip_plane", text="", icon="X").index = i
    layout.operator_menu_enum("volplot.add_clip_plane", "axis", text="Add Clip Plane",
                              icon="ADD")


def look(layout, obj, context):
    """Shading mode, background, camera view and the scene's render preset."""
    s = obj.volplot_settings
    col = _split(layout.column())
    col.prop(s, "mode")
    col.prop(s, "background")
    layout.operator_menu_enum("volplot.frame_camera", "view", text="Frame Camera",
                              icon="CAMERA_DATA")
    layout.operator_menu_enum("volplot.apply_preset", "preset", text="Apply Render Preset",
                              icon="SCENE")
    view = context.scene.view_settings.view_transform
    if view != "Standard":
        message(layout, f"Viewport colors pass through {view}; volplot's renders and "
                        "figures use Standard", "INFO")


def check_export(layout, obj):
    """Check Against Reference (with its last numbers) and Export Figure."""
    col = layout.column()
    if obj.volplot_settings.mode != "emission":
        message(col, "Lit plots are path traced: nothing exact to check", "INFO")
    col.operator("volplot.check_render", icon="CHECKMARK")
    if CHECK_KEY in obj:
        c = json.loads(obj[CHECK_KEY])
        message(col, f"Last check: RMSE {c['rmse']:.1e}, max {c['max_abs']:.1e}, "
                     f"{c['size'][0]}×{c['size'][1]} px")
    col.operator("volplot.export_figure", icon="IMAGE_DATA")


def new_plot(layout, context):
    """Import a file, or plot an expression (a closed sub-panel)."""
    layout.operator("volplot.import_volume", text="Import Volume…", icon="FILE_VOLUME")
    header, body = layout.panel("volplot_expression", default_closed=True)
    header.label(text="Expression")
    if body is None:
        return
    s = context.scene.volplot
    col = _split(body.column())
    col.prop(s, "expression", text="f(x,y,z)")
    col.prop(s, "extent")
    col.prop(s, "resolution")
    col.prop(s, "cmap", icon_value=swatch_icon(s.cmap))
    col.prop(s, "opacity")
    col.prop(s, "opacity_from")
    col.prop(s, "view")
    body.operator("volplot.add_expression", icon="VOLUME_DATA")
