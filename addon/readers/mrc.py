"""MRC/CCP4 density maps and tomograms (``.mrc``, ``.map``, ``.ccp4``, ``.rec``) through
mrcfile, memory-mapped.

Axes: mrcfile returns the data ``[section, row, column]``; the header's ``mapc``, ``mapr``,
``maps`` say which of X, Y, Z the columns, rows and sections run along (1, 2, 3), and the
data are transposed as a view to ``[x, y, z]`` accordingly (the usual ``mapc, mapr, maps =
1, 2, 3`` is ``[z, y, x]`` storage). Spacing is the voxel size (``cella / mx``...) in Å,
units ``"Å"``. Origin: the header ``origin`` (x, y, z) when it is non-zero, else the start
indices (``nxstart, nystart, nzstart``, given along columns, rows, sections) times the voxel
size, as UCSF Chimera does. A volume stack (4-D) is a series of Volumes; a single image
(2-D) is refused. ``value_range`` in :func:`info` is the header's ``dmin``/``dmax``.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ReaderError
from ._common import build, describe, frame_keys, need, need_3d, reading, reorient


def load(path, **options) -> list:
    """Volumes of an MRC file (one per volume of a stack)."""
    mrc, data, axes, spacing, origin = _open(path)
    prov = {"axis_map": [int(mrc.header.mapc), int(mrc.header.mapr), int(mrc.header.maps)]}
    time = 0 if data.ndim == 4 else None
    return [build(reorient(data, [a + data.ndim - 3 for a in axes], fixed=f), path, "mrc",
                  spacing=spacing, origin=origin, units="Å",
                  provenance={**prov, **({"frame": f[0]} if f else {})}, options=options)
            for f in frame_keys(data.shape, time)]


def info(path, **_) -> dict:
    """Shape, mode, voxel size, origin and dmin/dmax from the header."""
    mrc, data, axes, spacing, origin = _open(path)
    h = mrc.header
    vrange = (float(h.dmin), float(h.dmax)) if h.dmax > h.dmin else None
    return describe(path, "mrc", [data.shape[a + data.ndim - 3] for a in axes], data.dtype,
                    spacing, origin, "Å", value_range=vrange,
                    frames=data.shape[0] if data.ndim == 4 else None)


def _open(path):
    mrcfile = need("mrcfile")
    _check_size(mrcfile, path)
    with reading(path, "MRC"), np.errstate(divide="ignore", invalid="ignore"):  # cella / 0
        mrc = mrcfile.mmap(str(path), mode="r")
        data = mrc.data
        h = mrc.header
        maps = [int(h.maps), int(h.mapr), int(h.mapc)]  # data axis 0, 1, 2 → world 1..3
        voxel = mrc.voxel_size
        spacing = (float(voxel.x), float(voxel.y), float(voxel.z))
        header_origin = np.array([float(h.origin.x), float(h.origin.y), float(h.origin.z)])
        starts = [int(h.nzstart), int(h.nystart), int(h.nxstart)]  # along data axes 0, 1, 2
    need_3d(data.shape, path)
    if sorted(maps) != [1, 2, 3]:
        raise ReaderError(f"{path}: header axis map mapc/mapr/maps = {maps[::-1]} is not a "
                          "permutation of 1, 2, 3")
    axes = tuple(maps.index(w) for w in (1, 2, 3))
    if np.any(header_origin):
        origin = tuple(header_origin)
    else:
        origin = tuple(starts[axes[w]] * spacing[w] for w in range(3))
    return mrc, data, axes, spacing, origin


def _check_size(mrcfile, path) -> None:
    """Refuse header sizes below 1 and a file shorter than its header claims (mrcfile's
    memmap only says "mmap length is greater than file size")."""
    with reading(path, "MRC"):
        with mrcfile.open(str(path), header_only=True) as mrc:
            h = mrc.header
            n, mode, extended = (int(h.nx), int(h.ny), int(h.nz)), int(h.mode), int(h.nsymbt)
        itemsize = mrcfile.utils.dtype_from_mode(mode).itemsize
    if min(n) < 1:
        raise ReaderError(f"{path}: the MRC header's sizes nx, ny, nz = {n} must be ≥ 1; the "
                          "file is damaged")
    need, size = 1024 + extended + math.prod(n) * itemsize, path.stat().st_size
    if size < need:
        raise ReaderError(f"{path} is truncated: its header claims {n[0]}×{n[1]}×{n[2]} voxels "
                          f"of mode {mode}, {need} bytes with the header, but the file holds "
                          f"{size}")

