"""Exact empty-space culling (volplot.culling): the hidden interval is really hidden, and
culled volumes render bit-identically in the reference caster (issue: Cycles medium)."""

import numpy as np
import pytest

import volplot
from volplot.camera import Camera
from volplot.caster import raycast
from volplot.culling import covers, cull, hidden_interval, interval_from_json, interval_to_json
from volplot.transfer import TransferFunction

PAPER = "x**2 + y**2 + z**2 - x**4 - y**4 - z**4"


def threshold(at=0.5, vmin=0.0, vmax=1.0, **kw):
    return TransferFunction.from_colormap("viridis", vmin=vmin, vmax=vmax, unit_distance=0.2,
                                          opacity=("threshold", {"at": at, "ramp": True}), **kw)


def alpha(tf, s):
    return tf.tabulated().evaluate(np.asarray(s, np.float64))[1]


@pytest.mark.parametrize("tf, background", [
    (threshold(), 0.0),
    (threshold(0.8), -3.0),
    (threshold(outside="transparent"), -3.0),
    (threshold(vmin=0.01, scale="log"), 0.0),  # log scale: values ≤ 0 map to t = −inf
    (TransferFunction.from_colormap("gray", vmin=0, vmax=1,
                                    opacity=[(0, 0), (0.2, 0), (0.3, 0.5), (0.6, 0), (1, 0)]), 0.0),
])
def test_interval_is_hidden_and_tight(tf, background):
    lo, hi = hidden_interval(tf, background)
    assert lo < background < hi
    inner = np.linspace(max(lo, -10.0), min(hi, 10.0), 2001)
    assert np.all(alpha(tf, inner) == 0)
    if np.isfinite(hi):  # the first visible values lie within two ramp-table cells
        step = 2.0 * tf.denormalize(1 / 255) - tf.denormalize(0) if tf.scale == "linear" else 0
        beyond = hi + (step if step else hi)
        assert alpha(tf, beyond) > 0


def test_background_that_shows_culls_nothing():
    assert hidden_interval(threshold(), 0.9) is None  # the background itself is visible
    flat = TransferFunction.from_colormap("gray", vmin=0, vmax=1, opacity="linear")
    assert hidden_interval(flat, 0.0) is None  # α > 0 right above the background
    # transparent outside the range: a background above it hides the values above vmax
    lo, hi = hidden_interval(flat.replace(outside="transparent"), 2.0)
    assert hi == np.inf and 1.0 < lo < 1.01


def scene(volume):
    return Camera.frame(volume.bounds, view="iso", projection="PERSP", resolution=(48, 40))


@pytest.mark.parametrize("case", ["paper", "transparent_outside", "gradient", "two_field",
                                  "background"])
def test_culled_volume_renders_identically(case):
    vol = volplot.Volume.from_expression(PAPER, ((-1, 1),) * 3, (40, 36, 32))
    tf = threshold(0.7)
    if case == "transparent_outside":
        tf = threshold(0.6, vmin=0.1, outside="transparent")
    elif case == "gradient":
        vol = vol.with_gradient_magnitude()
        tf = tf.replace(gradient_ramp=([0.0, 1.0, 3.0], [0.2, 0.5, 1.0]))
    elif case == "two_field":
        vol = vol.with_field("temperature", np.random.default_rng(1).random(vol.shape))
        tf = tf.replace(color_field="temperature", color_range=(0.0, 1.0))
    elif case == "background":  # a non-zero background (CT air), hidden by the TF
        vol = volplot.Volume.from_array(vol.array() - 1.0, background=-1.0)
        tf = threshold(0.7, vmin=-1.0, vmax=0.0)
    hidden = hidden_interval(tf.tabulated(), vol.background)
    culled = cull(vol, hidden)
    assert culled is not vol and culled.provenance["culled"]["voxels"] > 0.2 * vol.data.size
    changed = culled.array() != vol.array()
    assert np.all(culled.array()[changed] == vol.background)
    for name in vol.fields:  # the extra grids are culled with the same mask
        assert np.all(culled.fields[name][changed] == 0)
    cam = scene(vol)
    a = raycast(vol, tf.tabulated(), cam, step=0.5 * vol.spacing[0], early_termination=1.0)
    b = raycast(culled, tf.tabulated(), cam, step=0.5 * vol.spacing[0], early_termination=1.0)
    assert a[..., :3].max() > 0.02
    # equal up to float32 rounding (empty-space skipping takes other jumps): a culled
    # visible voxel changes pixels by far more (next test)
    np.testing.assert_allclose(b, a, rtol=1e-5, atol=1e-7)


def test_culling_a_visible_voxel_would_change_the_image():
    """The test above can fail: zeroing one voxel next to a visible one changes pixels."""
    vol = volplot.Volume.from_expression(PAPER, ((-1, 1),) * 3, (32, 32, 32))
    tf = threshold(0.7).tabulated()
    a = vol.array()
    i = np.argwhere(alpha(tf, a) > 0)[0]
    wrong = a.copy()
    wrong[tuple(i)] = 0.0
    cam = scene(vol)
    img = [raycast(v, tf, cam, step=0.5 * vol.spacing[0], early_termination=1.0)
           for v in (vol, volplot.Volume.from_array(wrong, vol.spacing, vol.origin))]
    assert np.abs(img[0] - img[1]).max() > 1e-3


def test_culling_too_few_voxels_for_a_grid_of_their_own_returns_the_volume():
    """The default look of the paper's function hides a thin layer only (under 1 %): not
    worth a second grid for Cycles (scene passes WORTH_CULLING); a threshold hides most."""
    from volplot.culling import WORTH_CULLING
    from volplot.look import default_transfer_function

    vol = volplot.Volume.from_expression(PAPER, ((-1, 1),) * 3, (32, 32, 32))
    hidden = hidden_interval(default_transfer_function(vol).tabulated(), vol.background)
    few = cull(vol, hidden)
    assert few is not vol and 0 < few.provenance["culled"]["voxels"] < 0.01 * vol.data.size
    assert cull(vol, hidden, WORTH_CULLING) is vol
    hidden = hidden_interval(threshold(0.7, vmax=0.75).tabulated(), vol.background)
    assert cull(vol, hidden, WORTH_CULLING) is not vol


def test_nothing_to_cull_returns_the_volume():
    vol = volplot.Volume.from_expression("x + 2", ((-1, 1),) * 3, (8, 8, 8))  # all visible
    assert cull(vol, hidden_interval(threshold(), 0.0)) is vol
    assert cull(vol, None) is vol
    labels = volplot.Volume.from_array(np.zeros((4, 4, 4), np.int32), labels=True)
    assert cull(labels, (-1.0, 1.0)) is labels


def test_interval_json_and_cover():
    for iv in [(-np.inf, 0.5), (0.1, np.inf), (-2.0, 3.0), None]:
        assert interval_from_json(interval_to_json(iv)) == iv
    assert covers((-np.inf, 1.0), (-np.inf, 0.5)) and not covers((0.0, 1.0), (-np.inf, 0.5))
    assert not covers(None, (0.0, 1.0)) and covers(None, None)


def test_interval_under_a_ramp_window_is_hidden_in_cycles_table():
    """With the onset moved onto a table sample (RampSpec.window) the hidden interval is
    judged on the table Cycles bakes over that window, and stays hidden there."""
    tf = threshold(180 / 255)
    window = tf.to_ramps().window
    assert window != (0.0, 1.0)
    lo, hi = hidden_interval(tf, 0.0, window)
    cycles = tf.tabulated(window=window)
    assert lo == -np.inf and 0.69 < hi < 180 / 255
    assert np.all(cycles.evaluate(np.linspace(-1, hi, 4001))[1] == 0)
