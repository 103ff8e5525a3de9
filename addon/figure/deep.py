"""16-bit figure rasters: the renders at their full precision inside matplotlib's (8-bit)
text, lines and colorbars.

The figure is drawn twice by Agg at the output DPI: once as it is, to find where each
render lands, and once with the renders hidden on a transparent figure, which gives every
other mark with its coverage. The 16-bit image is the figure's background, then each render
(display sRGB floats, resampled to its pixels as ``imshow(interpolation="none")`` does),
then those marks over it.

>>> import numpy as np
>>> from matplotlib.figure import Figure
>>> fig = Figure(figsize=(1, 1))
>>> ax = fig.add_axes((0, 0, 1, 1))
>>> im = ax.imshow(np.full((2, 2, 3), 0.5004), interpolation="none"); im.set_gid(RENDER)
>>> ax.set_axis_off()
>>> deep = raster16(fig, dpi=8)
>>> deep.shape, deep.dtype.name, int(deep[4, 4, 0])
((8, 8, 4), 'uint16', 32794)
"""

from __future__ import annotations

import struct
import zlib

import numpy as np

#: The gid of the image artists that hold renders (overlays.show_render sets it).
RENDER = "volplot-render"


def raster16(fig, dpi: float) -> np.ndarray:
    """The figure as (H, W, 4) uint16 RGBA at ``dpi``, renders at full precision."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    canvas = FigureCanvasAgg(fig)
    renders = [im for ax in fig.axes for im in ax.get_images() if im.get_gid() == RENDER]
    face = np.array(fig.patch.get_facecolor(), float)
    old_dpi = fig.dpi
    fig.dpi = dpi
    try:
        for im in renders:
            im.set_visible(False)
        fig.patch.set_alpha(0.0)
        canvas.draw()
        marks = np.asarray(canvas.buffer_rgba()).astype(np.float64) / 255.0
    finally:
        for im in renders:
            im.set_visible(True)
        fig.patch.set_facecolor(face)
        fig.dpi = old_dpi
    h, w = marks.shape[:2]
    out = np.broadcast_to(face, (h, w, 4)).copy()
    for im in renders:  # the axes' place in figure fractions, in this raster's pixels
        box = im.axes.get_position()
        _paste(out, np.asarray(im.get_array(), float),
               (box.x0 * w, box.x1 * w, (1 - box.y1) * h, (1 - box.y0) * h))
    alpha = marks[..., 3:]
    out[..., :3] = marks[..., :3] * alpha + out[..., :3] * (1 - alpha)
    out[..., 3:] = alpha + out[..., 3:] * (1 - alpha)
    return np.round(np.clip(out, 0, 1) * 65535).astype(np.uint16)


def _paste(out, image, box) -> None:
    """Composite ``image`` (display floats, straight alpha) over ``out`` inside ``box`` =
    (x0, x1, top, bottom) in pixels, each output pixel taking the image pixel under its
    centre (as ``imshow(interpolation="none")`` draws it)."""
    x0, x1, top, bottom = box
    c0, c1, r0, r1 = (int(round(v)) for v in box)
    if c1 <= c0 or r1 <= r0:
        return
    ih, iw = image.shape[:2]
    cols = np.clip(((np.arange(c0, c1) + 0.5 - x0) / (x1 - x0) * iw).astype(int), 0, iw - 1)
    rows = np.clip(((np.arange(r0, r1) + 0.5 - top) / (bottom - top) * ih).astype(int), 0,
                   ih - 1)
    patch = image[rows][:, cols]
    rgb = patch[..., :3]
    a = patch[..., 3:] if patch.shape[-1] == 4 else np.ones(patch.shape[:2] + (1,))
    region = out[r0:r1, c0:c1]
    region[..., :3] = rgb * a + region[..., :3] * (1 - a)
    region[..., 3:] = a + region[..., 3:] * (1 - a)


def write_png16(path, rgba16: np.ndarray, dpi: float) -> None:
    """A 16-bit RGBA PNG with its DPI (pHYs)."""
    h, w = rgba16.shape[:2]
    rows = np.ascontiguousarray(rgba16.astype(">u2")).reshape(h, w * 4).view(np.uint8)
    raw = np.concatenate([np.zeros((h, 1), np.uint8), rows], axis=1)  # filter 0 per row
    ppm = int(round(dpi / 0.0254))

    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(
            ">I", zlib.crc32(kind + data) & 0xFFFFFFFF)

    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 16, 6, 0, 0, 0))
                + chunk(b"pHYs", struct.pack(">IIB", ppm, ppm, 1))
                + chunk(b"IDAT", zlib.compress(raw.tobytes(), 6)) + chunk(b"IEND", b""))


def write_tiff16(path, rgba16: np.ndarray, dpi: float) -> None:
    """A 16-bit RGBA TIFF (LZW-free, zlib) with its DPI."""
    import tifffile

    tifffile.imwrite(path, rgba16, photometric="rgb", extrasamples=("unassalpha",),
                     resolution=(dpi, dpi), resolutionunit="INCH", compression="zlib")
