"""A publication colorbar drawn from a TransferFunction: the colour ramp in data units with the
opacity curve over it, or a legend of the classes of a label map (matplotlib).

The strip is a raster image of the colours *as displayed* (sRGB), sampled evenly along the bar
through the axis's own scale (linear, log, or matplotlib's symlog with the TF's linthresh), so
the colour under every tick is the TF's colour at that value; ticks, labels and the opacity
line stay vector in PDF and SVG. Draw into any Axes; a bar about 3.5 in × 0.3 in suits a
journal column.

>>> from matplotlib.figure import Figure
>>> from volplot.transfer import TransferFunction
>>> tf = TransferFunction.from_colormap("viridis", vmin=0, vmax=1, opacity="linear")
>>> ax = Figure(figsize=(3.5, 1)).add_axes((0.1, 0.5, 0.8, 0.3))
>>> draw_colorbar(ax, tf, label="density", units="g/cm³", orientation="horizontal")["ticks"]
[0.0, 0.2, 0.4, 0.6, 0.8, 1.0]
"""

import math
from collections.abc import Mapping

import numpy as np
from matplotlib import patheffects
from matplotlib.patches import Patch

from ..colorspace import linear_to_srgb
from ..errors import TransferFunctionError
from ..transfer import TransferFunction
from .overlays import axes_inches, true_minus

ORIENTATIONS = ("vertical", "horizontal")
_SUPERSCRIPT = str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹")
MAX_SAMPLES = 8192  # colours along the strip at most (a jump in the TF never gets finer)
OPACITY_MARGIN = 0.06  # α = 0 and 1 sit this far inside the bar's edges, so the line shows
LINE = {"color": "0.1", "linewidth": 0.8, "solid_capstyle": "round", "solid_joinstyle": "round",
        "path_effects": [patheffects.Stroke(linewidth=2.2, foreground="white", alpha=0.85),
                         patheffects.Normal()]}


def displayed_colors(tf, s):
    """The sRGB colours ``(..., 3)`` that ``tf`` shows at data values ``s``, in [0, 1].

    >>> tf = TransferFunction([0, 1], [[0, 0, 0], [1, 1, 1]], [0, 1], [0, 1])
    >>> displayed_colors(tf, 0.5).round(3).tolist()  # linear 0.5 is sRGB 0.735
    [0.735, 0.735, 0.735]
    """
    return np.clip(linear_to_srgb(tf.evaluate(np.asarray(s, np.float64))[0]), 0.0, 1.0)


def _axis_label(label=None, units=None, power=0):
    """The label text: ``label`` with ``units`` in parentheses, the ticks' common factor
    10^``power`` before them; None when there is nothing to say.

    >>> _axis_label("density", "g/cm³"), _axis_label("density"), _axis_label(None, "K")
    ('density (g/cm³)', 'density', '(K)')
    >>> _axis_label("c", "mol/l", -9), _axis_label("c", None, 6), _axis_label("T (K)", None, 4)
    ('c (×10⁻⁹ mol/l)', 'c (×10⁶)', 'T (×10⁴ K)')
    """
    factor = f"×10{str(power).translate(_SUPERSCRIPT)}" if power else None
    if factor and units is None and label and label.endswith(")") and " (" in label:
        label, _, units = label[:-1].rpartition(" (")  # units written into the label
    inside = " ".join(str(p) for p in (factor, units) if p is not None)
    parts = [str(p) for p in (label, f"({inside})" if inside else None) if p is not None]
    return " ".join(parts) or None


def _tick_texts(values, power: int = 0) -> list[str]:
    """Tick labels of ``values`` / 10^``power``, all with the decimals the finest needs.

    >>> _tick_texts([0.0, 0.25, 0.5]), _tick_texts([-2e-9, 4e-9], -9)
    (['0.00', '0.25', '0.50'], ['−2', '4'])
    """
    scaled = [float(v) / 10.0**power for v in values]
    decimals = max((len(t.partition(".")[2]) for t in (f"{x:.10g}" for x in scaled)
                    if "e" not in t), default=0)
    return [true_minus(f"{x:.{decimals}f}") for x in scaled]


def _tick_power(tf) -> int:
    """The power of ten a linear bar's ticks are divided by (0: none), so that no tick label
    needs more than four digits before the point or zeros after it; matplotlib would put the
    factor in an offset text above the bar, where the opacity axis is."""
    if tf.scale != "linear":
        return 0
    top = max(abs(float(tf.vmin)), abs(float(tf.vmax)))
    power = math.floor(math.log10(top)) if top > 0 else 0
    return power if power < -2 or power > 3 else 0


def draw_colorbar(ax, tf, *, label=None, units=None, orientation="vertical", opacity=True,
                  ticks=None, n=512, names=None, data_range=None) -> dict:
    """Draw ``tf``'s colour ramp over [vmin, vmax] into ``ax``, in data units.

    The data axis (y for a vertical bar, ticks on the right; x for a horizontal one) is scaled
    like the TF, with matplotlib's round ticks inside the range unless ``ticks`` are given.
    At least ``n`` colours are sampled evenly along the bar, more where the colour changes
    fast, so each pixel is within 1/255 of the TF's sRGB colour at its value. With
    ``opacity`` the opacity curve α(s) runs over the strip as a dark line with a white halo,
    against an opacity axis 0…1 across the bar (top for vertical, right for horizontal); 0
    and 1 sit just inside the bar's edges so a curve at either stays visible. A label-map TF
    (``TransferFunction.labels``/``from_classes``) gets a legend of its visible classes instead
    (``draw_legend`` with ``names``; the label becomes its title). ``data_range``: the
    data's (min, max); an end of the bar the data pass gets a triangle in the colour the
    values beyond it take, so a range clipped to percentiles reads as clipped.

    Returns ``{"ticks": [...], "image": AxesImage, "opacity_line": Line2D or None,
    "extends": ["min" and/or "max"]}`` (the legend's dict for a label map).

    >>> from matplotlib.figure import Figure
    >>> tf = TransferFunction.from_colormap("viridis", vmin=1, vmax=1000, scale="log")
    >>> ax = Figure(figsize=(1, 3.5)).add_axes((0.2, 0.1, 0.3, 0.8))
    >>> draw_colorbar(ax, tf, label="density", units="g/cm³")["ticks"]
    [1.0, 10.0, 100.0, 1000.0]
    """
    _check_tf(tf)
    _check_orientation(orientation)
    if class_values(tf) is not None:
        return draw_legend(ax, tf, names, title=_axis_label(label, units),
                           orientation=orientation)
    n = _samples(n)
    vertical = orientation == "vertical"
    data_axis, other_axis = (ax.yaxis, ax.xaxis) if vertical else (ax.xaxis, ax.yaxis)
    _scale_data_axis(ax, data_axis, tf, vertical)
    data_axis.set_ticks(_ticks(tf, data_axis) if ticks is None else _given_ticks(tf, ticks))
    power = _tick_power(tf)
    if tf.scale == "linear":  # plain numbers: no offset or factor text over the opacity axis
        data_axis.set_ticklabels(_tick_texts(data_axis.get_majorticklocs(), power))
    text = _axis_label(label, units, power)
    if text is not None:
        data_axis.set_label_text(text)
    s = _strip_values(data_axis, tf, n)
    rgb = np.round(displayed_colors(tf, s) * 255).astype(np.uint8)  # rounded, not truncated
    strip = rgb[:, None] if vertical else rgb[None]
    image = ax.imshow(strip, origin="lower", extent=(0, 1, 0, 1), transform=ax.transAxes,
                      aspect="auto", interpolation="nearest", zorder=0)
    extends = clipped_ends(tf, data_range)
    room = max((_extend_triangle(ax, tf, end, vertical) for end in extends), default=0.0)
    line = None
    if opacity:  # its axis sits at the bar's top (right) end: clear of a triangle there
        line = _opacity_line(ax, other_axis, tf, s, vertical,
                             pad=1.5 + (room if "max" in extends else 0.0))
    else:
        other_axis.set_ticks([])
    return {"ticks": [float(t) for t in data_axis.get_majorticklocs()], "image": image,
            "opacity_line": line, "extends": extends}


def clipped_ends(tf, data_range) -> list[str]:
    """The ends of [vmin, vmax] that the data pass (by more than 1e-6 of the range) and
    where the values beyond show: the TF clamps them to its end colour with an opacity
    above 0 (values it makes transparent are not on the image, so not on the bar)."""
    if data_range is None or tf.outside != "clamp":
        return []
    lo, hi = (float(v) for v in data_range)
    slack = 1e-6 * (tf.vmax - tf.vmin)
    alpha = tf.evaluate(np.array([tf.vmin, tf.vmax], float))[1]
    return [end for end, passed, a in (("min", lo < tf.vmin - slack, alpha[0]),
                                       ("max", hi > tf.vmax + slack, alpha[1]))
            if passed and a > 0]


def _extend_triangle(ax, tf, end: str, vertical: bool) -> float:
    """A triangle past ``end`` of the bar, as tall as the bar is wide, in the colour of the
    values beyond it (the TF's end colour); returns its height in points."""
    from matplotlib.patches import Polygon

    w, h = axes_inches(ax)
    across, along = (w, h) if vertical else (h, w)
    k = across / along  # the triangle's height, in axes units along the bar
    tip, base = (1 + k, 1.0) if end == "max" else (-k, 0.0)
    corners = [(0, base), (1, base), (0.5, tip)]
    if not vertical:
        corners = [(y, x) for x, y in corners]
    color = displayed_colors(tf, [tf.vmax if end == "max" else tf.vmin])[0]
    spine = ax.spines["left"]
    ax.add_patch(Polygon(corners, closed=True, transform=ax.transAxes, clip_on=False,
                         facecolor=color, edgecolor=spine.get_edgecolor(),
                         linewidth=spine.get_linewidth(), zorder=3))
    return across * 72


def draw_legend(ax, tf, names=None, *, title=None, orientation="vertical") -> dict:
    """A legend of ``tf``'s visible classes (alpha > 0) in ``ax``, one swatch each in the
    class's sRGB colour; ``ax`` itself is hidden. ``names`` maps class values to names
    (default: the value as text); a horizontal legend lays the classes out in one row.

    Returns ``{"legend": Legend, "handles": [Patch], "classes": [value], "names": [str]}``.

    >>> from matplotlib.figure import Figure
    >>> tf = TransferFunction.labels(4, hidden=(0,))
    >>> ax = Figure(figsize=(1, 1)).add_axes((0.1, 0.1, 0.8, 0.8))
    >>> draw_legend(ax, tf, names={1: "bone", 3: "vessel"})["names"]
    ['bone', '2', 'vessel']
    """
    _check_tf(tf)
    values = class_values(tf)
    if values is None:
        raise TransferFunctionError("draw_legend needs a label-map TF (made with "
                                    "TransferFunction.labels or from_classes); draw a ramp "
                                    "with draw_colorbar")
    _check_orientation(orientation)
    names = _names(names, values)
    visible = [v for v in values if tf.evaluate(v)[1] > 0]
    texts = [names.get(v, _value_text(v)) for v in visible]
    handles = [Patch(facecolor=displayed_colors(tf, v), edgecolor="0.35", linewidth=0.4,
                     label=t) for v, t in zip(visible, texts)]
    ax.set_axis_off()
    legend = ax.legend(handles=handles, title=title, loc="upper left", frameon=False,
                       borderaxespad=0, handlelength=1, handleheight=1, handletextpad=0.5,
                       ncols=len(handles) if orientation == "horizontal" and handles else 1,
                       columnspacing=1.0, alignment="left")
    return {"legend": legend, "handles": handles, "classes": visible, "names": texts}


def class_values(tf):
    """The class values of a label-map TF (the layout ``from_classes`` makes: constant
    interpolation, stops half-way between classes, ½ beyond the ends), else None.

    >>> class_values(TransferFunction.from_classes([1, 5], [[1, 0, 0], [0, 0, 1]], [1, 1]))
    [1.0, 5.0]
    >>> class_values(TransferFunction.from_colormap("gray", vmin=0, vmax=1)) is None
    True
    """
    p = tf.color_positions
    if tf.interpolation != "constant" or not np.array_equal(p, tf.opacity_positions):
        return None
    values = [float(p[0]) + 0.5]
    for position in p[1:]:
        values.append(2.0 * float(position) - values[-1])
    bounds = np.append(p, tf.vmax)
    inside = all(lo < v < hi for v, lo, hi in zip(values, bounds[:-1], bounds[1:]))
    ok = math.isclose(tf.vmin, p[0]) and math.isclose(tf.vmax, values[-1] + 0.5)
    return values if inside and ok else None


# -- the ramp ------------------------------------------------------------------------------

def _check_tf(tf):
    if not isinstance(tf, TransferFunction):
        raise TransferFunctionError(f"expected a volplot TransferFunction, got {type(tf).__name__}"
                                    "; make one with TransferFunction.from_colormap(...)")
    if tf.color_field is not None:
        c0, c1 = tf.color_range
        raise TransferFunctionError(
            f"this TF's colour follows the field {tf.color_field!r} over color_range, not the "
            f"opacity field's range; draw its colours with draw_colorbar(ax, "
            f"tf.replace(color_field=None, color_range=None, vmin={c0:g}, vmax={c1:g}, "
            f"scale='linear'), opacity=False)"
        )


def _check_orientation(orientation):
    if orientation not in ORIENTATIONS:
        raise TransferFunctionError(f"orientation must be 'vertical' or 'horizontal', "
                                    f"got {orientation!r}")


def _samples(n):
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 2:
        raise TransferFunctionError(f"n is the number of colours along the bar, an integer "
                                    f">= 2 (e.g. 512), got {n!r}")
    return int(n)


def _scale_data_axis(ax, axis, tf, vertical):
    """The data axis scaled like the TF over [vmin, vmax], ticks and label on the outside."""
    kwargs = {"linthresh": tf.linthresh} if tf.scale == "symlog" else {}
    (ax.set_yscale if vertical else ax.set_xscale)(tf.scale, **kwargs)
    (ax.set_ylim if vertical else ax.set_xlim)(tf.vmin, tf.vmax)
    if vertical:
        axis.set_ticks_position("right")
        axis.set_label_position("right")


def _ticks(tf, axis):
    """The scale's own locator's ticks (MaxNLocator, LogLocator, SymmetricalLogLocator) that
    lie in [vmin, vmax], rounded to 12 digits (0.6, not 0.6000000000000001)."""
    locs = axis.get_major_locator().tick_values(tf.vmin, tf.vmax)
    return [float(f"{t:.12g}") for t in locs if _within(tf, t)]


def _given_ticks(tf, ticks):
    try:
        values = [float(t) for t in np.atleast_1d(np.asarray(ticks, np.float64))]
    except (TypeError, ValueError):
        raise TransferFunctionError(f"ticks must be numbers, got {ticks!r}") from None
    outside = [t for t in values if not (math.isfinite(t) and _within(tf, t))]
    if outside:
        raise TransferFunctionError(
            f"ticks {outside} lie outside the bar's range [{tf.vmin:g}, {tf.vmax:g}]; give "
            f"ticks inside it, or widen the range with tf.replace(vmin=..., vmax=...)"
        )
    return values


def _within(tf, t):
    slack = 1e-9 * (tf.vmax - tf.vmin)
    return tf.vmin - slack <= t <= tf.vmax + slack


def _along(axis, tf, n):
    """``n`` data values evenly spaced along the bar, through the axis's own scale (pixel
    centres of an ``n``-pixel strip)."""
    scale = axis.get_transform()
    f0, f1 = scale.transform(np.array([[tf.vmin], [tf.vmax]]))[:, 0]
    f = f0 + (np.arange(n) + 0.5) / n * (f1 - f0)
    return scale.inverted().transform(f[:, None])[:, 0]


def _strip_values(axis, tf, n):
    """The strip's data values: ``n`` at least, more (up to MAX_SAMPLES) where neighbours would
    differ by over 2/255, so every pixel shows the TF's colour at its value to 1/255."""
    s = _along(axis, tf, n)
    step = float(np.abs(np.diff(displayed_colors(tf, s), axis=0)).max())
    need = min(MAX_SAMPLES, math.ceil(n * step * 255 / 2))
    return _along(axis, tf, need) if need > n else s


def _opacity_line(ax, axis, tf, s, vertical, pad=1.5):
    """α(s) against the opacity axis 0…1 across the bar (data values ``s`` plus the opacity
    stops, so the curve's corners are sharp)."""
    stops = tf.opacity_positions[(tf.opacity_positions > s[0]) & (tf.opacity_positions < s[-1])]
    s = np.unique(np.concatenate([[tf.vmin], s, stops, [tf.vmax]]))
    alpha = tf.evaluate(s)[1]
    xy = (alpha, s) if vertical else (s, alpha)
    (line,) = ax.plot(*xy, **LINE, zorder=2)
    (ax.set_xlim if vertical else ax.set_ylim)(-OPACITY_MARGIN, 1 + OPACITY_MARGIN)
    axis.set_ticks([0, 1])
    axis.set_tick_params(labelsize="small", length=2, pad=pad)
    if vertical:
        axis.set_ticks_position("top")
        axis.set_label_position("top")
    else:
        axis.set_ticks_position("right")
        axis.set_label_position("right")
    axis.set_label_text("opacity", fontsize="small")
    axis.labelpad = 2
    return line


# -- the legend ----------------------------------------------------------------------------

def _names(names, values):
    if names is None:
        return {}
    if not isinstance(names, Mapping):
        raise TransferFunctionError(f"names must be a dict of class value → name, got "
                                    f"{type(names).__name__}")
    unknown = [k for k in names if k not in values]
    if unknown:
        raise TransferFunctionError(f"names has keys {unknown} that are no class of this TF; "
                                    f"its classes are {[_value_text(v) for v in values]}")
    return {float(k): str(v) for k, v in names.items()}


def _value_text(v):
    return f"{v:g}"
