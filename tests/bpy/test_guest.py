"""volplot is a guest in the user's Blender: every render preset, a check, a failed render
and a failed plot leave the user's scene settings, world and scenes as they were; plots
made with empty=True keep the user's scenes and add-ons (issue: do no harm)."""

import bpy
import numpy as np
import pytest

import volplot
import volplot.compat
import volplot.plotting
from volplot.errors import RenderError, SceneError, VolplotError, VolumeError, WriteError
from volplot.render_settings import PRESETS

#: Where the user's settings live; every scalar below these is compared (readonly ones too).
ROOTS = ("render", "render.image_settings", "cycles", "view_settings", "display_settings",
         "view_layers[0]", "view_layers[0].cycles")


def _struct(scene, path):
    obj = scene
    for part in path.replace("[0]", ".0").split("."):
        obj = obj[0] if part == "0" else getattr(obj, part, None)
    return obj


def dump(scene) -> dict:
    """Every scalar setting under ROOTS, each nested non-ID struct one level down, and the
    world with its node tree (names, types, inputs, links, images)."""
    out = {}

    def walk(struct, prefix, depth):
        for prop in struct.bl_rna.properties:
            key = f"{prefix}.{prop.identifier}"
            if prop.identifier == "rna_type":
                continue
            if prop.type == "POINTER":
                child = getattr(struct, prop.identifier)
                if depth and child is not None and not isinstance(child, bpy.types.ID):
                    walk(child, key, depth - 1)
                continue
            if prop.type == "COLLECTION":
                continue
            value = getattr(struct, prop.identifier)
            out[key] = tuple(value) if hasattr(value, "__len__") and not isinstance(
                value, str) else value

    for path in ROOTS:
        struct = _struct(scene, path)
        if struct is not None:
            walk(struct, path, 1)
    world = scene.world
    out["world"] = world.name if world else None
    if world and world.node_tree:
        for node in world.node_tree.nodes:
            out[f"world.{node.name}"] = (node.bl_idname, getattr(node, "image", None),
                                         [tuple(i.default_value) if hasattr(
                                             i.default_value, "__len__") else i.default_value
                                          for i in node.inputs if hasattr(i, "default_value")])
        out["world.links"] = sorted((lk.from_node.name, lk.to_node.name)
                                    for lk in world.node_tree.links)
    out["camera"] = scene.camera.name if scene.camera else None
    return out


def user_scene():
    """A scene as a user leaves it: odd output, colour management, device, an HDRI world."""
    scene = bpy.data.scenes.new("user's scene")
    bpy.context.window.scene = scene
    r = scene.render
    r.engine = "BLENDER_WORKBENCH"
    r.resolution_x, r.resolution_y, r.resolution_percentage = 96, 64, 50
    r.pixel_aspect_x = 1.25
    r.filepath = "/tmp/user-frames/frame_"
    r.image_settings.file_format = "JPEG"
    r.image_settings.quality = 77
    r.film_transparent = True
    r.dither_intensity = 0.3
    r.threads_mode = "FIXED"
    r.threads = 2
    c = scene.cycles
    c.device = "GPU"
    c.samples, c.seed, c.volume_bounces = 333, 42, 3
    c.use_denoising = c.use_adaptive_sampling = True
    c.pixel_filter_type, c.filter_width = "BOX", 2.0
    c.sample_clamp_direct = 5.0
    c.volume_step_rate = 3.0
    scene.view_settings.view_transform = "Filmic"
    scene.view_settings.exposure, scene.view_settings.gamma = 0.7, 1.3
    world = bpy.data.worlds.new("user's HDRI")
    tree = volplot.compat.node_tree(world)
    env = tree.nodes.new("ShaderNodeTexEnvironment")
    env.name = "HDRI"
    env.image = bpy.data.images.new("sky.hdr", 8, 4, float_buffer=True)
    tree.links.new(env.outputs["Color"], tree.nodes["Background"].inputs["Color"])
    tree.nodes["Background"].inputs["Strength"].default_value = 2.5
    scene.world = world
    return scene


@pytest.fixture
def user_plot(empty_scene):
    scene = user_scene()
    before = dump(scene)
    p = volplot.plot("exp(-6*(x*x + y*y + z*z))", shape=(20, 20, 20), resolution=(40, 30),
                     scene=scene)
    assert p.scene == scene
    return p, before


def settings_changed(before: dict, after: dict) -> dict:
    ignored = {"camera"}  # the plot's camera is the scene camera: the one thing a plot sets
    return {k: (before.get(k), after.get(k)) for k in set(before) | set(after)
            if before.get(k) != after.get(k) and k not in ignored}


def test_a_plot_changes_no_setting_of_the_users_scene(user_plot):
    p, before = user_plot
    assert settings_changed(before, dump(p.scene)) == {}
    assert p.scene.camera == p.object.users_scene[0].camera != None  # noqa: E711


@pytest.mark.parametrize("preset", sorted(PRESETS))
def test_every_preset_gives_the_settings_back(user_plot, preset, tmp_path):
    p, before = user_plot
    if preset == "unbiased" and volplot.compat.VERSION < (5, 0, 0):
        with pytest.raises(RenderError, match="null-scattering"):  # Blender 5.0 added it
            p.render(preset, path=tmp_path / "figure.png", samples=2)
        assert settings_changed(before, dump(p.scene)) == {}
        return
    result = p.render(preset, path=tmp_path / "figure.png", samples=2)
    assert result.rgba.shape[:2] == (30, 40)  # the plot's frame, not the user's 96×64 @ 50 %
    assert result.rgba[..., :3].max() > 0.01 and (tmp_path / "figure.png").stat().st_size
    assert settings_changed(before, dump(p.scene)) == {}
    assert bpy.data.worlds.get("user's HDRI").node_tree.nodes["HDRI"].image is not None
    assert not [w for w in bpy.data.worlds if w.get("volplot_temporary")]


def test_check_and_a_failed_render_give_the_settings_back(user_plot, tmp_path):
    p, before = user_plot
    assert p.check().rmse < 1e-3
    assert settings_changed(before, dump(p.scene)) == {}
    folder = tmp_path / "read-only"
    folder.mkdir()
    with pytest.raises(WriteError):  # the write fails after Cycles rendered
        _render_into_unwritable(p, folder)
    assert settings_changed(before, dump(p.scene)) == {}


def _render_into_unwritable(p, folder):
    """Render into a folder that refuses writes (chmod for users, a read-only bind mount
    would need root; os.access is what volplot asks, so that is what is refused here)."""
    import os

    real = os.access
    try:
        os.access = lambda path, mode: False if str(path) == str(folder) else real(path, mode)
        p.render("preview", path=folder / "figure.png")
    finally:
        os.access = real


def test_preview_does_not_stick_to_later_renders(empty_scene):
    p = volplot.plot("exp(-6*(x*x + y*y + z*z))", shape=(20, 20, 20), resolution=(96, 64))
    big = volplot.plot("exp(-6*(x*x + y*y + z*z))", shape=(20, 20, 20), resolution=(640, 320),
                       empty=True)
    assert big.render("preview").rgba.shape[:2] == (128, 256)  # longest side 256, same aspect
    assert p.render("preview", samples=1).rgba.shape[:2] == (64, 96)
    assert p.render("publication", samples=1).rgba.shape[:2] == (64, 96)
    assert p.render("check", resolution=(24, 16)).rgba.shape[:2] == (16, 24)
    assert p.render("check").rgba.shape[:2] == (64, 96)


def test_empty_true_keeps_the_users_scenes_and_addons():
    scene = user_scene()
    mesh = bpy.data.objects.new("user's object", bpy.data.meshes.new("m"))
    scene.collection.objects.link(mesh)
    addons = sorted(a.module for a in bpy.context.preferences.addons)
    for _ in range(2):
        p = volplot.plot("x*y*z", shape=(12, 12, 12), resolution=(24, 24), empty=True,
                         cmap="magma")
        assert p.scene != scene and bpy.context.scene == p.scene
        assert [o.name for o in p.scene.objects if o.type == "VOLUME"] == [p.object.name]
        assert p.render("check").rgba.shape[:2] == (24, 24)
    assert [o.name for o in scene.objects] == ["user's object"]
    assert sorted(a.module for a in bpy.context.preferences.addons) == addons
    assert volplot.TransferFunction.from_colormap("magma", vmin=0, vmax=1)  # catalogue intact


def test_a_failed_plot_into_a_new_scene_leaves_everything_as_it_was(monkeypatch):
    scene = user_scene()
    counts = {k: len(getattr(bpy.data, k)) for k in ("scenes", "objects", "worlds", "volumes",
                                                     "materials", "cameras")}

    def fail(*args, **kwargs):  # after the new scene and the volume object were made
        raise SceneError("no camera today")

    monkeypatch.setattr(volplot.plotting, "set_camera", fail)
    with pytest.raises(VolplotError, match="no camera today"):
        volplot.plot("x*y*z", shape=(12, 12, 12), resolution=(24, 24), empty=True)
    assert bpy.context.scene == scene
    assert {k: len(getattr(bpy.data, k)) for k in counts} == counts


def test_a_time_series_needs_a_frame(empty_scene, tmp_path):
    t4 = np.random.default_rng(0).random((3, 10, 11, 12)).astype(np.float32)
    path = tmp_path / "t4.npy"
    np.save(path, t4)
    frames = volplot.load(path)
    assert isinstance(frames, list) and len(frames) == 3
    with pytest.raises(VolumeError, match="time series of 3 frames; pass frame=k"):
        volplot.plot(str(path))
    with pytest.raises(VolumeError, match="0 to 2"):
        volplot.plot(str(path), frame=3)
    with pytest.raises(VolumeError, match="single volume"):
        volplot.plot("x*y", shape=(8, 8, 8), frame=1)
    p = volplot.plot(str(path), frame=1, resolution=(16, 16))
    np.testing.assert_array_equal(p.volume.array(), frames[1].array())
    assert volplot.plot(frames, frame=-1, resolution=(16, 16)).volume is frames[2]


def test_a_lit_plot_refuses_check_and_keeps_its_mode(empty_scene):
    p = volplot.plot("exp(-6*(x*x + y*y + z*z))", shape=(16, 16, 16), resolution=(16, 16),
                     mode="lit")
    with pytest.raises(SceneError, match="mode='lit'.*emission-absorption integral only"):
        p.check()
    back = volplot.Plot.from_object(p.object)
    assert back.mode == "lit"
    with pytest.raises(SceneError, match="mode='lit'"):
        back.check()
    emission = volplot.plot("exp(-6*(x*x + y*y + z*z))", shape=(16, 16, 16),
                            resolution=(16, 16), empty=True)
    assert volplot.Plot.from_object(emission.object).mode == "emission"


def test_the_users_own_objects_are_never_taken_over(empty_scene):
    mesh = bpy.data.objects.new("density", bpy.data.meshes.new("m"))
    empty_scene.collection.objects.link(mesh)
    user_volume = bpy.data.objects.new("blob", bpy.data.volumes.new("blob"))
    empty_scene.collection.objects.link(user_volume)
    user_volume.data.filepath = "/data/user/blob.vdb"
    p = volplot.plot("x*y*z", shape=(8, 8, 8), resolution=(8, 8))
    q = volplot.plot("x*y*z", shape=(8, 8, 8), resolution=(8, 8), name="blob")
    assert p.object != mesh and q.object != user_volume
    assert mesh.type == "MESH" and user_volume.data.filepath == "/data/user/blob.vdb"
    again = volplot.plot("x+y", shape=(8, 8, 8), resolution=(8, 8), name="blob")
    assert again.object == q.object  # volplot's own plot of that name is updated in place


def _cube(scene, size=1.0):
    import bmesh

    mesh = bpy.data.meshes.new("Cube")
    bm = bmesh.new()
    bmesh.ops.create_cube(bm, size=2 * size)
    bm.to_mesh(mesh)
    bm.free()
    cube = bpy.data.objects.new("Cube", mesh)
    scene.collection.objects.link(cube)
    return cube


def test_a_cube_in_the_plot_is_named_and_the_check_renders_the_plot_alone(empty_scene,
                                                                          monkeypatch):
    """A script's startup scene holds Blender's Cube at the origin: plotting there says so,
    renders show the cube (the user's scene), and a check compares the plot alone and gives
    the cube its visibility back, also when the check's render fails."""
    cube = _cube(empty_scene, 0.5)
    with pytest.warns(UserWarning, match=r"holds 'Cube', inside the plot's box.*empty=True"):
        p = volplot.plot("exp(-4*(x*x + y*y + z*z))", shape=(24, 24, 24),
                         resolution=(40, 40), view="+z", projection="ORTHO")
    comparison = p.check()
    assert comparison.rmse < 1e-3, comparison
    assert not cube.hide_render
    shown = p.render("check").rgba
    alone, _ = p.check_render()
    assert np.abs(shown - alone).max() > 0.1  # the grey cube, in front of the blob's centre

    def fail(*args, **kwargs):
        assert cube.hide_render  # hidden while the check renders
        raise RenderError("no render today")

    monkeypatch.setattr(volplot.plotting, "render", fail)
    with pytest.raises(RenderError):
        p.check_render(step_rate=1.0)
    assert not cube.hide_render


def test_a_plot_beside_other_objects_says_nothing(empty_scene, recwarn):
    cube = _cube(empty_scene, 0.5)
    cube.location = (5.0, 0.0, 0.0)
    volplot.plot("exp(-4*(x*x + y*y + z*z))", shape=(8, 8, 8), resolution=(8, 8))
    assert not [w for w in recwarn if "inside the plot's box" in str(w.message)]
