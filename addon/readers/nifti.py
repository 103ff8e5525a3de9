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
``scl_inter``) are applied as nibabel does. ``.nii`` is read lazily (memory-mapped);
``.nii.gz`` is decompressed into memory (gzip cannot be read slab-wise).
"""

from __future__ import annotations

import numpy as np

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
        source = img.dataobj
        if str(path).lower().endswith(".gz"):
            source = np.asanyarray(source)
        dtype = np.asarray(source[(slice(0, 1),) * len(source.shape)]).dtype
    dropped = {a: 0 for a in range(len(shape), len(source.shape))}  # trailing length-1 axes
    return [build(reorient(source, axes, flips, fixed={**dropped, **f}, dtype=dtype), path,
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
        shape = tuple(int(n) for n in img.shape)
        affine = np.asarray(img.affine, float)
    while len(shape) > 3 and shape[-1] == 1:
        shape = shape[:-1]
    need_3d(shape, path)
    if len(shape) > 4:
        raise ReaderError(f"{path}: {len(shape)}-D image {shape}; volplot reads 3-D volumes and "
                          "4-D time series")
    return img, shape, axis_aligned(affine[:3, :3], affine[:3, 3], shape, path, oblique)


def _units(img) -> str:
    return unit_name(img.header.get_xyzt_units()[0])
