"""Exact empty-space culling of the grid Cycles reads.

Cycles' biased ray marching walks every active leaf (8³ voxels) of the grid; a voxel the
transfer function can never show still costs steps. A value interval ``[lo, hi]`` that the
TF maps to zero opacity and that holds the grid background is *hidden*: any trilinear blend
of values in it stays in it, so σ = 0 there. A voxel whose whole 3×3×3 neighbourhood is
hidden touches only cells that are entirely hidden, so setting it to the background (which
makes whole leaves inactive, and Cycles then skips them) changes no sample anywhere: the
image is the same, only cheaper (about 2× for the paper's function).

The culled grid is tied to the TF it was culled for; ``scene.refresh_culling`` falls back to
the full grid when an edit of the ramps shows values inside the interval again.

>>> import numpy as np
>>> from volplot.transfer import TransferFunction
>>> tf = TransferFunction.from_colormap("gray", vmin=0, vmax=1,
...                                     opacity=("threshold", {"at": 0.5}))
>>> lo, hi = hidden_interval(tf, background=0.0)
>>> lo, round(hi, 3)
(-inf, 0.496)
"""

from __future__ import annotations

import numpy as np

from .ramp_fit import CYCLES_RAMP_TABLE as _TABLE
from .volume import Volume

# Culling keeps one cell of Cycles' ramp table away from the first visible value, whatever
# the lookup's rounding.
#: Points per table cell at which the zero set is also checked (narrow stops between samples).
_FINE = 16
#: Volumes with extra fields above this many voxels are not culled (their fields are culled
#: whole, with a whole mask); the primary grid alone is culled slab by slab at any size.
MAX_VOXELS = 512**3
#: Float32 bytes of the x-steps in which the culled voxels are counted (and masked whole).
STEP_BYTES = 16 * 2**20
#: The share of the voxels culling must set to the background for a plot to write the
#: culled grid: Cycles saves at most the leaves culling empties, and the second grid costs
#: about one more OpenVDB write (the default look of the paper's function culls 0.3 %).
WORTH_CULLING = 1 / 8


def hidden_interval(tf, background: float, window=(0.0, 1.0)) -> tuple[float, float] | None:
    """The widest data interval around ``background`` that ``tf`` shows with zero opacity
    (ends may be ±inf), shrunk by one ramp-table cell; None when the background is visible
    (culling then keeps every voxel). ``window``: where t ∈ [0, 1] lies on the ramps'
    input (RampSpec.window), which Cycles' table samples evenly."""
    u0, u1 = (float(w) for w in window)
    n = (_TABLE - 1) * _FINE + 1
    u = np.linspace(0.0, 1.0, n)  # the ramps' input, as Cycles' table samples it
    t = (u - u0) / (u1 - u0)
    zero = tf._evaluate_t(np.clip(t, 0.0, 1.0))[1] == 0.0
    table = zero[::_FINE]  # Cycles' table, interpolated: zero only between zero samples
    j = np.arange(n) // _FINE
    zero &= table[j] & (table[np.minimum(j + 1, _TABLE - 1)] | (np.arange(n) % _FINE == 0))
    below = tf.outside == "transparent" or zero[0]  # what t < 0 evaluates to
    above = tf.outside == "transparent" or zero[-1]
    tb = float(tf.normalize(np.float64(background)))
    if not np.isfinite(tb):  # log scale, background ≤ 0: t = −inf
        tb = -np.inf
    if tb < 0 or tb > 1:
        if not (below if tb < 0 else above):
            return None
        k = 0 if tb < 0 else n - 1
    else:
        k = int(round((u0 + tb * (u1 - u0)) * (n - 1)))
        if not zero[k]:
            return None
    lo_k, hi_k = k, k
    while lo_k > 0 and zero[lo_k - 1]:
        lo_k -= 1
    while hi_k < n - 1 and zero[hi_k + 1]:
        hi_k += 1
    cell = 1.0 / (_TABLE - 1) / (u1 - u0)  # one table cell, in t
    if tb < 0 and not zero[0]:  # only the region below the range is hidden
        lo_t, hi_t = -np.inf, -cell
    elif tb > 1 and not zero[-1]:
        lo_t, hi_t = 1.0 + cell, np.inf
    else:
        lo_t = -np.inf if lo_k == 0 and below else t[lo_k] + cell
        hi_t = np.inf if hi_k == n - 1 and above else t[hi_k] - cell
    if not ((lo_t < tb or lo_t == tb == -np.inf) and (tb < hi_t or tb == hi_t == np.inf)):
        return None
    lo = -np.inf if lo_t == -np.inf else float(tf.denormalize(lo_t))
    hi = np.inf if hi_t == np.inf else float(tf.denormalize(hi_t))
    return lo, hi


def cull(volume: Volume, interval, min_fraction: float = 0.0) -> Volume:
    """The volume with every voxel whose 3×3×3 neighbourhood lies in ``interval`` set to the
    background (extra fields to theirs, 0); the volume itself when nothing would change, or
    fewer than ``min_fraction`` of its voxels (scene: WORTH_CULLING).
    The culled values are computed slab by slab whenever they are read (``CulledArray``):
    a culled copy of a large grid is never held whole beside the original (extra fields,
    read as arrays by the caster, are culled whole)."""
    if interval is None or volume.is_labels or (volume.fields
                                                 and np.prod(volume.shape) > MAX_VOXELS):
        return volume
    data = CulledArray(volume.data, volume.shape, interval, volume.background)
    culled = data.count()
    if not culled or culled < min_fraction * np.prod(volume.shape, dtype=np.float64):
        return volume
    hidden = data.hidden() if volume.fields else None
    fields = {k: np.where(hidden, np.zeros((), np.asarray(v).dtype), v)
              for k, v in volume.fields.items()}
    lo, hi = interval
    provenance = dict(volume.provenance, culled={
        "hidden_interval": [_json_float(lo), _json_float(hi)], "voxels": culled})
    return Volume(data, volume.spacing, volume.origin, volume.name, volume.units,
                  volume.value_range, provenance, fields, background=volume.background)


class CulledArray:
    """``data`` with every voxel whose 3×3×3 neighbourhood lies in ``interval`` set to
    ``fill``, read as x-slabs (``a[i0:i1]``, or ``a[...]`` for all of it); outside the
    array counts as hidden."""

    ndim = 3

    def __init__(self, data, shape, interval, fill):
        self.data, self.shape, self.interval = data, tuple(shape), interval
        self.dtype = np.dtype(np.float32)
        self.fill = np.float32(fill)

    def __getitem__(self, key):
        if key is Ellipsis:
            return self._block(0, self.shape[0])
        if isinstance(key, slice) and key.step in (None, 1):
            i0, i1, _ = key.indices(self.shape[0])
            return self._block(i0, max(i0, i1))
        return self._block(0, self.shape[0])[key]

    def count(self) -> int:
        """How many voxels culling sets to the fill value."""
        return sum(int(self._hidden(i0, i1).sum()) for i0, i1 in self._steps())

    def hidden(self) -> np.ndarray:
        """The whole mask of culled voxels."""
        return np.concatenate([self._hidden(i0, i1) for i0, i1 in self._steps()])

    def _steps(self):
        step = max(1, STEP_BYTES // max(1, self.shape[1] * self.shape[2] * 4))
        return ((i0, min(i0 + step, self.shape[0])) for i0 in range(0, self.shape[0], step))

    def _hidden(self, i0: int, i1: int) -> np.ndarray:
        """Which voxels of x in [i0, i1) have their whole neighbourhood in the interval."""
        lo, hi = self.interval
        a0, a1 = max(i0 - 1, 0), min(i1 + 1, self.shape[0])
        block = np.asarray(self.data[a0:a1])
        inside = np.pad((block >= lo) & (block <= hi),
                        ((a0 - (i0 - 1), (i1 + 1) - a1), (1, 1), (1, 1)), constant_values=True)
        for axis in range(3):  # separable 3×3×3 erosion
            n = inside.shape[axis]
            take = [slice(None)] * 3
            parts = []
            for start in range(3):
                take[axis] = slice(start, n - 2 + start)
                parts.append(inside[tuple(take)])
            inside = parts[0] & parts[1] & parts[2]
        return inside

    def _block(self, i0: int, i1: int) -> np.ndarray:
        if i1 <= i0:
            return np.empty((0, *self.shape[1:]), np.float32)
        values = np.asarray(self.data[i0:i1], np.float32)
        return np.where(self._hidden(i0, i1), self.fill, values)


def _json_float(v: float):
    """±inf as None (JSON has no infinities)."""
    return float(v) if np.isfinite(v) else None


def interval_to_json(interval):
    """An interval as a JSON list, ±inf as None."""
    return None if interval is None else [_json_float(v) for v in interval]


def interval_from_json(value):
    """The inverse of interval_to_json."""
    if value is None:
        return None
    lo, hi = value
    return (-np.inf if lo is None else lo, np.inf if hi is None else hi)


def covers(interval, inner) -> bool:
    """Whether ``interval`` contains ``inner`` (both may be None: None covers nothing)."""
    if inner is None:
        return True
    return interval is not None and interval[0] <= inner[0] and inner[1] <= interval[1]
