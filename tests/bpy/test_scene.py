"""Scene building: the material recipe, read-back, presets, binding checks, in-place updates."""

import json
from pathlib import Path

import bpy
import numpy as np
import pytest

import volplot
from volplot import compat
from volplot.camera import Camera
from volplot.colorspace import linear_to_srgb
from volplot.cycles import render
from volplot.errors import RenderError, SceneError
from volplot.node_tree import build_material, read_clips, read_material
from volplot.render_settings import PRESETS
from volplot.scene import add_to_scene, check_grid_binding
from volplot.scene_camera import set_camera
from volplot.scene_settings import apply_settings
from volplot.transfer import TransferFunction

F32 = 1e-6  # node sockets and ramp stops store float32


def obj_volume_spacing(obj):
    """The spacing of a volplot object's grid, from its grid matrix."""
    obj.data.grids.load()
    return np.abs(np.diag(np.array(obj.data.grids[0].matrix_object))[:3])


def blob(n=24, name="density"):
    return volplot.Volume.from_expression("exp(-(x*x + y*y + z*z) * 8)", ((-1, 1),) * 3,
                                          (n, n, n), name=name)


TFS = {
    "viridis-threshold": TransferFunction.from_colormap(
        "viridis", vmin=0, vmax=1, opacity=("threshold", {"at": 180 / 255, "ramp": True})),
    "magma-log": TransferFunction.from_colormap("magma", vmin=1e-3, vmax=1, scale="log",
                                                opacity="sigmoid"),
    "coolwarm-symlog": TransferFunction.from_colormap("coolwarm", vmin=-10, vmax=10,
                                                      scale="symlog", linthresh=0.5),
    "gray-transparent": TransferFunction.from_colormap("gray", vmin=0.2, vmax=0.8,
                                                       outside="transparent"),
    "labels": TransferFunction.labels(4, hidden=(0, 2)),
}


@pytest.mark.parametrize("key", sorted(TFS))
def test_material_reads_back_equal(empty_scene, key):
    tf = TFS[key]
    mat = build_material(tf, "density", unit_distance=0.05)
    back, ud, grid = read_material(mat)
    assert grid == "density" and ud == pytest.approx(0.05, rel=F32)
    fitted = TransferFunction.from_ramps(tf.to_ramps(), tf.vmin, tf.vmax, scale=tf.scale,
                                         linthresh=tf.linthresh, outside=tf.outside,
                                         unit_distance=0.05)
    assert back.isclose(fitted, atol=1e-5), (back, fitted)
    s = back.denormalize(np.linspace(-0.1, 1.1, 2001)) if tf.scale == "linear" else \
        back.denormalize(np.linspace(0, 1, 2001))
    rgb_a, a_a = back.evaluate(s)
    rgb_b, a_b = tf.evaluate(s)
    if tf.interpolation == "linear":  # nearest-class maps jump at the same places
        assert np.abs(linear_to_srgb(rgb_a) - linear_to_srgb(rgb_b)).max() <= 1 / 255
        assert np.abs(a_a - a_b).max() <= 1 / 255


def test_user_edit_is_read_back(empty_scene):
    mat = build_material(TFS["viridis-threshold"], "density", unit_distance=0.1)
    ramp = mat.node_tree.nodes["volplot.color_ramp"].color_ramp
    ramp.elements[0].color = (1.0, 0.0, 0.0, 1.0)
    mat.node_tree.nodes["volplot.normalize"].inputs[2].default_value = 2.0
    back, _, _ = read_material(mat)
    assert back.vmax == 2.0
    np.testing.assert_allclose(back.evaluate(np.float64(0.0))[0], (1, 0, 0), atol=F32)


@pytest.mark.parametrize("name", ["ncar", "topo"])
def test_chained_colour_ramps_are_read_back_and_edited(empty_scene, name):
    """A map one Color Ramp cannot hold (ncar: a rainbow; topo: a steep sea-level segment)
    gets chained ramps: read back as the fitted stops, each ramp's edits seen where its
    part of the range lies, and the splits Cycles' tables follow."""
    from volplot.node_tree import colour_splits, cycles_transfer, ramp_window

    tf = TransferFunction.from_colormap(name, vmin=-2, vmax=3, opacity="linear")
    spec = tf.to_ramps()
    mat = build_material(tf, "density", unit_distance=0.5)
    nodes = mat.node_tree.nodes
    ramps = [n for n in nodes if n.bl_idname == "ShaderNodeValToRGB" and "color" in n.name]
    assert len(ramps) == len(spec.color_breaks) + 1 > 1
    assert all(len(r.color_ramp.elements) <= 32 for r in ramps)
    splits = colour_splits(mat)
    np.testing.assert_allclose(splits, spec.color_positions[list(spec.color_breaks)], atol=F32)
    back = read_material(mat)[0]
    fitted = TransferFunction.from_ramps(spec, -2, 3)
    s = np.linspace(-2.5, 3.5, 6001)
    np.testing.assert_allclose(back.evaluate(s)[0], fitted.evaluate(s)[0], atol=1e-5)
    users = linear_to_srgb(tf.evaluate(s)[0])
    table = cycles_transfer(mat).evaluate(s)[0]
    assert np.abs(linear_to_srgb(table) - users).max() <= 1 / 255
    assert ramp_window(mat) == spec.window
    last = ramps[-1].color_ramp.elements[-1]
    last.color = (1.0, 0.0, 1.0, 1.0)  # the top of the range, in the last ramp
    np.testing.assert_allclose(read_material(mat)[0].evaluate(np.float64(3.0))[0], (1, 0, 1),
                               atol=F32)
    middle = nodes["volplot.color_ramp.1"].color_ramp.elements[1]
    before = read_material(mat)[0]
    middle.color = (0.0, 1.0, 0.0, 1.0)
    edited = read_material(mat)[0]
    changed = np.abs(edited.evaluate(s)[0] - before.evaluate(s)[0]).max(axis=1) > 1e-6
    lo, hi = (float(tf.denormalize(b)) for b in (splits[0], (splits[1:] or (1.0,))[0]))
    assert changed.any() and np.all((s[changed] >= lo - 1e-6) & (s[changed] <= hi + 1e-6))


def test_recipe_nodes(empty_scene):
    obj = add_to_scene(blob(), TFS["viridis-threshold"])
    nodes = obj.data.materials[0].node_tree.nodes
    assert tuple(nodes["volplot.absorption"].inputs["Color"].default_value)[:3] == (0, 0, 0)
    assert nodes["volplot.attribute"].attribute_name == "density"
    assert obj.data.render.precision == "FULL" and obj.data.render.clipping == 0.0
    assert obj.data.render.space == "OBJECT"
    shift = np.eye(4)
    shift[:3, 3] = -compat.VOXEL_SAMPLE_OFFSET * np.asarray(obj_volume_spacing(obj))
    np.testing.assert_allclose(np.array(obj.matrix_world), shift, atol=1e-7)  # 5.x: identity
    assert obj.data.materials[0].cycles.volume_interpolation == "LINEAR"
    frames = {n.label for n in nodes if n.bl_idname == "NodeFrame"}
    assert {"1 Sample the grid", "2 Classify: transfer function"} <= frames
    assert all(n.label for n in nodes)


def test_update_in_place_and_several_volumes(empty_scene):
    a = add_to_scene(blob(), TFS["viridis-threshold"], name="a")
    b = add_to_scene(blob(16, name="other"), TFS["gray-transparent"], name="b")
    assert a.data.materials[0] != b.data.materials[0]
    again = add_to_scene(blob(), TFS["magma-log"], name="a")
    assert again == a and len(empty_scene.objects) == 2 and len(a.data.materials) == 1
    assert read_material(a.data.materials[0])[0].scale == "log"
    assert read_material(b.data.materials[0])[2] == "other"


def test_grid_file_is_reused_by_content(empty_scene, tmp_path, monkeypatch):
    monkeypatch.setenv("VOLPLOT_CACHE", str(tmp_path))
    add_to_scene(blob(), TFS["viridis-threshold"], name="a")
    add_to_scene(blob(), TFS["viridis-threshold"], name="b")
    assert len(list((tmp_path / "vdb").glob("*.vdb"))) == 2  # the full grid and a culled one
    add_to_scene(blob(20), TFS["viridis-threshold"], name="c")
    assert len(list((tmp_path / "vdb").glob("*.vdb"))) == 4
    add_to_scene(blob(20), TFS["viridis-threshold"], name="d", cull=False)
    assert len(list((tmp_path / "vdb").glob("*.vdb"))) == 4


def test_a_plot_whose_tf_hides_little_writes_one_grid(empty_scene, tmp_path, monkeypatch):
    """The default look of the paper's function culls under 1 % of the voxels: Cycles reads
    the full grid, and no culled copy is written (it would cost a second write)."""
    monkeypatch.setenv("VOLPLOT_CACHE", str(tmp_path))
    vol = volplot.Volume.from_expression("x**2 + y**2 + z**2 - x**4 - y**4 - z**4",
                                         ((-1, 1),) * 3, (32, 32, 32))
    p = volplot.plot(vol, resolution=(16, 16), empty=True)
    meta = json.loads(p.object["volplot"])
    assert meta["culled"] is None and p.object.data.filepath == meta["file"]
    assert [f.name for f in (tmp_path / "vdb").glob("*.vdb")] == [Path(meta["file"]).name]


def test_misspelt_grid_name_raises(empty_scene):
    obj = add_to_scene(blob(), TFS["viridis-threshold"])
    obj.data.materials[0].node_tree.nodes["volplot.attribute"].attribute_name = "densty"
    with pytest.raises(SceneError, match="densty"):
        check_grid_binding(obj)
    set_camera(Camera.frame(np.array([[-1.0] * 3, [1.0] * 3]), resolution=(8, 8)))
    with pytest.raises(SceneError, match="densty"):
        render("check")


def test_not_a_volplot_material(empty_scene):
    mat = bpy.data.materials.new("plain")
    with pytest.raises(SceneError, match="not a volplot material"):
        read_material(mat)


@pytest.mark.parametrize("name", sorted(PRESETS))
def test_presets_set_what_they_say(empty_scene, name):
    s = bpy.context.scene
    if name == "unbiased" and compat.VERSION < (5, 0, 0):
        with pytest.raises(RenderError, match="null-scattering"):
            apply_settings(name)
        return
    p = apply_settings(name)
    c = s.cycles
    assert s.render.engine == "CYCLES" and c.samples == p.samples
    assert not c.use_adaptive_sampling and not c.use_denoising
    assert c.sample_clamp_direct == 0 and c.sample_clamp_indirect == 0
    assert c.pixel_filter_type == p.pixel_filter and c.filter_width == pytest.approx(
        p.filter_width)
    assert getattr(c, "volume_biased", True) == p.biased
    assert c.volume_step_rate == pytest.approx(p.step_rate)
    assert s.view_settings.view_transform == "Standard" and s.view_settings.look == "None"
    assert s.view_settings.exposure == 0 and s.view_settings.gamma == 1
    assert c.film_exposure == 1.0
    assert (name == "check") == (p.filter_width < 0.1 and p.biased)
    assert (name == "unbiased") == (not p.biased)


def test_adaptive_sampling_only_when_asked(empty_scene):
    c = bpy.context.scene.cycles
    apply_settings(PRESETS["publication"].with_(adaptive_threshold=0.005))
    assert c.use_adaptive_sampling and c.adaptive_threshold == pytest.approx(0.005)
    apply_settings("publication")
    assert not c.use_adaptive_sampling


def test_threads_setting(empty_scene):
    apply_settings(PRESETS["check"].with_(threads=1))
    assert bpy.context.scene.render.threads_mode == "FIXED"
    assert bpy.context.scene.render.threads == 1


def test_gradient_ramp_reads_back_and_adds_the_grid(empty_scene):
    tf = TransferFunction.from_colormap("viridis", vmin=0, vmax=1,
                                        gradient_ramp=([0.1, 0.4, 2.0], [0.0, 0.3, 1.0]))
    obj = add_to_scene(blob(), tf)
    obj.data.grids.load()
    assert {g.name for g in obj.data.grids} == {"density", "gradient_magnitude"}
    back, _, _ = read_material(obj.data.materials[0])
    pos, val = back.gradient_ramp
    np.testing.assert_allclose(pos, [0.1, 0.4, 2.0], atol=1e-6)
    np.testing.assert_allclose(val, [0.0, 0.3, 1.0], atol=1e-6)
    check_grid_binding(obj)


def test_one_line_viridis_ramp_from_the_60th_percentile(empty_scene):
    data = np.random.default_rng(0).gamma(2.0, size=(24, 24, 24)).astype(np.float32)
    p = volplot.plot(data, cmap="viridis", opacity="linear", opacity_from="60%")
    back, _, _ = read_material(p.object.data.materials[0])
    p60 = float(np.percentile(data, 60))
    assert back.evaluate(np.float64(p60 * 0.98))[1] == 0.0
    assert back.evaluate(np.float64(back.vmax))[1] == pytest.approx(1.0, abs=1e-3)
    np.testing.assert_allclose(back.evaluate(np.float64(back.vmax))[0],
                               TransferFunction.from_colormap("viridis", vmin=0, vmax=1)
                               .evaluate(1.0)[0], atol=2e-3)


def test_clip_planes_and_box_read_back(empty_scene):
    planes = [((0.1, 0, 0), (2, 0, 0)), ((0, 0, -0.2), (0, 1, 1))]
    box = ((-0.5, -0.6, -0.7), (0.5, 0.6, 0.4))
    mat = build_material(TFS["viridis-threshold"], "density", 0.1, clip_planes=planes,
                         clip_box=box)
    back_planes, back_box = read_clips(mat)
    for (p, n), (bp, bn) in zip(planes, back_planes):
        n = np.asarray(n, float) / np.linalg.norm(n)
        np.testing.assert_allclose(bn, n, atol=1e-6)
        assert np.dot(n, bp) == pytest.approx(np.dot(n, p), abs=1e-6)  # the same plane
    np.testing.assert_allclose(back_box, box, atol=1e-6)
    assert read_clips(build_material(TFS["viridis-threshold"], "density", 0.1)) == ((), None)


def test_a_failed_plot_leaves_the_scene_as_it_was(empty_scene, monkeypatch):
    from volplot import plotting

    def fail(*args, **kwargs):
        raise SceneError("camera refused")

    kinds = ("objects", "volumes", "materials", "cameras", "lights")
    before = {k: len(getattr(bpy.data, k)) for k in kinds}
    monkeypatch.setattr(plotting, "set_camera", fail)
    with pytest.raises(SceneError, match="camera refused"):
        volplot.plot("x*y*z", shape=(8, 8, 8), mode="lit")
    assert {k: len(getattr(bpy.data, k)) for k in kinds} == before


def test_grids_named_as_blenders_own_attributes_still_render(empty_scene):
    """A grid named "v" (a velocity), "N" or "uv" rendered black: Blender reads those names
    as its own attributes. volplot writes them as NAME_grid, for the data grid and a
    colour field alike; every reserved name renders as the reference caster does."""
    from volplot.grid_names import RESERVED_GRID_NAMES

    a = blob(12).array()
    gray = TransferFunction.from_colormap("gray", vmin=0, vmax=1, opacity="linear",
                                          unit_distance=0.5)
    for name in sorted(RESERVED_GRID_NAMES):
        p = volplot.plot(volplot.Volume.from_array(a, name=name), cmap=gray,
                         resolution=(16, 16), name=f"plot {name}")
        image = p.render("check").rgba[..., :3]
        assert image.max() > 0.05, f"grid {name!r} renders black"
        assert np.sqrt(np.mean((image - p.reference()[..., :3]) ** 2)) < 1e-3, name
        assert [g.name for g in p.object.data.grids][0] == f"{name}_grid"
        bpy.data.objects.remove(p.object)
    volume = volplot.Volume.from_array(a).with_field("v", a[::-1].copy())
    tf = TransferFunction.from_colormap("coolwarm", vmin=0, vmax=1, opacity="linear",
                                        color_field="v", color_range=(0, 1), unit_distance=0.5)
    p = volplot.plot(volume, cmap=tf, resolution=(16, 16))
    back, _, _ = read_material(p.object.data.materials[0])
    assert back.color_field == "v"
    image = p.render("check").rgba[..., :3]
    assert np.sqrt(np.mean((image - p.reference()[..., :3]) ** 2)) < 1e-3
