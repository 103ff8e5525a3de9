"""The panels' pictures: histogram with the TF (volplot.histogram_image), colormap swatches
and the check's side-by-side image."""

import numpy as np
import pytest

from volplot import TransferFunction
from volplot.check_image import GAP, side_by_side
from volplot.colormaps import get_colormap, swatch
from volplot.colorspace import srgb_to_linear
from volplot.histogram_image import BAR_INSIDE, BAR_OUTSIDE, CURVE, draw


def test_histogram_bars_follow_the_counts_and_the_range():
    summary = {"min": 0.0, "max": 1.0, "counts": [1, 0, 100, 10]}
    tf = TransferFunction.from_colormap("gray", 0.5, 1.0, opacity=1.0)
    img = draw(summary, tf, (80, 60))
    plot = img[:50]  # above the strip
    heights = [(np.abs(plot[:, c, :3] - BAR_INSIDE).max(axis=1) < 1e-6).sum()
               + (np.abs(plot[:, c, :3] - BAR_OUTSIDE).max(axis=1) < 1e-6).sum()
               for c in (10, 30, 50, 70)]
    assert heights[2] > heights[3] > heights[0] > 0 == heights[1]
    col = plot[:, 50, :3]  # inside the range: bars are the light grey
    assert (np.abs(col - BAR_INSIDE).max(axis=1) < 1e-6).any()
    assert not (np.abs(plot[:, 10, :3] - BAR_INSIDE).max(axis=1) < 1e-6).any()
    # flat opacity 1: the curve runs along the top inside the range
    assert np.allclose(plot[0, 60, :3], CURVE)


def test_histogram_strip_shows_the_colormap():
    summary = {"min": 0.0, "max": 1.0, "counts": [1, 1]}
    tf = TransferFunction.from_colormap("magma", 0.0, 1.0)
    img = draw(summary, tf, (64, 40))
    for col in (0, 20, 63):  # each column shows the colour at its centre's value
        assert np.allclose(img[-1, col, :3], tf.evaluate((col + 0.5) / 64)[0], atol=1e-6)


def test_swatch_is_the_colormap_in_linear_rgb():
    img = swatch("viridis", (32, 4))
    assert img.shape == (4, 32, 4)
    assert np.allclose(img[2, -1, :3], srgb_to_linear(get_colormap("viridis", 32)[-1]))


def test_check_image_panels_and_difference():
    a = np.zeros((5, 7, 4), np.float32)
    b = a.copy()
    a[1, 2, :3] = 0.5
    b[1, 2, :3] = 0.49
    out = side_by_side(a, b, gain=10)
    assert out.shape == (5, 21 + 2 * GAP, 4)
    assert out[1, 2, 0] == 0.5 and out[1, 7 + GAP + 2, 0] == pytest.approx(0.49)
    assert out[1, 2 * (7 + GAP) + 2, 0] == pytest.approx(0.1, abs=1e-5)
    with pytest.raises(ValueError, match="differ"):
        side_by_side(a, b[:4])
