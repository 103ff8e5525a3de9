"""Where a view looks: the part of a volume its transfer function shows, inside the clipping.

``volplot.plot`` and the command line frame their cameras here, so a recipe's camera is
known before anything is rendered.

>>> import numpy as np
>>> from volplot import Volume
>>> from volplot.transfer import TransferFunction
>>> a = np.zeros((32, 32, 32), np.float32); a[4:10, 4:10, 4:10] = 1
>>> tf = TransferFunction.from_colormap("gray", vmin=0, vmax=1, opacity_from=0.5)
>>> box, points = visible_bounds(Volume.from_array(a), tf)
>>> box.tolist()
[[4.0, 4.0, 4.0], [9.0, 9.0, 9.0]]
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .camera import Camera
from .errors import CameraError

if TYPE_CHECKING:
    from .transfer import TransferFunction
    from .volume import Volume

#: A voxel counts as shown when a ray through the whole volume made of voxels like it
#: would reach this opacity (one 8-bit level).
VISIBLE = 1 / 255
FITS = ("visible", "grid")


def frame(volume, tf=None, view="figure", projection="PERSP", margin=0.05,
          resolution=(512, 512), clip_planes=(), clip_box=None, fit="visible") -> Camera:
    """The camera that shows what ``tf`` shows of ``volume`` inside the clipping
    (``fit="visible"``) or the whole grid (``fit="grid"``) from ``view``."""
    return frame_views(volume, tf, [view], projection, margin, resolution, clip_planes,
                       clip_box, fit)[0]


def frame_views(volume, tf=None, views=("figure",), projection="PERSP", margin=0.05,
                resolution=(512, 512), clip_planes=(), clip_box=None, fit="visible",
                whole_box: bool = False) -> list[Camera]:
    """:func:`frame` from each of ``views``, all at one scale (Camera.frame_views): the
    panels of a figure share their scale bar. ``whole_box`` fits the corners of the box
    of what is shown rather than the shown blocks (a figure draws its axes on that box)."""
    if fit not in FITS:
        raise CameraError(f"fit={fit!r}: use 'visible' (what the transfer function shows) "
                          "or 'grid' (the whole array)")
    box, points = visible_bounds(volume, tf if fit == "visible" else None, clip_planes,
                                 clip_box)
    return Camera.frame_views(box, list(views), projection=projection, margin=margin,
                              resolution=tuple(resolution),
                              points=None if whole_box else points)


def visible_bounds(volume: Volume, tf: TransferFunction | None = None, clip_planes=(),
                   clip_box=None):
    """What a view frames: ``(box, points)``. ``points`` are the corners of the tight boxes
    of the voxels the transfer function shows (see :data:`VISIBLE`) within each block of a
    grid of at most 64 blocks per axis, inside the clip planes and box; ``box`` is their
    bounding box. The view's margin
    holds the trilinear fall-off beyond them. The whole grid with its one-voxel fall-off
    (and no points) when the TF shows everything or nothing, or for label maps
    (``tests/bpy/test_framing.py``: the visible part fills the frame and nothing visible
    is cut off)."""
    spacing = np.asarray(volume.spacing, float)
    origin = np.asarray(volume.origin, float)
    shape = np.array(volume.shape)
    whole = np.stack([origin - spacing, origin + shape * spacing])
    if tf is None or volume.is_labels:
        return whole, None
    block = np.maximum(1, -(-shape // 64))
    cells = tuple(-(-shape // block))
    lo = np.full((3, *cells), np.iinfo(np.int64).max)
    hi = np.full((3, *cells), -1)
    ud = float(tf.unit_distance or volume.default_unit_distance)
    diagonal = float(np.linalg.norm((shape - 1) * spacing)) or ud
    threshold = -np.expm1(np.log1p(-VISIBLE) * ud / diagonal)  # α per unit distance
    ys, zs = (origin[a] + np.arange(shape[a]) * spacing[a] for a in (1, 2))
    for i0, slab in volume.slabs():
        seen = tf.shows(slab, threshold)
        if clip_planes or clip_box is not None:
            xs = origin[0] + (i0 + np.arange(len(slab))) * spacing[0]
            seen &= _kept(np.meshgrid(xs, ys, zs, indexing="ij"), clip_planes, clip_box)
        _add_slab_extents(lo, hi, i0, seen, block, cells)
    occupied = hi[0] >= 0
    if not occupied.any() or (occupied.all() and (lo.min(axis=(1, 2, 3)) == 0).all()
                              and (hi.max(axis=(1, 2, 3)) == shape - 1).all()):
        return whole, None
    a = origin + lo[:, occupied].T * spacing
    b = origin + hi[:, occupied].T * spacing
    points = np.concatenate([np.where(np.array(corner, bool), b, a)
                             for corner in np.ndindex(2, 2, 2)])
    box = np.stack([points.min(axis=0), points.max(axis=0)])
    flat = box[1] == box[0]
    if flat.any():  # one plane (a single voxel, say): frame its fall-off, a voxel each side
        return box + np.outer([-1.0, 1.0], np.where(flat, spacing, 0.0)), None
    return box, points


def _add_slab_extents(lo, hi, i0: int, seen: np.ndarray, block, cells) -> None:
    """Widen each block's tight index box (``lo``/``hi``: [axis, block x, y, z]) to the shown
    voxels of the x-slab ``seen`` that starts at x = ``i0``."""
    n, ny, nz = seen.shape
    bx, by, bz = (int(b) for b in block)
    cy, cz = cells[1], cells[2]
    padded = np.zeros((n, cy * by, cz * bz), bool)
    padded[:, :ny, :nz] = seen
    cube = padded.reshape(n, cy, by, cz, bz)
    along_y = cube.any(axis=4)  # [x, cell y, y in cell, cell z]
    along_z = cube.any(axis=2)  # [x, cell y, cell z, z in cell]
    shown = along_y.any(axis=2)  # [x, cell y, cell z]
    x = i0 + np.arange(n)
    cy0 = np.arange(cy)[:, None] * by
    cz0 = np.arange(cz)[None, :] * bz
    big = np.iinfo(np.int64).max
    firsts = (x[:, None, None], cy0 + along_y.argmax(axis=2), cz0 + along_z.argmax(axis=3))
    lasts = (x[:, None, None], cy0 + by - 1 - along_y[:, :, ::-1].argmax(axis=2),
             cz0 + bz - 1 - along_z[..., ::-1].argmax(axis=3))
    starts = np.flatnonzero(np.diff(x // bx, prepend=-1))  # first plane of each x block
    rows = x[starts] // bx
    for axis in range(3):
        first = np.where(shown, firsts[axis], big)
        last = np.where(shown, lasts[axis], -1)
        lo[axis, rows] = np.minimum(lo[axis, rows], np.minimum.reduceat(first, starts, axis=0))
        hi[axis, rows] = np.maximum(hi[axis, rows], np.maximum.reduceat(last, starts, axis=0))


def _kept(xyz, clip_planes, clip_box) -> np.ndarray:
    """Which world points the clip planes (keeping ``(x − point)·normal ≥ 0``) and the clip
    box keep."""
    keep = np.ones(xyz[0].shape, bool)
    for point, normal in clip_planes:
        keep &= sum((c - p) * n for c, p, n in zip(xyz, point, normal)) >= 0
    if clip_box is not None:
        for c, lo, hi in zip(xyz, *clip_box):
            keep &= (c >= lo) & (c <= hi)
    return keep
