"""sRGB ⇄ linear RGB, the IEC 61966-2-1 piecewise transfer: the one place colours are converted.

Colormaps are written in sRGB; Blender's Color Ramp stores and blends linear RGB. Both
functions work elementwise on any array shape and keep float32 input float32. Values outside
[0, 1] are mapped with the same formula mirrored at zero (``f(-c) = -f(c)``), so the two
functions stay exact inverses.

>>> round(float(srgb_to_linear(0.5)), 6)
0.214041
>>> round(float(linear_to_srgb(srgb_to_linear(0.5))), 12)
0.5
"""

import numpy as np

_SRGB_KNEE = 0.04045  # sRGB value where the linear segment meets the power curve
_LINEAR_KNEE = 0.0031308  # the same point in linear units (0.04045 / 12.92)


def _float_array(x):
    a = np.asarray(x)
    return a if a.dtype in (np.float32, np.float64) else a.astype(np.float64)


def srgb_to_linear(c):
    """Decode sRGB values in [0, 1] to linear RGB.

    >>> srgb_to_linear([0.0, 1.0]).tolist()
    [0.0, 1.0]
    """
    c = _float_array(c)
    a = np.abs(c)
    out = np.where(a <= _SRGB_KNEE, a / 12.92, ((a + 0.055) / 1.055) ** 2.4)
    return (np.sign(c) * out).astype(c.dtype, copy=False)


def linear_to_srgb(lin):
    """Encode linear RGB values in [0, 1] as sRGB.

    >>> round(float(linear_to_srgb(0.214041)), 4)
    0.5
    """
    lin = _float_array(lin)
    a = np.abs(lin)
    out = np.where(a <= _LINEAR_KNEE, a * 12.92, 1.055 * a ** (1 / 2.4) - 0.055)
    return (np.sign(lin) * out).astype(lin.dtype, copy=False)


def error_units(linear_tolerance: float, srgb_tolerance: float = 1 / 255):
    """A map of linear values in which one unit is the tighter of the two tolerances: the
    sRGB error over ``srgb_tolerance`` where sRGB is steeper (dark colours), the linear
    error over ``linear_tolerance`` above. A ramp fit minimax in it meets both tolerances
    when its worst error is ≤ 1.

    >>> m = error_units(1e-3)  # 0.001 linear near white, 1e-4 near black = 12.92e-4 sRGB
    >>> round(float(m(0.9) - m(0.899)), 6), round(float(m(0.0011) - m(0.001)), 3)
    (1.0, 0.329)
    """
    # sRGB's slope above its linear toe is 1.055/2.4 · x^(1/2.4 − 1); where it is the
    # larger term, x is below the crossover xc.
    xc = max((srgb_tolerance / linear_tolerance / (1.055 / 2.4)) ** (-2.4 / 1.4), _LINEAR_KNEE)
    sc = float(linear_to_srgb(np.float64(xc)))

    def metric(v):
        v = np.asarray(v, np.float64)
        return np.where(v <= xc, linear_to_srgb(np.minimum(v, xc)) / srgb_tolerance,
                        sc / srgb_tolerance + (v - xc) / linear_tolerance)

    return metric
