"""What the transfer-function panel needs to know about a volume's values, kept small
enough to store on the object (JSON) so the panel never rereads the grid.

Statistics are over the *non-background* finite voxels (those not equal to the grid's
background value, e.g. the zeros around a skull-stripped brain), subsampled evenly to at
most :data:`MAX_SAMPLES` voxels for large grids.

>>> import numpy as np
>>> from volplot import Volume
>>> a = np.zeros((8, 8, 8), np.float32); a[2:6, 2:6, 2:6] = np.arange(64).reshape(4, 4, 4)
>>> s = summarize(Volume.from_array(a))
>>> s["min"], s["max"], len(s["percentiles"]), sum(s["counts"])
(0.0, 63.0, 101, 63)
"""

from __future__ import annotations

import json

import numpy as np

from .errors import VolplotError

#: Voxels the percentiles and histogram are computed from, at most.
MAX_SAMPLES = 4_000_000
#: Histogram bins over [min, max].
BINS = 128
#: Percentile table (0 … 100 %) kept for "robust" ranges and "transparent below p%".
PERCENTILES = np.linspace(0.0, 100.0, 101)
#: The robust range, in percentiles.
ROBUST = (1.0, 99.0)


def sample_values(volume) -> np.ndarray:
    """Every k-th voxel in C order, at most :data:`MAX_SAMPLES`, read one x-slab at a time
    (a lazy source is never read whole)."""
    size = int(np.prod(volume.shape))
    step = max(1, -(-size // MAX_SAMPLES))
    parts, plane = [], int(np.prod(volume.shape[1:]))
    for i0, slab in volume.slabs():
        start = -(i0 * plane) % step  # the first index of the slab on the global stride
        parts.append(slab.reshape(-1)[start::step].copy())
    return np.concatenate(parts)


def summarize(volume, values=None) -> dict:
    """min/max of the whole grid, the background value, and percentiles, histogram counts
    (:data:`BINS` bins over [min, max]) and label classes of the non-background values
    (``values``: the volume's sample_values, when the caller has them already)."""
    values = sample_values(volume) if values is None else values
    values = values[np.isfinite(values)]
    if values.size == 0:
        raise VolplotError(f"{volume.name!r} has no finite values to plot")
    shown = values[values != volume.background]
    if shown.size == 0:
        shown = values
    lo, hi = float(values.min()), float(values.max())
    counts, _ = np.histogram(shown, BINS, (lo, hi if hi > lo else lo + 1.0))
    out = {
        "min": lo, "max": hi, "background": float(volume.background),
        "percentiles": [float(v) for v in np.percentile(shown, PERCENTILES)],
        "counts": [int(c) for c in counts],
        "bounds": np.asarray(volume.bounds, float).tolist(),
        "units": volume.units, "labels": None,
    }
    if volume.is_labels:
        out["labels"] = [int(v) for v in np.unique(values)]
    return out


def percentile(summary: dict, p: float) -> float:
    """The ``p``-th percentile (0 … 100) of the non-background values, interpolated in the
    stored table."""
    if not 0.0 <= p <= 100.0:
        raise VolplotError(f"a percentile must be within 0 … 100, got {p}")
    return float(np.interp(p, PERCENTILES, summary["percentiles"]))


def robust_range(summary: dict) -> tuple[float, float]:
    """The 1st … 99th percentile of the non-background values (the full range when those
    coincide)."""
    lo, hi = (percentile(summary, p) for p in ROBUST)
    return (lo, hi) if hi > lo else full_range(summary)


def full_range(summary: dict) -> tuple[float, float]:
    """The grid's min … max (widened by one when the data is constant)."""
    lo, hi = summary["min"], summary["max"]
    return (lo, hi) if hi > lo else (lo, lo + 1.0)


def threshold(volume, spec, summary: dict | None = None):
    """A "transparent below" as a data value: a number is one already; a percentile
    (``"60%"`` or ``"p60"``) is taken over the *non-background* voxels (60 % of the brain,
    not of the brain and the empty box around it; ``summary``: the volume's, if made
    already). None stays None.

    >>> import numpy as np
    >>> from volplot import Volume
    >>> a = np.zeros((8, 8, 8), np.float32); a[:2] = np.arange(1, 129).reshape(2, 8, 8)
    >>> threshold(Volume.from_array(a), "50%")  # the zeros (background) are left out
    64.5
    """
    from .datastats import _percent

    if spec is None:
        return None
    pct = _percent(spec)
    if pct is None:
        return float(spec)
    if not 0.0 <= pct <= 100.0:  # checked before summarizing: that reads the whole grid
        raise VolplotError(
            f"opacity_from={spec!r}: a percentile must be within 0 … 100 ('0%' … '100%'); "
            "to give a data value instead, pass a number (opacity_from=0.3)")
    return percentile(summary or summarize(volume), pct)


def dumps(summary: dict) -> str:
    """The summary as the JSON text stored on an object."""
    return json.dumps(summary, separators=(",", ":"))


def loads(text: str) -> dict:
    """A summary back from :func:`dumps`."""
    return json.loads(text)
