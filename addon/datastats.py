"""Statistics of data for transfer functions: robust ranges, percentiles, cached histograms.

>>> import numpy as np
>>> data_range(np.r_[np.arange(101.0), 1e6])  # an outlier does not move the range
(1.01, 99.99)
"""

import hashlib

import numpy as np

from .errors import TransferFunctionError


def _percent(spec):
    """'60%' or 'p60' → 60.0; anything else → None."""
    if isinstance(spec, str):
        text = spec.strip().lower()
        try:
            if text.endswith("%"):
                return float(text[:-1])
            if text.startswith("p"):
                return float(text[1:])
        except ValueError:
            pass
        raise TransferFunctionError(f"{spec!r} is not a percentile; write e.g. '60%' or 'p60'")
    return None


def _finite(data, positive=False):
    a = np.asarray(data).ravel()
    a = a[np.isfinite(a)]
    a = a[a > 0] if positive else a
    if a.size == 0:
        what = "positive finite" if positive else "finite"
        raise TransferFunctionError(f"the data has no {what} values to take a range from")
    return a


def data_range(data, percentile=(1, 99), positive=False):
    """Robust (vmin, vmax): the given percentiles of the finite values (NaN ignored).

    Falls back to the finite min/max when the percentiles coincide; ``positive`` keeps only
    values > 0 (for a log scale). Constant data raises TransferFunctionError.

    >>> import numpy as np
    >>> data_range(np.r_[np.arange(101.0), 1e6])
    (1.01, 99.99)
    """
    a = _finite(data, positive)
    lo, hi = (float(v) for v in np.percentile(a, percentile))
    if not hi > lo:
        lo, hi = float(a.min()), float(a.max())
    if not hi > lo:
        raise TransferFunctionError(f"the data is constant ({lo}); give vmin and vmax")
    return lo, hi


_HIST_CACHE = {}
_HIST_CACHE_SIZE = 16


def histogram(data, bins=256, vmin=None, vmax=None, log=False):
    """Counts and edges of the finite values between vmin and vmax (default: the data range).

    ``log=True`` spaces the bins logarithmically (values ≤ 0 are left out). Results are
    memoised by a blake2b hash of the array's bytes and the arguments, and returned as
    read-only arrays shared between cache hits.

    >>> import numpy as np
    >>> counts, edges = histogram(np.arange(10.0), bins=5)
    >>> counts.tolist()
    [2, 2, 2, 2, 2]
    """
    a = np.ascontiguousarray(data)
    digest = hashlib.blake2b(a.view(np.uint8).ravel(), digest_size=16)
    digest.update(repr((a.dtype.str, a.shape)).encode())
    key = (digest.hexdigest(), int(bins), vmin, vmax, bool(log))
    if key in _HIST_CACHE:
        return _HIST_CACHE[key]
    finite = _finite(a, positive=log)
    lo = float(finite.min()) if vmin is None else float(vmin)
    hi = float(finite.max()) if vmax is None else float(vmax)
    if not hi > lo or (log and lo <= 0):
        raise TransferFunctionError(f"histogram needs 0 < vmin < vmax on log bins, vmin < vmax "
                                    f"otherwise; got {lo}, {hi}")
    edges = np.geomspace(lo, hi, bins + 1) if log else np.linspace(lo, hi, bins + 1)
    counts, _ = np.histogram(finite, edges)
    counts.flags.writeable = edges.flags.writeable = False
    if len(_HIST_CACHE) >= _HIST_CACHE_SIZE:
        _HIST_CACHE.pop(next(iter(_HIST_CACHE)))
    _HIST_CACHE[key] = result = (counts, edges)
    return result
