"""Colormap lookup through cmap, sRGB ⇄ linear, categorical palettes."""

import numpy as np
import pytest

from volplot.colormaps import categorical_palette, colormap_names, get_colormap
from volplot.colorspace import linear_to_srgb, srgb_to_linear
from volplot.errors import TransferFunctionError

pytestmark = pytest.mark.unit


@pytest.mark.parametrize("name", ["viridis", "magma", "inferno", "plasma", "cividis", "turbo",
                                  "twilight", "coolwarm", "RdBu", "gray", "bone", "hot", "jet",
                                  "Greys", "Blues", "cmocean:thermal", "thermal",
                                  "colorcet:fire", "CET_L3", "flag"])
def test_names_resolve(name):
    lut = get_colormap(name)
    assert lut.shape == (256, 3) and lut.dtype == np.float64
    assert lut.min() >= 0 and lut.max() <= 1


def test_known_values_and_reversal():
    assert np.allclose(get_colormap("viridis")[0], [0.267004, 0.004874, 0.329415])
    assert np.array_equal(get_colormap("viridis_r"), get_colormap("viridis")[::-1])
    assert np.array_equal(get_colormap("cmocean:thermal_r")[0], get_colormap("thermal")[-1])
    assert get_colormap("gray")[[0, -1]].tolist() == [[0, 0, 0], [1, 1, 1]]
    lut = get_colormap("viridis")
    lut[:] = 0  # a copy: the cache is untouched
    assert get_colormap("viridis")[0, 0] > 0


def test_unknown_name_suggests_close_matches():
    with pytest.raises(TransferFunctionError, match="viridis"):
        get_colormap("virdis")
    with pytest.raises(TransferFunctionError):
        get_colormap("")


def test_names_are_continuous_and_resolvable():
    names = colormap_names()
    assert {"viridis", "magma", "coolwarm", "RdBu", "thermal", "CET_L3"} <= set(names)
    assert not any(n.split(":")[-1].rsplit("_", 1)[-1].isdigit() and
                   n.split(":")[-1].rsplit("_", 1)[0] in ("Blues", "RdBu", "Set1") for n in names)
    assert "tab10" not in names and "flag" not in names and len(names) == len(set(names))
    for n in names[::25]:
        assert get_colormap(n).shape == (256, 3)
    assert all(get_colormap(n).shape == (256, 3) for n in ["pantanal"])  # 257-sample source


def test_categorical_palette_repeats():
    p = categorical_palette(12, "tab10")
    assert p.shape == (12, 3) and np.array_equal(p[10], p[0]) and np.array_equal(p[11], p[1])
    assert np.allclose(p[0], [0.12156863, 0.46666667, 0.70588235])
    assert len({tuple(c) for c in categorical_palette(20, "tab20")}) == 20
    three = categorical_palette(3, "viridis")
    assert np.array_equal(three[[0, -1]], get_colormap("viridis", 3)[[0, -1]])
    assert np.array_equal(categorical_palette(10, "tab10_r")[0], p[9])


def test_srgb_linear_piecewise_formula():
    c = np.array([0.0, 0.04045, 0.5, 1.0])
    assert np.allclose(srgb_to_linear(c), [0, 0.04045 / 12.92, ((0.5 + 0.055) / 1.055) ** 2.4, 1])
    x = np.linspace(-0.2, 1.2, 1001)
    assert np.allclose(linear_to_srgb(srgb_to_linear(x)), x, atol=1e-12)
    assert srgb_to_linear(np.float32(0.5)).dtype == np.float32
    assert linear_to_srgb(0.0031308) == pytest.approx(0.0031308 * 12.92)
