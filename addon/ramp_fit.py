"""Fit a dense piecewise-linear curve with the few stops a Blender Color Ramp holds (32).

Two steps, both aimed at the largest per-channel error (minimax), measured at the dense
samples, which is where a piecewise-linear target deviates most:

1. *Positions*: an exact dynamic programme picks the subset of samples whose chords have
   the least worst error (segments up to ``_SEGMENT`` samples long; error linearised
   through the metric's slope, which is exact to first order at the 1/255 scale).
2. *Values*: stop values move off the curve by Lawson's iteratively reweighted least
   squares, which roughly halves the error of a convex stretch; they stay within each
   channel's range, and the on-curve values are kept if they measure better.

The fit interpolates ``values`` as given (linear RGB for colour, the way the ramp blends)
while ``metric`` can measure errors in another space (sRGB for colour, the space figures
are judged in).

>>> import numpy as np
>>> x = np.linspace(0, 1, 256)
>>> pos, val, err = fit_ramp(x, x**2, max_stops=32)
>>> len(pos) <= 32 and float(err[0]) < 2e-4
True
"""

import numpy as np

from .errors import TransferFunctionError

MAX_STOPS = 32  # Blender's Color Ramp limit
#: Colour ramps a material chains at most (each MAX_STOPS, sharing their end stops) when
#: one cannot hold a colormap within 1/255 as Cycles tabulates it (rainbows, cyclic maps,
#: steep segments; of the 325 bundled maps 42 need 2–5; each ramp costs shading time).
MAX_COLOUR_RAMPS = 8
#: Cycles bakes every Color Ramp into this many evenly spaced samples (t = i/256: its
#: RAMP_TABLE_SIZE 256, plus one) and interpolates them linearly. Measured on the bpy 4.2.23
#: and 5.0.1 wheels (tests/bpy/test_fidelity.py: a kink between two samples): 256 samples
#: at i/255 put a threshold's onset up to one cell late and missed 8-bit renders by 10/255.
CYCLES_RAMP_TABLE = 257
_SEGMENT = 32  # longest segment, in samples, the position search considers (at least)
_LAWSON_ITERATIONS = 20


def fit_ramp(positions01, values, max_stops=MAX_STOPS, metric=None):
    """Choose at most ``max_stops`` stops for a dense curve; return ``(pos, vals, max_err)``.

    ``positions01`` (N,) non-decreasing in [0, 1] (a repeated position is a jump),
    ``values`` (N,) or (N, C). ``metric`` maps values to the space errors are measured in
    (default: the values' own space). ``max_err`` has one entry per channel. A curve of
    ``N <= max_stops`` samples is returned unchanged with zero error.

    >>> fit_ramp([0, 0.5, 1], [0, 1, 0], max_stops=2)[2].round(6).tolist()  # a flat 0.5
    [0.5]
    """
    x = np.asarray(positions01, dtype=np.float64)
    v = np.asarray(values, dtype=np.float64)
    single = v.ndim == 1
    v = v[:, None] if single else v
    if x.ndim != 1 or len(x) < 2 or v.ndim != 2 or v.shape[0] != len(x):
        raise TransferFunctionError(
            f"fit_ramp needs N >= 2 positions and (N,) or (N, C) values; got positions "
            f"{x.shape} and values {np.shape(values)}"
        )
    if np.any(np.diff(x) < 0) or not (np.all(np.isfinite(x)) and np.all(np.isfinite(v))):
        raise TransferFunctionError("fit_ramp needs finite values and non-decreasing positions")
    if max_stops < 2:
        raise TransferFunctionError(f"max_stops must be at least 2, got {max_stops}")
    metric = metric or (lambda a: a)
    if len(x) <= max_stops:
        idx, stops = np.arange(len(x)), v
    else:
        slope = _slope(metric, v)
        idx = _positions(x, v, slope, max_stops)
        stops = _values(x, v, metric, slope, idx)
    err = np.abs(metric(_at_samples(x, idx, stops)) - metric(v)).max(axis=0)
    return x[idx], (stops[:, 0] if single else stops), err


def table_window(onset: float | None) -> tuple[float, float]:
    """The part ``(u0, u1)`` of a ramp's input range [0, 1] that the data range maps onto,
    so that t = ``onset`` (where opacity starts to rise from 0) falls on one of Cycles'
    table samples u = i/256: the table then holds the kink exactly instead of spreading it
    over a cell (u0 = 0, u1 = 1 when there is no onset or it is on a sample already).

    >>> u0, u1 = table_window(180 / 255)
    >>> k = (u0 + 180 / 255 * (u1 - u0)) * (CYCLES_RAMP_TABLE - 1)
    >>> round(k, 9), u1
    (181.0, 1.0)
    """
    cells = CYCLES_RAMP_TABLE - 1
    if onset is None or not 0 < onset < 1:
        return 0.0, 1.0
    k = np.ceil(onset * cells - 1e-9)
    return float((k / cells - onset) / (1.0 - onset)), 1.0


def table_inputs(splits=(), n: int = CYCLES_RAMP_TABLE) -> np.ndarray:
    """The ramp inputs at which Cycles samples a colour (or opacity) ramp, or chained ramps
    meeting at ``splits``: ``n`` evenly spaced samples over each ramp's part of [0, 1]
    (the shared ends once)."""
    ends = [0.0, *(float(b) for b in splits), 1.0]
    return np.concatenate([np.linspace(a, b, int(n))[k > 0:]
                           for k, (a, b) in enumerate(zip(ends, ends[1:]))])


def on_window(t, window):
    """Ramp positions of stops at t ∈ [0, 1] when t maps onto ``window`` of the input."""
    return window[0] + np.asarray(t, float) * (window[1] - window[0])


def off_window(positions, values, window):
    """Stops of a ramp over its input (``positions``, ``values``) as stops on t ∈ [0, 1],
    where t maps onto ``window``: those inside it, plus its two ends with the ramp's values
    there (an input clamped to the window reads the blend of the stops around each end)."""
    u0, u1 = (float(w) for w in window)
    values = np.asarray(values)
    t = (np.asarray(positions, float) - u0) / (u1 - u0)
    inside = (t > 0) & (t < 1)
    ends = interpolate(positions, values, [u0, u1])
    return (np.concatenate([[0.0], t[inside], [1.0]]),
            np.concatenate([ends[:1], values[inside], ends[1:]]))


def _hat(x, idx):
    """Segment and weight of every sample between the chosen sample indices ``idx``.

    Works in index space, so both sides of a jump (a repeated position) are told apart.
    """
    seg = np.clip(np.searchsorted(idx, np.arange(len(x)), side="right") - 1, 0, len(idx) - 2)
    p = x[idx]
    return seg, np.clip(_ratio(x - p[seg], p[seg + 1] - p[seg]), 0.0, 1.0)


def _at_samples(x, idx, stops):
    seg, w = _hat(x, idx)
    return stops[seg] + (stops[seg + 1] - stops[seg]) * w[:, None]


def interpolate(stop_positions, stop_values, at):
    """Piecewise-linear interpolation that honours repeated stop positions (jumps).

    At a repeated position the later stop wins, as in Blender's Color Ramp; outside the
    stops the end values hold. ``stop_values`` is (S,) or (S, C).

    >>> interpolate([0, 0.5, 0.5, 1], [0, 0, 1, 1], [0.25, 0.5, 0.75]).tolist()
    [0.0, 1.0, 1.0]
    """
    p = np.asarray(stop_positions, dtype=np.float64)
    sv = np.asarray(stop_values, dtype=np.float64)
    at = np.asarray(at, dtype=np.float64)
    seg = np.clip(np.searchsorted(p, at, side="right") - 1, 0, len(p) - 2)
    w = np.clip(_ratio(at - p[seg], p[seg + 1] - p[seg]), 0.0, 1.0)
    w = np.where(at >= p[-1], 1.0, w)
    w = w.reshape(w.shape + (1,) * (sv.ndim - 1))
    return sv[seg] + (sv[seg + 1] - sv[seg]) * w


def _ratio(num, den):
    num, den = np.broadcast_arrays(np.asarray(num, np.float64), np.asarray(den, np.float64))
    return np.divide(num, den, out=np.zeros(num.shape), where=den > 0)


def _slope(metric, v, h=1e-6):
    """|d metric / d value| at each sample: turns value errors into metric errors."""
    return np.abs(metric(v + h) - metric(v - h)) / (2 * h)


def _positions(x, v, slope, max_stops):
    """Exact min-max choice of stop indices (first and last included) by dynamic programming."""
    n = len(x)
    reach = -(-2 * (n - 1) // (max_stops - 1))  # twice the shortest even split: always feasible
    window = min(n - 1, max(_SEGMENT, reach))
    # cost[b, d]: worst linearised error of the chord from sample b - d to sample b.
    cost = np.full((n, window + 1), np.inf)
    cost[1:, 1] = 0.0
    view = np.lib.stride_tricks.sliding_window_view
    vt, st = v.T.astype(np.float32), slope.T.astype(np.float32)  # (C, N): contiguous windows
    for d in range(2, window + 1):
        xs, vs, ss = view(x, d + 1), view(vt, d + 1, axis=1), view(st, d + 1, axis=1)
        w = _ratio(xs - xs[:, :1], xs[:, -1:] - xs[:, :1]).astype(np.float32)
        chord = vs[..., :1] + (vs[..., -1:] - vs[..., :1]) * w
        cost[d:, d] = (np.abs(chord - vs) * ss).max(axis=(0, 2))
    best = np.full(n, np.inf)
    best[0] = 0.0
    b = np.arange(n)[:, None]
    a = b - np.arange(window + 1)[None, :]
    valid = a >= 0
    back = []
    for _ in range(max_stops - 1):
        cand = np.where(valid, np.maximum(best[np.clip(a, 0, None)], cost), np.inf)
        cand[:, 0] = best  # d = 0: reuse fewer segments
        choice = np.argmin(cand, axis=1)
        best = cand[np.arange(n), choice]
        back.append(choice)
    idx, i = [n - 1], n - 1
    for choice in reversed(back):
        i -= choice[i]
        if i != idx[-1]:
            idx.append(i)
    return np.array(idx[::-1])


def _values(x, v, metric, slope, idx):
    """Move stop values off the curve (Lawson's minimax IRLS) when that lowers the worst error."""
    seg, w = _hat(x, idx)
    s, channels = len(idx), v.shape[1]
    lo, hi = v.min(axis=0), v.max(axis=0)
    target = metric(v)
    left, right = (1 - w)[:, None], w[:, None]
    # Flat bin numbers (channel, stop) of each sample's two stops, for one bincount per term.
    bins_l = seg[:, None] + s * np.arange(channels)[None, :]
    bins_r = bins_l + 1
    rows = np.arange(s)

    def at_samples(stops):
        return stops[seg] * left + stops[seg + 1] * right

    def sums(bins, weights):
        return np.bincount(bins.ravel(), weights.ravel(), s * channels).reshape(channels, s)

    best = v[idx]
    best_err = np.abs(metric(best[seg] * left + best[seg + 1] * right) - target).max()
    u = np.ones_like(v)
    for _ in range(_LAWSON_ITERATIONS):
        g = u * slope**2 + 1e-30  # weights of the linearised squared error
        matrix = np.zeros((channels, s, s))
        matrix[:, rows, rows] = sums(bins_l, g * left**2) + sums(bins_r, g * right**2)
        off = sums(bins_l, g * left * right)[:, :-1]
        matrix[:, rows[:-1], rows[1:]] = off
        matrix[:, rows[1:], rows[:-1]] = off
        matrix[:, rows, rows] += 1e-12  # keeps stops with no samples between them solvable
        rhs = sums(bins_l, g * left * v) + sums(bins_r, g * right * v)
        try:
            stops = np.clip(np.linalg.solve(matrix, rhs[..., None])[..., 0].T, lo, hi)
        except np.linalg.LinAlgError:  # weights collapsed onto a jump's two stops: stop here
            break
        approx = at_samples(stops)
        err = np.abs(metric(approx) - target).max()
        if err < best_err:
            best, best_err = stops, err
        r = np.abs(approx - v) * slope
        u = u * (r / (r.max(axis=0) + 1e-30) + 1e-6)
        u /= u.sum(axis=0)
    return best
