"""Cycles (``check`` preset) against the numpy reference caster, scene by scene.

Bounds (issue: reference caster): RMSE ≤ 1e-4 in linear units on smooth scenes, ≤ 1e-3 on
every scene, and 8-bit PNGs within 1/255. A failing case saves both images and their
difference under out/tests/ for a person to look at.
"""

import numpy as np
import pytest
from PIL import Image

import volplot
from volplot import compat
from volplot.colorspace import linear_to_srgb
from volplot.metrics import compare, save_comparison
from volplot.node_tree import read_material
from volplot.plotting import plot
from volplot.presets import ct_chest
from volplot.transfer import TransferFunction

RES = (64, 64)
FINE = 0.125  # caster step in voxels: its own discretisation error stays far below 1e-4


def gaussian():
    v = volplot.Volume.from_expression("exp(-(x*x + y*y + z*z) / (2 * 0.3**2))",
                                       ((-1, 1),) * 3, (40, 40, 40))
    tf = TransferFunction.from_colormap("inferno", vmin=0, vmax=1, opacity=("linear",
                                        {"high": 0.6}), unit_distance=0.3)
    return v, tf, {}


def paper():
    v = volplot.Volume.from_expression("x**2 + y**2 + z**2 - x**4 - y**4 - z**4",
                                       ((-1, 1),) * 3, (48, 48, 48))
    top = v.value_range[1]
    tf = TransferFunction.from_colormap(
        "viridis", vmin=0, vmax=top, unit_distance=0.2,
        opacity=("threshold", {"at": 180 / 255, "ramp": True}))  # the paper's Figure 3
    return v, tf, {}


def slab():
    a = np.zeros((32, 32, 32), np.float32)
    a[:, :, 10:22] = 1.0  # touches the x and y borders: the border trap
    v = volplot.Volume.from_array(a, spacing=(0.05,) * 3, origin=(-0.775,) * 3)
    tf = TransferFunction.from_colormap("gray", vmin=0, vmax=1, opacity=("linear",
                                        {"high": 0.3}), unit_distance=0.1)
    return v, tf, {}


def phantom():
    """CT-like: a soft-tissue cylinder (40 HU) with two bone rods (700 HU), lying on a
    table slab (300 HU) in air (−1000 HU); a clip plane removes the table."""
    n = 48
    x, y, z = np.meshgrid(*[np.linspace(-1, 1, n)] * 3, indexing="ij")
    hu = np.full((n, n, n), -1000.0, np.float32)
    hu[(x**2 + y**2 < 0.55) & (np.abs(z) < 0.8)] = 40
    for cx in (-0.35, 0.35):
        hu[((x - cx) ** 2 + (y + 0.1) ** 2 < 0.02) & (np.abs(z) < 0.7)] = 700
    hu[(y < -0.8) & (y > -0.95)] = 300
    v = volplot.Volume.from_array(hu, spacing=(2 / (n - 1),) * 3, origin=(-1, -1, -1),
                                  units="mm", background=-1000)
    tf = ct_chest().replace(unit_distance=0.1)
    return v, tf, {"clip_planes": [((0, -0.75, 0), (0, 1, 0))]}


def corner_cube():
    """A constant cube touching index 0 on three faces (the border trap of design.md)."""
    a = np.zeros((32, 32, 32), np.float32)
    a[:16, :16, :16] = 1.0
    v = volplot.Volume.from_array(a, spacing=(0.05,) * 3, origin=(-0.775,) * 3)
    tf = TransferFunction.from_colormap("gray", vmin=0, vmax=1, opacity=("linear",
                                        {"high": 0.3}), unit_distance=0.1)
    return v, tf, {}


def gradient_tf():
    """The paper's boundary finder: opacity × a ramp over |∇f| (a 2-D transfer function)."""
    v = volplot.Volume.from_expression("exp(-(x*x + y*y + z*z) / (2 * 0.35**2))",
                                       ((-1, 1),) * 3, (40, 40, 40))
    tf = TransferFunction.from_colormap("plasma", vmin=0, vmax=1, unit_distance=0.2,
                                        opacity=("linear", {"high": 0.8}),
                                        gradient_ramp=([0.0, 0.5, 1.5], [0.0, 0.2, 1.0]))
    return v, tf, {}


SCENES = {"gaussian": (gaussian, 1e-4), "paper": (paper, 1e-4), "slab": (slab, 1e-3),
          "corner": (corner_cube, 1e-3), "phantom": (phantom, 1e-3),
          "gradient": (gradient_tf, 1e-4)}


def srgb8(linear):
    return np.round(np.clip(linear_to_srgb(np.clip(linear, 0, 1)), 0, 1) * 255).astype(int)


@pytest.mark.parametrize("projection", ["ORTHO", "PERSP"])
@pytest.mark.parametrize("name", sorted(SCENES))
def test_cycles_equals_reference(empty_scene, artifacts, name, projection):
    make, bound = SCENES[name]
    volume, tf, extra = make()
    # fit="grid": the views these bounds were measured at (the whole array box)
    p = plot(volume, cmap=tf, view="iso", projection=projection, resolution=RES, fit="grid",
             **extra)
    png = artifacts / "cycles.png"
    cycles = p.render("check", path=png, color_depth="8").rgba
    reference = p.reference(step=FINE * min(volume.spacing), early_termination=1.0)
    c = compare(cycles, reference, ignore_alpha=True)
    if c.rmse > bound:
        save_comparison(cycles, reference, artifacts, name)
    assert c.rmse <= bound, str(c)
    written = np.asarray(Image.open(png).convert("RGB"), int)
    levels = np.abs(written - srgb8(reference[..., :3]))
    # Measured limit: Cycles' narrowest pixel filter (0.01 px) still moves samples by about
    # 0.01 px, which on a steep silhouette near black (where sRGB's slope is 12.92) can
    # shift a pixel by 2 levels; everywhere else the files agree to 1/255.
    # Cycles seeds its step jitter per object (the name): over five names the hard-edged
    # phantom in perspective had 0.08–0.15 % of values at 2 levels, every other scene ≤ 0.07 %.
    new = compat.VERSION >= (5, 0, 0)  # Blender 4.3: up to 0.2 % of values at 2–3 levels
    share = (2e-3 if name == "phantom" else 1e-3) if new else 3e-3
    assert levels.max() <= (2 if new else 3) and np.mean(levels > 1) <= share
    assert cycles[..., :3].max() > 0.05  # the scene is not empty


def test_border_trap_needs_the_active_shell(empty_scene, tmp_path):
    """Without the one-voxel active shell Cycles drops the fall-off of data touching the
    array border (design.md); with it (what add_to_scene writes) the images agree."""
    volume, tf, _ = corner_cube()
    p = plot(volume, cmap=tf, view="-x", projection="ORTHO", resolution=(32, 32), fit="grid")
    reference = p.reference(step=FINE * min(volume.spacing), early_termination=1.0)
    good = compare(p.render("check").rgba, reference, ignore_alpha=True)
    bare = tmp_path / "bare.vdb"
    volume.write_vdb(bare)
    p.object.data.filepath = str(bare)
    trapped = compare(p.render("check").rgba, reference, ignore_alpha=True)
    assert good.rmse <= 1e-3, good.rmse
    if compat.VERSION >= (5, 0, 0):  # Blender 4.x pads its own volume bounds: no trap there
        assert trapped.rmse > 5e-2, trapped.rmse


def test_opaque_background_is_kept_inside_the_grid(empty_scene):
    """A background with opacity would fill Cycles' leaf margins; volplot warns and limits
    the medium to the field's support, where the caster integrates."""
    volume, tf, extra = phantom()
    volume = volplot.Volume.from_array(volume.data, spacing=volume.spacing,
                                       origin=volume.origin)  # background 0 HU: opaque
    with pytest.warns(UserWarning, match="background"):
        p = plot(volume, cmap=tf, view="iso", projection="ORTHO", resolution=(48, 48), **extra)
    reference = p.reference(step=FINE * min(volume.spacing), early_termination=1.0)
    c = compare(p.render("check").rgba, reference, ignore_alpha=True)
    assert c.rmse <= 1e-3, str(c)


def test_check_reports_agreement(empty_scene):
    volume, tf, _ = gaussian()
    p = plot(volume, cmap=tf, projection="ORTHO", resolution=(32, 32))
    fine = {"step": FINE * min(volume.spacing), "tolerance": 1e-4}
    c = p.check(background=(0.1, 0.1, 0.1), **fine)
    assert c.rmse < 1e-4 and "RMSE" in str(c).upper()
    t = p.check(background="transparent", **fine)
    assert t.rmse < 1e-4 and len(t.rmse_per_channel) == 4


def two_fields():
    """Opacity from density, colour from a second quantity (temperature)."""
    density = volplot.Volume.from_expression("exp(-(x*x + y*y + z*z) / (2 * 0.4**2))",
                                             ((-1, 1),) * 3, (36, 36, 36))
    x = np.linspace(-1, 1, 36)
    temperature = np.broadcast_to(300 + 200 * x[:, None, None], (36, 36, 36))
    volume = density.with_field("temperature", temperature)
    tf = TransferFunction.from_colormap("coolwarm", vmin=0, vmax=1, unit_distance=0.3,
                                        opacity=("linear", {"high": 0.7}),
                                        color_field="temperature", color_range=(100, 500))
    return volume, tf, {}


@pytest.mark.parametrize("projection", ["ORTHO", "PERSP"])
def test_two_field_plot_matches_reference(empty_scene, projection):
    volume, tf, _ = two_fields()
    p = plot(volume, cmap=tf, view="+z", projection=projection, resolution=RES)
    back, _, _ = read_material(p.object.data.materials[0])
    assert back.color_field == "temperature" and back.color_range == pytest.approx((100, 500))
    cycles = p.render("check").rgba
    c = compare(cycles, p.reference(step=FINE * min(volume.spacing), early_termination=1.0),
                ignore_alpha=True)
    assert c.rmse <= 1e-4, str(c)
    left, right = cycles[32, 20, :3], cycles[32, 44, :3]  # cold (blue) side, hot (red) side
    assert left[2] > left[0] and right[0] > right[2]


def test_publication_filter_matches_the_filtered_reference(empty_scene):
    """The anti-aliased preset against the caster averaged under the same pixel filter."""
    volume, tf, _ = gaussian()
    p = plot(volume, cmap=tf, projection="ORTHO", resolution=(32, 32))
    cycles = p.render("publication", samples=64).rgba
    step = 0.25 * min(volume.spacing)
    filtered = compare(cycles, p.reference(filtered=True, step=step), ignore_alpha=True)
    centres = compare(cycles, p.reference(step=step), ignore_alpha=True)
    assert filtered.rmse <= 4e-4 and centres.rmse > 4 * filtered.rmse, (filtered.rmse,
                                                                      centres.rmse)


def test_a_clip_box_through_a_dense_medium_checks_within_the_bound(empty_scene):
    """The MRI cut in half in the UI (docs/ui.md): a hard cut through an opaque medium
    converged only as the step (RMSE 2.6e-3 at ⅛-voxel steps on the 2 mm brain); clip
    surfaces are ramps a voxel wide (caster.geometry.CLIP_RAMP_VOXELS), so the check
    converges as on smooth scenes: 3e-5 here, 8.4e-4 with a hard cut."""
    z, y, x = np.mgrid[-1:1:40j, -1:1:40j, -1:1:40j]
    ball = np.clip(1.2 - np.sqrt(x**2 + 1.3 * y**2 + 0.8 * z**2), 0, 1).astype(np.float32)
    ball += 0.15 * np.sin(9 * x) * np.cos(7 * y) * (ball > 0)
    vol = volplot.Volume.from_array(ball, spacing=(2.0,) * 3, units="mm")
    lo, hi = vol.bounds
    box = (tuple(lo), (lo[0] + 0.5 * (hi[0] - lo[0]), hi[1], hi[2]))
    p = volplot.plot(vol, cmap="magma", opacity="linear", opacity_from=0.2, unit_distance=1.0,
                     resolution=(96, 64), clip_box=box)
    c = p.check(tolerance=1e-4)  # steps as fine as a check judged at 1e-4 needs
    assert c.rmse <= 2e-4, str(c)
