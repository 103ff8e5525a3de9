"""The publication colorbar: strip colours as displayed at the ticks, round ticks in data units,
the opacity curve, vector text in PDF/SVG, label-map legends and refused inputs."""

import doctest
import io
import math
import re
import subprocess
import sys
import xml.etree.ElementTree as ET
import zlib

import matplotlib
import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from volplot.colorspace import linear_to_srgb
from volplot.errors import TransferFunctionError
from volplot.figure import colorbar
from volplot.figure.colorbar import draw_colorbar, draw_legend
from volplot.transfer import TransferFunction

DPI = 100
SCALES = {
    "linear": {"vmin": 0, "vmax": 1},
    "log": {"vmin": 1, "vmax": 1000, "scale": "log"},
    "symlog": {"vmin": -100, "vmax": 100, "scale": "symlog", "linthresh": 1.0},
}
TOLERANCE = 2  # 8-bit units: 1/255 for the strip, +1 for the canvas's rounding


def _tf(scale, cmap="viridis", opacity="linear"):
    return TransferFunction.from_colormap(cmap, opacity=opacity, **SCALES[scale])


def _srgb255(tf, s):
    """What the bar must show at data values ``s``: tf's colour as displayed, 0..255."""
    return np.clip(linear_to_srgb(tf.evaluate(np.asarray(s, float))[0]), 0, 1) * 255


def _bar(orientation, dpi=DPI):
    """A figure with an Agg canvas and a 3.2 in × 0.4 in bar axes."""
    fig = Figure(figsize=(4, 4), dpi=dpi)
    FigureCanvasAgg(fig)
    rect = (0.4, 0.1, 0.1, 0.8) if orientation == "vertical" else (0.1, 0.4, 0.8, 0.1)
    return fig, fig.add_axes(rect)


def _render(fig):
    fig.canvas.draw()
    return np.asarray(fig.canvas.buffer_rgba())[..., :3].astype(float)


def _along_strip(ax, rgb, vertical, inset=3):
    """(data values at the pixel centres, their colours, their display coordinates) along the
    strip's middle line, ``inset`` pixels clear of the frame."""
    bb = ax.get_window_extent()
    lo, hi = (bb.y0, bb.y1) if vertical else (bb.x0, bb.x1)
    centres = np.arange(math.ceil(lo) + inset, math.floor(hi) - inset) + 0.5
    middle = (bb.x0 + bb.x1) / 2 if vertical else (bb.y0 + bb.y1) / 2
    across = np.full_like(centres, middle)
    points = np.c_[across, centres] if vertical else np.c_[centres, across]
    values = ax.transData.inverted().transform(points)[:, 1 if vertical else 0]
    height = rgb.shape[0]
    index = np.floor(centres).astype(int)
    pixels = (rgb[height - 1 - index, int(middle)] if vertical
              else rgb[height - 1 - int(middle), index])
    return values, pixels, centres


# -- the colour strip ----------------------------------------------------------------------

@pytest.mark.parametrize("orientation", ["vertical", "horizontal"])
@pytest.mark.parametrize("scale", list(SCALES))
def test_strip_shows_the_tf_colour_at_each_tick(scale, orientation):
    tf = _tf(scale)
    fig, ax = _bar(orientation)
    drawn = draw_colorbar(ax, tf, orientation=orientation, opacity=False)
    vertical = orientation == "vertical"
    assert (ax.get_yscale() if vertical else ax.get_xscale()) == scale
    values, pixels, centres = _along_strip(ax, _render(fig), vertical)
    assert len(values) > 250
    for tick in drawn["ticks"]:
        at = ax.transData.transform((0.5, tick) if vertical else (tick, 0.5))[1 if vertical else 0]
        i = int(np.argmin(np.abs(centres - at)))  # the pixel at the tick (3 px in at the ends)
        assert abs(centres[i] - at) <= (0.5 if tf.vmin < tick < tf.vmax else 4.5)
        error = np.abs(pixels[i] - _srgb255(tf, values[i])).max()
        assert error <= TOLERANCE, (tick, pixels[i], _srgb255(tf, values[i]))
        if tf.vmin < tick < tf.vmax:  # and the TF's colour at the tick value itself
            assert np.abs(pixels[i] - _srgb255(tf, tick)).max() <= TOLERANCE + 1


@pytest.mark.parametrize("scale", list(SCALES))
def test_every_pixel_of_the_strip_is_the_tf_colour(scale):
    tf = _tf(scale, cmap="turbo")
    fig, ax = _bar("horizontal")
    draw_colorbar(ax, tf, orientation="horizontal", opacity=False)
    values, pixels, _ = _along_strip(ax, _render(fig), vertical=False)
    error = np.abs(pixels - _srgb255(tf, values)).max(axis=1)
    assert error.max() <= TOLERANCE, values[np.argmax(error)]
    assert len(values) > 300 and values[0] < values[-1]  # the whole 320-pixel bar, in order


def test_colours_are_srgb_not_linear():
    """A grey ramp half-way shows sRGB 0.5 (188 in linear RGB would be the bug)."""
    tf = TransferFunction([0, 1], [[0, 0, 0], [1, 1, 1]], [0, 1], [1, 1])
    fig, ax = _bar("horizontal")
    draw_colorbar(ax, tf, orientation="horizontal", opacity=False)
    values, pixels, _ = _along_strip(ax, _render(fig), vertical=False)
    i = int(np.argmin(np.abs(values - 0.5)))
    assert np.abs(pixels[i] - 255 * linear_to_srgb(tf.evaluate(values[i])[0])).max() <= 2
    assert 180 < pixels[i][0] < 192  # linear 0.5 → sRGB 0.735 (not 128)


def test_strip_is_an_image_in_axes_coordinates_finer_where_needed():
    fig, ax = _bar("vertical")
    gray = TransferFunction([1, 1000], [[0.4] * 3, [0.6] * 3], [1, 1000], [1, 1], scale="log")
    assert draw_colorbar(ax, gray, opacity=False, n=64)["image"].get_array().shape == (64, 1, 3)
    fig, ax = _bar("vertical")
    drawn = draw_colorbar(ax, _tf("log", cmap="turbo"), opacity=False, n=64)
    image = drawn["image"]
    assert image.get_array().shape[0] > 64  # turbo is steep: more samples than n
    assert np.abs(np.diff(image.get_array().astype(int), axis=0)).max() <= 3  # 2 + rounding
    assert image.get_extent() == [0, 1, 0, 1] and image.get_transform() is ax.transAxes
    assert ax.get_ylim() == (1.0, 1000.0)


# -- ticks and labels ----------------------------------------------------------------------

def test_linear_ticks_are_round_multiples():
    fig, ax = _bar("vertical")
    ticks = draw_colorbar(ax, _tf("linear"))["ticks"]
    step = ticks[1] - ticks[0]
    assert ticks[0] == 0 and ticks[-1] == 1 and 3 <= len(ticks) <= 11
    assert any(math.isclose(step, s) for s in (0.1, 0.2, 0.25, 0.5))
    assert all(math.isclose(t / step, round(t / step), abs_tol=1e-9) for t in ticks)
    assert ticks == [round(t, 10) for t in ticks]  # 0.6, not 0.6000000000000001
    assert list(ax.yaxis.get_majorticklocs()) == ticks


def test_log_and_symlog_ticks_are_decades():
    fig, ax = _bar("vertical")
    assert draw_colorbar(ax, _tf("log"))["ticks"] == [1, 10, 100, 1000]
    fig, ax = _bar("horizontal")
    ticks = draw_colorbar(ax, _tf("symlog"), orientation="horizontal")["ticks"]
    assert ticks == [-100, -10, -1, 0, 1, 10, 100]
    assert ax.xaxis.get_transform().linthresh == 1.0


def test_given_ticks_override_the_locator():
    fig, ax = _bar("vertical")
    drawn = draw_colorbar(ax, _tf("log"), ticks=[2, 50, 700])
    assert drawn["ticks"] == [2, 50, 700] == list(ax.yaxis.get_majorticklocs())


@pytest.mark.parametrize(("label", "units", "text"), [
    ("density", "g/cm³", "density (g/cm³)"), ("density", None, "density"), (None, "K", "(K)"),
])
def test_axis_label_with_units(label, units, text):
    fig, ax = _bar("horizontal")
    draw_colorbar(ax, _tf("linear"), label=label, units=units, orientation="horizontal")
    assert ax.get_xlabel() == text


def test_no_label_by_default_and_labels_are_not_clipped():
    fig, ax = _bar("vertical")
    draw_colorbar(ax, _tf("linear"), label="density", units="g/cm³")
    renderer = fig.canvas.get_renderer()
    fig.canvas.draw()
    box = ax.get_tightbbox(renderer)
    assert fig.bbox.contains(box.x0, box.y0) and fig.bbox.contains(box.x1, box.y1)
    fig, ax = _bar("vertical")
    draw_colorbar(ax, _tf("linear"))
    assert ax.get_ylabel() == ""


# -- the opacity curve ---------------------------------------------------------------------

@pytest.mark.parametrize("orientation", ["vertical", "horizontal"])
@pytest.mark.parametrize("scale", list(SCALES))
def test_opacity_line_is_the_tf_alpha(scale, orientation):
    tf = _tf(scale, opacity=("sigmoid", {"center": 0.4, "width": 0.1}))
    fig, ax = _bar(orientation)
    line = draw_colorbar(ax, tf, orientation=orientation)["opacity_line"]
    vertical = orientation == "vertical"
    s, alpha = ((line.get_ydata(), line.get_xdata()) if vertical
                else (line.get_xdata(), line.get_ydata()))
    assert s[0] == tf.vmin and s[-1] == tf.vmax and np.all(np.diff(s) > 0) and len(s) >= 512
    np.testing.assert_allclose(alpha, tf.evaluate(s)[1], rtol=0, atol=1e-6)
    assert alpha.min() < 0.05 and alpha.max() > 0.95  # the sigmoid is really drawn
    limits = ax.get_xlim() if vertical else ax.get_ylim()
    assert limits[0] <= 0 and limits[1] >= 1 and limits[1] - limits[0] < 1.2
    assert (ax.get_xlabel() if vertical else ax.get_ylabel()) == "opacity"


def test_opacity_line_keeps_its_corners():
    tf = TransferFunction.from_colormap("magma", vmin=1, vmax=1000, scale="log",
                                        opacity=[(1, 0), (10, 0), (100, 0.6), (1000, 1)])
    fig, ax = _bar("vertical")
    line = draw_colorbar(ax, tf)["opacity_line"]
    s, alpha = line.get_ydata(), line.get_xdata()
    for stop, value in ((10, 0.0), (100, 0.6)):
        assert np.any(s == stop) and alpha[s == stop][0] == pytest.approx(value)


def test_opacity_line_reads_dark_with_a_white_halo():
    tf = _tf("linear")  # α = s: the line crosses the strip's diagonal
    fig, ax = _bar("vertical", dpi=200)
    draw_colorbar(ax, tf)
    rgb = _render(fig)
    x, y = ax.transData.transform((0.5, 0.5))
    row = rgb[rgb.shape[0] - 1 - int(y), int(x) - 8:int(x) + 9]
    assert row.max(axis=1).min() < 80  # the line, dark over teal
    assert row.min(axis=1).max() > 200  # the halo, near white beside it
    assert np.abs(row[0] - _srgb255(tf, 0.5)).max() <= 6  # the strip further out


def test_without_opacity_no_line_and_no_opacity_ticks():
    fig, ax = _bar("vertical")
    drawn = draw_colorbar(ax, _tf("linear"), opacity=False)
    assert drawn["opacity_line"] is None and not ax.lines
    assert len(ax.get_xticks()) == 0 and ax.get_xlabel() == ""


@pytest.mark.parametrize("orientation", ["vertical", "horizontal"])
@pytest.mark.parametrize("data_range, ends", [((0.0, 1.0), []), ((0.2, 0.9), []),
                                              ((-0.5, 1.0), ["min"]), ((0.0, 3.0), ["max"]),
                                              ((-1.0, 2.0), ["min", "max"])])
def test_ends_the_data_pass_get_a_triangle_in_their_colour(orientation, data_range, ends):
    """A range clipped below the data's maximum (the default look's 99th percentile) reads
    as clipped: a triangle past each end the data pass, in the TF's colour there."""
    from matplotlib.patches import Polygon

    fig, ax = _bar(orientation)
    tf = _tf("linear", opacity=0.5)
    drawn = draw_colorbar(ax, tf, data_range=data_range, orientation=orientation)
    assert drawn["extends"] == ends
    triangles = [p for p in ax.patches if isinstance(p, Polygon)]
    assert len(triangles) == len(ends)
    for end, tri in zip(ends, triangles):
        along = tri.get_xy()[:, 1 if orientation == "vertical" else 0]
        assert (along.max() > 1) if end == "max" else (along.min() < 0)  # outside the bar
        value = tf.vmax if end == "max" else tf.vmin
        np.testing.assert_allclose(np.asarray(tri.get_facecolor()[:3]) * 255,
                                   _srgb255(tf, [value])[0], atol=1)


def test_no_triangle_where_the_values_beyond_are_not_on_the_image():
    """Values the TF makes transparent beyond its range (outside='transparent', or clear at
    that end: the demo's paper look) are not shown, so the bar does not mark them."""
    for tf in (_tf("linear", opacity=0.5).replace(outside="transparent"), _tf("linear")):
        fig, ax = _bar("vertical")
        assert draw_colorbar(ax, tf, data_range=(-1.0, 0.5))["extends"] == []
    fig, ax = _bar("vertical")
    assert draw_colorbar(ax, _tf("linear"), data_range=(0.0, 2.0))["extends"] == ["max"]


# -- vector output -------------------------------------------------------------------------

def _pdf_texts(data):
    """The text of every BT … ET block in the PDF's content streams (Type 42: UTF-16BE)."""
    escapes = {b"n": b"\n", b"r": b"\r", b"t": b"\t", b"b": b"\b", b"f": b"\f"}

    def unescape(m):
        code = m[1]
        return bytes([int(code, 8)]) if re.fullmatch(rb"[0-7]+", code) else escapes.get(code, code)

    texts = []
    for stream in re.findall(rb"stream\r?\n(.*?)endstream", data, re.S):
        content = zlib.decompressobj().decompress(stream)
        for block in re.findall(rb"\bBT\b(.*?)\bET\b", content, re.S):
            strings = re.findall(rb"\(((?:\\.|[^\\)])*)\)", block, re.S)
            raw = b"".join(re.sub(rb"\\([0-7]{1,3}|.)", unescape, s, flags=re.S)
                           for s in strings)
            texts.append(raw.decode("utf-16-be"))
    return texts


def _saved(fig, fmt, rc):
    buffer = io.BytesIO()
    with matplotlib.rc_context(rc):
        fig.savefig(buffer, format=fmt)
    return buffer.getvalue()


def test_pdf_keeps_text_as_text_and_the_strip_as_an_image():
    fig, ax = _bar("vertical")
    drawn = draw_colorbar(ax, _tf("linear"), label="density", units="g/cm³")
    data = _saved(fig, "pdf", {"pdf.fonttype": 42})
    assert b"/FontFile2" in data  # a TrueType font embedded: text stays text
    assert b"/Subtype /Image" in data
    texts = _pdf_texts(data)
    assert "density (g/cm³)" in texts and "opacity" in texts
    assert {f"{t:.1f}" for t in drawn["ticks"]} <= set(texts)


def test_svg_keeps_text_as_text_and_the_strip_as_an_image():
    fig, ax = _bar("horizontal")
    drawn = draw_colorbar(ax, _tf("linear"), label="density", units="g/cm³",
                          orientation="horizontal")
    root = ET.fromstring(_saved(fig, "svg", {"svg.fonttype": "none"}))
    texts = {"".join(el.itertext()).strip() for el in root.iter("{http://www.w3.org/2000/svg}text")}
    assert "density (g/cm³)" in texts and "opacity" in texts
    assert {f"{t:.1f}" for t in drawn["ticks"]} <= texts
    assert len(list(root.iter("{http://www.w3.org/2000/svg}image"))) == 1
    styles = [el.get("style", "") for el in root.iter("{http://www.w3.org/2000/svg}path")]
    assert any("stroke: #1a1a1a" in style for style in styles)  # the opacity line, a vector path
    assert len(list(root.iter("{http://www.w3.org/2000/svg}use"))) >= len(drawn["ticks"])


# -- label maps ----------------------------------------------------------------------------

def test_label_map_gets_a_legend_of_visible_classes():
    tf = TransferFunction.from_classes([0, 2, 3, 7, 9], [[0, 0, 0], [0.9, 0.1, 0.1],
                                       [0.1, 0.7, 0.2], [0.2, 0.3, 0.95], [1, 0.8, 0]],
                                       [0.0, 1.0, 0.5, 0.0, 0.3])
    fig, ax = _bar("vertical")
    drawn = draw_colorbar(ax, tf, label="tissue")
    legend = drawn["legend"]
    assert drawn["classes"] == [2, 3, 9]  # 0 and 7 are hidden (alpha 0)
    assert [t.get_text() for t in legend.get_texts()] == ["2", "3", "9"]
    assert legend.get_title().get_text() == "tissue"
    rgb = _render(fig)
    renderer = fig.canvas.get_renderer()
    for value, handle in zip(drawn["classes"], legend.legend_handles):
        expected = _srgb255(tf, value)
        assert np.abs(np.asarray(handle.get_facecolor()[:3]) * 255 - expected).max() <= 1
        box = handle.get_window_extent(renderer)
        pixel = rgb[rgb.shape[0] - 1 - int((box.y0 + box.y1) / 2), int((box.x0 + box.x1) / 2)]
        assert np.abs(pixel - expected).max() <= TOLERANCE, (value, pixel, expected)


def test_legend_names_and_horizontal_layout():
    tf = TransferFunction.labels(4, hidden=(0,))
    fig, ax = _bar("horizontal")
    drawn = draw_legend(ax, tf, names={1: "bone", 3: "vessel"}, orientation="horizontal")
    assert drawn["names"] == ["bone", "2", "vessel"]
    assert [t.get_text() for t in drawn["legend"].get_texts()] == ["bone", "2", "vessel"]
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    ys = {round(h.get_window_extent(renderer).y0) for h in drawn["legend"].legend_handles}
    assert len(ys) == 1  # one row


def test_class_values_read_back_from_classes():
    assert colorbar.class_values(TransferFunction.labels([3, 4, 10])) == [3, 4, 10]
    assert colorbar.class_values(TransferFunction.from_classes([5], [[1, 0, 0]], [1])) == [5]
    stepped = TransferFunction([0, 0.3], [[0, 0, 0], [1, 1, 1]], [0, 0.3], [1, 1], 0, 1,
                               interpolation="constant")
    assert colorbar.class_values(stepped) is None  # constant, but no class layout
    fig, ax = _bar("vertical")
    assert draw_colorbar(ax, stepped, opacity=False)["image"] is not None  # drawn as a ramp


# -- refused inputs ------------------------------------------------------------------------

@pytest.mark.parametrize(("call", "match"), [
    (lambda ax: draw_colorbar(ax, _tf("linear"), orientation="diagonal"),
     "'vertical' or 'horizontal'"),
    (lambda ax: draw_colorbar(ax, _tf("linear"), n=1), r"integer >= 2"),
    (lambda ax: draw_colorbar(ax, _tf("log"), ticks=[0, 10]), r"widen the range"),
    (lambda ax: draw_colorbar(ax, _tf("linear"), ticks=["a"]), "ticks must be numbers"),
    (lambda ax: draw_colorbar(ax, "viridis"), r"TransferFunction.from_colormap"),
    (lambda ax: draw_legend(ax, _tf("linear")), "labels or from_classes"),
    (lambda ax: draw_legend(ax, TransferFunction.labels(3), names={5: "x"}),
     r"classes are \['0', '1', '2'\]"),
    (lambda ax: draw_legend(ax, TransferFunction.labels(3), names=["a"]), "dict"),
    (lambda ax: draw_colorbar(ax, TransferFunction.from_colormap(
        "viridis", vmin=0, vmax=1, color_field="temperature", color_range=(200, 400))),
     r"color_field=None, color_range=None, vmin=200, vmax=400"),
])
def test_bad_input_names_the_fix(call, match):
    fig, ax = _bar("vertical")
    with pytest.raises(TransferFunctionError, match=match):
        call(ax)


def test_log_bar_below_zero_is_refused_with_symlog_as_the_fix():
    with pytest.raises(TransferFunctionError, match="symlog"):
        _tf("log").replace(vmin=0)


# -- the module ----------------------------------------------------------------------------

def test_import_volplot_does_not_import_matplotlib():
    code = ("import sys, volplot, volplot.transfer; "
            "assert 'matplotlib' not in sys.modules, 'matplotlib imported'")
    subprocess.run([sys.executable, "-c", code], check=True)


def test_docstring_examples_run():
    result = doctest.testmod(colorbar, optionflags=doctest.ELLIPSIS)
    assert result.failed == 0 and result.attempted > 0


@pytest.mark.parametrize("orientation", ["vertical", "horizontal"])
def test_small_values_take_their_power_of_ten_into_the_label(orientation):
    """matplotlib would print "1e−9" as an offset text at the bar's end, over the opacity
    axis; the factor goes into the label instead, and the ticks are plain numbers."""
    fig, ax = _bar(orientation)
    tf = TransferFunction.from_colormap("viridis", vmin=0.0, vmax=7.3e-9, opacity="linear")
    drawn = draw_colorbar(ax, tf, label="c", units="mol/l", orientation=orientation)
    fig.canvas.draw()
    axis = ax.yaxis if orientation == "vertical" else ax.xaxis
    assert axis.get_label_text() == "c (×10⁻⁹ mol/l)"
    assert axis.get_offset_text().get_text() == ""
    texts = [t.get_text() for t in axis.get_ticklabels()]
    assert texts == [f"{t * 1e9:.0f}" for t in drawn["ticks"]] and len(texts) >= 3
    fig, ax = _bar(orientation)  # an offset (1000.1 … 1000.5) is spelt out too
    tf = TransferFunction.from_colormap("viridis", vmin=1000.1, vmax=1000.5, opacity="linear")
    draw_colorbar(ax, tf, orientation=orientation)
    fig.canvas.draw()
    axis = ax.yaxis if orientation == "vertical" else ax.xaxis
    assert axis.get_offset_text().get_text() == ""
    assert all(t.get_text().startswith("1000.") for t in axis.get_ticklabels())
