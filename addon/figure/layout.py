"""Journal figures: renders in a grid of panels, with a colorbar from the same transfer
function, scale bars, axes, titles and panel letters, sized in millimetres, saved as PNG,
TIFF, PDF or SVG (text and lines vector, the render an embedded raster, fonts embedded).

>>> import numpy as np
>>> from volplot.camera import Camera
>>> from volplot.transfer import TransferFunction
>>> cam = Camera(position=(0, 0, 10), up=(0, 1, 0), projection="ORTHO", ortho_scale=2.0,
...              resolution=(64, 48))
>>> panel = Panel(np.zeros((48, 64, 4), np.float32), cam,
...               TransferFunction.from_colormap("viridis", vmin=0, vmax=1), units="mm")
>>> fig = compose([panel], width="single", scalebar=True)
>>> round(fig.get_figwidth() * 25.4)
89
"""

from __future__ import annotations

import string
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..atomic import replacing
from ..colorspace import linear_to_srgb
from ..errors import VolplotError
from ..file_checks import check_image
from . import overlays

#: Column widths (mm) of the common journal layouts (Nature, Science and Cell agree to 1 mm).
WIDTHS_MM = {"single": 89.0, "one-and-half": 120.0, "double": 183.0}
#: A vertical colorbar's width, and the shortest one beside the panels (inches); a shorter
#: one goes under them, across.
BAR_WIDTH = 0.16
#: The column (inches) a shared colorbar beside the panels takes, its ticks and label included.
BAR_COLUMN = 0.78
MIN_BAR_LENGTH = 0.9
#: The smallest text a figure draws (points): journals ask for 5–7 pt (Nature: 5 pt at least).
MIN_FONT_PT = 5.0
FORMATS = (".png", ".tif", ".tiff", ".pdf", ".svg")
_MM = 1 / 25.4


class FigureError(VolplotError, ValueError):
    """A figure layout or output that cannot be made as asked."""


@dataclass
class Panel:
    """One render and what is drawn with it.

    ``image``: Cycles' linear RGBA (H, W, 4), row 0 at the top (``RenderResult.rgba``);
    ``camera``: the camera it was rendered with; ``bounds``: the world box the axes show;
    ``space``: "RAS" or "LPS" for orientation letters; ``label``: the quantity's name and
    ``value_units`` its units (``units`` are the world's: the scale bar's and the axes');
    ``value_range``: the data's (min, max), so the colorbar marks an end the data pass;
    ``names``: class value → name for a label map's legend.
    """

    image: np.ndarray
    camera: object
    tf: object = None
    bounds: tuple | None = None
    units: str = ""
    title: str = ""
    label: str = ""
    value_units: str = ""
    space: str | None = None
    value_range: tuple | None = None  # the data's (min, max): the colorbar marks clipping
    names: dict | None = None  # class value → name, for a label map's legend
    overlays: dict = field(default_factory=dict)


#: Room (points) the projected box axes' tick labels and names take around the box.
AXES_LABEL_ROOM_PT = 14.0


def axes_margin(width, views: int, columns: int | None = None) -> float:
    """The framing margin (a fraction of the render's width, Camera.frame's ``margin``)
    that leaves room inside each render for its box axes' labels, in a figure ``width``
    wide with ``views`` panels in ``columns`` (default: one row) beside a colorbar."""
    cols = columns or views
    panel = max((width_inches(width) - BAR_COLUMN) / cols, 0.3)
    return max(0.14, AXES_LABEL_ROOM_PT / 72 / panel)


def width_inches(width) -> float:
    """A figure width from "single", "double", "one-and-half", a number of millimetres, or
    a string "85mm" / "3.5in"."""
    if isinstance(width, str):
        text = width.strip().lower()
        if text in WIDTHS_MM:
            return WIDTHS_MM[text] * _MM
        for suffix, scale in (("mm", _MM), ("in", 1.0), ("cm", 10 * _MM)):
            if text.endswith(suffix):
                try:
                    return float(text[: -len(suffix)]) * scale
                except ValueError:
                    break
        raise FigureError(f"figure width {width!r}: use 'single', 'double', 'one-and-half', "
                          "a number of millimetres, or a string such as '85mm' or '3.5in'")
    if not width or width <= 0:
        raise FigureError(f"figure width {width!r} must be positive (millimetres)")
    return float(width) * _MM


def display_image(rgba, background=(1.0, 1.0, 1.0)) -> np.ndarray:
    """The render as shown: composited over ``background`` (linear RGB) in linear light,
    then sRGB (the Standard view transform); ``background=None`` keeps transparency as
    straight alpha for a transparent figure."""
    rgba = np.asarray(rgba, float)
    rgb = np.clip(rgba[..., :3], 0, None)
    alpha = np.clip(rgba[..., 3:4], 0, 1) if rgba.shape[-1] == 4 else np.ones(rgb.shape[:2] + (1,))
    if background is None:
        with np.errstate(divide="ignore", invalid="ignore"):
            straight = np.where(alpha > 0, rgb / alpha, 0.0)
        return np.concatenate([linear_to_srgb(np.clip(straight, 0, 1)), alpha], axis=-1)
    over = rgb + (1 - alpha) * np.asarray(background, float)
    return linear_to_srgb(np.clip(over, 0, 1))


def compose(panels, *, columns: int | None = None, width="single", colorbar="shared",
            scalebar: bool | str = False, axes: bool = False, letters: bool | None = None,
            title: str | None = None, background=None, font_size: float = 7.0,
            text_color=None):
    """A matplotlib Figure of ``panels`` in a grid (``columns``, default all in one row).

    ``colorbar``: "shared" (one bar right of the grid, from the first panel's TF), "each"
    (one under every panel) or None. ``scalebar``: True (every panel), "first" or
    False. ``axes``: plain axes in world units around axis-aligned orthographic views,
    the projected bounding box with ticks in other views. ``letters``: panel letters a,
    b, … (default: when there are several panels). ``background``: the figure's linear
    RGB colour; None is a transparent figure (the renders keep their alpha). Overlays are
    placed in each render's pixels through its camera; what they drew is kept in
    ``panel.overlays``.
    """
    from matplotlib.figure import Figure

    from .colorbar import class_values, clipped_ends

    panels = list(panels)
    if not panels:
        raise FigureError("a figure needs at least one panel")
    if colorbar not in ("shared", "each", None):
        raise FigureError(f"colorbar={colorbar!r}: use 'shared', 'each' or None")
    if colorbar and any(p.tf is None for p in panels):
        raise FigureError("a colorbar needs each panel's transfer function (Panel.tf)")
    n = len(panels)
    cols = columns or n
    rows = -(-n // cols)
    letters = n > 1 if letters is None else letters
    fw = width_inches(width)
    pt = 1 / 72
    margin, gap = 3 * pt, 4 * pt
    bar_col = BAR_COLUMN if colorbar == "shared" else 0.0
    legend = colorbar == "shared" and class_values(panels[0].tf) is not None
    if legend:  # as wide as its names
        bar_col = max(bar_col, 0.19 + _legend_width(panels[0], font_size - 1))
    under = 0.55 if colorbar == "each" else 0.0  # a bar, its ticks and its label
    head = font_size * 1.5 * pt if any(p.title for p in panels) or letters else 0.0
    top = font_size * 1.8 * pt if title else 0.0
    framed = axes and any(overlays.axis_aligned(p.camera) for p in panels)
    pad_left, pad_bottom = (font_size * 4.6 * pt, font_size * 3.6 * pt) if framed else (0, 0)
    aspect = max(p.image.shape[0] / p.image.shape[1] for p in panels)

    def grid(bar_col, band):
        """Panel width and height, a row's height and the figure's height."""
        pw = (fw - 2 * margin - bar_col - (cols - 1) * gap - cols * pad_left) / cols
        cell = head + pw * aspect + under + pad_bottom
        return pw, pw * aspect, cell, top + rows * cell + (rows - 1) * gap + 2 * margin + band

    band = 0.0  # a shared colorbar under the grid (when one beside it would be too short)
    pw, ph, cell, fh = grid(bar_col, band)
    extends = clipped_ends(panels[0].tf, panels[0].value_range) if colorbar else []
    # over a bar beside the grid: the opacity axis' ticks and label, and a clipping triangle
    above = (2 * font_size + 6) * pt + (BAR_WIDTH if "max" in extends else 0.0)
    below = BAR_WIDTH if "min" in extends else 0.0
    grid_h = rows * cell + (rows - 1) * gap - head - under
    if (colorbar == "shared" and not legend
            and grid_h - max(0.1 * grid_h, above) - 0.1 * grid_h - below < MIN_BAR_LENGTH):
        bar_col, band = 0.0, 0.55
        pw, ph, cell, fh = grid(bar_col, band)
    if pw <= 0.3:
        raise FigureError(f"{fw / _MM:.0f} mm is too narrow for {cols} panels; use a wider "
                          "figure or fewer columns")
    face = "none" if background is None else tuple(linear_to_srgb(np.asarray(background)))
    ink = text_color or ("black" if background is None or np.mean(background) > 0.5
                         else "white")
    fig = Figure(figsize=(fw, fh))
    fig.patch.set_facecolor(face)
    for k, p in enumerate(panels):
        r, c = divmod(k, cols)
        left = margin + c * (pw + gap + pad_left) + pad_left
        bottom = fh - margin - top - r * (cell + gap) - head - ph
        ax = fig.add_axes((left / fw, bottom / fh, pw / fw, ph / fh))
        shown = display_image(p.image, background)
        overlays.show_render(ax, shown)
        bar = scalebar is True or (scalebar == "first" and k == 0)
        p.overlays = _draw_overlays(ax, p, bar, axes, font_size, ink, _overlay_ink(shown))
        if p.title:
            ax.set_title(p.title, fontsize=font_size, color=ink, pad=2)
        if letters:
            fig.text((left - pad_left) / fw, (bottom + ph + head) / fh,
                     string.ascii_lowercase[k % 26],
                     fontsize=font_size + 2, fontweight="bold", color=ink, ha="left",
                     va="top")
        if colorbar == "each":
            cax = fig.add_axes(((left + 0.1 * pw) / fw,
                                (bottom - pad_bottom - 0.19) / fh,
                                0.8 * pw / fw, 0.07 / fh))
            _colorbar(cax, p, "horizontal", font_size, ink)
    if colorbar == "shared" and band:
        grid_w = fw - 2 * margin
        cax = fig.add_axes(((margin + 0.2 * grid_w) / fw, (margin + band - 0.19) / fh,
                            0.6 * grid_w / fw, 0.07 / fh))
        _colorbar(cax, panels[0], "horizontal", font_size, ink)
    elif colorbar == "shared":  # beside the grid (its height as measured above)
        grid_top = fh - margin - top - head
        above, below = max(0.1 * grid_h, above), 0.1 * grid_h + below
        cax = fig.add_axes(((fw - margin - bar_col + 0.14) / fw, (grid_top - grid_h + below) / fh,
                            BAR_WIDTH / fw, (grid_h - above - below) / fh))
        _colorbar(cax, panels[0], "vertical", font_size, ink)
    if title:
        fig.suptitle(title, fontsize=font_size + 1, color=ink, y=1 - margin / fh, va="top")
    return fig


def _overlay_ink(shown) -> str:
    """White or black, whichever stands out on a render as shown (a transparent one is
    judged over white, the page it will be printed on)."""
    rgb = shown[..., :3]
    if shown.shape[-1] == 4:
        rgb = rgb * shown[..., 3:] + (1 - shown[..., 3:])
    return "white" if np.median(rgb @ [0.2126, 0.7152, 0.0722]) < 0.5 else "black"


def _draw_overlays(ax, panel: Panel, scalebar: bool, axes: bool, font_size: float,
                   ink, over: str) -> dict:
    """Scale bar, axes (plain axes in world units for axis-aligned orthographic views, the
    projected bounding box otherwise) and orientation letters of one panel: ``ink`` outside
    the render, ``over`` on it."""
    drawn = {}
    aligned = overlays.axis_aligned(panel.camera) is not None
    if axes and aligned:
        drawn["axes"] = overlays.draw_frame_axes(ax, panel.camera, panel.units,
                                                 fontsize=_smaller(font_size, 0.5), color=ink)
    elif axes:
        if panel.bounds is None:
            raise FigureError("axes need the data's bounds (Panel.bounds = (lo, hi))")
        drawn["axes"] = overlays.draw_axes(ax, panel.camera, panel.bounds, panel.units,
                                           color="0.75" if over == "white" else "0.3",
                                           fontsize=_smaller(font_size, 1.5))
    if panel.space and aligned:
        drawn["orientation"] = overlays.draw_side_letters(ax, panel.camera, panel.space,
                                                          color=over, fontsize=font_size)
    elif panel.space:
        drawn["orientation"] = overlays.draw_orientation(ax, panel.camera, panel.space,
                                                         color=over,
                                                         fontsize=_smaller(font_size, 1))
    if scalebar:  # last, in a corner the labels above leave free
        drawn["scalebar"] = overlays.draw_scalebar(ax, panel.camera, panel.units, color=over,
                                                   fontsize=_smaller(font_size, 1),
                                                   avoid=list(ax.texts))
    return drawn


def _text_width(text: str, size: float) -> float:
    """Width in inches of one line of ``text`` at ``size`` points (matplotlib's font)."""
    from matplotlib.textpath import TextPath

    return TextPath((0, 0), text, size=size).get_extents().width / 72


def _legend_width(panel: Panel, size: float) -> float:
    """Inches a label map's legend takes: a swatch, a gap and its longest name."""
    from .colorbar import class_values

    names = panel.names or {}
    texts = [names.get(v, f"{v:g}") for v in class_values(panel.tf)] + [panel.label or ""]
    return 1.5 * size / 72 + max((_text_width(t, size) for t in texts if t), default=0.0)


def _smaller(font_size: float, by: float) -> float:
    """A secondary text's size: ``by`` points below the figure's, but not below
    :data:`MIN_FONT_PT` (unless the figure's own size is smaller)."""
    return min(font_size, max(MIN_FONT_PT, font_size - by))


def _colorbar(cax, panel: Panel, orientation: str, font_size: float, ink) -> None:
    from matplotlib import rc_context

    from .colorbar import draw_colorbar

    tf, label, units, opacity = panel.tf, panel.label or None, panel.value_units or None, True
    if tf.color_field is not None:  # the colours of the colour field; its opacity is not
        c0, c1 = tf.color_range     # a function of these values
        tf = tf.replace(color_field=None, color_range=None, vmin=c0, vmax=c1, scale="linear")
        units, opacity = None, False
    with rc_context({"font.size": _smaller(font_size, 1), "text.color": ink, "axes.labelcolor": ink,
                     "xtick.color": ink, "ytick.color": ink, "axes.edgecolor": ink}):
        draw_colorbar(cax, tf, label=label, units=units, orientation=orientation,
                      opacity=opacity, names=panel.names,
                      data_range=panel.value_range if opacity else None)
    data, across = ("y", "x") if orientation == "vertical" else ("x", "y")
    # sizes fixed now: relative ones ("small") would resolve against rcParams when saved
    cax.tick_params(axis=data, labelsize=_smaller(font_size, 1))
    cax.tick_params(axis=across, labelsize=_smaller(font_size, 1.5))
    label = getattr(cax, f"{data}axis").label
    label.set_fontsize(_smaller(font_size, 0.5))
    length = overlays.axes_inches(cax)[1 if data == "y" else 0]
    if " (" in label.get_text() and _text_width(label.get_text(), label.get_fontsize()) > length:
        label.set_text(label.get_text().replace(" (", "\n(", 1))  # units on a line of their own
    getattr(cax, f"{across}axis").label.set_fontsize(_smaller(font_size, 1))


def save(fig, path, dpi: float = 300, metadata: dict | None = None, depth: int = 8) -> Path:
    """Write ``fig`` atomically (format from the suffix): PNG or TIFF at ``dpi`` (the DPI is
    recorded in the file; ``depth=16`` keeps the renders at 16 bits, volplot.figure.deep),
    or PDF/SVG with vector text and lines, fonts embedded and the render as an embedded
    raster at its own resolution. ``metadata``: matplotlib's, with the keys of the format
    (SVG takes Dublin Core keys such as Description)."""
    from matplotlib import rc_context

    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in FORMATS:
        raise FigureError(f"{path}: a figure is written as one of {', '.join(FORMATS)}")
    if depth not in (8, 16):
        raise FigureError(f"depth={depth!r}: figure rasters are 8 or 16 bits")
    path.parent.mkdir(parents=True, exist_ok=True)
    if depth == 16 and suffix in (".png", ".tif", ".tiff"):
        from . import deep

        pixels = deep.raster16(fig, dpi)
        writer = deep.write_png16 if suffix == ".png" else deep.write_tiff16
        with replacing(path, check=check_image) as tmp:
            writer(tmp, pixels, dpi)
        return path
    kwargs = {"dpi": dpi, "facecolor": fig.get_facecolor()}
    if metadata and suffix in (".pdf", ".svg", ".png"):
        kwargs["metadata"] = metadata
    if suffix in (".tif", ".tiff"):
        kwargs["pil_kwargs"] = {"compression": "tiff_lzw", "dpi": (dpi, dpi)}
    with rc_context({"pdf.fonttype": 42, "ps.fonttype": 42, "svg.fonttype": "none"}), \
            replacing(path, check=check_image) as tmp:
        fig.savefig(tmp, format=suffix.lstrip(".").replace("tiff", "tif"), **kwargs)
    return path
