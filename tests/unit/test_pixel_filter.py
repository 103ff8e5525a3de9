"""Cycles' pixel filters as sub-pixel offsets and weights."""

import numpy as np
import pytest

from volplot.camera import Camera
from volplot.errors import RenderError
from volplot.pixel_filter import filter_offsets


@pytest.mark.parametrize("kind", ["BOX", "GAUSSIAN", "BLACKMAN_HARRIS"])
def test_weights_are_normalised_symmetric_and_within_the_window(kind):
    offs = np.array(filter_offsets(kind, 1.5, n=6))
    assert offs[:, 2].sum() == pytest.approx(1.0)
    half = {"BOX": 0.5, "GAUSSIAN": 0.75, "BLACKMAN_HARRIS": 1.5}[kind]
    assert np.abs(offs[:, :2]).max() < half
    np.testing.assert_allclose(offs[:, 0].dot(offs[:, 2]), 0, atol=1e-12)


def test_blackman_harris_peaks_at_the_centre():
    offs = np.array(filter_offsets("BLACKMAN_HARRIS", 1.5, n=5))
    assert offs[12, 2] == offs[:, 2].max() and offs[12, 0] == offs[12, 1] == 0


def test_unknown_filter_is_refused():
    with pytest.raises(RenderError, match="pixel filter"):
        filter_offsets("MITCHELL", 1.0)


@pytest.mark.parametrize("projection", ["ORTHO", "PERSP"])
def test_subpixel_shift_moves_rays_by_whole_pixels(projection):
    cam = Camera(position=(1, 2, 6), target=(0, 0, 0), projection=projection,
                 resolution=(8, 6))
    o, d = cam.rays()
    o2, d2 = cam.subpixel(1.0, -1.0).rays()  # one right, one down
    np.testing.assert_allclose(d2[:-1, :-1], d[1:, 1:], atol=1e-12)
    np.testing.assert_allclose(o2[:-1, :-1], o[1:, 1:], atol=1e-12)
