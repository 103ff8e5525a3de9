"""Cycles' pixel filters as weighted sub-pixel offsets, so the reference caster can render
what an anti-aliased preset renders (Cycles samples x and y independently from a 1-D table
of the filter, so the 2-D filter is the product of two 1-D ones).

>>> offsets = filter_offsets("BLACKMAN_HARRIS", 1.5, n=5)
>>> round(sum(w for _, _, w in offsets), 12)
1.0
"""

from __future__ import annotations

import numpy as np

from .errors import RenderError


def _profile(kind: str, x: np.ndarray, width: float) -> np.ndarray:
    """The 1-D filter at offsets ``x`` (pixels) for a filter ``width`` pixels wide."""
    if kind == "BOX":
        return np.ones_like(x)
    if kind == "GAUSSIAN":  # Cycles: exp(-2 x²) over a window of `width`, x in units of width/6
        return np.exp(-2.0 * (x / (width / 6.0)) ** 2)
    if kind == "BLACKMAN_HARRIS":
        p = 2.0 * np.pi * (x / width + 0.5)
        return 0.35875 - 0.48829 * np.cos(p) + 0.14128 * np.cos(2 * p) - 0.01168 * np.cos(3 * p)
    raise RenderError(f"unknown pixel filter {kind!r}; use BOX, GAUSSIAN or BLACKMAN_HARRIS")


def filter_offsets(kind: str, width: float, n: int = 7) -> list[tuple[float, float, float]]:
    """``n × n`` sub-pixel offsets (dx, dy) with normalised weights for a Cycles filter.

    Cycles forces BOX to one pixel whatever its width, and spreads Blackman–Harris over
    twice the width it is given (measured: a 1.5 px setting matches a 3 px window to RMSE
    5e-5, against 1.7e-3 for 1.5 px).
    """
    if kind == "BOX":
        width = 1.0
    elif kind == "BLACKMAN_HARRIS":
        width = 2.0 * width
    if not width > 0 or n < 1:
        raise RenderError(f"filter width must be positive and n ≥ 1, got {width}, {n}")
    x = (np.arange(n) + 0.5) / n * width - width / 2.0  # midpoints of n equal cells
    w = _profile(kind, x, width)
    w2 = np.outer(w, w)
    w2 /= w2.sum()
    return [(float(x[i]), float(x[j]), float(w2[j, i])) for j in range(n) for i in range(n)]


def downsample(image: np.ndarray, k: int, kind: str, width: float) -> np.ndarray:
    """A (k·H, k·W, C) render of pixel centres filtered down to (H, W, C) with a Cycles
    pixel filter (as :func:`filter_offsets` models it): a deterministic anti-aliasing with
    k² samples per pixel and no sampling noise. At the image's edges the filter's weights
    are renormalised over the sub-pixels inside the frame.

    >>> img = np.zeros((4, 4, 1)); img[:, 2:] = 1.0
    >>> out = downsample(img, 2, "BLACKMAN_HARRIS", 1.5)
    >>> out.shape, bool(0 < out[0, 0, 0] < out[0, 1, 0] < 1)
    ((2, 2, 1), True)
    """
    if kind == "BOX":
        width = 1.0
    elif kind == "BLACKMAN_HARRIS":
        width = 2.0 * width
    h, w = image.shape[0] // k, image.shape[1] // k

    def weights(n: int) -> np.ndarray:
        centres = (np.arange(n * k) + 0.5) / k - 0.5  # sub-pixel centres, output pixels
        x = centres[None, :] - np.arange(n)[:, None]
        m = np.where(np.abs(x) <= width / 2, _profile(kind, x, width), 0.0)
        return m / m.sum(axis=1, keepdims=True)

    wy, wx = weights(h), weights(w)
    sub = image[: h * k, : w * k].astype(np.float64)
    rows = (wy @ sub.reshape(h * k, -1)).reshape(h, w * k, -1)  # filter down the columns
    return np.einsum("ikc,lk->ilc", rows, wx, optimize=True).astype(np.float32)
