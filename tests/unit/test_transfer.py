"""TransferFunction: evaluation, scales, ranges, histogram, JSON, labels."""

import json

import numpy as np
import pytest

from volplot import datastats
from volplot.colorspace import linear_to_srgb, srgb_to_linear
from volplot.datastats import data_range, histogram
from volplot.errors import TransferFunctionError
from volplot.transfer import TransferFunction
from volplot.volume import default_unit_distance

pytestmark = pytest.mark.unit


def two_stop(**kw):
    return TransferFunction([0, 10], [[1, 0, 0], [0, 0, 1]], [0, 10], [0.2, 0.6], **kw)


def test_midpoint_colour_is_blended_in_linear_rgb():
    rgb, alpha = two_stop().evaluate(5.0)
    assert np.allclose(rgb, [0.5, 0.0, 0.5])  # linear; sRGB would be 0.735
    assert np.allclose(linear_to_srgb(rgb[0]), 0.7353569830524495)
    assert alpha == pytest.approx(0.4)
    rgb, alpha = two_stop().evaluate(np.array([2.5], dtype=np.float32))
    assert rgb.dtype == alpha.dtype == np.float32
    assert np.allclose(alpha, 0.3) and np.allclose(rgb, [[0.75, 0, 0.25]])


def test_srgb_stops_are_decoded_once():
    tf = TransferFunction([0, 1], [[0.5, 0.5, 0.5]] * 2, [0, 1], [1, 1])
    assert np.allclose(tf.evaluate(0.3)[0], srgb_to_linear(0.5))


def test_extinction_formula_and_clip():
    tf = two_stop(unit_distance=2.0)
    assert tf.extinction(5.0) == pytest.approx(-np.log(1 - 0.4) / 2.0)
    assert tf.extinction(5.0, unit_distance=4.0) == pytest.approx(-np.log(0.6) / 4.0)
    opaque = TransferFunction([0, 1], [[1, 1, 1]] * 2, [0, 1], [1, 1], unit_distance=1.0)
    assert opaque.extinction(0.5) == pytest.approx(-np.log(1e-6))
    with pytest.raises(TransferFunctionError, match="unit_distance"):
        two_stop().extinction(1.0)


def test_outside_clamp_and_transparent():
    s = np.array([-5.0, 15.0, np.nan])
    rgb, alpha = two_stop().evaluate(s)
    assert alpha[:2].tolist() == [0.2, 0.6] and np.allclose(rgb[0], [1, 0, 0])
    assert alpha[2] == 0 and np.all(rgb[2] == 0)
    assert two_stop(outside="transparent").evaluate(s)[1].tolist() == [0, 0, 0]
    assert two_stop(outside="transparent").evaluate(10.0)[1] == pytest.approx(0.6)


def test_log_scale():
    tf = TransferFunction.from_colormap("gray", vmin=1, vmax=1000, scale="log")
    assert np.allclose(tf.normalize([1, 10, 100, 1000]), [0, 1 / 3, 2 / 3, 1])
    assert tf.evaluate(10.0)[1] == pytest.approx(1 / 3)
    # Values <= 0 are below the range: t = -inf, the low end (clamp) or transparent.
    assert tf.normalize(0.0) == -np.inf and tf.normalize(-3.0) == -np.inf
    assert tf.evaluate(np.array([0.0, -1.0]))[1].tolist() == [0.0, 0.0]
    with pytest.raises(TransferFunctionError, match="symlog"):
        TransferFunction.from_colormap("gray", vmin=0, vmax=10, scale="log")
    with pytest.raises(TransferFunctionError, match="positive"):
        TransferFunction.from_colormap("gray", data=-np.ones(10), scale="log")
    auto = TransferFunction.from_colormap("gray", data=np.r_[-5.0, 0.0, np.geomspace(1, 1e4, 99)],
                                          scale="log", percentile=(0, 100))
    assert (auto.vmin, auto.vmax) == (1.0, pytest.approx(1e4))


def test_symlog_scale():
    tf = TransferFunction.from_colormap("gray", vmin=-99, vmax=99, scale="symlog", linthresh=1)
    expected = 0.5 + 0.5 * np.log10(1 + 9) / np.log10(100)
    assert tf.normalize(9.0) == pytest.approx(expected)
    assert tf.normalize(0.0) == pytest.approx(0.5)
    assert np.allclose(tf.denormalize(tf.normalize([-50, -0.5, 3, 99])), [-50, -0.5, 3, 99])


def test_percentile_range_ignores_outlier_and_nan():
    rng = np.random.default_rng(0)
    a = rng.normal(size=10_000)
    with_outlier = np.r_[a, 1e6, np.nan]
    assert data_range(with_outlier) == pytest.approx(data_range(a), abs=0.01)
    tf = TransferFunction.auto(with_outlier)
    assert tf.vmax < 3.0
    with pytest.raises(TransferFunctionError, match="constant"):
        data_range(np.full(10, 3.0))


def test_opacity_from_percentile_one_liner():
    a = np.random.default_rng(1).random((20, 20, 20))
    tf = TransferFunction.from_colormap("viridis", data=a, opacity="linear", opacity_from="60%")
    p60 = np.percentile(a, 60)
    assert tf.evaluate(p60 - 1e-3)[1] == 0.0 and tf.evaluate(tf.vmax)[1] == pytest.approx(1.0)
    mid = (p60 + tf.vmax) / 2
    assert tf.evaluate(mid)[1] == pytest.approx(0.5, abs=1e-6)
    assert tf.isclose(TransferFunction.from_colormap("viridis", data=a, opacity_from="p60"))
    with pytest.raises(TransferFunctionError, match="needs data"):
        TransferFunction.from_colormap("viridis", vmin=0, vmax=1, opacity_from="60%")


def test_opacity_specs():
    pairs = TransferFunction.from_colormap("gray", vmin=0, vmax=10, opacity=[(0, 0), (5, 1)])
    assert pairs.evaluate(2.5)[1] == pytest.approx(0.5) and pairs.evaluate(9)[1] == 1
    evenly = TransferFunction.from_colormap("gray", vmin=0, vmax=10, opacity=[0, 1, 0])
    assert evenly.evaluate(5.0)[1] == pytest.approx(1.0)
    assert TransferFunction.from_colormap("gray", vmin=0, vmax=1, opacity=0.3).evaluate(0.7)[1] \
        == pytest.approx(0.3)
    tent = TransferFunction.from_colormap("gray", vmin=0, vmax=1,
                                          opacity=("tent", {"centers": 0.5, "widths": 0.1}))
    assert tent.evaluate([0.3, 0.5])[1].tolist() == [0.0, 1.0]
    with pytest.raises(TransferFunctionError, match="preset"):
        TransferFunction.from_colormap("gray", vmin=0, vmax=1, opacity="nope")


def test_auto_opacity_rule():
    rng = np.random.default_rng(2)
    background = rng.normal(0.1, 0.01, 50_000)  # the dominant mode
    feature = rng.uniform(0.2, 1.0, 5_000)
    tf = TransferFunction.auto(np.r_[background, feature])
    counts, edges = histogram(np.r_[background, feature], 256, tf.vmin, tf.vmax)
    start = edges[np.argmax(counts) + 1]
    assert tf.evaluate([0.1, start])[1].tolist() == [0.0, 0.0]
    assert tf.evaluate(tf.vmax)[1] == pytest.approx(1.0)
    assert tf.evaluate((start + tf.vmax) / 2)[1] == pytest.approx(0.5)


def test_histogram_cache_hit():
    a = np.random.default_rng(3).random(1000)
    first = histogram(a, bins=16)
    assert histogram(a.copy(), bins=16) is first  # keyed by content, not id
    assert histogram(a, bins=8) is not first
    assert first[0].sum() == 1000 and not first[0].flags.writeable
    b = a.copy()
    b[0] = 0.5
    assert histogram(b, bins=16) is not first
    assert len(datastats._HIST_CACHE) <= datastats._HIST_CACHE_SIZE


def test_json_round_trip_string_and_file(tmp_path):
    tf = TransferFunction.from_colormap("magma", vmin=-2, vmax=5, opacity="sigmoid",
                                        unit_distance=0.5, scale="symlog", linthresh=0.1,
                                        outside="transparent", gradient_ramp=([0, 1], [0, 1]),
                                        color_field="temperature")
    assert TransferFunction.from_json(tf.to_json()) == tf
    path = tmp_path / "tf.json"
    tf.to_json(path)
    assert TransferFunction.from_json(path) == tf
    assert TransferFunction.from_json(str(path)) == tf
    assert [p.name for p in tmp_path.iterdir()] == ["tf.json"]  # no temp file left behind


@pytest.mark.parametrize("text, match", [
    ("{not json", "not valid JSON"),
    ('{"schema": "other"}', "not a volplot transfer function"),
    ('{"schema": "volplot.transfer_function", "version": 99}', "version 99"),
    ('{"schema": "volplot.transfer_function", "version": 1}', "lacks"),
])
def test_bad_json(text, match):
    with pytest.raises(TransferFunctionError, match=match):
        TransferFunction.from_json(text)


def test_bad_values_in_json(tmp_path):
    d = two_stop().to_dict()
    d["opacity"]["values"] = [0.2, 7.0]
    with pytest.raises(TransferFunctionError, match=r"\[0, 1\]"):
        TransferFunction.from_json(json.dumps(d))
    d = two_stop().to_dict()
    d["color"]["positions"] = [10, 0]
    with pytest.raises(TransferFunctionError, match="ascending"):
        TransferFunction.from_dict(d)
    with pytest.raises(TransferFunctionError, match="cannot read"):
        TransferFunction.from_json(tmp_path / "missing.json")


def test_equality_and_isclose():
    tf = two_stop()
    assert tf == two_stop() and tf != two_stop(outside="transparent")
    nudged = tf.replace(colors=tf.colors + 1e-12 * (tf.colors < 1))
    assert tf != nudged and tf.isclose(nudged, atol=1e-9)


def test_assignment_revalidates():
    tf = two_stop()
    tf.unit_distance = 2.0
    assert tf.extinction(5.0) == pytest.approx(-np.log(0.6) / 2.0)
    tf.vmax = 20.0
    assert tf.normalize(10.0) == pytest.approx(0.5)
    with pytest.raises(TransferFunctionError, match="positive"):
        tf.unit_distance = -1.0
    assert tf.unit_distance == 2.0
    with pytest.raises(ValueError):
        tf.colors[0, 0] = 0.5  # read-only


def test_lut():
    values, rgb, alpha = two_stop().lut(11)
    assert np.allclose(values, np.arange(11)) and rgb.shape == (11, 3)
    assert np.allclose(alpha, np.linspace(0.2, 0.6, 11))


def test_labels_mode():
    tf = TransferFunction.labels([0, 1, 2, 5], palette="tab10", hidden=(0,))
    palette = [[0.12156863, 0.46666667, 0.70588235], [1.0, 0.49803922, 0.05490196],
               [0.17254902, 0.62745098, 0.17254902], [0.83921569, 0.15294118, 0.15658824]]
    rgb, alpha = tf.evaluate(np.array([0, 1, 2, 5, 1.4, 3.4, 3.6]))
    assert alpha.tolist() == [0, 1, 1, 1, 1, 1, 1]
    assert np.allclose(linear_to_srgb(rgb[:4]), palette, atol=1e-3)
    assert np.array_equal(rgb[4], rgb[1]) and np.array_equal(rgb[5], rgb[2])  # nearest class
    assert np.array_equal(rgb[6], rgb[3])
    spec = tf.to_ramps()
    assert spec.interpolation == "CONSTANT" and float(spec.color_error.max()) == 0.0
    assert TransferFunction.from_ramps(spec, tf.vmin, tf.vmax, name="labels").isclose(tf)
    assert len(TransferFunction.labels(40, palette="tab20").colors) == 40


def test_default_unit_distance():
    assert default_unit_distance((11, 21, 31), (1, 1, 1)) == pytest.approx(
        np.linalg.norm([10, 20, 30]) / 20)
    assert default_unit_distance((3, 3, 3), 2.0) == pytest.approx(np.sqrt(3) * 4 / 2)


def test_validation_messages():
    with pytest.raises(TransferFunctionError, match="vmin < vmax"):
        two_stop(vmin=3, vmax=3)
    with pytest.raises(TransferFunctionError, match="scale"):
        two_stop(scale="cubic")
    with pytest.raises(TransferFunctionError, match="unknown colormap"):
        TransferFunction.from_colormap("viridiss", vmin=0, vmax=1)
    with pytest.raises(TransferFunctionError, match="vmin and vmax"):
        TransferFunction.from_colormap("viridis")


def test_two_field_colour_spans_its_own_range():
    tf = TransferFunction.from_colormap("gray", vmin=0, vmax=1, opacity="linear",
                                        color_field="temperature", color_range=(100, 500))
    rgb, alpha = tf.evaluate(np.array([300.0]))  # colour from temperature 300: mid-grey
    assert rgb[0] == pytest.approx(srgb_to_linear(np.full(3, 0.5)), abs=2e-3)
    assert alpha[0] == 1.0  # opacity clamps: 300 is above the density range
    back = TransferFunction.from_json(tf.to_json())
    assert back == tf and back.color_range == (100.0, 500.0)
    assert len(tf.tabulated().color_positions) == 257
    assert tf.tabulated().color_positions[-1] == 500.0
    with pytest.raises(TransferFunctionError, match="color_range"):
        TransferFunction.from_colormap("gray", vmin=0, vmax=1, color_range=(0, 1))
    with pytest.raises(TransferFunctionError, match="low < high"):
        TransferFunction.from_colormap("gray", vmin=0, vmax=1, color_field="t",
                                       color_range=(5, 5))


SHOWN_TFS = [
    TransferFunction.from_colormap("gray", vmin=0, vmax=1, opacity="linear"),
    TransferFunction.from_colormap("viridis", vmin=-1, vmax=2, opacity=("power", {"exponent": 3})),
    TransferFunction.from_colormap("magma", vmin=0.01, vmax=10, scale="log", opacity="sigmoid"),
    TransferFunction.from_colormap("coolwarm", vmin=-10, vmax=10, scale="symlog",
                                   opacity=[(-10, 0.5), (0, 0), (10, 1)]),
    TransferFunction.from_colormap("gray", vmin=0.2, vmax=0.8, outside="transparent",
                                   opacity="linear"),
    TransferFunction.from_colormap("gray", vmin=0, vmax=1,
                                   opacity=[(0, 0), (0.2, 0), (0.3, 0.5), (0.6, 0), (1, 0)]),
]


@pytest.mark.parametrize("tf", SHOWN_TFS, ids=lambda tf: f"{tf.scale}-{tf.outside}")
def test_shows_is_evaluate_against_a_threshold(tf):
    """tf.shows (interval tests, what framing and the default look run over every voxel)
    gives what evaluating the curve does, on values in and far outside the range."""
    rng = np.random.default_rng(0)
    v = np.concatenate([rng.uniform(-20, 20, 20000), rng.uniform(-1, 2, 20000),
                        [-np.inf, np.inf, 0.0, tf.vmin, tf.vmax]]).astype(np.float32)
    for c in (1e-4, 0.01, 0.3, 0.99):
        assert np.array_equal(tf.shows(v, c), tf.evaluate(v)[1] >= c), c


def test_threshold_onset_lands_on_a_table_sample():
    """The paper's threshold (0 below 180/255, rising after) is kept as a stop, and the
    ramp window puts it on one of the 257 samples Cycles bakes: the tabulated TF is then
    exactly 0 below the threshold and rises right after it."""
    tf = TransferFunction.from_colormap("viridis", vmin=0, vmax=1,
                                        opacity=("threshold", {"at": 180 / 255, "ramp": True}))
    spec = tf.to_ramps()
    u0, u1 = spec.window
    assert 0 < u0 < 1 / 255 and u1 == 1.0
    kink = (u0 + 180 / 255 * (u1 - u0)) * 256
    assert kink == pytest.approx(round(kink), abs=1e-9)
    assert 180 / 255 in spec.opacity_positions.tolist()
    cycles = tf.tabulated(window=spec.window)
    below = np.linspace(0, 180 / 255 - 1e-9, 1000)
    assert np.all(cycles.evaluate(below)[1] == 0)
    assert cycles.evaluate(np.float64(180 / 255 + 2e-3))[1] > 0
    plain = tf.tabulated()  # without the window the table spreads the onset below it
    assert plain.evaluate(np.float64(180 / 255 - 1e-3))[1] > 0


def test_dense_opacity_is_fitted_as_voxel_opacity():
    """The default look's t³ (129 stops) in 32 stops: fitted in α its top ended 2e-4 low,
    which is σ 40 % low where the voxel is dense; fitted as one voxel's opacity it ends
    exactly and no voxel's opacity is off by more than 1e-4."""
    from volplot.ramp_fit import interpolate
    from volplot.transfer import ALPHA_MAX

    tf = TransferFunction.from_colormap("viridis", vmin=0, vmax=1,
                                        opacity=("power", {"exponent": 3.0}))
    k = 0.04  # voxel size / unit distance
    spec = tf.to_ramps(voxel_depth=k)
    t = np.linspace(0, 1, 20001)

    def voxel(a):
        return -np.expm1(k * np.log1p(-np.clip(a, 0, ALPHA_MAX)))

    fitted = interpolate(spec.opacity_positions, spec.opacity_values, t)
    assert len(spec.opacity_positions) <= 32 and spec.opacity_values[-1] == 1.0
    assert np.abs(voxel(fitted) - voxel(tf.evaluate(t)[1])).max() < 1e-4
    with pytest.raises(TransferFunctionError, match="voxel_depth"):
        tf.to_ramps(voxel_depth=0)
