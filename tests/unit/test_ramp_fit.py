"""Fitting dense curves to Blender's 32-stop Color Ramp, and the RampSpec round trip."""

import numpy as np
import pytest

from volplot.colormaps import colormap_names
from volplot.colorspace import linear_to_srgb
from volplot.errors import TransferFunctionError
from volplot.ramp_fit import fit_ramp, interpolate
from volplot.transfer import TransferFunction

pytestmark = pytest.mark.unit

# Maps whose 32-stop LINEAR ramp misses 1/255 per sRGB channel, with the measured worst error
# in 8-bit steps (max over channels). They change hue quickly (rainbows, cyclic and banded maps),
# which linear-RGB interpolation between 32 stops cannot follow more closely.
EXCEPTIONS = {
    "ncar": 9.48, "nipy_spectral": 6.71, "hsv": 4.16, "yorick:rainbow": 2.94, "stern": 2.03,
    "jet": 1.9, "seasons": 1.72, "CET_C6": 1.67, "hsl": 1.61, "fusion": 1.57, "RdYeBuCy": 1.43,
    "delta": 1.43, "fire": 1.27, "CET_C1": 1.24, "emergency": 1.23, "CET_C4": 1.23,
    "wildfire": 1.23, "viola": 1.21, "gnuplot2": 1.18, "CET_R4": 1.16, "balance": 1.15,
    "rainforest": 1.11, "redshift": 1.09, "kindlmann": 1.06, "CET_CBC2": 1.06, "icefire": 1.05,
    "CET_C7": 1.01, "CET_C11": 1.01, "GreenFireBlue": 1.01,
}


def test_every_bundled_colormap_fits_32_stops():
    misses = {}
    for name in colormap_names():
        spec = TransferFunction.from_colormap(name, vmin=0, vmax=1).to_ramps()
        assert len(spec.color_positions) <= 32 and spec.color_positions[[0, -1]].tolist() == [0, 1]
        assert np.all(np.diff(spec.color_positions) >= 0)
        err = float(spec.color_error.max()) * 255
        if err > 1.0:
            misses[name] = err
    for name, err in misses.items():
        assert name in EXCEPTIONS, f"{name} misses 1/255 with 32 stops: {err:.2f}/255"
        assert err <= EXCEPTIONS[name] + 0.01
    assert set(EXCEPTIONS) == set(misses), "an exception now fits: drop it from the list"


def test_fit_is_exact_for_few_stops_and_honours_jumps():
    pos, val, err = fit_ramp([0, 0.3, 0.3, 1], [0, 0, 1, 1])
    assert pos.tolist() == [0, 0.3, 0.3, 1] and err.tolist() == [0.0]
    x = np.linspace(0, 1, 200)
    step = np.where(x < 0.5, 0.0, 1.0)
    x = np.insert(x, 100, x[100])  # a jump: both sides at the same position
    step = np.insert(step, 100, 0.0)
    pos, val, err = fit_ramp(x, step, max_stops=4)
    assert err[0] < 1e-9 and len(pos) <= 4


def test_fit_smooth_curve_and_channels():
    x = np.linspace(0, 1, 256)
    values = np.stack([x**2, np.sin(3 * x) ** 2, 1 - x], axis=1)
    pos, val, err = fit_ramp(x, values, max_stops=32)
    assert val.shape == (len(pos), 3) and len(pos) <= 32
    direct = np.abs(interpolate(pos, val, x) - values).max(axis=0)
    assert np.allclose(direct, err) and err.max() < 2e-3
    assert err[2] < 1e-9  # a straight line needs no more than its ends


def test_fit_rejects_bad_input():
    with pytest.raises(TransferFunctionError, match="non-decreasing"):
        fit_ramp([0, 1, 0.5], [0, 1, 2])
    with pytest.raises(TransferFunctionError, match="N >= 2"):
        fit_ramp([0], [1])


def test_interpolate_later_stop_wins_at_a_repeat():
    assert interpolate([0, 0.5, 0.5, 1], [0, 0, 1, 1], [0.5, 0.49, 2.0]).tolist() == [1, 0, 1]


def test_ramps_round_trip_small_tf():
    tf = TransferFunction([0, 4, 10], [[1, 0, 0], [0, 1, 0], [0, 0, 1]], [0, 2, 10],
                          [0, 0.5, 1], unit_distance=0.7, name="three")
    spec = tf.to_ramps()
    assert spec.interpolation == "LINEAR" and spec.opacity_error == 0.0
    assert np.allclose(spec.color_positions, [0, 0.4, 1]) and np.allclose(spec.colors_linear[1],
                                                                          [0, 1, 0])
    back = TransferFunction.from_ramps(spec, 0, 10, unit_distance=0.7, name="three")
    assert back.isclose(tf, atol=1e-12)


def test_ramps_round_trip_fitted_tf_log_scale():
    tf = TransferFunction.from_colormap("magma", vmin=1, vmax=1e3, scale="log", opacity="sigmoid")
    spec = tf.to_ramps()
    assert len(spec.opacity_positions) <= 32 and spec.opacity_error < 0.01
    back = TransferFunction.from_ramps(spec, 1, 1e3, scale="log")
    assert back.to_ramps().color_error.max() == 0.0  # already within the limit: copied as is
    s = np.geomspace(1, 1e3, 1000)
    diff = np.abs(linear_to_srgb(back.evaluate(s)[0]) - linear_to_srgb(tf.evaluate(s)[0]))
    assert diff.max() <= spec.color_error.max() + 1e-9 <= 1 / 255
    assert np.abs(back.evaluate(s)[1] - tf.evaluate(s)[1]).max() <= spec.opacity_error + 1e-9


def test_stops_outside_the_range_are_cut_to_0_1():
    tf = TransferFunction([-10, 10], [[0, 0, 0], [1, 1, 1]], [-10, 10], [0, 1], vmin=0, vmax=5)
    spec = tf.to_ramps()
    assert spec.color_positions.tolist() == [0.0, 1.0]
    assert np.allclose(spec.opacity_values, [0.5, 0.75])
