"""NIfTI-1/2 images (``.nii``, ``.nii.gz``) through nibabel.

Axes: voxel ``(i, j, k)`` maps to world (scanner RAS+ mm) by the image affine (sform, else
qform). When that affine is axis-aligned, i.e. a diagonal up to axis swaps and sign flips
(the common case), the data are transposed and flipped as a view so that the Volume's
``[x, y, z]`` are the world's R, A, S axes: spacing is ``|zooms|``, origin the world position
of the reoriented first voxel, so every voxel lands where the affine puts it. Rotated
(oblique) affines are refused unless ``oblique="index"``, which keeps the voxel grid
(spacing = voxel sizes, origin = affine translation) and records the full affine, with a
warning, without applying the rotation. The affine is always kept in provenance.

A 4-D image is a time series (one Volume per volume along the 4th axis); trailing length-1
axes are dropped. Units from ``xyzt_units`` (mm, µm, m). Scale factors (``scl_slope``,
``scl_inter``) are applied slab by slab (:class:`Scaled`), never to the whole image at once.
``.nii`` is read lazily (memory-mapped); ``.nii.gz`` is decompressed into memory in its stored
type (gzip cannot be read slab-wise).
"""

from __future__ import annotations

import os

import numpy as np

from ..budget import check_voxels
from ..errors import ReaderError
from ._common import (
    axis_aligned,
    build,
    describe,
    frame_keys,
    need,
    need_3d,
    reading,
    reorient,
    unit_name,
)


def load(path, oblique: str = "refuse", **options) -> list:
    """Volumes of a NIfTI image (one per frame)."""
    img, shape, (axes, flips, spacing, origin, notes) = _open(path, oblique)
    with reading(path, "NIfTI"):
        proxy = img.dataobj
        raw = proxy.get_unscaled()  # a memmap for .nii, in memory (stored dtype) for .nii.gz
        slope, inter = float(proxy.slope), float(proxy.inter)
    source = raw if (slope, inter) == (1.0, 0.0) else Scaled(raw, slope, inter)
    dropped = {a: 0 for a in range(len(shape), len(source.shape))}  # trailing length-1 axes
    return [build(reorient(source, axes, flips, fixed={**dropped, **f}), path,
                  "nifti", spacing=spacing, origin=origin, units=_units(img),
                  provenance={**notes, **({"frame": f[3]} if f else {})}, options=options)
            for f in frame_keys(shape, 3 if len(shape) == 4 else None)]


def info(path, oblique: str = "refuse", **_) -> dict:
    """Shape, dtype, geometry and calibration range from the header."""
    img, shape, (axes, _, spacing, origin, notes) = _open(path, oblique)
    header = img.header
    cal = (float(header["cal_min"]), float(header["cal_max"]))
    return describe(path, "nifti", [shape[a] for a in axes], img.get_data_dtype(), spacing,
                    origin, _units(img), frames=shape[3] if len(shape) == 4 else None,
                    value_range=cal if cal[1] > cal[0] else None, **notes)


def _open(path, oblique):
    nib = need("nibabel")
    with reading(path, "NIfTI"):
        img = nib.load(str(path))
        shape = tuple(int(n) for n in img.header["dim"][1:1 + int(img.header["dim"][0])])
        affine = np.asarray(img.affine, float)
        bad = [(a, n) for a, n in enumerate(shape) if n < 1]
        if bad:
            raise ReaderError(f"{path}: the header gives size {bad[0][1]} along axis "
                              f"{bad[0][0]}; sizes must be ≥ 1 (a damaged header)")
        check_voxels(shape, f"{path}: the header's image")  # before anything is mapped
        if not str(path).lower().endswith(".gz"):
            need_bytes = int(img.dataobj.offset) + int(np.prod(shape)) * \
                img.get_data_dtype().itemsize
            have = os.path.getsize(path)
            if have < need_bytes:
                raise ReaderError(f"{path} is truncated: its header needs {need_bytes} bytes, "
                                  f"the file has {have}")
    while len(shape) > 3 and shape[-1] == 1:
        shape = shape[:-1]
    need_3d(shape, path)
    if len(shape) > 4:
        raise ReaderError(f"{path}: {len(shape)}-D image {shape}; volplot reads 3-D volumes and "
                          "4-D time series")
    return img, shape, axis_aligned(affine[:3, :3], affine[:3, 3], shape, path, oblique)


def _units(img) -> str:
    """The world length unit from ``xyzt_units`` ("" for codes NIfTI does not define)."""
    try:
        return unit_name(img.header.get_xyzt_units()[0])
    except KeyError:  # a damaged or foreign xyzt_units byte
        return ""


class Scaled:
    """``raw * slope + inter`` as float32, computed only for the block asked for (a scaled
    512 MiB uint16 image would be 2 GiB as nibabel's float64 array)."""

    def __init__(self, raw, slope: float, inter: float):
        self.raw, self.slope, self.inter = raw, slope, inter
        self.shape, self.dtype = raw.shape, np.dtype(np.float32)

    #: Bytes of float64 temporaries at a time (nibabel's arithmetic, then float32).
    TEMP_BYTES = 8 * 2**20

    def __getitem__(self, key):
        raw = self.raw[key]
        out = np.empty(np.shape(raw), np.float32)
        if out.ndim == 0:
            return np.float32(float(raw) * self.slope + self.inter)
        rows = max(1, self.TEMP_BYTES // max(1, 8 * out[:1].size))
        for i in range(0, len(out), rows):
            block = np.array(raw[i:i + rows], np.float64)
            block *= self.slope
            block += self.inter
            out[i:i + rows] = block
        return out
