"""Opacity presets: piecewise-linear curves ``(positions, values)`` with values in [0, 1].

Each preset's parameters and returned positions are in the units of ``vmin``/``vmax``:
the default ``(0, 1)`` gives positions on the normalised axis t, data limits give data
units. A repeated position is a jump (the later value wins, as in Blender's Color Ramp).

>>> threshold(180, vmin=0, vmax=255)
(array([  0., 180., 180., 255.]), array([0., 0., 1., 1.]))
"""

import numpy as np

from .errors import TransferFunctionError

_SAMPLES = 129  # samples of the smooth presets (sigmoid, gaussian)


def _curve(p01, values, vmin, vmax):
    if not vmax > vmin:
        raise TransferFunctionError(f"opacity preset needs vmin < vmax, got {vmin}, {vmax}")
    values = np.asarray(values, dtype=np.float64)
    if not (np.all(np.isfinite(values)) and values.min() >= -1e-12
            and values.max() <= 1 + 1e-12):
        raise TransferFunctionError(
            f"opacity values must lie within 0 … 1 (an opacity is a fraction of the light "
            f"absorbed per unit distance), got {values.min():g} … {values.max():g}; for a "
            "more opaque plot shorten unit_distance instead")
    values = np.clip(values, 0.0, 1.0)  # rounding only
    return vmin + np.asarray(p01, dtype=np.float64) * (vmax - vmin), values


def _to01(value, vmin, vmax):
    return (np.asarray(value, dtype=np.float64) - vmin) / (vmax - vmin)


def linear(low=0.0, high=1.0, vmin=0.0, vmax=1.0):
    """Opacity rising linearly from ``low`` at vmin to ``high`` at vmax.

    >>> linear()[1].tolist()
    [0.0, 1.0]
    """
    return _curve([0.0, 1.0], [low, high], vmin, vmax)


def linear_r(low=0.0, high=1.0, vmin=0.0, vmax=1.0):
    """Opacity falling linearly from ``high`` at vmin to ``low`` at vmax (alias ``inverse``).

    >>> linear_r()[1].tolist()
    [1.0, 0.0]
    """
    return _curve([0.0, 1.0], [high, low], vmin, vmax)


def flat(alpha=0.5, vmin=0.0, vmax=1.0):
    """Constant opacity ``alpha``.

    >>> flat(0.2)[1].tolist()
    [0.2, 0.2]
    """
    return _curve([0.0, 1.0], [alpha, alpha], vmin, vmax)


def sigmoid(center=0.5, width=0.1, low=0.0, high=1.0, vmin=0.0, vmax=1.0):
    """Logistic step from ``low`` to ``high`` centred on ``center``; ``width`` is its scale.

    Sampled at 129 points (and exactly at the centre).

    >>> float(sigmoid(0.5)[1][64])
    0.5
    """
    c, w = _to01(center, vmin, vmax), float(width) / (vmax - vmin)
    if not w > 0:
        raise TransferFunctionError(f"sigmoid width must be positive, got {width}")
    p = np.union1d(np.linspace(0.0, 1.0, _SAMPLES), np.clip([c], 0, 1))
    return _curve(p, low + (high - low) / (1 + np.exp(-(p - c) / w)), vmin, vmax)


def threshold(at, above=1.0, ramp=False, vmin=0.0, vmax=1.0):
    """Zero below ``at``; above it ``above`` (a step) or, with ``ramp``, rising to ``above``.

    The reference paper's Figure 3 leaves values below 180 of 255 transparent:
    ``threshold(180, vmin=0, vmax=255)``.

    >>> threshold(0.5, ramp=True)[1].tolist()
    [0.0, 0.0, 1.0]
    """
    a = float(np.clip(_to01(at, vmin, vmax), 0.0, 1.0))
    if ramp:
        return _curve([0.0, a, 1.0], [0.0, 0.0, above], vmin, vmax)
    return _curve([0.0, a, a, 1.0], [0.0, 0.0, above, above], vmin, vmax)


def _bumps(centers, widths, peaks, vmin, vmax):
    c = np.atleast_1d(_to01(centers, vmin, vmax))
    w = np.broadcast_to(np.asarray(widths, dtype=np.float64) / (vmax - vmin), c.shape)
    h = np.broadcast_to(np.asarray(peaks, dtype=np.float64), c.shape)
    if not np.all(w > 0):
        raise TransferFunctionError(f"widths must be positive, got {widths}")
    return c, w, h


def tent(centers, widths, peaks=1.0, vmin=0.0, vmax=1.0):
    """Triangles of half-width ``widths`` peaking at ``peaks`` on each centre (the maximum
    where they overlap): isolates one or several materials.

    >>> tent(0.5, 0.1)[1].round(12).tolist()
    [0.0, 0.0, 1.0, 0.0, 0.0]
    """
    c, w, h = _bumps(centers, widths, peaks, vmin, vmax)
    p = np.concatenate([[0.0, 1.0], c - w, c, c + w])
    if len(c) > 1:  # overlapping tents: sample the maximum finely
        p = np.concatenate([p, np.linspace(0.0, 1.0, 2 * _SAMPLES - 1)])
    p = np.unique(np.clip(p, 0.0, 1.0))
    tri = np.clip(1 - np.abs(p[None, :] - c[:, None]) / w[:, None], 0, 1)
    tri[tri < 1e-9] = 0.0  # exact zeros at the feet, whatever the rounding of c ± w
    return _curve(p, np.max(h[:, None] * tri, 0), vmin, vmax)


def gaussian(centers, widths, peaks=1.0, vmin=0.0, vmax=1.0):
    """Gaussians (standard deviation ``widths``) peaking at ``peaks`` on each centre, the
    maximum where they overlap; sampled at 129 points plus the centres.

    >>> float(gaussian(0.5, 0.1)[1].max())
    1.0
    """
    c, w, h = _bumps(centers, widths, peaks, vmin, vmax)
    p = np.union1d(np.linspace(0.0, 1.0, _SAMPLES), np.clip(c, 0.0, 1.0))
    v = np.max(h[:, None] * np.exp(-0.5 * ((p[None, :] - c[:, None]) / w[:, None]) ** 2), 0)
    return _curve(p, v, vmin, vmax)


def power(exponent=3.0, high=1.0, vmin=0.0, vmax=1.0):
    """Opacity ``high · t^exponent``: nearly transparent low values, opaque at the top (the
    default look of ``volplot.plot``, volplot.look).

    >>> power()[1][[0, 64, -1]].round(4).tolist()
    [0.0, 0.125, 1.0]
    """
    if not exponent > 0:
        raise TransferFunctionError(f"power opacity needs exponent > 0, got {exponent!r}")
    t = np.linspace(0.0, 1.0, _SAMPLES)
    return _curve(t, high * t**exponent, vmin, vmax)


PRESETS = {
    "linear": linear,
    "power": power,
    "linear_r": linear_r,
    "inverse": linear_r,
    "flat": flat,
    "sigmoid": sigmoid,
    "threshold": threshold,
    "tent": tent,
    "gaussian": gaussian,
}


def opacity_preset(name, **params):
    """The preset ``name`` with ``params`` (positions on [0, 1] unless vmin/vmax are given).

    >>> opacity_preset("flat", alpha=0.3)[1].tolist()
    [0.3, 0.3]
    """
    if name not in PRESETS:
        raise TransferFunctionError(
            f"unknown opacity preset {name!r}; choose one of {', '.join(sorted(PRESETS))}"
        )
    try:
        return PRESETS[name](**params)
    except TypeError as exc:
        raise TransferFunctionError(f"opacity preset {name!r}: {exc}") from None
