"""Cycles against the integral of the transfer function the user asked for (not the ramp
fitted to it): the paper's own scene, volplot's default look and a smooth scene; and the
table Cycles bakes each Color Ramp into (257 samples), on which those results rest."""

import numpy as np
import pytest

import volplot
from volplot.caster import Raycaster
from volplot.colorspace import linear_to_srgb
from volplot.metrics import save_comparison
from volplot.node_tree import colour_splits, ramp_window, read_material
from volplot.scene_camera import read_camera
from volplot.transfer import TransferFunction

PAPER = "x**2 + y**2 + z**2 - x**4 - y**4 - z**4"
FINE = 0.125  # caster step in voxels


def srgb8(linear):
    return np.round(np.clip(linear_to_srgb(np.clip(linear, 0, 1)), 0, 1) * 255).astype(int)


def users_integral(p, tf=None, step=FINE):
    """The reference caster's image of the plot's camera with the user's own TF."""
    with Raycaster(p.volume, tf or p.tf, step=step * min(p.volume.spacing)) as caster:
        return caster.render(read_camera(p.scene), early_termination=1.0)[..., :3]


def compare_8bit(cycles, integral):
    levels = np.abs(srgb8(cycles) - srgb8(integral)).max(axis=-1)
    rmse = float(np.sqrt(np.mean((cycles - integral) ** 2)))
    return rmse, int(levels.max()), float(np.mean(levels > 1))


def test_cycles_bakes_each_ramp_into_257_samples(empty_scene):
    """Values rise along x across a kink of the opacity curve that lies between table
    samples (not a threshold's onset, which volplot moves onto one): Cycles' image is the
    TF tabulated at 257 points, not at 256 (what volplot assumed before, 10/255 off)."""
    th = 180 / 255
    x = np.linspace(th - 0.01, th + 0.01, 129)
    a = np.broadcast_to(x[:, None, None], (129, 12, 12)).astype(np.float32).copy()
    tf = TransferFunction.from_colormap("viridis", vmin=0, vmax=1, unit_distance=2.0,
                                        opacity=[(0.0, 0.0), (0.5, 0.4), (th, 0.0),
                                                 (1.0, 0.4)])
    p = volplot.plot(a, cmap=tf, view="-y", projection="ORTHO", resolution=(256, 48),
                     fit="grid", cull=False)
    assert ramp_window(p.object.data.materials[0]) == (0.0, 1.0)
    cycles = p.render("check", samples=16).rgba[16:32, 40:216, :3]  # inside the slab
    back = read_material(p.object.data.materials[0])[0]
    error = {n: float(np.abs(cycles - users_integral(p, back.tabulated(n))[16:32, 40:216])
                      .max()) for n in (256, 257)}
    # measured: 6.2e-3 at 256 samples, 1.7e-3 at 257 (the rest is Cycles' step jitter)
    assert error[257] < 3e-3 and error[256] > 2.5 * error[257], error


@pytest.mark.parametrize("scene", ["paper threshold", "default look", "smooth",
                                   "smooth ncar", "smooth topo"])
def test_cycles_equals_the_integral_of_the_users_tf(empty_scene, artifacts, scene):
    """The paper's scene (96³, transparent below 180/255 of the range and linear above,
    viridis, the default three-quarter perspective view, 128²: it missed the 8-bit claim
    by 10/255 on 0.58 % of pixels), the default look on the same function, and a smooth
    Gaussian in plasma and in two maps on chained colour ramps (ncar, a rainbow; topo, a
    steep sea-level segment, whose colour changes within a fraction of a voxel: Cycles
    and the caster then march 1/8 and 1/32 voxel). Measured (bpy 5.0.1): RMSE 4.1e-5,
    1.5e-4, 2e-5, 1.1e-4 and 1.3e-4; 8-bit at most 1 level, but for ncar 2 levels on
    0.04 % of pixels (the documented claim: at most 0.1 % at 2/255). The two chained maps
    are fitted within 1/255 in sRGB, looser in linear RGB than plasma (ncar 5e-4, topo
    6e-3, plasma 6e-4), hence their RMSE."""
    render, step, worst_allowed = {}, FINE, 1
    if scene.startswith("smooth"):
        volume = volplot.Volume.from_expression("exp(-(x*x + y*y + z*z) / (2 * 0.35**2))",
                                                ((-1, 1),) * 3, (48, 48, 48))
        cmap = scene.split()[1] if " " in scene else "plasma"
        p = volplot.plot(volume, cmap=cmap, opacity="linear", clim=(0, 1),
                         resolution=(96, 96))
        assert bool(colour_splits(p.object.data.materials[0])) == (cmap != "plasma")
        bound = 1e-4
        if cmap != "plasma":
            render, step, worst_allowed = {"step_rate": 0.125, "samples": 16}, FINE / 4, 2
            bound = 2e-4
    else:
        volume = volplot.Volume.from_expression(PAPER, ((-1, 1),) * 3, (96, 96, 96))
        top = volume.value_range[1]
        options = {"opacity": [(0.0, 0.0), (top * 180 / 255, 0.0), (top, 1.0)],
                   "clim": (0, top)} if scene == "paper threshold" else {}
        p = volplot.plot(volume, resolution=(128, 128), **options)
        bound = 1e-4 if scene == "paper threshold" else 3e-4
    cycles = p.render("check", **render).rgba[..., :3]
    integral = users_integral(p, step=step)
    rmse, worst, share = compare_8bit(cycles, integral)
    if rmse > bound or worst > 1:
        save_comparison(cycles, integral, artifacts, scene.replace(" ", "_"))
    assert rmse <= bound and worst <= worst_allowed and share <= 1e-3, (rmse, worst, share)
    assert cycles.max() > 0.05  # the scene is not empty
