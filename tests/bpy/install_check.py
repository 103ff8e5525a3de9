"""Run in a fresh process with HOME pointed at a temporary folder: install the built zip
into bpy's user extension repository, enable it twice, disable it, and print JSON facts."""

import json
import sys

import bpy  # isort: skip  (bpy must come first: it puts addon_utils on the path)
import addon_utils  # noqa: E402

zip_path = sys.argv[-1]
facts = {}
bpy.ops.extensions.package_install_files(filepath=zip_path, repo="user_default",
                                         enable_on_install=True)
pkg = "bl_ext.user_default.volplot"
facts["enabled"] = pkg in bpy.context.preferences.addons
module = sys.modules[pkg]
classes = [*module.operators.CLASSES, *module.panels.CLASSES]
facts["classes"] = [c.__name__ for c in classes]
facts["registered"] = [c.__name__ for c in classes if c.is_registered]
facts["operators"] = sorted(n for n in dir(bpy.ops.volplot))
import volplot  # noqa: E402  (resolves to the installed extension's library)

facts["volplot_file"] = volplot.__file__
facts["volplot_is_addon"] = volplot is module.addon
addon_utils.enable(pkg, default_set=True)  # enabling twice is harmless
facts["registered_after_second_enable"] = [c.__name__ for c in classes if c.is_registered]
facts["scene_settings"] = hasattr(bpy.context.scene, "volplot")
bpy.context.scene.render.resolution_x = bpy.context.scene.render.resolution_y = 24
settings = bpy.context.scene.volplot
settings.resolution, settings.opacity_from, settings.cmap = 24, 60.0, "magma"
settings.opacity = "linear"  # culls exactly (the ramp fit of t³ is not exactly 0)
facts["add_expression"] = list(bpy.ops.volplot.add_expression())
obj = bpy.data.objects.get("density")
from volplot.node_tree import read_material  # noqa: E402

tf = read_material(obj.data.materials[0])[0] if obj else None
facts["ui_plot_alpha_at_vmin"] = None if tf is None else float(tf.evaluate(tf.vmin)[1])
facts["ui_plot_alpha_at_vmax"] = None if tf is None else float(tf.evaluate(tf.vmax)[1])
meta = json.loads(obj["volplot"])
facts["culled"] = meta["culled"] is not None and obj.data.filepath != meta["file"]
facts["guard_registered"] = module._culling_guard in bpy.app.handlers.depsgraph_update_post
ramp = obj.data.materials[0].node_tree.nodes["volplot.opacity_ramp"].color_ramp
for element in ramp.elements:  # a user edit in the shader editor: everything visible
    element.alpha = max(element.alpha, 0.05)
bpy.context.view_layer.update()  # runs depsgraph_update_post
meta = json.loads(obj["volplot"])
facts["full_grid_after_edit"] = meta["culled"] is None and obj.data.filepath == meta["file"]
bpy.context.view_layer.objects.active = obj
scene = bpy.context.scene


def user_settings():
    r, c = scene.render, scene.cycles
    return [r.resolution_x, r.resolution_y, r.filepath, r.image_settings.file_format,
            c.samples, c.pixel_filter_type, c.filter_width, c.device,
            scene.view_settings.view_transform, scene.world and scene.world.name]


facts["settings_before_check"] = user_settings()
facts["check_render"] = list(bpy.ops.volplot.check_render())
facts["settings_after_check"] = user_settings()
addon_utils.disable(pkg, default_set=True)
facts["registered_after_disable"] = [c.__name__ for c in classes if c.is_registered]
facts["volplot_after_disable"] = "volplot" in sys.modules and sys.modules["volplot"] is module.addon
facts["scene_settings_after_disable"] = hasattr(bpy.types.Scene, "volplot")
facts["guard_after_disable"] = module._culling_guard in bpy.app.handlers.depsgraph_update_post
print("FACTS " + json.dumps(facts))
