"""Check Against Reference from the panel: Cycles and the numpy reference caster render
the active volume, Blender stays responsive (the caster runs in a thread, Esc cancels and
leaves the scene as it was), and an image editor shows both images and their difference."""

import json

import bpy
import numpy as np

from .. import addon as volplot
from ..addon.check_image import GAIN, side_by_side
from ..addon.check_step import TOLERANCE
from ..addon.plotting import compare_check
from .common import active_plot, guarded
from .settings import BACKGROUND_VALUES
from .tasks import BackgroundTask

#: Longest side of the check images (the reference caster's cost grows with it).
CHECK_SIDE = 256
#: Custom property of the volume holding its last check's numbers (JSON).
CHECK_KEY = "volplot_check"


class VOLPLOT_OT_check_render(bpy.types.Operator, BackgroundTask):
    """Render the active volume with Cycles' check preset and with the reference caster,
    show both and their difference, and report how far apart they are"""

    bl_idname = "volplot.check_render"
    bl_label = "Check Against Reference"
    label = "checking against the reference caster"

    max_side: bpy.props.IntProperty(name="Size", default=CHECK_SIDE, min=16, max=4096,
                                    description="Longest side of the check images")

    @classmethod
    def poll(cls, context):
        obj = active_plot(context)
        return obj is not None and obj.volplot_settings.mode == "emission"

    def execute(self, context):
        obj = active_plot(context)
        background = BACKGROUND_VALUES[obj.volplot_settings.background]

        def prepare():
            plot = volplot.Plot.from_object(obj, context.scene)
            cycles, camera = plot.check_render(background, self.max_side)
            return cycles, plot.reference_job(background, camera=camera, auto_step=True,
                                              **plot.check_options())

        prepared = guarded(self, prepare)
        if isinstance(prepared, set):
            return prepared
        cycles, job = prepared

        def finish(context, reference):
            return self._show(context, obj, cycles, reference, background)

        return self.start(context, job, finish)

    def _show(self, context, obj, cycles, reference, background):
        c = compare_check(cycles, reference, background)
        numbers = {"rmse": float(c.rmse), "psnr": float(c.psnr), "max_abs": float(c.max_abs),
                   "size": list(cycles.shape[1::-1]), "gain": GAIN}
        obj[CHECK_KEY] = json.dumps(numbers)
        image = _image(f"volplot check: {obj.name}", side_by_side(cycles, reference))
        _show_later(context, image.name)
        passed = c.rmse <= TOLERANCE
        verdict = ("Check passed: Cycles matches the reference caster" if passed else
                   f"Check failed: Cycles is further from the reference caster than "
                   f"{TOLERANCE:g} RMSE")
        self.report({"INFO" if passed else "WARNING"},
                    f"{verdict} (RMSE {c.rmse:.2e}, PSNR {c.psnr:.1f} dB, max error "
                    f"{c.max_abs:.2e}; image {image.name!r}: Cycles | reference | "
                    f"{GAIN:g}× difference)")
        return {"FINISHED"}


def _image(name: str, rgba: np.ndarray):
    """A float image data-block holding ``rgba`` (row 0 at the top), replaced if it exists."""
    h, w = rgba.shape[:2]
    image = bpy.data.images.get(name)
    if image is None or tuple(image.size) != (w, h):
        if image is not None:
            bpy.data.images.remove(image)
        image = bpy.data.images.new(name, w, h, alpha=True, float_buffer=True)
    image.pixels.foreach_set(np.ascontiguousarray(rgba[::-1]).ravel())
    image.update()
    return image


def _show_later(context, name: str) -> None:
    """Show image ``name`` in an image editor once the operator has ended (a window opened
    while a modal operator runs would keep the operator's handler)."""
    if context.window is None or bpy.app.background:
        return
    window = context.window

    def show():
        image = bpy.data.images.get(name)
        if image is not None and window in bpy.context.window_manager.windows[:]:
            with bpy.context.temp_override(window=window):
                _open_image_editor(image)

    bpy.app.timers.register(show, first_interval=0.05)


def _open_image_editor(image) -> None:
    """Show ``image`` in an image editor: one of the screen's, else a new window."""
    wm = bpy.context.window_manager
    for window in wm.windows:
        for area in window.screen.areas:
            if area.type == "IMAGE_EDITOR":
                area.spaces.active.image = image
                return
    before = set(wm.windows)
    bpy.ops.wm.window_new()
    new = [w for w in wm.windows if w not in before]
    if not new:
        return
    area = max(new[0].screen.areas, key=lambda a: a.width * a.height)
    area.type = "IMAGE_EDITOR"
    area.spaces.active.image = image
    region = next(r for r in area.regions if r.type == "WINDOW")
    with bpy.context.temp_override(window=new[0], area=area, region=region):
        bpy.ops.image.view_all(fit_view=True)  # the three panels fill the editor


CLASSES = (VOLPLOT_OT_check_render,)
