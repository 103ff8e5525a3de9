"""Panel settings → TransferFunction (volplot.tf_settings)."""

import numpy as np
import pytest

from volplot import TransferFunction
from volplot import tf_settings as ts
from volplot.errors import TransferFunctionError
from volplot.look import OPACITY
from volplot.presets import preset


def test_colormap_settings_equal_from_colormap():
    s = ts.TFSettings(cmap="magma", vmin=-1.0, vmax=3.0, opacity="linear", unit_distance=2.0)
    want = TransferFunction.from_colormap("magma", -1.0, 3.0, opacity="linear",
                                          unit_distance=2.0)
    assert ts.build(s).isclose(want)
    s.opacity = "default"
    assert ts.build(s).isclose(TransferFunction.from_colormap(
        "magma", -1.0, 3.0, opacity=OPACITY, unit_distance=2.0))


def test_reverse_strength_and_thresholds():
    s = ts.TFSettings(cmap="viridis", vmin=0.0, vmax=1.0, opacity="flat", reverse=True,
                      strength=0.4)
    tf = ts.build(s)
    fwd = TransferFunction.from_colormap("viridis", 0.0, 1.0)
    assert np.allclose(tf.evaluate(1.0)[0], fwd.evaluate(0.0)[0])
    assert float(tf.evaluate(0.5)[1]) == pytest.approx(0.4)
    s.below, s.below_value = "value", 0.7
    assert float(ts.build(s).evaluate(0.69)[1]) == 0.0
    summary = {"percentiles": list(np.linspace(0.0, 1.0, 101))}
    s.below, s.below_percentile = "percentile", 25.0
    tf = ts.build(s, summary)
    assert float(tf.evaluate(0.24)[1]) == 0.0 and float(tf.evaluate(0.3)[1]) > 0


def test_preset_labels_and_refusals():
    s = ts.TFSettings(source="preset", preset="ct_bone", unit_distance=0.5)
    tf = ts.build(s)
    hu = np.linspace(-1000, 2000, 61)
    assert np.allclose(tf.evaluate(hu)[1], preset("ct_bone").evaluate(hu)[1])
    assert tf.unit_distance == 0.5
    s = ts.TFSettings(source="labels", classes=[ts.LabelClass(1, color=(1, 0, 0)),
                                                ts.LabelClass(4, visible=False)])
    assert ts.build(s).evaluate([1.0, 4.0])[1].tolist() == [1.0, 0.0]
    with pytest.raises(TransferFunctionError, match="min < max"):
        ts.build(ts.TFSettings(vmin=2.0, vmax=1.0))
    with pytest.raises(TransferFunctionError, match="percentile"):
        ts.build(ts.TFSettings(below="percentile"))
    with pytest.raises(TransferFunctionError, match="material"):
        ts.build(ts.TFSettings(source="custom"))
    with pytest.raises(TransferFunctionError, match="strength"):
        ts.build(ts.TFSettings(strength=2.0))


def test_for_plot_reads_range_classes_and_srgb_colours():
    tf = TransferFunction.labels([0, 1, 2])
    s = ts.for_plot(tf, 1.5, labels=[(0, "bg"), (1, "a"), (2, "b")])
    assert s.source == "labels" and [c.visible for c in s.classes] == [False, True, True]
    back = ts.build(s)
    assert np.allclose(back.evaluate([1.0, 2.0])[0], tf.evaluate([1.0, 2.0])[0], atol=1e-6)
    s = ts.for_plot(TransferFunction.from_colormap("gray_r", 2.0, 5.0), 3.0, "gray_r")
    assert (s.cmap, s.reverse, s.vmin, s.vmax, s.unit_distance) == ("gray", True, 2.0, 5.0, 3.0)
