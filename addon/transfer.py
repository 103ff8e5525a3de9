"""TransferFunction: data value → colour and opacity, the same for the material and the caster.

Optical model (design.md): α(s) is the opacity of a slab one *unit distance* thick, so the
extinction is σ(s) = −ln(1 − α(s)) / unit_distance and the emission is c(s)·σ(s).

Evaluation, exactly what Blender's Color Ramp (interpolation LINEAR, blending linear RGB)
does with the input t:

* t = (scale(s) − scale(vmin)) / (scale(vmax) − scale(vmin)), with scale the identity,
  log10, or the symmetric log sign(s)·log10(1 + |s|/linthresh).
* Colour: piecewise-linear in t between the stops, in *linear* RGB (the sRGB stops are
  decoded once). Opacity: piecewise-linear in t. ``interpolation='constant'`` holds each
  stop until the next one instead (Blender's CONSTANT; used for label maps).
* Outside the stops the end values hold; ``outside='transparent'`` makes values outside
  [vmin, vmax] fully transparent. NaN is transparent (colour 0, opacity 0). On a log
  scale values ≤ 0 map to t = −inf: below the range.

>>> import numpy as np
>>> tf = TransferFunction.from_colormap("viridis", vmin=0, vmax=1, opacity="linear")
>>> rgb, alpha = tf.evaluate(np.array([0.0, 0.5, 1.0]))
>>> alpha.tolist()
[0.0, 0.5, 1.0]
"""

import dataclasses
import json
import math
import os
from pathlib import Path

import numpy as np

from . import opacity as _opacity
from .atomic import replacing
from .colormaps import categorical_palette, get_colormap
from .colorspace import error_units, linear_to_srgb, srgb_to_linear
from .datastats import _finite, _percent, data_range, histogram
from .errors import TransferFunctionError
from .file_checks import check_json
from .ramp_fit import (
    CYCLES_RAMP_TABLE,
    MAX_COLOUR_RAMPS,
    MAX_STOPS,
    fit_ramp,
    interpolate,
    off_window,
    on_window,
    table_inputs,
    table_window,
)

SCHEMA = "volplot.transfer_function"
SCHEMA_VERSION = 1
SCALES = ("linear", "log", "symlog")
OUTSIDE = ("clamp", "transparent")
INTERPOLATIONS = ("linear", "constant")
#: Linear-RGB tolerances a colour fit tries, tightest first (TransferFunction._fit_colour).
COLOUR_LINEAR_TOLERANCES = (2.5e-4, 5e-4, 1e-3, 2e-3)
#: A colour fit chains more ramps before it settles for a looser tolerance than this: about
#: what keeps a smooth scene's image within 1e-4 RMSE of the user's TF.
COLOUR_IMAGE_TOLERANCE = 1e-3
ALPHA_MAX = 1.0 - 1e-6  # α is clipped here before −ln(1 − α): σ stays finite (≈ 13.8 / unit)


@dataclasses.dataclass(frozen=True)
class RampSpec:
    """What a Blender Color Ramp pair holds: stops on t ∈ [0, 1] and the fit's errors.

    ``colors_linear`` (S, 3) go straight into ``element.color``; ``color_error`` is the
    largest per-channel deviation from the TransferFunction in sRGB, ``color_error_linear``
    the same in linear RGB, ``opacity_error`` in opacity; ``interpolation`` is the ramp's
    ('LINEAR' or 'CONSTANT'). ``window`` is the part of the ramps' input range that t ∈
    [0, 1] maps onto (``ramp_fit.table_window``): a ramp stop at t lies at
    ``window[0] + t · (window[1] − window[0])``. ``color_breaks`` are the indices of the
    colour stops where a further chained Color Ramp takes over (each ramp holds at most
    MAX_STOPS stops and shares its end stop with the next; empty: one ramp).
    """

    color_positions: np.ndarray
    colors_linear: np.ndarray
    opacity_positions: np.ndarray
    opacity_values: np.ndarray
    color_error: np.ndarray
    opacity_error: float
    interpolation: str = "LINEAR"
    color_error_linear: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(3))
    window: tuple = (0.0, 1.0)
    color_breaks: tuple = ()


def _breaks(stops: int, max_stops: int) -> tuple:
    """RampSpec.color_breaks of ``stops`` colour stops on ramps of ``max_stops``: every
    ramp but the last full, each starting on the previous one's last stop."""
    return tuple(range(max_stops - 1, stops - 1, max_stops - 1))


def _table_breaks(t, rgb, pos, val, breaks, window) -> tuple:
    """Breaks (RampSpec.color_breaks) that also keep Cycles' tables of the colour ramps
    within 1/255 in sRGB of the TF's colour (stops ``t``, ``rgb``): while a table misses
    and fewer than MAX_COLOUR_RAMPS ramps are chained, the stop nearest to where it misses
    most becomes a meeting point of two ramps. A kink there is then a table sample of both
    (exact); elsewhere Cycles' 257 samples per ramp cut it, which smears a steep segment,
    such as a colormap's sea-level jump, over a table cell."""
    x = np.linspace(0.0, 1.0, 16 * (CYCLES_RAMP_TABLE - 1) + 1)
    target = linear_to_srgb(interpolate(t, rgb, x))
    u, xu = on_window(pos, window), on_window(x, window)
    breaks = tuple(breaks)
    while len(breaks) + 1 < MAX_COLOUR_RAMPS:
        inputs = table_inputs(u[list(breaks)], CYCLES_RAMP_TABLE)
        table = interpolate(inputs, interpolate(u, val, inputs), xu)
        err = np.abs(linear_to_srgb(table) - target).max(axis=1)
        seg = np.clip(np.searchsorted(pos, x, side="right") - 1, 0, len(pos) - 2)
        nearest = np.where(x - pos[seg] <= pos[seg + 1] - x, seg, seg + 1)
        cut = np.zeros(len(pos), bool)
        cut[[0, *breaks, len(pos) - 1]] = True
        err[cut[nearest]] = 0.0  # next to a stop where ramps meet: that kink is exact
        if err.max() <= 1 / 255:
            break
        new = tuple(sorted({*breaks, int(nearest[err.argmax()])}))
        cuts = [0, *new, len(pos) - 1]
        if any(pos[a] == pos[b] for a, b in zip(cuts, cuts[1:])):
            break
        breaks = new
    return breaks


def _array(value, name, ndim):
    try:
        a = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise TransferFunctionError(f"{name} must be numbers, got {value!r}") from None
    if a.ndim != ndim or not np.all(np.isfinite(a)):
        raise TransferFunctionError(f"{name} must be a finite {ndim}-d array, got shape {a.shape}")
    a.flags.writeable = False
    return a




@dataclasses.dataclass(eq=False)
class TransferFunction:
    """Colour stops and an opacity curve over a data range, plus how to read the data.

    Positions are data units, ascending (a repeated position is a jump); ``colors`` are
    sRGB in [0, 1]; ``unit_distance`` None means the volume's default
    (``default_unit_distance``). ``gradient_ramp`` = (positions, values) multiplies the
    opacity by a curve over the gradient magnitude (2-D transfer function);
    ``color_field`` names a second grid that drives the colour (None: the same field);
    its colour stops are then in that grid's units and span ``color_range`` (default: the
    first and last colour stop), linearly — a two-field plot, opacity from one quantity
    and colour from another.
    Assigning a field re-validates; ``replace`` gives a changed copy.

    >>> tf = TransferFunction([0, 1], [[0, 0, 0], [1, 1, 1]], [0, 1], [0, 1])
    >>> float(tf.evaluate(0.5)[1])
    0.5
    """

    color_positions: np.ndarray
    colors: np.ndarray
    opacity_positions: np.ndarray
    opacity_values: np.ndarray
    vmin: float = None
    vmax: float = None
    unit_distance: float = None
    scale: str = "linear"
    linthresh: float = 1.0
    outside: str = "clamp"
    name: str = ""
    interpolation: str = "linear"
    gradient_ramp: tuple = None
    color_field: str = None
    color_range: tuple = None

    def __post_init__(self):
        def put(field, value):
            object.__setattr__(self, field, value)

        cp = _array(self.color_positions, "color_positions", 1)
        colors = _array(self.colors, "colors", 2)
        op = _array(self.opacity_positions, "opacity_positions", 1)
        ov = _array(self.opacity_values, "opacity_values", 1)
        least = 1 if self.interpolation == "constant" else 2
        if len(cp) < least or colors.shape != (len(cp), 3):
            raise TransferFunctionError(f"need at least {least} colour stops with (K, 3) "
                                        f"colors; got {len(cp)} positions, colors {colors.shape}")
        if len(op) < least or ov.shape != op.shape:
            raise TransferFunctionError(f"need at least {least} opacity stops with as many "
                                        f"values; got {len(op)} positions, {len(ov)} values")
        for name, pos in (("color_positions", cp), ("opacity_positions", op)):
            if np.any(np.diff(pos) < 0):
                raise TransferFunctionError(f"{name} must be ascending, got {pos.tolist()}")
        if colors.min() < 0 or colors.max() > 1 or ov.min() < 0 or ov.max() > 1:
            raise TransferFunctionError("colors (sRGB) and opacity_values must lie in [0, 1]")
        own = (op[0], op[-1]) if self.color_field is not None else (  # colour stops of
            min(cp[0], op[0]), max(cp[-1], op[-1]))  # another field are in its own units
        vmin = own[0] if self.vmin is None else self.vmin
        vmax = own[1] if self.vmax is None else self.vmax
        vmin, vmax = float(vmin), float(vmax)
        if not (math.isfinite(vmin) and math.isfinite(vmax) and vmax > vmin):
            raise TransferFunctionError(f"need finite vmin < vmax, got {vmin}, {vmax}")
        self._check_choices()
        # a colour field's stops are on its own linear axis, not the log one
        first = op[0] if self.color_field is not None else min(cp[0], op[0])
        if self.scale == "log" and (vmin <= 0 or first <= 0):
            raise TransferFunctionError(
                f"a log scale needs vmin and every stop > 0 (vmin={vmin}, first stops "
                f"{cp[0]}, {op[0]}); use scale='symlog' for data that reaches 0 or below"
            )
        ud = self.unit_distance
        if ud is not None and not (math.isfinite(ud) and ud > 0):
            raise TransferFunctionError(f"unit_distance must be positive or None, got {ud}")
        if self.gradient_ramp is not None:
            gp = _array(self.gradient_ramp[0], "gradient_ramp positions", 1)
            gv = _array(self.gradient_ramp[1], "gradient_ramp values", 1)
            if len(gp) < 2 or gv.shape != gp.shape or np.any(np.diff(gp) < 0):
                raise TransferFunctionError("gradient_ramp needs ≥ 2 ascending positions and "
                                            "as many values")
            put("gradient_ramp", (gp, gv))
        if self.color_field is None and self.color_range is not None:
            raise TransferFunctionError("color_range applies to a color_field; set both")
        if self.color_field is not None:
            c0, c1 = (float(v) for v in (self.color_range or (cp[0], cp[-1])))
            if not (math.isfinite(c0) and math.isfinite(c1) and c1 > c0):
                raise TransferFunctionError(f"color_range must be finite with low < high, "
                                            f"got {(c0, c1)}")
            put("color_range", (c0, c1))
        for field, value in (("color_positions", cp), ("colors", colors), ("vmin", vmin),
                             ("opacity_positions", op), ("opacity_values", ov), ("vmax", vmax),
                             ("unit_distance", None if ud is None else float(ud)),
                             ("linthresh", float(self.linthresh)), ("name", str(self.name))):
            put(field, value)
        lin = srgb_to_linear(colors)
        lin.flags.writeable = False
        put("_colors_linear", lin)
        put("_color_t", self._color_normalize(cp) if self.color_field else self.normalize(cp))
        put("_opacity_t", self.normalize(op))

    def __setattr__(self, name, value):
        """Assigning a field re-validates the TF and refreshes its tables (arrays stay
        read-only, so they can only change by assignment)."""
        old = self.__dict__.get(name)
        object.__setattr__(self, name, value)
        if "_color_t" in self.__dict__ and not name.startswith("_"):
            try:
                self.__post_init__()
            except TransferFunctionError:
                object.__setattr__(self, name, old)  # a refused value leaves the TF as it was
                raise

    def _check_choices(self):
        for field, allowed in (("scale", SCALES), ("outside", OUTSIDE),
                               ("interpolation", INTERPOLATIONS)):
            if getattr(self, field) not in allowed:
                raise TransferFunctionError(f"{field} must be one of {allowed}, "
                                            f"got {getattr(self, field)!r}")
        if self.scale == "symlog" and not self.linthresh > 0:
            raise TransferFunctionError(f"symlog needs linthresh > 0, got {self.linthresh}")
        if self.color_field is not None and not isinstance(self.color_field, str):
            raise TransferFunctionError(f"color_field must be a grid name, "
                                        f"got {self.color_field!r}")

    # -- the data axis -------------------------------------------------------------------

    def _forward(self, s):
        if self.scale == "log":
            with np.errstate(divide="ignore", invalid="ignore"):
                return np.where(s > 0, np.log10(np.where(s > 0, s, 1.0)), -np.inf)
        if self.scale == "symlog":
            return np.sign(s) * np.log10(1.0 + np.abs(s) / self.linthresh)
        return s

    def _inverse(self, y):
        if self.scale == "log":
            return 10.0**y
        if self.scale == "symlog":
            return np.sign(y) * self.linthresh * (10.0 ** np.abs(y) - 1.0)
        return y

    def normalize(self, s):
        """Data values → t (0 at vmin, 1 at vmax), unclipped; float32 stays float32.

        >>> float(TransferFunction.from_colormap("gray", vmin=1, vmax=100, scale="log")
        ...       .normalize(10))
        0.5
        """
        s = np.asarray(s)
        dtype = np.float32 if s.dtype == np.float32 else np.float64
        f0, f1 = self._forward(np.array([self.vmin, self.vmax]))
        return ((self._forward(s.astype(np.float64)) - f0) / (f1 - f0)).astype(dtype)

    def _color_denormalize(self, t):
        """Colour t → colour-stop positions (the colour field's units for two fields)."""
        if self.color_field:
            c0, c1 = self.color_range
            return c0 + np.asarray(t, np.float64) * (c1 - c0)
        return self.denormalize(t)

    def denormalize(self, t):
        """t → data values, the inverse of ``normalize``.

        >>> float(TransferFunction.from_colormap("gray", vmin=-1, vmax=3).denormalize(0.5))
        1.0
        """
        f0, f1 = self._forward(np.array([self.vmin, self.vmax]))
        return self._inverse(f0 + np.asarray(t, dtype=np.float64) * (f1 - f0))

    # -- evaluation ----------------------------------------------------------------------

    def _lookup(self, stops_t, values, t):
        if self.interpolation == "constant":
            i = np.clip(np.searchsorted(stops_t, t, side="right") - 1, 0, len(stops_t) - 1)
            return values[i]
        return interpolate(stops_t, values, t)

    def _color_normalize(self, c):
        """Colour-field values → colour t over ``color_range`` (two-field plots)."""
        c0, c1 = self.color_range
        return (np.asarray(c, np.float64) - c0) / (c1 - c0)

    def _evaluate_t(self, t, tc=None):
        """Colour at ``tc`` (default ``t``) and opacity at ``t``, both normalised."""
        t = np.asarray(t, dtype=np.float64)
        tc = t if tc is None else np.asarray(tc, dtype=np.float64)
        rgb = self._lookup(self._color_t, self._colors_linear, tc)
        alpha = self._lookup(self._opacity_t, self.opacity_values, t)
        hidden = np.isnan(t)
        if self.outside == "transparent":
            hidden |= (t < 0) | (t > 1)
        alpha = np.where(hidden, 0.0, alpha)
        rgb = np.where(np.isnan(tc)[..., None], 0.0, rgb)
        return rgb, alpha

    def evaluate(self, s):
        """``(rgb_linear (..., 3), alpha (...))`` at data values ``s``; float32 stays float32.

        >>> tf = TransferFunction([0, 1], [[0, 0, 0], [1, 1, 1]], [0, 1], [0, 1])
        >>> tf.evaluate(0.5)[0].tolist()  # half-way in linear RGB (sRGB 0.735)
        [0.5, 0.5, 0.5]
        """
        s = np.asarray(s)
        tc = self._color_normalize(s) if self.color_field else None
        rgb, alpha = self._evaluate_t(self.normalize(s), tc)
        dtype = np.float32 if s.dtype == np.float32 else np.float64
        return rgb.astype(dtype), alpha.astype(dtype)

    def shows(self, s, threshold: float) -> np.ndarray:
        """Whether α(s) ≥ ``threshold`` (> 0), elementwise: ``evaluate(s)[1] >= threshold``
        without evaluating the curve per value. The values where it holds are a few
        intervals, found once from the opacity stops; the test is then comparisons in the
        data's own dtype (the framing and the default look run it over every voxel).

        >>> tf = TransferFunction.from_colormap("gray", vmin=0, vmax=1, opacity="linear")
        >>> tf.shows(np.array([0.1, 0.25, 0.9], np.float32), 0.25).tolist()
        [False, True, True]
        """
        s = np.asarray(s)
        if self.interpolation == "constant" or not threshold > 0:
            return np.asarray(self.evaluate(s)[1]) >= threshold
        shown = np.zeros(s.shape, bool)
        for lo, hi in self._shown_intervals(float(threshold)):
            shown |= (s >= lo) & (s <= hi)
        return shown

    def _shown_intervals(self, c: float) -> list:
        """Closed data intervals (ends may be ±inf) where the linear opacity curve ≥ c."""
        t, a = np.asarray(self._opacity_t, float), np.asarray(self.opacity_values, float)
        parts = [(-np.inf, t[0])] if a[0] >= c else []
        for t0, t1, a0, a1 in zip(t[:-1], t[1:], a[:-1], a[1:]):
            if a0 >= c and a1 >= c:
                parts.append((t0, t1))
            elif a0 >= c or a1 >= c:
                cross = t0 + (c - a0) / (a1 - a0) * (t1 - t0)
                parts.append((t0, cross) if a0 >= c else (cross, t1))
        if a[-1] >= c:
            parts.append((t[-1], np.inf))
        if self.outside == "transparent":
            parts = [(max(lo, 0.0), min(hi, 1.0)) for lo, hi in parts if hi >= 0 and lo <= 1]
        merged = []
        for lo, hi in parts:
            if merged and lo <= merged[-1][1]:
                merged[-1] = (merged[-1][0], max(merged[-1][1], hi))
            else:
                merged.append((lo, hi))
        return [(-np.inf if lo == -np.inf else float(self.denormalize(lo)),
                 np.inf if hi == np.inf else float(self.denormalize(hi))) for lo, hi in merged]

    def extinction(self, s, unit_distance=None):
        """σ(s) = −ln(1 − α(s)) / unit_distance, α clipped at 1 − 1e-6 so σ stays finite.

        ``unit_distance`` defaults to the TF's own; pass ``default_unit_distance(shape,
        spacing)`` when that is None.

        >>> tf = TransferFunction.from_colormap("gray", vmin=0, vmax=1, opacity="flat")
        >>> round(float(tf.extinction(0.3, unit_distance=2.0)), 6)  # −ln(0.5) / 2
        0.346574
        """
        ud = self.unit_distance if unit_distance is None else float(unit_distance)
        if ud is None or not ud > 0:
            raise TransferFunctionError(
                "extinction needs a positive unit_distance: pass unit_distance= or set it "
                "on the TransferFunction (default_unit_distance(shape, spacing) gives VTK's)"
            )
        alpha = self.evaluate(s)[1]
        return (-np.log1p(-np.clip(alpha, 0.0, ALPHA_MAX)) / ud).astype(alpha.dtype)

    def gradient_factor(self, g):
        """The gradient-magnitude opacity factor at ``g`` (1 without a gradient_ramp).

        >>> TransferFunction.from_colormap("gray", vmin=0, vmax=1).gradient_factor(3.0)
        array(1.)
        """
        if self.gradient_ramp is None:
            return np.ones_like(np.asarray(g, dtype=np.float64))
        return interpolate(*self.gradient_ramp, g)

    def lut(self, n=1024):
        """``(values, rgb_linear, alpha)`` at ``n`` points evenly spaced in t over [vmin, vmax].

        >>> values, rgb, alpha = TransferFunction.from_colormap("gray", vmin=0, vmax=2).lut(3)
        >>> values.tolist(), alpha.tolist()
        ([0.0, 1.0, 2.0], [0.0, 0.5, 1.0])
        """
        t = np.linspace(0.0, 1.0, int(n))
        return (self.denormalize(t), *self._evaluate_t(t))

    # -- Blender's Color Ramp ------------------------------------------------------------

    def tabulated(self, n=CYCLES_RAMP_TABLE, window=(0.0, 1.0), color_splits=()):
        """This TF as Cycles evaluates it: sampled at ``n`` evenly spaced points of the ramps'
        input and interpolated linearly between them (Cycles bakes each Color Ramp into 257
        samples). ``window`` is where t ∈ [0, 1] lies on that input (RampSpec.window);
        samples outside it hold the end values, as a Color Ramp does past its stops.
        ``color_splits``: where on that input chained colour ramps meet (each is sampled
        evenly over its own part; node_tree.colour_splits reads them from a material).

        >>> tf = TransferFunction.from_colormap("viridis", vmin=0, vmax=1)
        >>> len(tf.tabulated().color_positions)
        257
        """
        if self.interpolation == "constant":
            return self
        t, alpha = self._table(window, lambda tt: self._evaluate_t(tt)[1], n)
        tc, rgb = self._table((0.0, 1.0) if self.color_field else window,
                              lambda tt: self._evaluate_t(tt)[0], n, color_splits)
        gradient = self.gradient_ramp
        if gradient is not None:
            g = np.linspace(gradient[0][0], gradient[0][-1], int(n))
            gradient = (g, self.gradient_factor(g))
        return self.replace(color_positions=self._color_denormalize(tc),
                            colors=np.clip(linear_to_srgb(rgb), 0.0, 1.0),
                            opacity_positions=self.denormalize(t), opacity_values=alpha,
                            gradient_ramp=gradient)

    @staticmethod
    def _table(window, curve, n, splits=()):
        """(t, values): Cycles' table of ``curve`` (a function of t) as stops on t ∈ [0, 1]:
        the samples inside the window, plus its two ends, where the (clamped) input reads
        the blend of the samples around them. With ``splits`` (ramp inputs where chained
        ramps meet) each ramp's part of the input has ``n`` samples of its own."""
        u0, u1 = (float(w) for w in window)
        u = table_inputs(splits, n)
        return off_window(u, curve(np.clip((u - u0) / (u1 - u0), 0.0, 1.0)), window)

    def to_ramps(self, max_stops=MAX_STOPS, voxel_depth=1.0):
        """The Color Ramp stops for colour (linear RGB) and opacity, fitted to ``max_stops``.

        Stops lie on t ∈ [0, 1]; a TF with few enough stops is copied exactly (zero error).
        Opacity is fitted in what the image is made of, the opacity of one voxel,
        1 − (1 − α)^k with ``voxel_depth`` k = voxel size / unit distance (a dense voxel's
        α near 1 is then fitted closely: its σ = −ln(1 − α) is what Cycles integrates). A
        threshold (opacity 0 up to t = κ, rising after) keeps its kink: κ is a stop, and
        ``window`` puts it on one of Cycles' table samples.

        >>> spec = TransferFunction.from_colormap("viridis", vmin=0, vmax=1).to_ramps()
        >>> len(spec.color_positions) <= 32 and float(spec.color_error.max()) <= 1 / 255
        True
        """
        ct, cv = self._stops01(self._color_t, self._colors_linear)
        ot, ov = self._stops01(self._opacity_t, self.opacity_values)
        constant = self.interpolation == "constant"
        if constant and max(len(ct), len(ot)) > max_stops:
            raise TransferFunctionError(
                f"a constant ramp holds at most {max_stops} stops; this one needs "
                f"{max(len(ct), len(ot))} (fewer classes, or merge some)"
            )
        pc, vc, breaks = self._fit_colour(ct, cv, max_stops)
        po, vo, onset = self._fit_opacity(ot, ov, max_stops, voxel_depth)
        window = (0.0, 1.0) if constant else table_window(onset)
        if not constant:
            breaks = _table_breaks(ct, cv, pc, vc, breaks,
                                   (0.0, 1.0) if self.color_field else window)
        fitted_c, fitted_o = self._lookup(pc, vc, ct), self._lookup(po, vo, ot)
        return RampSpec(
            color_positions=pc,
            colors_linear=vc,
            opacity_positions=po,
            opacity_values=vo,
            color_error=np.abs(linear_to_srgb(fitted_c) - linear_to_srgb(cv)).max(axis=0),
            color_error_linear=np.abs(fitted_c - cv).max(axis=0),
            opacity_error=float(np.abs(fitted_o - ov).max()),
            interpolation="CONSTANT" if constant else "LINEAR",
            window=window,
            color_breaks=breaks,
        )

    @staticmethod
    def _fit_colour(t, rgb, max_stops):
        """(positions, values, breaks): colour stops within 1/255 in sRGB of the TF, fitted
        as closely in linear RGB (what Cycles emits and the image adds up) as that allows.
        One ramp of ``max_stops`` when it can keep 1/255 (the tightest of
        COLOUR_LINEAR_TOLERANCES it reaches, else the best sRGB fit); otherwise the fewest
        chained ramps (up to MAX_COLOUR_RAMPS, each rendered ramp costs shading time) that
        reach COLOUR_IMAGE_TOLERANCE, then the looser tolerances, then the best sRGB fit.
        ``breaks``: RampSpec.color_breaks."""
        def fit(stops, tolerances):
            for tolerance in tolerances:
                pos, val, err = fit_ramp(t, rgb, stops, metric=error_units(tolerance))
                if err.max() <= 1.0:
                    return pos, val
            return None

        def srgb_fit(stops):
            pos, val, err = fit_ramp(t, rgb, stops, metric=linear_to_srgb)
            return (pos, val) if err.max() <= 1 / 255 else None

        chained = [ramps * (max_stops - 1) + 1 for ramps in range(2, MAX_COLOUR_RAMPS + 1)]
        tight = [x for x in COLOUR_LINEAR_TOLERANCES if x <= COLOUR_IMAGE_TOLERANCE]
        loose = [x for x in COLOUR_LINEAR_TOLERANCES if x > COLOUR_IMAGE_TOLERANCE]
        found = fit(max_stops, COLOUR_LINEAR_TOLERANCES) or srgb_fit(max_stops)
        for tier in (tight, loose):
            for stops in chained:
                found = found or fit(stops, tier)
        for stops in chained:
            found = found or srgb_fit(stops)
        if found is None:
            found = fit_ramp(t, rgb, chained[-1] if chained else max_stops,
                             metric=linear_to_srgb)[:2]
        return (*found, _breaks(len(found[0]), max_stops))

    def _fit_opacity(self, t, alpha, max_stops, voxel_depth):
        """(positions, values, onset): the opacity stops, fitted in voxel opacity, with a
        threshold's onset κ (None without one) kept as a stop."""
        k = float(voxel_depth)
        if not k > 0 or not np.isfinite(k):
            raise TransferFunctionError(f"voxel_depth must be positive, got {voxel_depth}")

        def metric(a):
            return -np.expm1(k * np.log1p(-np.clip(a, 0.0, ALPHA_MAX)))

        rising = np.flatnonzero(alpha > 0)
        j = int(rising[0]) - 1 if rising.size else -1
        if j < 1 or self.interpolation == "constant" or len(t) <= max_stops:
            pos, val, _ = fit_ramp(t, alpha, max_stops, metric=metric)
            return pos, val, (float(t[j]) if j >= 0 and len(t) <= max_stops else None)
        pos, val, _ = fit_ramp(t[j:], alpha[j:], max_stops - 1, metric=metric)
        return np.concatenate([[0.0], pos]), np.concatenate([[0.0], val]), float(t[j])

    def _stops01(self, t, values):
        """The stops cut to t ∈ [0, 1] (the ramp's input range), at least two of them.

        Stops outside are replaced by the curve's value at 0 or 1; the ramp holds its end
        values beyond its stops, as the TransferFunction does.
        """
        keep = (t >= 0) & (t <= 1)
        head = [0.0] if t[0] < 0 and not np.any(t == 0) else []
        tail = [1.0] if (t[-1] > 1 and not np.any(t == 1)) or keep.sum() + len(head) < 2 else []
        ends = np.array(head + tail)
        new_t = np.concatenate([ends[:len(head)], t[keep], ends[len(head):]])
        ends_v = self._lookup(t, values, ends).reshape((len(ends),) + values.shape[1:])
        return new_t, np.concatenate([ends_v[:len(head)], values[keep], ends_v[len(head):]])

    @classmethod
    def from_ramps(cls, spec, vmin, vmax, **fields):
        """Rebuild a TransferFunction from a RampSpec read back from Blender.

        ``fields`` are the other TransferFunction fields (scale, linthresh, outside,
        unit_distance, name, gradient_ramp, color_field); colours go back to sRGB.

        >>> tf = TransferFunction.from_colormap("viridis", vmin=0, vmax=1)
        >>> back = TransferFunction.from_ramps(tf.to_ramps(), 0, 1)
        >>> len(back.color_positions) <= 32
        True
        """
        probe = cls([vmin, vmax], [[0, 0, 0]] * 2, [vmin, vmax], [0, 0], vmin, vmax,
                    **{k: v for k, v in fields.items() if k in ("scale", "linthresh",
                                                               "color_field", "color_range")})
        colors = linear_to_srgb(np.clip(np.asarray(spec.colors_linear, np.float64), 0, 1))
        return cls(probe._color_denormalize(spec.color_positions), np.clip(colors, 0, 1),
                   probe.denormalize(spec.opacity_positions), spec.opacity_values, vmin, vmax,
                   interpolation="constant" if spec.interpolation == "CONSTANT" else "linear",
                   **fields)

    # -- constructors --------------------------------------------------------------------

    @classmethod
    def from_colormap(cls, cmap="viridis", vmin=None, vmax=None, *, data=None,
                      opacity="linear", opacity_from=None, percentile=(1, 99),
                      unit_distance=None, scale="linear", linthresh=1.0, outside="clamp",
                      name=None, **fields):
        """A colormap over [vmin, vmax] with an opacity curve, PyVista style.

        * ``cmap``: a colormap name (``colormaps.get_colormap``) or an (N, 3) sRGB array.
        * ``vmin``/``vmax``: default to the ``percentile`` range of ``data``.
        * ``opacity``: a preset name (``opacity.PRESETS``, on t ∈ [0, 1]), ``(name,
          {params})``, a number (flat), a list of numbers (evenly spaced over the range),
          a list of ``(value, alpha)`` pairs in data units, or ``"auto"`` (see ``auto``).
        * ``opacity_from``: transparent below this data value or percentile of ``data``
          ('60%' or 'p60'); the opacity curve is squeezed onto the part above.

        >>> import numpy as np
        >>> a = np.random.default_rng(0).normal(size=(16, 16, 16))
        >>> tf = TransferFunction.from_colormap("viridis", data=a, opacity="linear",
        ...                                     opacity_from="60%")
        >>> float(tf.evaluate(np.percentile(a, 59))[1])
        0.0
        """
        log = scale == "log"
        if vmin is None or vmax is None:
            if data is None:
                raise TransferFunctionError("give vmin and vmax, or data= to take them from")
            lo, hi = data_range(data, percentile, positive=log)
            vmin = lo if vmin is None else vmin
            vmax = hi if vmax is None else vmax
        if not float(vmin) < float(vmax):  # NaN fails too
            raise TransferFunctionError(f"vmin={vmin!r} must be below vmax={vmax!r}: the value "
                                        "range runs from vmin up to vmax")
        if isinstance(cmap, str):
            colors, label = get_colormap(cmap), cmap
        else:
            colors, label = _array(cmap, "cmap colours", 2), "custom"
        axis = cls([vmin, vmax], [[0, 0, 0]] * 2, [vmin, vmax], [0, 0], vmin, vmax,
                   scale=scale, linthresh=linthresh)
        if fields.get("color_field") is not None:
            c0, c1 = fields.get("color_range") or (vmin, vmax)
            positions = np.linspace(c0, c1, len(colors))
        else:
            positions = axis.denormalize(np.linspace(0.0, 1.0, len(colors)))
        op, ov = cls._opacity_curve(axis, opacity, data)
        if opacity_from is not None:
            pct = _percent(opacity_from)
            if pct is not None and data is None:
                raise TransferFunctionError("opacity_from as a percentile needs data=")
            start = (float(opacity_from) if pct is None
                     else float(np.percentile(_finite(data, log), pct)))
            t0 = float(np.clip(axis.normalize(start), 0.0, 1.0))
            t = np.maximum(axis.normalize(op), 0.0)  # (sym)log scales round vmin to t < 0
            op = axis.denormalize(np.concatenate([[0.0, t0], t0 + t * (1 - t0)]))
            ov = np.concatenate([[0.0, 0.0], ov])
        return cls(positions, colors, op, ov, vmin, vmax, unit_distance=unit_distance,
                   scale=scale, linthresh=linthresh, outside=outside,
                   name=label if name is None else name, **fields)

    @staticmethod
    def _opacity_curve(axis, spec, data):
        """(positions in data units, values) for an opacity spec of from_colormap."""
        if isinstance(spec, str) and spec == "auto":
            if data is None:
                raise TransferFunctionError("opacity='auto' needs data=")
            return _auto_opacity(axis, data)
        if isinstance(spec, str) or (isinstance(spec, tuple) and len(spec) == 2
                                     and isinstance(spec[0], str)):
            name, params = (spec, {}) if isinstance(spec, str) else spec
            t, values = _opacity.opacity_preset(name, **dict(params))
            return axis.denormalize(t), values
        if isinstance(spec, (int, float)):
            t, values = _opacity.flat(float(spec))
            return axis.denormalize(t), values
        pairs = np.asarray(spec, dtype=np.float64)
        if pairs.ndim == 1 and len(pairs) >= 2:
            return axis.denormalize(np.linspace(0.0, 1.0, len(pairs))), pairs
        if pairs.ndim == 2 and pairs.shape[1] == 2 and len(pairs) >= 2:
            return pairs[:, 0], pairs[:, 1]
        raise TransferFunctionError(
            f"opacity {spec!r} is not a preset name, (name, params), number, list of "
            "alphas or list of (value, alpha) pairs"
        )

    @classmethod
    def auto(cls, data, cmap="viridis", opacity="auto", percentile=(1, 99), **kwargs):
        """Data-driven defaults: range from robust percentiles (NaN ignored) and the
        "auto" opacity rule.

        Auto opacity: transparent up to the upper edge of the most populated bin of a
        256-bin histogram over [vmin, vmax] (the background), then rising linearly to 1
        at vmax (the upper percentile). If that bin is the last one the ramp starts at
        vmin instead.

        >>> import numpy as np
        >>> a = np.zeros((16, 16, 16)); a[4:12, 4:12, 4:12] = np.linspace(0, 1, 8)
        >>> float(TransferFunction.auto(a).evaluate(0.0)[1])
        0.0
        """
        return cls.from_colormap(cmap, data=data, opacity=opacity, percentile=percentile,
                                 **kwargs)

    @classmethod
    def labels(cls, classes, palette="tab10", hidden=(0,), alpha=1.0, unit_distance=None,
               name="labels"):
        """One colour per integer class, nearest-class lookup, ``hidden`` classes transparent.

        ``classes`` is a number of classes (0 … n−1) or the class values. Piecewise
        constant (Blender's CONSTANT ramp): stops at vmin = first − ½ and half-way between
        neighbouring classes; colours from ``colormaps.categorical_palette``.

        >>> tf = TransferFunction.labels(3)
        >>> tf.evaluate([0, 1, 2])[1].tolist()
        [0.0, 1.0, 1.0]
        """
        values = np.unique(np.arange(classes) if np.ndim(classes) == 0 else
                           np.asarray(classes, dtype=np.float64))
        if values.size == 0:
            raise TransferFunctionError("labels needs at least one class")
        opacity = np.where(np.isin(values, np.asarray(hidden, dtype=np.float64)), 0.0, alpha)
        return cls.from_classes(values, categorical_palette(len(values), palette), opacity,
                                unit_distance=unit_distance, name=name)

    @classmethod
    def from_classes(cls, values, colors, alphas, unit_distance=None, name="labels"):
        """A label-map TF from class values, their sRGB colours and opacities (the inverse of
        reading classes off a label material).

        >>> tf = TransferFunction.from_classes([1, 5], [[1, 0, 0], [0, 0, 1]], [1.0, 0.5])
        >>> tf.evaluate([1.0, 5.0])[1].tolist()
        [1.0, 0.5]
        """
        values = np.asarray(values, dtype=np.float64)
        order = np.argsort(values)
        values = values[order]
        positions = np.concatenate([[values[0] - 0.5], (values[:-1] + values[1:]) / 2])
        return cls(positions, np.asarray(colors, float)[order], positions,
                   np.asarray(alphas, float)[order], values[0] - 0.5, values[-1] + 0.5,
                   unit_distance=unit_distance, name=name, interpolation="constant")

    # -- values, files -------------------------------------------------------------------

    def replace(self, **changes):
        """A copy with some fields changed.

        >>> TransferFunction.from_colormap("gray", vmin=0, vmax=1).replace(vmax=2).vmax
        2.0
        """
        names = [f.name for f in dataclasses.fields(self)]
        return type(self)(**{n: changes.get(n, getattr(self, n)) for n in names})

    def to_dict(self):
        """A JSON-ready dict (schema ``volplot.transfer_function``, version 1).

        >>> TransferFunction.from_colormap("gray", vmin=0, vmax=1).to_dict()["version"]
        1
        """
        gradient = None if self.gradient_ramp is None else {
            "positions": self.gradient_ramp[0].tolist(), "values": self.gradient_ramp[1].tolist()}
        return {
            "schema": SCHEMA, "version": SCHEMA_VERSION, "name": self.name,
            "vmin": self.vmin, "vmax": self.vmax, "scale": self.scale,
            "linthresh": self.linthresh, "outside": self.outside,
            "interpolation": self.interpolation, "unit_distance": self.unit_distance,
            "color": {"positions": self.color_positions.tolist(), "srgb": self.colors.tolist()},
            "opacity": {"positions": self.opacity_positions.tolist(),
                        "values": self.opacity_values.tolist()},
            "gradient_opacity": gradient, "color_field": self.color_field,
            "color_range": None if self.color_range is None else list(self.color_range),
        }

    @classmethod
    def from_dict(cls, d, source="<dict>"):
        """The inverse of ``to_dict``; a bad dict raises TransferFunctionError naming ``source``.

        >>> tf = TransferFunction.from_colormap("gray", vmin=0, vmax=1)
        >>> TransferFunction.from_dict(tf.to_dict()) == tf
        True
        """
        if not isinstance(d, dict) or d.get("schema") != SCHEMA:
            raise TransferFunctionError(f"{source} is not a volplot transfer function "
                                        f"(expected \"schema\": \"{SCHEMA}\")")
        if d.get("version") != SCHEMA_VERSION:
            raise TransferFunctionError(f"{source} has schema version {d.get('version')!r}; "
                                        f"this volplot reads version {SCHEMA_VERSION}")
        try:
            gradient = d.get("gradient_opacity")
            return cls(
                d["color"]["positions"], d["color"]["srgb"],
                d["opacity"]["positions"], d["opacity"]["values"], d["vmin"], d["vmax"],
                unit_distance=d.get("unit_distance"), scale=d.get("scale", "linear"),
                linthresh=d.get("linthresh", 1.0), outside=d.get("outside", "clamp"),
                name=d.get("name", ""), interpolation=d.get("interpolation", "linear"),
                gradient_ramp=None if gradient is None else (gradient["positions"],
                                                             gradient["values"]),
                color_field=d.get("color_field"), color_range=d.get("color_range"),
            )
        except (KeyError, TypeError, ValueError) as exc:
            raise TransferFunctionError(f"{source} lacks or mistypes {exc}") from None
        except TransferFunctionError as exc:
            raise TransferFunctionError(f"{source}: {exc}") from None

    def to_json(self, path=None):
        """The JSON text; with ``path``, also written atomically (temp file + os.replace).

        >>> TransferFunction.from_colormap("gray", vmin=0, vmax=1).to_json()[:1]
        '{'
        """
        text = json.dumps(self.to_dict(), indent=1)
        if path is not None:
            path = Path(path)
            with replacing(path, check=check_json) as tmp, \
                    open(tmp, "w", encoding="utf-8") as f:
                f.write(text)
                f.flush()
                os.fsync(f.fileno())
        return text

    @classmethod
    def from_json(cls, path_or_text):
        """Read a TF from JSON text or a file path; bad input raises TransferFunctionError.

        >>> tf = TransferFunction.from_colormap("gray", vmin=0, vmax=1)
        >>> TransferFunction.from_json(tf.to_json()) == tf
        True
        """
        text, source = path_or_text, "the JSON text"
        if isinstance(path_or_text, Path) or not str(path_or_text).lstrip().startswith("{"):
            source = f"file {str(path_or_text)!r}"
            try:
                text = Path(path_or_text).read_text(encoding="utf-8")
            except (OSError, UnicodeDecodeError) as exc:
                raise TransferFunctionError(f"cannot read {source}: {exc}") from None
        try:
            d = json.loads(text)
        except json.JSONDecodeError as exc:
            raise TransferFunctionError(f"{source} is not valid JSON: {exc}") from None
        return cls.from_dict(d, source)

    def isclose(self, other, atol=1e-9):
        """Equal up to ``atol`` in every number (same choices, names and stop counts).

        >>> tf = TransferFunction.from_colormap("gray", vmin=0, vmax=1)
        >>> tf.isclose(tf.replace(vmax=1 + 1e-12))
        True
        """
        if not isinstance(other, TransferFunction):
            return False
        for f in dataclasses.fields(self):
            a, b = getattr(self, f.name), getattr(other, f.name)
            if f.name == "gradient_ramp" and a is not None and b is not None:
                a, b = np.concatenate(a), np.concatenate(b)
            if isinstance(a, (np.ndarray, float)) and isinstance(b, (np.ndarray, float)):
                if np.shape(a) != np.shape(b) or not np.allclose(a, b, rtol=0, atol=atol):
                    return False
            elif a != b:
                return False
        return True

    def __eq__(self, other):
        if not isinstance(other, TransferFunction):
            return NotImplemented
        return self.isclose(other, atol=0.0)

    __hash__ = None

    def __repr__(self):
        return (f"TransferFunction({self.name!r}, vmin={self.vmin:g}, vmax={self.vmax:g}, "
                f"scale={self.scale!r}, {len(self.color_positions)} colour stops, "
                f"{len(self.opacity_positions)} opacity stops, "
                f"unit_distance={self.unit_distance})")


def _auto_opacity(axis, data):
    """The "auto" rule (see TransferFunction.auto) on the axis's range, in data units."""
    log = axis.scale == "log"
    counts, edges = histogram(data, 256, axis.vmin, axis.vmax, log=log)
    mode = int(np.argmax(counts))
    start = float(edges[mode + 1]) if mode + 1 < len(counts) else axis.vmin
    t0 = float(np.clip(axis.normalize(start), 0.0, 1.0))
    return axis.denormalize(np.array([0.0, t0, 1.0])), np.array([0.0, 0.0, 1.0])
