"""Export Figure: the journal figure of the active volume (Plot.figure), from the panel."""

import os

import bpy
from bpy.props import BoolProperty, EnumProperty, IntProperty, StringProperty
from bpy_extras.io_utils import ExportHelper

from .. import addon as volplot
from .common import active_plot, guarded
from .settings import BACKGROUND_VALUES

_FORMATS = [(".pdf", "PDF", "Vector figure, fonts embedded"), (".svg", "SVG", "Vector figure"),
            (".png", "PNG", "Raster figure"), (".tif", "TIFF", "Raster figure")]
_VIEWS = [("camera", "Camera", "The plot's camera, as the viewport shows it"),
          ("three", "Three Views", "Lateral (+x), top (+z) and front (-y), orthographic"),
          ("iso", "Iso", "One orthographic view from the iso direction")]
_WIDTHS = [("single", "Single Column", "89 mm"), ("double", "Double Column", "183 mm")]
_QUALITY = [("preview", "Preview", "Fast, noisy"), ("publication", "Publication",
                                                   "Anti-aliased, within 1/255 of converged")]


class VOLPLOT_OT_export_figure(bpy.types.Operator, ExportHelper):
    """Render a figure of the active volume with colorbar, scale bar and axes (PDF, SVG,
    PNG or TIFF), with its provenance sidecar (.json) beside it"""

    bl_idname = "volplot.export_figure"
    bl_label = "Export Figure"
    filename_ext = ".pdf"
    filter_glob: StringProperty(default="*.pdf;*.svg;*.png;*.tif;*.tiff", options={"HIDDEN"})
    file_format: EnumProperty(name="Format", items=_FORMATS, default=".pdf",
                              update=lambda self, ctx: self._set_ext(),
                              description="The figure's file type")
    views: EnumProperty(name="Views", items=_VIEWS, default="camera",
                        description="The panels of the figure")
    colorbar: BoolProperty(name="Colorbar", default=True,
                           description="A colorbar with the opacity curve beside the panels")
    scalebar: BoolProperty(name="Scale Bar", default=True,
                           description="A bar of a round length in the data's units")
    axes: BoolProperty(name="Axes", default=False,
                       description="Axes with ticks in the data's units")
    title: StringProperty(name="Title", description="The figure's title (empty: none)")
    width: EnumProperty(name="Width", items=_WIDTHS, default="single",
                        description="The journal column width")
    dpi: IntProperty(name="DPI", default=300, min=50, max=1200,
                     description="Dots per inch of the renders in the figure")
    quality: EnumProperty(name="Quality", items=_QUALITY, default="publication",
                          description="The render preset")

    @classmethod
    def poll(cls, context):
        return active_plot(context) is not None

    def _set_ext(self):
        self.filename_ext = self.file_format
        if self.filepath:
            self.filepath = os.path.splitext(self.filepath)[0] + self.file_format

    def execute(self, context):
        obj = active_plot(context)
        path = self.filepath
        if os.path.splitext(path)[1].lower() not in (".pdf", ".svg", ".png", ".tif", ".tiff"):
            path = os.path.splitext(path)[0] + self.file_format
        views = {"camera": None, "three": ["+x", "+z", "-y"], "iso": ["iso"]}[self.views]
        background = BACKGROUND_VALUES[obj.volplot_settings.background]

        def run():
            wm = context.window_manager
            wm.progress_begin(0, 1)
            try:
                plot = volplot.Plot.from_object(obj, context.scene)
                out = plot.figure(path, views=views, preset=self.quality,
                                  background=background, colorbar=self.colorbar,
                                  scalebar=self.scalebar, axes=self.axes, title=self.title,
                                  width=self.width, dpi=self.dpi)
            finally:
                wm.progress_end()
            self.report({"INFO"}, f"wrote {out.output} and its sidecar {out.sidecar}")
            return {"FINISHED"}

        return guarded(self, run)


CLASSES = (VOLPLOT_OT_export_figure,)
