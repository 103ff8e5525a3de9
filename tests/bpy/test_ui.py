"""The Blender UI drives the same library as scripts: every operator and panel property of
the extension, registered from this repository, changes the material (read back from its
nodes) as the library would; errors are reported and leave the scene as it was (issue:
the Blender UI)."""

import importlib.util
import json
import re
import sys
from pathlib import Path

import bpy
import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
PACKAGE = "volplot_ui_under_test"


@pytest.fixture(scope="module")
def ext():
    """The extension, registered as Blender registers it (then unregistered)."""
    spec = importlib.util.spec_from_file_location(PACKAGE, ROOT / "__init__.py",
                                                  submodule_search_locations=[str(ROOT)])
    module = importlib.util.module_from_spec(spec)
    sys.modules[PACKAGE] = module
    spec.loader.exec_module(module)
    module.register()
    yield module
    module.unregister()
    for name in [n for n in sys.modules if n == PACKAGE or n.startswith(PACKAGE + ".")]:
        del sys.modules[name]


@pytest.fixture
def scene(ext, empty_scene):
    return empty_scene


def lib(ext, name):
    """A library module as the extension holds it."""
    return importlib.import_module(f"{PACKAGE}.addon.{name}")


def brain_file(folder: Path, n=24, spacing=50.0) -> Path:
    """A NIfTI blob far larger than Blender's default 1000-unit view clip end."""
    import nibabel

    x = np.linspace(-1, 1, n)
    a = 100 * np.exp(-4 * (x[:, None, None] ** 2 + x[None, :, None] ** 2
                           + x[None, None, :] ** 2))
    path = folder / "mni_t1.nii.gz"
    nibabel.Nifti1Image(a.astype(np.float32), np.diag([spacing] * 3 + [1.0])).to_filename(path)
    return path


def imported(folder, **props):
    assert bpy.ops.volplot.import_volume(filepath=str(brain_file(folder)), **props) == \
        {"FINISHED"}
    return bpy.context.active_object


def tf_of(ext, obj):
    tf, ud, _ = lib(ext, "node_tree").read_material(obj.data.materials[0])
    return tf, ud


def view3d():
    return next(a for a in bpy.context.screen.areas if a.type == "VIEW_3D")


# ----------------------------------------------------------------- import and see
def test_import_makes_the_plot_active_named_and_visible(scene, tmp_path):
    resolution = (scene.render.resolution_x, scene.render.resolution_y)
    scene.render.engine = next(e for e in ("BLENDER_EEVEE_NEXT", "BLENDER_EEVEE")
                               if e in scene.render.bl_rna.properties["engine"].enum_items)
    obj = imported(tmp_path, cmap="magma")
    assert obj.name == "mni_t1" and obj.type == "VOLUME" and obj.select_get()
    assert [o for o in scene.objects if o.select_get()] == [obj]
    area = view3d()
    space = area.spaces.active
    assert space.shading.type == "RENDERED" and space.region_3d.view_perspective == "CAMERA"
    assert scene.render.engine == "CYCLES"
    # the data is ~1150 units across: the view's clip range holds all of it
    lo, hi = np.array(json.loads(obj["volplot_summary"])["bounds"])
    eye = np.array(scene.camera.matrix_world.translation)
    far = max(np.linalg.norm(np.array(c) - eye) for c in
              [(x, y, z) for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    assert space.clip_end >= 2 * far > 1000 and scene.camera.data.clip_end >= far
    assert scene.eevee.volumetric_end >= far  # for when the user goes back to EEVEE
    assert (scene.render.resolution_x, scene.render.resolution_y) == resolution


def test_import_reader_options_and_stem(scene, tmp_path):
    obj = imported(tmp_path, downsample=2, override_spacing=True, spacing=(1.0, 2.0, 3.0))
    info = json.loads(obj["volplot"])
    from volplot.vdb import read_vdb

    v = read_vdb(info["file"], info["grid"])
    assert v.shape == (12, 12, 12) and v.spacing == pytest.approx((2.0, 4.0, 6.0))
    names = importlib.import_module(f"{PACKAGE}.operators.importing")
    assert names.stem("/d/mni_t1.nii.gz") == "mni_t1" and names.stem("/d/ct/") == "ct"


def test_nan_policy_refuses_or_replaces(scene, tmp_path):
    a = np.ones((8, 8, 8), np.float32)
    a[2, 3, 4] = np.nan
    np.save(tmp_path / "holes.npy", a)
    before = sorted(o.name for o in bpy.data.objects)
    with pytest.raises(RuntimeError, match="NaN"):
        bpy.ops.volplot.import_volume(filepath=str(tmp_path / "holes.npy"))
    assert sorted(o.name for o in bpy.data.objects) == before
    assert bpy.ops.volplot.import_volume(filepath=str(tmp_path / "holes.npy"),
                                         nan="zero") == {"FINISHED"}


def test_failed_import_names_the_file_and_leaves_the_scene(scene, tmp_path):
    bad = tmp_path / "broken.nii"
    bad.write_bytes(b"not a nifti")
    before = sorted(o.name for o in bpy.data.objects), scene.render.engine
    with pytest.raises(RuntimeError, match="broken.nii"):
        bpy.ops.volplot.import_volume(filepath=str(bad))
    assert (sorted(o.name for o in bpy.data.objects), scene.render.engine) == before


def test_file_handler_menus_and_filter_list_what_this_blender_reads(ext):
    readers = importlib.import_module(f"{PACKAGE}.addon.readers")
    ok, missing = readers.readable()
    handler = bpy.types.FileHandler.bl_rna_get_subclass_py("VOLPLOT_FH_volume")
    assert handler.bl_import_operator == "volplot.import_volume"
    assert set(handler.bl_file_extensions.split(";")) == set(ok) and ".nii.gz" in ok
    assert not set(missing) & set(ok)
    draws = [f.__name__ for f in getattr(bpy.types.VIEW3D_MT_add.draw, "_draw_funcs", [])]
    assert "_menu_add" in draws


def test_add_expression_from_the_add_menu(scene):
    s = scene.volplot
    s.expression, s.resolution, s.cmap, s.opacity = "exp(-4*(x*x+y*y+z*z))", 16, "inferno", \
        "linear"
    assert bpy.ops.volplot.add_expression() == {"FINISHED"}
    obj = bpy.context.active_object
    assert obj.volplot_settings.cmap == "inferno" and obj.volplot_settings.opacity == "linear"


# ----------------------------------------------------------------- transfer function
def test_every_tf_property_rebuilds_the_material(ext, scene, tmp_path):
    transfer_function = lib(ext, "transfer").TransferFunction.from_colormap
    obj = imported(tmp_path)
    s = obj.volplot_settings
    s.opacity = "linear"
    s.vmin, s.vmax = 10.0, 80.0
    s.cmap = "magma"
    tf, _ = tf_of(ext, obj)
    want = transfer_function("magma", 10.0, 80.0, opacity="linear")
    v = np.linspace(0, 100, 41)
    assert (tf.vmin, tf.vmax) == pytest.approx((10.0, 80.0), rel=1e-6)
    assert np.abs(tf.evaluate(v)[0] - want.evaluate(v)[0]).max() < 0.02
    assert np.abs(tf.evaluate(v)[1] - want.evaluate(v)[1]).max() < 2e-3
    s.cmap_pick = "plasma"  # the swatch picker sets the colormap
    assert s.cmap == "plasma" and tf_of(ext, obj)[0].evaluate(80.0)[0] == pytest.approx(
        transfer_function("plasma", 10.0, 80.0).evaluate(80.0)[0], abs=0.02)
    s.cmap = "magma"
    assert s.cmap_pick == "magma"  # the picker shows the colormap in use
    s.reverse = True
    assert np.abs(tf_of(ext, obj)[0].evaluate(80.0)[0] - want.evaluate(10.0)[0]).max() < 0.02
    s.strength = 0.25
    assert tf_of(ext, obj)[0].evaluate(80.0)[1] == pytest.approx(0.25, abs=2e-3)
    s.strength = 1.0
    s.below, s.below_value = "value", 50.0
    alpha = tf_of(ext, obj)[0].evaluate([45.0, 80.0])[1]
    assert alpha[0] == 0 and alpha[1] == pytest.approx(1.0, abs=2e-3)
    s.below, s.below_percentile = "percentile", 90.0
    summary = json.loads(obj["volplot_summary"])
    p90 = float(np.interp(90, np.linspace(0, 100, 101), summary["percentiles"]))
    assert tf_of(ext, obj)[0].evaluate(p90 - 1.0)[1] == 0
    s.below = "none"
    s.unit_distance = 3.5
    assert tf_of(ext, obj)[1] == pytest.approx(3.5, rel=1e-6)
    s.vmin = 1.0
    s.scale = "log"
    assert tf_of(ext, obj)[0].scale == "log"
    for name, value in (("step", (0.0, 1.0)), ("flat", (1.0, 1.0)), ("inverse", (1.0, 0.0))):
        s.scale = "linear"
        s.opacity = name
        got = tf_of(ext, obj)[0].evaluate([1.5, 79.5])[1]
        assert got == pytest.approx(value, abs=0.03), name
    assert s.error == ""


def test_range_buttons_and_a_refused_range(ext, scene, tmp_path):
    obj = imported(tmp_path)
    s = obj.volplot_settings
    summary = json.loads(obj["volplot_summary"])
    bpy.ops.volplot.set_range(which="full")
    assert (s.vmin, s.vmax) == pytest.approx((summary["min"], summary["max"]), rel=1e-5)
    bpy.ops.volplot.set_range(which="robust")
    p = np.interp([1, 99], np.linspace(0, 100, 101), summary["percentiles"])
    assert (s.vmin, s.vmax) == pytest.approx(tuple(p), rel=1e-5)
    before = tf_of(ext, obj)[0]
    s.vmax = s.vmin - 1
    assert "min < max" in s.error and tf_of(ext, obj)[0].isclose(before)
    bpy.ops.volplot.set_range(which="robust")
    assert s.error == ""


def test_ct_presets_are_buttons(ext, scene, tmp_path):
    presets = lib(ext, "presets")
    obj = imported(tmp_path)
    for name in presets.PRESETS:
        assert bpy.ops.volplot.ct_preset(preset=name) == {"FINISHED"}
        tf, _ = tf_of(ext, obj)
        want = presets.preset(name)
        hu = np.linspace(want.vmin, want.vmax, 101)
        assert np.abs(tf.evaluate(hu)[1] - want.evaluate(hu)[1]).max() < 0.02, name
        assert obj.volplot_settings.source == "preset"
    obj.volplot_settings.cmap = "gray"  # a colormap edit makes it a colormap again
    assert obj.volplot_settings.source == "colormap"


def test_label_map_classes_toggle_and_recolour(ext, scene, tmp_path):
    lab = (np.indices((12, 12, 12)).sum(0) // 8).astype(np.int16)
    np.save(tmp_path / "seg.npy", lab)
    assert bpy.ops.volplot.import_volume(filepath=str(tmp_path / "seg.npy"),
                                         labels=True) == {"FINISHED"}
    obj = bpy.context.active_object
    s = obj.volplot_settings
    assert s.source == "labels" and [c.value for c in s.classes] == list(np.unique(lab))
    assert [c.visible for c in s.classes] == [False, True, True, True, True]
    s.classes[2].visible = False
    tf, _ = tf_of(ext, obj)
    assert tf.evaluate([1.0, 2.0, 3.0])[1].tolist() == pytest.approx([1.0, 0.0, 1.0], abs=1e-5)
    s.classes[3].color = (1.0, 0.0, 0.0)
    rgb = tf_of(ext, obj)[0].evaluate(3.0)[0]
    assert rgb == pytest.approx([1.0, 0.0, 0.0], abs=1e-4)  # linear red is sRGB red


def test_hand_edits_in_the_shader_editor_are_read_back(ext, scene, tmp_path):
    obj = imported(tmp_path)
    s = obj.volplot_settings
    nodes = obj.data.materials[0].node_tree.nodes
    nodes["volplot.sigma"].inputs[1].default_value = -0.5  # unit distance 2
    bpy.context.view_layer.update()
    assert s.source == "colormap" and s.unit_distance == pytest.approx(2.0)
    nodes["volplot.color_ramp"].color_ramp.elements[0].color = (1, 0, 0, 1)
    bpy.context.view_layer.update()
    assert s.source == "custom"
    s.unit_distance = 4.0  # a custom TF keeps its ramps through other edits
    assert tuple(nodes["volplot.color_ramp"].color_ramp.elements[0].color) == \
        pytest.approx((1, 0, 0, 1))
    assert tf_of(ext, obj)[1] == pytest.approx(4.0)


def test_settings_are_saved_in_the_blend(ext, scene, tmp_path):
    obj = imported(tmp_path)
    obj.volplot_settings.cmap, obj.volplot_settings.strength = "cividis", 0.5
    blend = tmp_path / "saved.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend), copy=True)
    with bpy.data.libraries.load(str(blend)) as (src, dst):
        dst.objects = ["mni_t1"]
    copy = dst.objects[0]
    assert copy.volplot_settings.cmap == "cividis" and copy.volplot_settings.strength == 0.5


def test_save_and_load_transfer_function(ext, scene, tmp_path):
    obj = imported(tmp_path)
    obj.volplot_settings.cmap = "viridis"
    path = tmp_path / "tf.json"
    assert bpy.ops.volplot.save_transfer_function(filepath=str(path)) == {"FINISHED"}
    saved = lib(ext, "transfer").TransferFunction.from_json(path)
    obj.volplot_settings.cmap = "gray"
    assert bpy.ops.volplot.load_transfer_function(filepath=str(path)) == {"FINISHED"}
    tf, ud = tf_of(ext, obj)
    v = np.linspace(saved.vmin, saved.vmax, 33)
    assert np.abs(tf.evaluate(v)[0] - saved.evaluate(v)[0]).max() < 0.01
    assert ud == pytest.approx(saved.unit_distance) and obj.volplot_settings.source == "custom"
    with pytest.raises(RuntimeError, match="nope.json"):
        bpy.ops.volplot.load_transfer_function(filepath=str(tmp_path / "nope.json"))


# ----------------------------------------------------------------- clipping and look
def test_clip_box_and_movable_clip_planes(ext, scene, tmp_path):
    read_clips = lib(ext, "node_tree").read_clips
    obj = imported(tmp_path)
    s = obj.volplot_settings
    lo, hi = np.array(json.loads(obj["volplot_summary"])["bounds"])
    s.clip_max = (0.5, 1.0, 1.0)
    assert read_clips(obj.data.materials[0])[1] is None  # off until enabled
    s.use_clip_box = True
    box = np.array(read_clips(obj.data.materials[0])[1])
    assert box[1, 0] == pytest.approx(lo[0] + 0.5 * (hi[0] - lo[0]), rel=1e-5)
    assert bpy.ops.volplot.add_clip_plane(axis="-Z") == {"FINISHED"}
    (point, normal), = read_clips(obj.data.materials[0])[0]
    assert normal == pytest.approx((0, 0, -1), abs=1e-6)
    empty = s.clip_planes[0].empty
    name = empty.name
    empty.location.z += 100.0  # moved in the viewport
    bpy.context.view_layer.update()
    (point, normal), = read_clips(obj.data.materials[0])[0]
    assert np.dot(point, normal) == pytest.approx(-((lo[2] + hi[2]) / 2 + 100.0), rel=1e-5)
    assert bpy.ops.volplot.remove_clip_plane(index=0) == {"FINISHED"}
    assert read_clips(obj.data.materials[0])[0] == () and name not in bpy.data.objects
    bpy.ops.volplot.add_clip_plane(axis="+X")
    bpy.data.objects.remove(s.clip_planes[0].empty)  # deleted in the outliner
    bpy.context.view_layer.update()
    assert read_clips(obj.data.materials[0])[0] == ()


def test_frame_camera_keeps_the_plots_frame(ext, scene, tmp_path):
    obj = imported(tmp_path)
    frame = list(scene.camera["volplot_frame"])
    scene.render.resolution_x, scene.render.resolution_y = 300, 900  # the user's output
    assert bpy.ops.volplot.frame_camera(view="+z") == {"FINISHED"}
    assert list(scene.camera["volplot_frame"]) == frame
    forward = -np.array(scene.camera.matrix_world.col[2][:3])
    assert forward == pytest.approx((0, 0, -1), abs=1e-6)
    assert (scene.render.resolution_x, scene.render.resolution_y) == (300, 900)
    assert obj.name in scene.objects


def test_lit_mode_and_background(ext, scene, tmp_path):
    obj = imported(tmp_path)
    obj.volplot_settings.mode = "lit"
    assert lib(ext, "node_tree").read_mode(obj.data.materials[0]) == "lit"
    assert any(o.get("volplot_role") == "key light" for o in scene.objects)
    assert not bpy.ops.volplot.check_render.poll()
    obj.volplot_settings.mode = "emission"
    assert bpy.ops.volplot.check_render.poll()


# ----------------------------------------------------------------- check and export
def test_check_shows_cycles_reference_and_difference(ext, scene, tmp_path):
    obj = imported(tmp_path)
    obj.volplot_settings.opacity = "linear"
    state = dict(engine=scene.render.engine, res=(scene.render.resolution_x,
                                                 scene.render.resolution_y),
                 objects=sorted(o.name for o in bpy.data.objects))
    assert bpy.ops.volplot.check_render(max_side=40) == {"FINISHED"}
    numbers = json.loads(obj["volplot_check"])
    assert numbers["rmse"] < 1e-3 and max(numbers["size"]) == 40
    image = bpy.data.images[f"volplot check: {obj.name}"]
    w, h = image.size
    px = np.array(image.pixels[:]).reshape(h, w, 4)[::-1]
    third = (w - 4) // 3
    cycles, reference = px[:, :third, :3], px[:, third + 2:2 * third + 2, :3]
    assert cycles.max() > 0.05 and np.abs(cycles - reference).max() < 0.02
    assert state == dict(engine=scene.render.engine, res=(scene.render.resolution_x,
                                                         scene.render.resolution_y),
                         objects=sorted(o.name for o in bpy.data.objects))


def test_export_figure_with_colorbar_and_sidecar(ext, scene, tmp_path):
    obj = imported(tmp_path)
    obj.volplot_settings.background = "white"
    out = tmp_path / "fig.png"
    assert bpy.ops.volplot.export_figure(filepath=str(out), quality="preview",
                                         views="three", dpi=100) == {"FINISHED"}
    recipe = json.loads(Path(str(out) + ".json").read_text())
    assert recipe["figure"]["colorbar"] is True and len(recipe["figure"]["panels"]) == 3
    from PIL import Image

    img = np.asarray(Image.open(out).convert("RGB"))
    assert img.shape[1] > 300 and (img.reshape(-1, 3) == 255).all(axis=1).mean() > 0.3


def test_the_panel_settings_describe_the_material_plot_made(ext, scene, tmp_path):
    """What the panel shows after a plot is what the material holds: rebuilding from the
    settings changes nothing (so the first edit changes only what was edited)."""
    settings = importlib.import_module(f"{PACKAGE}.operators.settings")
    s = scene.volplot
    s.expression, s.resolution, s.opacity_from = "exp(-4*(x*x+y*y+z*z))", 20, 60.0
    bpy.ops.volplot.add_expression()
    made = [bpy.context.active_object]
    made.append(imported(tmp_path, cmap="plasma", opacity="sigmoid"))
    for obj in made:
        before, ud = tf_of(ext, obj)
        settings.apply(obj)
        after, ud2 = tf_of(ext, obj)
        v = np.linspace(before.vmin, before.vmax, 257)
        assert np.abs(before.evaluate(v)[1] - after.evaluate(v)[1]).max() < 2e-3, obj.name
        assert np.abs(before.evaluate(v)[0] - after.evaluate(v)[0]).max() < 2e-3, obj.name
        assert ud2 == pytest.approx(ud)
    assert made[0].volplot_settings.below == "percentile"


class FakeLayout:
    """Stands in for a UILayout (no UI in background Blender) and checks what is drawn:
    every property exists on its data, every operator and its property exist."""

    def __init__(self, drawn):
        self.drawn = drawn

    def __getattr__(self, name):  # row, column, box, split, grid_flow …
        return lambda *a, **k: FakeLayout(self.drawn)

    def __setattr__(self, name, value):
        object.__setattr__(self, name, value)

    def prop(self, data, name, **kw):
        assert name in data.bl_rna.properties, (type(data).__name__, name)
        self.drawn.append(name)

    def operator(self, idname, **kw):
        group, op = idname.split(".")
        assert hasattr(getattr(bpy.ops, group), op), idname
        self.drawn.append(idname)
        return _OpProps(idname)

    def operator_menu_enum(self, idname, prop, **kw):
        rna = getattr(getattr(bpy.ops, idname.split(".")[0]), idname.split(".")[1]).get_rna_type()
        assert prop in rna.properties, (idname, prop)
        self.drawn.append(idname)

    def panel(self, idname, default_closed=False):
        return FakeLayout(self.drawn), FakeLayout(self.drawn)

    def template_icon_view(self, data, name, **kw):
        assert name in data.bl_rna.properties, (type(data).__name__, name)
        self.drawn.append(name)

    def template_list(self, listtype, list_id, data, prop, active_data, active_prop, **kw):
        assert prop in data.bl_rna.properties and active_prop in data.bl_rna.properties
        self.drawn.append(listtype)


class _OpProps:
    def __init__(self, idname):
        group, op = idname.split(".")
        self.rna = getattr(getattr(bpy.ops, group), op).get_rna_type()

    def __setattr__(self, name, value):
        if name != "rna":
            assert name in self.rna.properties, name
        object.__setattr__(self, name, value)


class _Context:
    def __init__(self, scene):
        self.scene = scene
        self.preferences = bpy.context.preferences
        self.region = None


def test_every_panel_draws_existing_properties_and_operators(ext, scene, tmp_path):
    drawing = importlib.import_module(f"{PACKAGE}.panels.drawing")
    obj = imported(tmp_path)
    context = _Context(scene)
    drawn = []
    obj.volplot_settings.below = "percentile"
    obj.volplot_settings.scale = "symlog"
    for source in ("colormap", "preset", "custom", "labels"):
        obj.volplot_settings.source = source
        drawing.transfer_function(FakeLayout(drawn), obj, context)
    obj.volplot_settings.source = "colormap"
    bpy.ops.volplot.add_clip_plane()
    drawing.clipping(FakeLayout(drawn), obj)
    drawing.look(FakeLayout(drawn), obj, context)
    drawing.check_export(FakeLayout(drawn), obj)
    drawing.new_plot(FakeLayout(drawn), context)
    for needed in ("cmap", "cmap_pick", "vmin", "vmax", "opacity", "below_percentile",
                   "unit_distance",
                   "volplot.ct_preset", "volplot.set_range", "VOLPLOT_UL_classes",
                   "use_clip_box", "clip_min", "volplot.remove_clip_plane", "mode",
                   "background", "volplot.check_render", "volplot.export_figure",
                   "volplot.add_expression", "volplot.import_volume", "linthresh"):
        assert needed in drawn, needed


#: British spellings; Blender's interface is in US English, and so is volplot's.
BRITISH = re.compile(r"colour|centre|grey|normalis|behaviour|visualis|analys", re.I)
#: Lower-case words a Title Case name may hold (Blender's interface guidelines).
LOWER = {"volplot", "from", "with", "into", "over", "onto", "than"}


def _not_title_case(text: str) -> list[str]:
    """Words of four or more letters in ``text`` that Title Case would capitalise."""
    return [w for w in re.findall(r"[A-Za-z]+", text)
            if len(w) >= 4 and w[0].islower() and w not in LOWER]


def _ui_texts(ext):
    """(where, name, description, enum items) of every property, operator, menu and panel
    the extension registers, as Blender shows them."""
    out = []
    for cls in ext._CLASSES:
        if issubclass(cls, bpy.types.Operator):
            rna = getattr(bpy.ops, cls.bl_idname.split(".")[0])
            rna = getattr(rna, cls.bl_idname.split(".")[1]).get_rna_type()
            out.append((cls.bl_idname, cls.bl_label, rna.description, ()))
            props = rna.properties
        elif issubclass(cls, bpy.types.PropertyGroup):
            props = cls.bl_rna.properties
        else:
            out.append((cls.__name__, getattr(cls, "bl_label", "") or "x",
                        cls.__doc__ or "", ()))
            continue
        for p in props:
            if p.identifier in ("rna_type", "name") or p.is_hidden or p.type == "COLLECTION":
                continue
            items = [(i.name, i.description) for i in getattr(p, "enum_items", ())]
            out.append((f"{cls.__name__}.{p.identifier}", p.name, p.description, items))
    return out


def test_every_ui_text_has_a_tooltip_title_case_and_us_spelling(ext):
    """Every property, enum item and operator has a tooltip; names are in Title Case and
    every text in US spelling, as in the rest of Blender's interface."""
    import ast

    problems = []
    for where, name, description, items in _ui_texts(ext):
        if not description.strip():
            problems.append(f"{where}: no tooltip")
        for item, item_description in items:
            if not item_description.strip():
                problems.append(f"{where} item {item!r}: no tooltip")
            if _not_title_case(item):
                problems.append(f"{where} item {item!r}: not Title Case")
        if _not_title_case(name):
            problems.append(f"{where} {name!r}: not Title Case")
    for path in [*ROOT.glob("operators/*.py"), *ROOT.glob("panels/*.py")]:
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Constant) and isinstance(node.value, str) \
                    and BRITISH.search(node.value):
                problems.append(f"{path.name}:{node.lineno}: {node.value[:60]!r}")
            if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and (
                    node.func.attr in ("operator", "prop", "operator_menu_enum")
                    or (node.func.attr == "label" and getattr(node.func.value, "id", "")
                        == "header")):  # buttons, fields and section headers
                for kw in node.keywords:
                    if kw.arg == "text" and isinstance(kw.value, ast.Constant) \
                            and _not_title_case(kw.value.value):
                        problems.append(f"{path.name}:{node.lineno}: {kw.value.value!r} "
                                        "is not Title Case")
    assert not problems, "\n".join(problems)


def test_long_messages_wrap_to_the_sidebar(ext):
    """A label is one line that Blender cuts where the region ends: panel messages (errors
    included) are wrapped to the region's width, every word kept."""
    drawing = importlib.import_module(f"{PACKAGE}.panels.drawing")
    text = ("the transfer function gives the grid background (0) opacity 0.5, so the "
            "volume's faces show as a translucent skin a voxel thick")
    narrow = drawing.message(FakeLayout([]), text, "INFO", width=200)
    wide = drawing.message(FakeLayout([]), text, "INFO", width=1200)
    per_line = (200 - 40) / drawing.CHAR_PIXELS
    assert len(narrow) > 2 and all(len(line) <= per_line for line in narrow)
    assert wide == [text]
    assert " ".join(narrow) == text
