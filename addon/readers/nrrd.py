"""NRRD files (``.nrrd``, and ``.nhdr`` detached headers) through pynrrd.

Axes: NRRD lists axes fastest first; pynrrd's ``index_order="F"`` (used here) returns the
data indexed in that order, so file axis 0 (fastest) is ``i``. ``space directions`` give the
index→world matrix (row ``a`` of pynrrd's array is the world step of axis ``a``) and ``space
origin`` the position of the first voxel. An axis-aligned matrix (diagonal up to swaps and
flips) is applied exactly by transposing and flipping the data, as for NIfTI; a rotated one
is refused unless ``oblique="index"`` (voxel grid kept, matrix recorded, rotation not
applied). Files without ``space directions`` use ``spacings`` and ``axis mins``. One axis
with no direction (``none``: time, list, vector components) gives a series of Volumes along
it. Units from ``space units`` (all three must agree). The data are read into memory.
"""

from __future__ import annotations

import math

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
    """Volumes of an NRRD file (one per entry of a non-spatial axis)."""
    nrrd = need("nrrd")
    header, spatial, series, (axes, flips, spacing, origin, notes) = _geometry(path, oblique)
    sizes = [int(n) for n in header["sizes"]]
    with reading(path, "NRRD"):
        check_voxels(sizes, str(path))  # before pynrrd allocates what the header claims
        try:
            data, _ = nrrd.read(str(path), index_order="F")
        except nrrd.NRRDError as exc:
            if not str(exc).startswith("Size of the data"):
                raise
            raise ReaderError(f"{path}: the data do not hold the {math.prod(sizes)} values "
                              f"its sizes {sizes} need; the file is truncated, or its sizes, "
                              "type or encoding are wrong") from None
    prov = {**notes, "space": header.get("space", "")}
    stored = [a for a in range(data.ndim) if a != series]  # axes/flips refer to these
    return [build(reorient(data, [stored[a] for a in axes], flips, fixed=f), path, "nrrd",
                  spacing=spacing, origin=origin, units=_units(header),
                  provenance={**prov, **({"frame": f[series]} if f else {})}, options=options)
            for f in frame_keys(data.shape, series)]


def info(path, oblique: str = "refuse", **_) -> dict:
    """Shape, type and geometry from the header alone."""
    header, spatial, series, (axes, _, spacing, origin, notes) = _geometry(path, oblique)
    sizes = [int(n) for n in header["sizes"]]
    return describe(path, "nrrd", [spatial[a] for a in axes], header["type"], spacing, origin,
                    _units(header), space=header.get("space"), encoding=header.get("encoding"),
                    frames=None if series is None else sizes[series], **notes)


def _geometry(path, oblique):
    nrrd = need("nrrd")
    with reading(path, "NRRD"):
        header = nrrd.read_header(str(path))
    missing = [k for k in ("type", "dimension", "sizes", "encoding") if k not in header]
    if missing:
        raise ReaderError(f"{path}: the NRRD header lacks the required field(s) "
                          f"{', '.join(missing)}; the file is damaged or not an NRRD file")
    sizes = [int(n) for n in header["sizes"]]
    need_3d(sizes, path)
    if len(sizes) != int(header["dimension"]) or min(sizes) < 1:
        raise ReaderError(f"{path}: the NRRD header's sizes {sizes} do not match its dimension "
                          f"{header['dimension']} (one size ≥ 1 per axis); the file is damaged")
    if header["type"] not in nrrd.reader._TYPEMAP_NRRD2NUMPY:
        raise ReaderError(f"{path}: NRRD type {header['type']!r} is not a number type volplot "
                          "reads (int8 … int64, uint8 … uint64, float, double)")
    if header["encoding"] not in _ENCODINGS:
        raise ReaderError(f"{path}: NRRD encoding {header['encoding']!r} is not one pynrrd "
                          f"reads ({', '.join(_ENCODINGS)}); re-save the file as raw or gzip")
    for field in ("space directions", "spacings", "axis mins"):
        if field in header and len(header[field]) != len(sizes):
            raise ReaderError(f"{path}: the NRRD field {field!r} has {len(header[field])} "
                              f"entries for {len(sizes)} axes; the header is damaged")
    if "space directions" in header:
        rows = np.array([np.full(3, np.nan) if r is None else r
                         for r in header["space directions"]], float)
        rows = rows.reshape(len(sizes), -1)
    else:
        steps = np.asarray(header.get("spacings", [1.0] * len(sizes)), float)
        axis = np.cumsum(np.isfinite(steps)) - 1  # the world axis of each spatial file axis
        rows = np.array([np.eye(3)[min(axis[a], 2)] * steps[a] for a in range(len(sizes))])
    nonspatial = [a for a in range(len(sizes)) if not np.all(np.isfinite(rows[a]))]
    if len(sizes) - len(nonspatial) != 3 or len(nonspatial) > 1 or rows.shape[1] != 3:
        raise ReaderError(f"{path}: needs three spatial axes and at most one other; sizes "
                          f"{sizes}, space directions {rows.tolist()}")
    series = nonspatial[0] if nonspatial else None
    spatial_axes = [a for a in range(len(sizes)) if a != series]
    matrix = rows[spatial_axes].T
    if "space origin" in header:
        origin = np.asarray(header["space origin"], float)
        if origin.shape != (3,):
            raise ReaderError(f"{path}: the NRRD space origin {origin.tolist()} is not three "
                              "numbers; the header is damaged")
    else:
        mins = np.asarray(header.get("axis mins", [0.0] * len(sizes)), float)
        origin = np.nan_to_num(mins[spatial_axes])
    spatial = [sizes[a] for a in spatial_axes]
    return header, spatial, series, axis_aligned(matrix, origin, spatial, path, oblique)


_ENCODINGS = ("raw", "ascii", "text", "txt", "gzip", "gz", "bzip2", "bz2")


def _units(header) -> str:
    units = {unit_name(u) for u in header.get("space units", [])}
    return units.pop() if len(units) == 1 else ""
