"""Cycles reads a culled grid (volplot.culling): same image as the full grid, and edits of
the transfer function never render from a grid culled for an older one (issue: Cycles
medium)."""

import json

import numpy as np
import pytest

import volplot
from volplot.metrics import compare
from volplot.node_tree import build_material, read_material
from volplot.plotting import Plot, plot
from volplot.scene import culling_guard
from volplot.transfer import TransferFunction

RES = (64, 64)


def paper(at=180 / 255):
    v = volplot.Volume.from_expression("x**2 + y**2 + z**2 - x**4 - y**4 - z**4",
                                       ((-1, 1),) * 3, (40, 40, 40))
    tf = TransferFunction.from_colormap("viridis", vmin=0, vmax=v.value_range[1],
                                        unit_distance=0.2,
                                        opacity=("threshold", {"at": at, "ramp": True}))
    return v, tf


def meta(obj):
    return json.loads(obj["volplot"])


def active_voxels(path):
    from volplot.vdb import openvdb_module

    grids, _ = openvdb_module().readAll(str(path))
    return grids[0].activeVoxelCount()


def test_culled_grid_renders_like_the_full_grid(empty_scene):
    vol, tf = paper()
    full = plot(vol, cmap=tf, view="iso", resolution=RES, cull=False)
    assert meta(full.object)["culled"] is None
    a = full.render("check").rgba
    p = plot(vol, cmap=tf, view="iso", resolution=RES, name="culled")
    m = meta(p.object)
    assert m["culled"][0] is None and 0 < m["culled"][1] < 180 / 255 * vol.value_range[1]
    assert p.object.data.filepath != m["file"]
    assert active_voxels(p.object.data.filepath) < 0.5 * active_voxels(m["file"])
    p.object.hide_render, full.object.hide_render = False, True
    b = p.render("check").rgba
    reference = p.reference(step=0.125 * vol.spacing[0], early_termination=1.0)
    assert compare(b, reference, ignore_alpha=True).rmse <= 1e-4
    assert compare(a, reference, ignore_alpha=True).rmse <= 1e-4
    assert compare(a, b, ignore_alpha=True).rmse <= 1e-4


def test_render_reculls_after_a_tf_change(empty_scene):
    vol, tf = paper()
    p = plot(vol, cmap=tf, view="iso", resolution=RES)
    first = p.object.data.filepath
    lower = paper(at=0.4)[1]
    build_material(lower, vol.name, 0.2, p.object.data.materials[0])  # not via add_to_scene
    result = p.render("check")
    m = meta(p.object)
    assert p.object.data.filepath not in (first, m["file"])
    assert m["culled"][1] < 0.4 * vol.value_range[1]
    checked = Plot.from_object(p.object)  # full grid from the file, TF from the material
    assert checked.tf.isclose(read_material(p.object.data.materials[0])[0])
    reference = checked.reference(step=0.125 * vol.spacing[0], early_termination=1.0)
    assert compare(result.rgba, reference, ignore_alpha=True).rmse <= 1e-4


def test_edit_that_shows_everything_falls_back_to_the_full_grid(empty_scene):
    vol, tf = paper()
    p = plot(vol, cmap=tf, view="iso", resolution=RES)
    ramp = p.object.data.materials[0].node_tree.nodes["volplot.opacity_ramp"].color_ramp
    for element in ramp.elements[1:]:  # as a person would in the shader editor; the
        element.alpha = max(element.alpha, 0.05)  # background (t = 0) stays transparent
    culling_guard(p.scene)  # the extension runs this after every material edit
    m = meta(p.object)
    assert m["culled"] is None and p.object.data.filepath == m["file"]
    c = Plot.from_object(p.object).check(tolerance=1e-4)  # steps fit for 1e-4
    assert c.rmse <= 1e-4, str(c)
    rgb = p.render("check").rgba[..., :3]
    edge = np.concatenate([rgb[0], rgb[-1], rgb[:, 0], rgb[:, -1]])
    assert rgb.max() > 0.05 and edge.max() < rgb.max()


def test_edit_that_shows_the_background_warns(empty_scene):
    vol, tf = paper()
    p = plot(vol, cmap=tf, view="iso", resolution=(16, 16))
    ramp = p.object.data.materials[0].node_tree.nodes["volplot.opacity_ramp"].color_ramp
    ramp.elements[0].alpha = 0.05  # the background value (t = 0) becomes visible
    with pytest.warns(UserWarning, match="background .* opacity 0.05"):
        p.render("check")
    with pytest.warns(UserWarning, match="skin"):  # rebuilt: the medium is clipped to the
        p = plot(vol, cmap=read_material(p.object.data.materials[0])[0], view="iso",
                 resolution=(16, 16))  # data, and plot says why
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        p.render("check")
