"""Scale bars, bounding-box axes and orientation letters drawn over a render, in its pixels.

Everything is placed by projecting world points through the same :class:`volplot.camera.
Camera` that Cycles rendered with, so it lands exactly on the image: the image Axes must
show the render with :func:`show_render` (data coordinates = render pixels, centre of the
top-left pixel at (0, 0), y down, as ``Camera.project`` returns them).

>>> from volplot.camera import Camera
>>> nice_length(37.0), nice_length(0.0042)
(20.0, 0.002)
>>> cam = Camera(position=(0, 0, 10), up=(0, 1, 0), projection="ORTHO", ortho_scale=4.0,
...              resolution=(200, 100))
>>> round(pixels_per_unit(cam), 6)  # 200 px across 4 world units
50.0
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import VolplotError

#: Letters for the positive end of each world axis, by anatomical space.
SPACES = {"RAS": "RAS", "LPS": "LPS"}
_OPPOSITE = {"R": "L", "L": "R", "A": "P", "P": "A", "S": "I", "I": "S"}
_HALO = 1.5  # outline width (points) that keeps overlay lines visible on any background
# Text gets no outline: matplotlib draws outlined text as paths, and figure text must stay
# text in PDF and SVG.


def nice_length(longest: float) -> float:
    """The largest 1-2-5 × 10^k length not longer than ``longest`` (> 0)."""
    if not longest > 0 or not math.isfinite(longest):
        raise VolplotError(f"a scale bar needs a positive length, not {longest!r}")
    k = math.floor(math.log10(longest))
    for step in (5.0, 2.0, 1.0):
        length = step * 10.0**k
        if length <= longest * (1 + 1e-12):
            return float(f"{length:.12g}")
    return float(f"{10.0 ** (k - 1) * 5:.12g}")


def number_text(v) -> str:
    """A tick value as the figures print it: the shortest form, with a true minus sign.

    >>> number_text(-0.5), number_text(2.0)
    ('−0.5', '2')
    """
    return true_minus(f"{v:g}")


def true_minus(text: str) -> str:
    """``text`` with its hyphens as minus signs (U+2212), as figures print numbers."""
    return text.replace("-", "−")


def pixels_per_unit(camera, at=None) -> float:
    """Render pixels per world unit across the image at world point ``at`` (default: the
    camera's target); exact in orthographic views, at that depth in perspective."""
    at = np.asarray(camera.target if at is None else at, float)
    right = camera.rotation()[:, 0]
    x, y, _ = camera.project(np.stack([at, at + right]))
    return float(math.hypot(x[1] - x[0], y[1] - y[0]))


def show_render(ax, rgba_srgb) -> None:
    """Show an (H, W, 3|4) display-ready image in ``ax`` with pixel data coordinates."""
    h, w = rgba_srgb.shape[:2]
    image = ax.imshow(rgba_srgb, extent=(-0.5, w - 0.5, h - 0.5, -0.5), interpolation="none",
                      origin="upper")
    image.set_gid("volplot-render")  # what a 16-bit raster keeps at full precision (deep)
    ax.set_xlim(-0.5, w - 0.5)
    ax.set_ylim(h - 0.5, -0.5)
    ax.set_axis_off()


def _halo(color):
    from matplotlib import patheffects

    other = "black" if _luminance(color) > 0.5 else "white"
    return [patheffects.withStroke(linewidth=_HALO, foreground=other)]


def _luminance(color) -> float:
    from matplotlib.colors import to_rgb

    r, g, b = to_rgb(color)
    return 0.2126 * r + 0.7152 * g + 0.0722 * b


#: Where a scale bar may go, in the order tried (the orientation triad takes upper right).
CORNERS = ("lower right", "lower left", "upper left", "upper right")


def draw_scalebar(ax, camera, units: str = "", fraction: float = 0.25, length=None,
                  color="white", location: str = "lower right", fontsize=7,
                  avoid=()) -> dict:
    """A bar of a round world ``length`` (default: the 1-2-5 length nearest below
    ``fraction`` of the image width) in the render's pixels, labelled with its length and
    ``units``; in perspective the length holds at the target's depth, and the label says so.

    ``location`` is one of :data:`CORNERS`; with ``avoid`` (artists already drawn, such as
    the axes' labels) the bar goes to the first corner, from ``location`` on, where it
    overlaps none of them (``location`` if none is free).

    Returns {"length": world length, "pixels": its length in render pixels, "line": …,
    "text": …, "location": the corner used}.
    """
    if location not in CORNERS:
        raise VolplotError(f"scale bar location {location!r}: use one of {list(CORNERS)}")
    w = camera.resolution[0]
    length = float(length) if length is not None else nice_length(
        fraction * w / pixels_per_unit(camera))
    label = f"{length:g} {'voxel' if units == 'voxels' and length == 1 else units}".strip()
    if camera.projection != "ORTHO":
        label += " (at centre)"
    boxes = [a.get_window_extent() for a in avoid]
    order = [location] + [c for c in CORNERS if c != location] if boxes else [location]
    for corner in order:
        bar = _scalebar_at(ax, camera, length, label, color, corner, fontsize)
        if not any(b.overlaps(mine) for b in boxes
                   for mine in (bar["line"].get_window_extent(),
                                bar["text"].get_window_extent())):
            return bar
        bar["line"].remove()
        bar["text"].remove()
    return _scalebar_at(ax, camera, length, label, color, location, fontsize)


def _scalebar_at(ax, camera, length: float, label: str, color, corner: str,
                 fontsize) -> dict:
    """The bar and its label drawn in ``corner`` (label on the image's inner side)."""
    w, h = camera.resolution
    pixels = length * pixels_per_unit(camera)
    pad = 0.05 * min(w, h)
    right, lower = corner.endswith("right"), corner.startswith("lower")
    x1 = w - 0.5 - pad if right else -0.5 + pad + pixels
    x0, y = x1 - pixels, (h - 0.5 - pad) if lower else (-0.5 + pad)
    (line,) = ax.plot([x0, x1], [y, y], color=color, linewidth=2, solid_capstyle="butt",
                      path_effects=_halo(color))
    text = ax.text(x1 if right else x0, y - 0.02 * h if lower else y + 0.02 * h, label,
                   color=color, va="bottom" if lower else "top",
                   ha="right" if right else "left", fontsize=fontsize)
    return {"length": length, "pixels": pixels, "line": line, "text": text,
            "location": corner}


def box_edges(bounds) -> list[tuple[int, np.ndarray, np.ndarray]]:
    """The 12 edges of an axis-aligned box as (axis, start, end) in world units."""
    lo, hi = (np.asarray(b, float) for b in bounds)
    edges = []
    for axis in range(3):
        b, c = [a for a in range(3) if a != axis]
        for vb in (lo[b], hi[b]):
            for vc in (lo[c], hi[c]):
                start = np.empty(3)
                start[axis], start[b], start[c] = lo[axis], vb, vc
                end = start.copy()
                end[axis] = hi[axis]
                edges.append((axis, start, end))
    return edges


def draw_axes(ax, camera, bounds, units: str = "", labels=("x", "y", "z"), color="0.75",
              fontsize=6, nticks: int = 4) -> dict:
    """The data's bounding box (world ``bounds`` = (lo, hi)) with round ticks in data
    units along one outer edge per axis, projected through ``camera``.

    For each axis the tick edge is the parallel edge drawn farthest from the box's
    projected centre, towards the image's bottom (x, y) or left (z); it carries as many
    ticks (up to ``nticks``) as its labels fit side by side, and none when even two would
    overlap (an edge seen end on). Returns {"edges": [(axis, (x0, y0), (x1, y1))],
    "ticks": {axis: (values, px, py)}}.
    """
    lo, hi = (np.asarray(b, float) for b in bounds)
    centre = camera.project((lo + hi) / 2)
    cx, cy = float(centre[0]), float(centre[1])
    drawn, ticks = [], {}
    best = {}
    for axis, start, end in box_edges((lo, hi)):
        x, y, _ = camera.project(np.stack([start, end]))
        ax.plot(x, y, color=color, linewidth=0.6, solid_capstyle="round")
        drawn.append((axis, (float(x[0]), float(y[0])), (float(x[1]), float(y[1]))))
        mx, my = x.mean(), y.mean()
        score = (my - cy) if axis < 2 else (cx - mx)
        if axis not in best or score > best[axis][0]:
            best[axis] = (score, start, mx, my)
    points_per_pixel = 72 * axes_inches(ax)[0] / camera.resolution[0]
    for axis, (_, start, mx, my) in best.items():
        end = start.copy()
        end[axis] = hi[axis]
        ex, ey, _ = camera.project(np.stack([start, end]))
        along = np.array([ex[1] - ex[0], ey[1] - ey[0]]) * points_per_pixel
        span = float(np.linalg.norm(along))
        d = np.abs(along) / (span or 1.0)

        def fits(values, d=d, span=span):  # neighbours' labels clear across or down
            apart = span / max(len(values) - 1, 1)
            across = fontsize * (0.62 * _widest(values) + 0.3)
            return len(values) > 1 and (apart * d[0] >= across or apart * d[1] >= 1.3 * fontsize)

        values = fitting_ticks(lo[axis], hi[axis], nticks, fits, least=0)
        if not values:  # an edge seen end on: no room for two labels
            continue
        points = np.repeat(start[None], len(values), axis=0)
        points[:, axis] = values
        px, py, _ = camera.project(points)
        out = np.array([mx - cx, my - cy])
        out /= np.linalg.norm(out) or 1.0
        tick = 0.012 * max(camera.resolution)
        align = _away(out)
        texts = []
        for v, x, y in zip(values, px, py):
            ax.plot([x, x + out[0] * tick], [y, y + out[1] * tick], color=color, linewidth=0.6)
            texts.append(ax.text(x + out[0] * 1.8 * tick, y + out[1] * 1.8 * tick, number_text(v),
                                 color=color, fontsize=fontsize, **align))
        name = f"{labels[axis]} ({units})" if units else labels[axis]
        reach = 1.8 * tick + _depth(ax, texts, out) + tick
        upright = abs(out[0]) > 2 * abs(out[1])  # beside an upright edge: read bottom to top
        ax.text(mx + out[0] * reach, my + out[1] * reach, name, color=color,
                fontsize=fontsize, **({"rotation": 90, "ha": align["ha"], "va": "center"}
                                      if upright else align))
        ticks[axis] = (values, px, py)
    return {"edges": drawn, "ticks": ticks}


def fitting_ticks(lo: float, hi: float, nticks: int, fits, least: int = 2) -> list[float]:
    """Round (1-2-5) tick values within [lo, hi]: the most, up to ``nticks``, that
    ``fits(values)`` accepts, down to the outermost two of the coarsest; when none fits,
    those of ``least`` ticks (none for 0)."""
    from matplotlib.ticker import MaxNLocator

    slack = 1e-9 * abs(hi - lo)
    for n in range(nticks, 1, -1):
        values = [v for v in MaxNLocator(n, steps=[1, 2, 5, 10]).tick_values(lo, hi)
                  if lo - slack <= v <= hi + slack]
        if n <= least or fits(values):
            return values
    ends = values[:: max(len(values) - 1, 1)]
    return ends if len(ends) == 2 and fits(ends) else []


def _widest(values) -> int:
    """Characters in the longest of ``values``' labels."""
    return max((len(number_text(v)) for v in values), default=0)


def _away(out) -> dict:
    """Text alignment that puts a label on the ``out`` side of its anchor (image
    coordinates, y down), so that it grows away from the edge it labels."""
    ha = "left" if out[0] > 0.38 else "right" if out[0] < -0.38 else "center"
    va = "top" if out[1] > 0.38 else "bottom" if out[1] < -0.38 else "center"
    return {"ha": ha, "va": va}


def _depth(ax, texts, out) -> float:
    """How far the largest of ``texts`` reaches along ``out``, in image pixels."""
    to_data = ax.transData.inverted()
    depth = 0.0
    for text in texts:
        box = text.get_window_extent()
        (x0, y0), (x1, y1) = to_data.transform([[box.x0, box.y0], [box.x1, box.y1]])
        depth = max(depth, abs(x1 - x0) * abs(out[0]) + abs(y1 - y0) * abs(out[1]))
    return depth


def draw_orientation(ax, camera, space: str = "RAS", color="white", fontsize=7,
                     size: float = 0.07) -> dict:
    """Anatomical orientation letters (R/L, A/P, S/I) for data in ``space`` coordinates
    (``"RAS"``: NIfTI; ``"LPS"``: DICOM): a small triad in the upper-right corner whose arms
    are the world axes projected through ``camera``, each labelled with the letter of the
    direction it points to. Returns {letter: (dx, dy)} of the arm directions on screen."""
    if space not in SPACES:
        raise VolplotError(f"orientation space {space!r}: use one of {sorted(SPACES)}")
    w, h = camera.resolution
    arm = size * min(w, h)
    ox, oy = w - 0.5 - 0.08 * min(w, h) - arm, -0.5 + 0.08 * min(w, h) + arm
    origin = np.asarray(camera.target, float)
    scale = 1.0 / pixels_per_unit(camera)
    x0, y0, _ = camera.project(origin)
    arms = {}
    for axis, letter in enumerate(SPACES[space]):
        tip = origin.copy()
        tip[axis] += scale
        x1, y1, _ = camera.project(tip)
        d = np.array([float(x1 - x0), float(y1 - y0)])
        if np.linalg.norm(d) < 0.2:  # the axis points at the viewer: show the letter there
            letter = letter if camera.forward[axis] < 0 else _OPPOSITE[letter]
            ax.text(ox, oy, letter, color=color, fontsize=fontsize, ha="center", va="center")
            arms[letter] = (0.0, 0.0)
            continue
        ax.plot([ox, ox + d[0] * arm], [oy, oy + d[1] * arm], color=color, linewidth=0.8,
                path_effects=_halo(color))
        ax.text(ox + d[0] * arm * 1.45, oy + d[1] * arm * 1.45, letter, color=color,
                fontsize=fontsize, ha="center", va="center")
        arms[letter] = (float(d[0]), float(d[1]))
    return arms


def axis_aligned(camera):
    """For an orthographic view along a world axis: ((axis, sign) across the image,
    (axis, sign) up the image); else None. Such views get plain 2-D axes in world units."""
    if camera.projection != "ORTHO":
        return None
    rot = camera.rotation()
    out = []
    for column in (0, 1):  # the camera's right and up, in world coordinates
        v = rot[:, column]
        axis = int(np.argmax(np.abs(v)))
        if abs(abs(v[axis]) - 1) > 1e-9:
            return None
        out.append((axis, int(np.sign(v[axis]))))
    return tuple(out)


def draw_frame_axes(ax, camera, units: str = "", labels=("x", "y", "z"), nticks: int = 5,
                    color=None, fontsize=6) -> dict:
    """Plain axes around an axis-aligned orthographic render: round ticks in world units at
    the pixels the camera projects them to (at most ``nticks``, fewer where their labels
    would not fit side by side in the panel), and axis labels with units (a reversed axis,
    values falling to the right or downwards, is labelled with an arrow). Returns
    {"x": (axis, values, pixels), "y": (axis, values, pixels)}."""
    aligned = axis_aligned(camera)
    if aligned is None:
        raise VolplotError("frame axes need an orthographic view along a world axis; use "
                           "draw_axes (the projected box) for other views")
    w, h = camera.resolution
    centre = np.asarray(camera.target, float)
    ppu = pixels_per_unit(camera)
    cx, cy, _ = camera.project(centre)
    out = {}
    for key, (axis, sign), (c_px, size) in (("x", aligned[0], (float(cx), w)),
                                            ("y", aligned[1], (float(cy), h))):
        step = 1.0 if key == "x" else -1.0  # screen y grows downwards
        ends = [centre[axis] + sign * step * (p - c_px) / ppu for p in (-0.5, size - 0.5)]
        lo, hi = min(ends), max(ends)
        room = 72 * axes_inches(ax)[0 if key == "x" else 1]

        def fits(values, across=key == "x", room=room):  # side by side within the panel
            each = fontsize * (0.62 * _widest(values) + 0.9) if across else fontsize * 1.6
            return len(values) * each <= room

        values = fitting_ticks(lo, hi, nticks, fits)
        pixels = [c_px + sign * step * (v - centre[axis]) * ppu for v in values]
        name = f"{labels[axis]} ({units})" if units else labels[axis]
        if sign < 0:  # values fall to the right (x) or upwards (y)
            name = f"← {name}" if key == "x" else f"{name} ↓"
        setter = ax.set_xticks if key == "x" else ax.set_yticks
        setter(pixels, [number_text(v) for v in values])
        (ax.set_xlabel if key == "x" else ax.set_ylabel)(
            name, fontsize=fontsize, **({"color": color} if color else {}))
        out[key] = (axis, values, pixels)
    ax.set_axis_on()
    ax.tick_params(labelsize=fontsize, length=2.5, width=0.5, pad=1.5,
                   **({"colors": color} if color else {}))
    for spine in ax.spines.values():
        spine.set_linewidth(0.5)
    return out


def axes_inches(ax) -> tuple[float, float]:
    """The width and height of ``ax`` on its figure, in inches."""
    box = ax.get_position()
    fw, fh = ax.figure.get_size_inches()
    return box.width * fw, box.height * fh


def draw_side_letters(ax, camera, space: str = "RAS", color="white", fontsize=7) -> dict:
    """Orientation letters at the left and right edges of an axis-aligned view (e.g. P and
    A on a lateral view of RAS data). Returns {"left": letter, "right": letter}."""
    if space not in SPACES:
        raise VolplotError(f"orientation space {space!r}: use one of {sorted(SPACES)}")
    aligned = axis_aligned(camera)
    if aligned is None:
        raise VolplotError("side letters need an orthographic view along a world axis")
    axis, sign = aligned[0]
    positive = SPACES[space][axis]
    right = positive if sign > 0 else _OPPOSITE[positive]
    w, h = camera.resolution
    pad = 0.04 * w
    for x, letter, ha in ((-0.5 + pad, _OPPOSITE[right], "left"),
                          (w - 0.5 - pad, right, "right")):
        ax.text(x, (h - 1) / 2, letter, color=color, fontsize=fontsize, ha=ha, va="center")
    return {"left": _OPPOSITE[right], "right": right}
