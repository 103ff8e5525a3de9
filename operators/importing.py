"""File ▸ Import ▸ Volume, drag-and-drop of volume files, and Add ▸ Volume Plot."""

import os

import bpy
import numpy as np
from bpy.props import (
    BoolProperty,
    CollectionProperty,
    EnumProperty,
    FloatVectorProperty,
    IntProperty,
    StringProperty,
)
from bpy_extras.io_utils import ImportHelper

from .. import addon as volplot
from ..addon import data_summary, readers
from ..addon.plotting import scratch
from ..addon.transfer import TransferFunction
from . import settings
from .common import EXACT_COLORS, adopt, guarded, opacity_spec, output_resolution
from .tasks import BackgroundTask

_NAN = [("refuse", "Refuse", "Stop with an error naming the first NaN/Inf voxel"),
        ("background", "Background", "Replace NaN/Inf by the grid background"),
        ("zero", "Zero", "Replace NaN/Inf by 0")]


def stem(path: str) -> str:
    """The object name of a file: its name without the volume suffix (``mni_t1.nii.gz`` →
    ``mni_t1``)."""
    name = os.path.basename(os.path.normpath(path))
    for suffix in sorted(readers.SUFFIXES, key=len, reverse=True):
        if name.lower().endswith(suffix) and len(name) > len(suffix):
            return name[: -len(suffix)]
    return os.path.splitext(name)[0] or name


def _glob() -> str:
    return ";".join(f"*{s}" for s in readers.readable()[0])


class VOLPLOT_OT_import_volume(bpy.types.Operator, ImportHelper, BackgroundTask):
    """Read a volume file (or a folder of DICOM or TIFF slices) and plot it, named after it"""

    bl_idname = "volplot.import_volume"
    bl_label = "Import Volume"
    bl_options = {"REGISTER", "UNDO"}
    label = "reading"

    filter_glob: StringProperty(default=_glob(), options={"HIDDEN"})
    directory: StringProperty(subtype="DIR_PATH", options={"HIDDEN", "SKIP_SAVE"})
    files: CollectionProperty(type=bpy.types.OperatorFileListElement,
                              options={"HIDDEN", "SKIP_SAVE"})
    cmap: StringProperty(name="Colormap", default="viridis", search=settings.cmap_search,
                         description=settings.CMAP_TIP)
    opacity: EnumProperty(name="Opacity", items=settings.OPACITY_ITEMS, default="default",
                          description=settings.OPACITY_TIP)
    labels: BoolProperty(name="Label Map", description="The values are class numbers: "
                                                        "one color per class")
    override_spacing: BoolProperty(name="Override Spacing",
                                   description="Use the spacing below, not the file's")
    spacing: FloatVectorProperty(name="Spacing", size=3, default=(1.0, 1.0, 1.0), min=1e-9,
                                 description="Voxel size along x, y, z (world units)")
    nan: EnumProperty(name="NaN/Inf", items=_NAN, default="refuse",
                      description="What to do with voxels that are not numbers")
    downsample: IntProperty(name="Downsample", default=1, min=1, max=16,
                            description="Keep every n-th voxel per axis (a quick preview)")
    exact_colors: BoolProperty(name=EXACT_COLORS[0], description=EXACT_COLORS[1],
                               default=True)

    def draw(self, context):
        col = self.layout.column()
        col.prop(self, "cmap")
        col.prop(self, "opacity")
        col.prop(self, "labels")
        col.prop(self, "override_spacing")
        sub = col.column()
        sub.enabled = self.override_spacing
        sub.prop(self, "spacing")
        col.prop(self, "nan")
        col.prop(self, "downsample")
        col.prop(self, "exact_colors")
        missing = readers.missing_libraries()
        if missing:  # one line per missing library, naming its formats
            box = col.box()
            box.label(text="Not readable in this Blender:", icon="INFO")
            for library, suffixes in sorted(missing.items()):
                box.label(text=f"{', '.join(suffixes)} (needs {library})")

    def invoke(self, context, event):
        if self.directory and len(self.files):  # dropped on a 3D view
            return self.invoke_popup(context) if hasattr(self, "invoke_popup") \
                else self.execute(context)
        return ImportHelper.invoke(self, context, event)

    def _paths(self) -> list[str]:
        if self.directory and len(self.files):
            return [os.path.join(self.directory, f.name) for f in self.files if f.name]
        return [self.filepath]

    def execute(self, context):
        paths = self._paths()
        options = {"labels": self.labels}
        if self.override_spacing:
            options["spacing"] = tuple(self.spacing)
        if self.nan != "refuse":
            options["nan"] = 0.0 if self.nan == "zero" else "background"
        k = self.downsample
        self.label = f"reading {os.path.basename(paths[0])}"

        def work():
            out = []
            for path in paths:
                volume = readers.load(path, **options)
                frames = len(volume) if isinstance(volume, list) else 1
                first = volume[0] if frames > 1 else volume
                out.append((path, first.downsampled(k), frames))
            return out

        return self.start(context, work, self._add)

    def _add(self, context, loaded):
        with scratch(keep=True):  # nothing is left of a failed import
            for path, volume, frames in loaded:
                cmap = (TransferFunction.labels(np.unique(volume.array()))
                        if volume.is_labels else self.cmap)
                p = volplot.plot(volume, cmap=cmap, opacity=opacity_spec(self.opacity),
                                 scene=context.scene, name=stem(path),
                                 resolution=output_resolution(context.scene))
                adopt(self, context, p, self.cmap, self.opacity)
                if frames > 1:
                    self.report({"INFO"}, f"{path} is a time series of {frames} frames; "
                                          "showing frame 0")
        return {"FINISHED"}


class VOLPLOT_FH_volume(bpy.types.FileHandler):
    """Drop volume files on a 3D view to plot them."""

    bl_idname = "VOLPLOT_FH_volume"
    bl_label = "Volume Plot (volplot)"
    bl_import_operator = "volplot.import_volume"
    bl_file_extensions = ";".join(readers.readable()[0])

    @classmethod
    def poll_drop(cls, context):
        return context.area is not None and context.area.type == "VIEW_3D"


class VOLPLOT_OT_add_expression(bpy.types.Operator):
    """Sample f(x, y, z) on a grid and add it as a volume plot"""

    bl_idname = "volplot.add_expression"
    bl_label = "Plot Expression"
    bl_options = {"REGISTER", "UNDO"}
    exact_colors: BoolProperty(name=EXACT_COLORS[0], description=EXACT_COLORS[1],
                               default=True)

    def execute(self, context):
        s = context.scene.volplot
        w = s.extent

        def run():
            volume = volplot.as_volume(s.expression, bounds=((-w, w),) * 3,
                                       shape=(s.resolution,) * 3)
            summary = data_summary.summarize(volume)  # percentiles as the panel takes them
            below = s.opacity_from if s.opacity_from > 0 else None
            p = volplot.plot(volume, cmap=s.cmap, opacity=opacity_spec(s.opacity),
                             view=s.view, scene=context.scene,
                             resolution=output_resolution(context.scene),
                             opacity_from=None if below is None else
                             data_summary.percentile(summary, below))
            return adopt(self, context, p, s.cmap, s.opacity, below, summary)

        return guarded(self, run)


class VOLPLOT_MT_add(bpy.types.Menu):
    """Add ▸ Volume Plot"""

    bl_idname = "VOLPLOT_MT_add"
    bl_label = "Volume Plot"

    def draw(self, context):
        self.layout.operator(VOLPLOT_OT_add_expression.bl_idname, text="Expression",
                             icon="VOLUME_DATA")
        self.layout.operator(VOLPLOT_OT_import_volume.bl_idname, text="From File…",
                             icon="FILE_VOLUME")


def _menu_import(self, context):
    self.layout.operator(VOLPLOT_OT_import_volume.bl_idname, text="Volume (volplot)")


def _menu_add(self, context):
    self.layout.menu(VOLPLOT_MT_add.bl_idname, icon="VOLUME_DATA")


CLASSES = (VOLPLOT_OT_import_volume, VOLPLOT_FH_volume, VOLPLOT_OT_add_expression,
           VOLPLOT_MT_add)


def register():
    """Add the File ▸ Import and Add menu entries."""
    bpy.types.TOPBAR_MT_file_import.append(_menu_import)
    bpy.types.VIEW3D_MT_add.append(_menu_add)


def unregister():
    """Remove the menu entries."""
    bpy.types.TOPBAR_MT_file_import.remove(_menu_import)
    bpy.types.VIEW3D_MT_add.remove(_menu_add)
