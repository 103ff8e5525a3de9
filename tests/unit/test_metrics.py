"""Image metrics, difference images and saved comparisons."""

import numpy as np
import pytest

from volplot.errors import VolplotError
from volplot.metrics import compare, save_comparison

pytestmark = pytest.mark.unit


def test_metrics_of_a_known_difference():
    a = np.zeros((4, 5, 4), np.float32)
    b = a.copy()
    b[..., 0] = 0.1
    b[0, 0, 2] = 0.5
    c = compare(a, b)
    np.testing.assert_allclose(c.rmse_per_channel, [0.1, 0, 0.5 / np.sqrt(20), 0], rtol=1e-6)
    np.testing.assert_allclose(c.max_abs_per_channel, [0.1, 0, 0.5, 0], rtol=1e-6)
    np.testing.assert_allclose(c.mean_abs_per_channel, [0.1, 0, 0.5 / 20, 0], rtol=1e-6)
    assert c.rmse == pytest.approx(np.sqrt((20 * 0.01 + 0.25) / 80), rel=1e-6)
    assert c.psnr == pytest.approx(-20 * np.log10(c.rmse))
    assert c.psnr_per_channel[1] == np.inf
    assert compare(a, a).psnr == np.inf
    text = str(c)
    assert "rmse" in text and "psnr" in text and text.count("\n") == 4
    assert compare(a, b, ignore_alpha=True).channels == ("r", "g", "b")


def test_difference_image_is_amplified_rgb():
    a = np.zeros((3, 3, 4))
    b = np.full((3, 3, 4), 0.01)
    d = compare(a, b).difference_image(scale=50)
    assert d.shape == (3, 3, 3) and d.dtype == np.float32
    np.testing.assert_allclose(d, 0.5, rtol=1e-6)
    assert compare(a, b).difference_image().max() == pytest.approx(1.0)
    assert compare(np.zeros((2, 2)), np.ones((2, 2))).difference_image().shape == (2, 2, 3)


def test_shape_mismatch_is_refused():
    with pytest.raises(VolplotError, match="shape"):
        compare(np.zeros((2, 2, 4)), np.zeros((3, 2, 4)))


def test_save_comparison_writes_viewable_files(tmp_path):
    a = np.random.default_rng(1).random((6, 7, 4)).astype(np.float32)
    paths = save_comparison(a, a * 0.9, tmp_path / "out", "case")
    assert [p.name.split(".")[0] for p in paths] == ["case_a", "case_b", "case_diff", "case"]
    assert all(p.exists() and p.stat().st_size > 0 for p in paths)
    assert "rmse" in paths[-1].read_text()
