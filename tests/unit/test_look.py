"""The default look shows the colormap's top where the data has it; the old default (linear
opacity, VTK's unit distance) does not (issue: publication figures, the default look)."""

import numpy as np
import pytest

import volplot
from volplot.camera import Camera
from volplot.colormaps import get_colormap
from volplot.colorspace import linear_to_srgb
from volplot.look import default_transfer_function, visible_thickness
from volplot.transfer import TransferFunction

N = 48


def volumes():
    x, y, z = np.meshgrid(*[np.linspace(-1, 1, N)] * 3, indexing="ij")
    r = np.sqrt(x**2 + y**2 + z**2)
    ball = np.where(r < 0.8, 0.6 + 0.4 * np.sin(9 * x) * np.sin(8 * y) * np.sin(7 * z), 0)
    return {
        "gaussian": volplot.Volume.from_expression("exp(-4*(x*x + y*y + z*z))",
                                                   ((-1, 1),) * 3, (N,) * 3),
        "paper": volplot.Volume.from_expression("x**2 + y**2 + z**2 - x**4 - y**4 - z**4",
                                                ((-1, 1),) * 3, (N,) * 3),
        "mri-like": volplot.Volume.from_array(ball.astype(np.float32),
                                              spacing=(2 / (N - 1),) * 3, origin=(-1,) * 3),
    }


def top_of_colormap_shown(image) -> float:
    """The 99.5th percentile of the colormap positions of the pixels whose colour is a
    viridis colour (to 0.1 in sRGB): how far up the colormap the plot reaches."""
    cmap = get_colormap("viridis")
    srgb = np.clip(linear_to_srgb(np.clip(image[..., :3], 0, 1)), 0, 1).reshape(-1, 3)
    srgb = srgb[srgb.sum(axis=1) > 0.1]
    d = ((srgb[:, None] - cmap[None]) ** 2).sum(-1)
    on_map = d.min(axis=1) < 0.01
    t = d.argmin(axis=1) / (len(cmap) - 1)
    return float(np.percentile(t[on_map], 99.5)) if on_map.any() else 0.0


CAMERA = Camera.frame(((-1, -1, -1), (1, 1, 1)), view="figure", projection="PERSP",
                      resolution=(56, 56))


@pytest.mark.parametrize("name", ["gaussian", "paper", "mri-like"])
def test_the_default_look_reaches_the_top_of_the_colormap(name):
    volume = volumes()[name]
    image = volplot.raycast(volume, default_transfer_function(volume), CAMERA)
    assert top_of_colormap_shown(image) >= 0.85
    assert image[..., :3].max() > 0.6  # vivid, not a dim haze


def test_the_old_default_stays_in_the_middle_of_the_colormap():
    volume = volumes()["gaussian"]
    old = TransferFunction.from_colormap("viridis", data=volume.array(), opacity="linear")
    assert top_of_colormap_shown(volplot.raycast(volume, old, CAMERA)) < 0.6


def test_the_unit_distance_follows_the_data_not_the_grid():
    """Sampled twice as finely, the same data gets the same unit distance (VTK's halves)."""
    coarse = volplot.Volume.from_expression("exp(-4*(x*x + y*y + z*z))", ((-1, 1),) * 3,
                                            (24,) * 3)
    fine = volplot.Volume.from_expression("exp(-4*(x*x + y*y + z*z))", ((-1, 1),) * 3,
                                          (48,) * 3)
    a, b = default_transfer_function(coarse), default_transfer_function(fine)
    assert a.unit_distance == pytest.approx(b.unit_distance, rel=0.1)
    assert coarse.default_unit_distance == pytest.approx(2 * fine.default_unit_distance,
                                                         rel=0.1)


def test_visible_thickness_of_a_slab():
    a = np.zeros((20, 20, 20), np.float32)
    a[:, :, 5:9] = 1.0  # 4 voxels thick along z, 20 along x and y
    tf = TransferFunction.from_colormap("gray", vmin=0, vmax=1, opacity="linear")
    thickness = visible_thickness(volplot.Volume.from_array(a), tf)
    assert thickness == pytest.approx(20.0)  # the 90th percentile: the long columns
    tf_none = TransferFunction.from_colormap("gray", vmin=2, vmax=3, opacity="linear",
                                             outside="transparent")
    assert visible_thickness(volplot.Volume.from_array(a), tf_none) == pytest.approx(
        np.sqrt(3) * 19)  # nothing shows: the grid's diagonal
