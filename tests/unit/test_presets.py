"""Opacity presets and CT presets in Hounsfield units."""

import numpy as np
import pytest

from volplot import opacity, presets
from volplot.colorspace import linear_to_srgb
from volplot.errors import TransferFunctionError
from volplot.transfer import TransferFunction

pytestmark = pytest.mark.unit


def srgb_at(tf, hu):
    return linear_to_srgb(tf.evaluate(float(hu))[0])


def test_threshold_figure_3():
    pos, val = opacity.threshold(180, vmin=0, vmax=255)
    tf = TransferFunction.from_colormap("gray", vmin=0, vmax=255, opacity=list(zip(pos, val)))
    alpha = tf.evaluate(np.arange(256.0))[1]
    assert np.all(alpha[:180] == 0.0) and np.all(alpha[180:] == 1.0)
    pos, val = opacity.threshold(180 / 255, above=0.8, ramp=True)
    assert np.interp(179 / 255, pos, val) == 0.0
    assert np.interp(1.0, pos, val) == pytest.approx(0.8)


def test_simple_presets():
    assert opacity.linear()[1].tolist() == [0, 1]
    assert opacity.linear_r()[1].tolist() == [1, 0]
    assert opacity.PRESETS["inverse"] is opacity.linear_r
    assert opacity.flat(0.25)[1].tolist() == [0.25, 0.25]
    pos, val = opacity.sigmoid(center=0.3, width=0.05)
    assert np.interp(0.3, pos, val) == pytest.approx(0.5)
    assert val[0] < 0.01 and val[-1] > 0.99 and np.all(np.diff(val) >= 0)
    pos, val = opacity.linear(vmin=-10, vmax=30)
    assert pos.tolist() == [-10, 30]


def test_tent_and_gaussian_isolate_materials():
    pos, val = opacity.tent([0.2, 0.7], 0.1, peaks=[0.5, 1.0])
    at = lambda x: float(np.interp(x, pos, val))  # noqa: E731
    assert (at(0.2), at(0.7), at(0.45), at(0.25)) == (0.5, 1.0, 0.0, pytest.approx(0.25))
    pos, val = opacity.gaussian(300, 50, vmin=0, vmax=1000)
    assert np.interp(300, pos, val) == pytest.approx(1.0)
    assert np.interp(350, pos, val) == pytest.approx(np.exp(-0.5), abs=1e-3)
    assert np.interp(800, pos, val) < 1e-6


def test_preset_lookup_errors():
    with pytest.raises(TransferFunctionError, match="choose one of"):
        opacity.opacity_preset("linaer")
    with pytest.raises(TransferFunctionError, match="unexpected keyword"):
        opacity.opacity_preset("flat", height=2)
    with pytest.raises(TransferFunctionError, match="ct_bone"):
        presets.preset("ct_bones")


def test_ct_chest_colours_and_opacity():
    tf = presets.ct_chest()
    assert np.allclose(srgb_at(tf, 1000), [1, 1, 1])  # bone white
    assert np.allclose(srgb_at(tf, 50), presets.RED)  # soft tissue red
    red = srgb_at(tf, 50)
    assert red[0] > 0.7 and red[1] < 0.2 and red[2] < 0.2
    alpha = tf.evaluate(np.array([-1000.0, -700, -75, 50, 200, 1000]))[1]
    assert alpha.tolist() == [0.0, 0.02, 0.0, 0.05, 0.0, 0.9]
    assert tf.to_ramps().color_error.max() == 0.0  # few stops: the ramp is exact


@pytest.mark.parametrize("name, inside, outside", [
    ("ct_lung", (-900, -700, -500), (-1000, -300)),
    ("ct_fat", (-100, -75, -50), (-200, 40)),
    ("ct_soft_tissue", (20, 50, 80), (-40, 140)),
    ("ct_bone", (700, 1200, 1900), (100, 250)),
])
def test_material_presets(name, inside, outside):
    tf = presets.preset(name)
    assert np.all(tf.evaluate(np.array(inside, float))[1] > 0)
    assert np.all(tf.evaluate(np.array(outside, float))[1] == 0)
    assert tf.name == name
    if name == "ct_bone":
        assert np.allclose(srgb_at(tf, 1000), [1, 1, 1])
    if name == "ct_soft_tissue":
        assert np.allclose(srgb_at(tf, 50), presets.RED)
