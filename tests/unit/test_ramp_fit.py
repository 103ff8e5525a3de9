"""Fitting dense curves to Blender's 32-stop Color Ramp, and the RampSpec round trip."""

import numpy as np
import pytest

from volplot.colormaps import colormap_names
from volplot.colorspace import linear_to_srgb
from volplot.errors import TransferFunctionError
from volplot.ramp_fit import MAX_COLOUR_RAMPS, fit_ramp, interpolate, on_window
from volplot.transfer import TransferFunction

pytestmark = pytest.mark.unit

def test_every_bundled_colormap_fits_within_one_level_as_cycles_renders_it():
    """Every bundled colormap on chained ramps of at most 32 stops, within 1/255 of the
    user's TF in 8-bit sRGB both as fitted and as Cycles tabulates each ramp (257 samples
    over its part of the input); most need one ramp, rainbows and steep maps a few."""
    x = np.linspace(0, 1, 8193)
    ramps = []
    for name in colormap_names():
        tf = TransferFunction.from_colormap(name, vmin=0, vmax=1)
        spec = tf.to_ramps()
        cuts = [0, *spec.color_breaks, len(spec.color_positions) - 1]
        assert len(cuts) - 1 <= MAX_COLOUR_RAMPS and np.all(np.diff(cuts) <= 31), name
        assert np.all(np.diff(spec.color_positions) >= 0)
        assert np.all(np.diff(spec.color_positions[cuts]) > 0), name  # no empty ramp
        assert float(spec.color_error.max()) * 255 <= 1.0, name
        splits = on_window(spec.color_positions[list(spec.color_breaks)], spec.window)
        cycles = TransferFunction.from_ramps(spec, 0, 1).tabulated(
            window=spec.window, color_splits=tuple(splits))
        users = linear_to_srgb(tf.evaluate(x)[0])
        assert np.abs(linear_to_srgb(cycles.evaluate(x)[0]) - users).max() * 255 <= 1.0, name
        ramps.append(len(cuts) - 1)
    counts = np.bincount(ramps)
    assert counts[1] > 0.8 * len(ramps) and len(counts) > 2  # one ramp is the rule


def test_a_steep_segment_meets_cycles_table_on_a_ramp_boundary():
    """A colour jump over 1/1000 of the range between table samples: one ramp's table
    smears it over a cell (tens of levels off); a second ramp meeting at the jump's kink
    holds it within one level."""
    tf = TransferFunction([0, 0.3001, 0.3011, 1], [[0, 0, 1], [0, 0, 1], [1, 1, 0], [1, 1, 0]],
                          [0, 1], [1, 1], 0, 1)
    spec = tf.to_ramps()
    assert spec.color_breaks
    x = np.linspace(0, 1, 100001)
    users = linear_to_srgb(tf.evaluate(x)[0])
    one = tf.tabulated(window=spec.window)
    splits = on_window(spec.color_positions[list(spec.color_breaks)], spec.window)
    chained = tf.tabulated(window=spec.window, color_splits=tuple(splits))
    assert np.abs(linear_to_srgb(one.evaluate(x)[0]) - users).max() * 255 > 20
    assert np.abs(linear_to_srgb(chained.evaluate(x)[0]) - users).max() * 255 <= 1.0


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
