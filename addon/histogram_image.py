"""The transfer-function panel's picture: the data's histogram (log counts) with the value
range, the opacity curve over it and the colormap along the bottom, as an RGBA raster.

Drawn with numpy (a few hundred pixels, redrawn on every edit) from a
volplot.data_summary and the transfer function the material holds, so an edit made in
the Shader Editor shows here too.

>>> from volplot.transfer import TransferFunction
>>> summary = {"min": 0.0, "max": 1.0, "counts": [5, 1, 0, 2]}
>>> tf = TransferFunction.from_colormap("magma", vmin=0.2, vmax=0.8, opacity="linear")
>>> draw(summary, tf, (64, 40)).shape
(40, 64, 4)
"""

from __future__ import annotations

import numpy as np

#: Colours (linear RGB): panel background, bars outside and inside the range, the curve.
BACKGROUND = (0.02, 0.02, 0.02)
BAR_OUTSIDE = (0.12, 0.12, 0.12)
BAR_INSIDE = (0.45, 0.45, 0.45)
CURVE = (1.0, 0.85, 0.2)
RANGE_MARK = (0.9, 0.9, 0.9)
#: Height of the colormap strip, as a fraction of the image.
STRIP = 0.12


def axis(summary: dict, tf) -> tuple[float, float]:
    """The values the picture spans: the data's range and the TF's, whichever is wider."""
    lo, hi = min(summary["min"], tf.vmin), max(summary["max"], tf.vmax)
    return (lo, hi) if hi > lo else (lo, lo + 1.0)


def draw(summary: dict, tf, size=(256, 120)) -> np.ndarray:
    """Linear RGBA float32 (height, width, 4), row 0 at the top."""
    w, h = (int(v) for v in size)
    img = np.empty((h, w, 4), np.float32)
    img[..., :3], img[..., 3] = BACKGROUND, 1.0
    lo, hi = axis(summary, tf)
    x = lo + (np.arange(w) + 0.5) / w * (hi - lo)  # the value at each column's centre
    strip = max(2, int(round(STRIP * h)))
    plot_h = h - strip - 1

    counts = np.asarray(summary["counts"], float)
    edges = np.linspace(summary["min"], summary["max"], len(counts) + 1)
    col = np.searchsorted(edges, x, side="right") - 1
    inside_data = (col >= 0) & (col < len(counts)) & (x <= summary["max"])
    level = np.log1p(counts) / max(np.log1p(counts).max(), 1e-12)
    bar = np.where(inside_data, level[np.clip(col, 0, len(counts) - 1)], 0.0)
    rows = np.arange(plot_h)[:, None]
    filled = rows >= plot_h - np.round(bar * (plot_h - 1))[None, :]
    in_range = (x >= tf.vmin) & (x <= tf.vmax)
    colour = np.where(in_range[:, None], BAR_INSIDE, BAR_OUTSIDE)
    img[:plot_h][filled] = np.broadcast_to(np.c_[colour, np.ones(w)], (plot_h, w, 4))[filled]

    rgb, alpha = tf.evaluate(np.clip(x, tf.vmin, tf.vmax))
    img[h - strip:, :, :3] = np.asarray(rgb, float)[None, :, :]  # linear already
    for v in (tf.vmin, tf.vmax):  # range marks, full height
        c = int(np.clip(np.floor((v - lo) / (hi - lo) * w), 0, w - 1))
        img[:plot_h, c, :3] = RANGE_MARK
    _polyline(img, np.asarray(np.where(in_range, alpha, 0.0), float), plot_h)
    return img


def _polyline(img: np.ndarray, alpha: np.ndarray, plot_h: int) -> None:
    """The opacity curve (0 at the plot's bottom, 1 at its top), two pixels thick, with
    vertical runs filled so steps stay connected."""
    y = np.round((1.0 - alpha) * (plot_h - 2)).astype(int)
    for c in range(len(y)):
        a, b = sorted((y[c], y[c - 1] if c else y[c]))
        img[a:b + 2, c, :3] = CURVE
