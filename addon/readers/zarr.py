"""Zarr v2 stores (``.zarr`` folders) and OME-Zarr images, read lazily slab by slab.

OME-Zarr (a group with ``multiscales`` metadata): ``level=`` picks the resolution (default 0,
full resolution). Axes come from the metadata's ``axes`` names (``t``, ``c``, ``z``, ``y``,
``x``; without names, the last axes are taken as ``[.., z, y, x]``); spacing and origin from
the ``scale`` and ``translation`` coordinate transformations (dataset level, then multiscale
level), units from the space axes' ``unit``. A ``c`` axis with more than one channel needs
``channel=``; a ``t`` axis gives a time series.

Plain arrays: ``array=`` is the array's path inside a group (default: the only array with 3
or more axes); ``order="zyx"`` (default) or any naming of the stored axes as for HDF5, with
spacing from the attributes ``element_size_um``/``spacing``/``origin``/``units``.

Either way the array is wrapped in a lazy ``[x, y, z]`` view that reads one x-slab at a time.
"""

from __future__ import annotations

import struct
from numbers import Integral

import numpy as np

from ..errors import ReaderError
from ._common import (
    attr_geometry,
    build,
    describe,
    frame_keys,
    need,
    need_3d,
    parse_order,
    reading,
    reorient,
    unit_name,
)


def load(path, array: str | None = None, order: str = "zyx", level: int = 0,
         channel: int | None = None, **options) -> list:
    """Volumes of one zarr array (one per frame), lazily read; missing chunks (which zarr
    reads as the fill value) are warned about."""
    arr, geo = _open(path, array, order, level, channel)
    _warn_missing_chunks(arr, path)
    fixed, time = geo.pop("fixed"), geo.pop("time")
    axes, prov = geo.pop("axes"), geo.pop("provenance")
    keys = [{**fixed, **f} for f in frame_keys(arr.shape, time)]
    return [build(reorient(arr, axes, fixed=k), path, "zarr", **geo,
                  provenance={**prov, **({"frame": k[time]} if time is not None else {})},
                  options=options) for k in keys]


def info(path, array: str | None = None, order: str = "zyx", level: int = 0,
         channel: int | None = None, **_) -> dict:
    """Shape, dtype, geometry and the arrays in the store."""
    arr, geo = _open(path, array, order, level, channel)
    time = geo["time"]
    return describe(path, "zarr", [arr.shape[a] for a in geo["axes"]], arr.dtype,
                    geo["spacing"], geo["origin"], geo["units"], **geo["provenance"],
                    frames=None if time is None else arr.shape[time])


def _warn_missing_chunks(arr, path) -> None:
    stored, total = arr.nchunks_initialized, arr.nchunks
    if stored < total:
        import warnings

        warnings.warn(f"{path}: {total - stored} of {total} chunks of {arr.name or 'the array'}"
                      f" are missing from the store; zarr reads them as the fill value "
                      f"{arr.fill_value!r} (an unfinished write or a partial copy?)",
                      stacklevel=3)


def _open(path, array, order, level, channel):
    zarr = need("zarr")
    import os

    if os.path.isdir(path) and not any(os.path.exists(os.path.join(path, f))
                                       for f in (".zarray", ".zgroup")):
        raise ReaderError(f"{path}: a folder with no .zarray or .zgroup, so no zarr array or "
                          "group (an unfinished copy, or not a zarr v2 store?)")
    with reading(path, "zarr"):  # zarr parses metadata lazily: every access may fail
        root = zarr.open(str(path), mode="r")
        if isinstance(root, zarr.Array):
            return _checked(root, path), _plain(root, path, "", order)
        if "multiscales" in root.attrs and array is None:
            arr, geo = _ome(root, path, level, channel)
            return _checked(arr, path), geo
        arrays = {}

        def visit(name, obj):  # returning anything but None would stop the walk
            if isinstance(obj, zarr.Array):
                arrays[name] = obj.shape

        root.visititems(visit)
        volumes = [n for n, s in arrays.items() if len(s) >= 3]
        if array is None and len(volumes) != 1:
            raise ReaderError(f"{path}: choose an array with array=; it holds "
                              f"{arrays or 'none'}")
        name = array if array is not None else volumes[0]
        if name.strip("/") not in arrays:
            raise ReaderError(f"{path} has no array {name!r}; it holds {arrays or 'none'}")
        arr = root[name]
        return _checked(arr, path), _plain(arr, path, name, order)


def _checked(arr, path):
    """``arr``, refused when its metadata cannot describe data (chunks below 1); a Blosc
    compressor is wrapped so that each chunk's header is checked before c-blosc reads it."""
    if any(int(c) < 1 for c in arr.chunks):
        raise ReaderError(f"{path}: array {arr.name or '/'} has chunks {arr.chunks}; every "
                          "chunk size must be at least 1 (damaged .zarray)")
    codec = arr.compressor
    if codec is not None and codec.codec_id == "blosc" and not arr.filters:
        arr._compressor = CheckedBlosc(codec, int(np.prod(arr.chunks)) * arr.dtype.itemsize,
                                       f"{path}: array {arr.name or '/'}")
    return arr


class CheckedBlosc:
    """numcodecs' Blosc codec that first checks a chunk's 16-byte header: a damaged header
    (sizes that are not a whole chunk, a zero block size) makes c-blosc write past its
    buffer and crash the process; here it is a ReaderError naming the array."""

    def __init__(self, codec, nbytes: int, where: str):
        self.codec, self.nbytes, self.where = codec, nbytes, where

    def decode(self, buf, out=None):
        data = memoryview(buf).cast("B")
        # the header: version, versionlz, flags, typesize (bytes), then uint32 nbytes,
        # blocksize and cbytes, little-endian (c-blosc's blosc.h)
        sizes = struct.unpack_from("<III", data, 4) if len(data) >= 16 else None
        if sizes is not None:
            sizes = (sizes[0], sizes[2], sizes[1])  # (bytes, compressed, block)
        if sizes is None or sizes[0] != self.nbytes or sizes[1] != len(data) or \
                not 0 < sizes[2] <= self.nbytes:
            raise ReaderError(f"{self.where} has a damaged chunk: its Blosc header gives "
                              f"(bytes, compressed, block) = {sizes}, a chunk holds "
                              f"{self.nbytes} bytes in {len(data)} stored")
        return self.codec.decode(buf, out)

    def __getattr__(self, name):
        return getattr(self.codec, name)


def _plain(arr, path, name, order) -> dict:
    need_3d(arr.shape, path, f" in array {name!r}" if name else "")
    letters, time, axes = parse_order(order, arr.ndim, path)
    with reading(path, "zarr"):
        spacing, origin, units = attr_geometry(arr.attrs, letters, path)
    return {"axes": axes, "time": time, "fixed": {}, "spacing": spacing, "origin": origin,
            "units": units, "name": name.rsplit("/", 1)[-1] or None,
            "provenance": {"array": name, "order": letters}}


def _ome(root, path, level, channel):
    for name, value in (("level", level), ("channel", channel)):
        if value is not None and (isinstance(value, bool) or not isinstance(value, Integral)):
            raise ReaderError(f"{path}: {name}={value!r} must be a whole number (an index, "
                              "from 0)")
    with reading(path, "OME-Zarr"):
        ms = root.attrs["multiscales"][0]
        datasets = ms.get("datasets") or []
        if not datasets:
            raise ReaderError(f"{path}: the OME metadata lists no datasets (no resolution "
                              "levels)")
        if not 0 <= level < len(datasets):
            raise ReaderError(f"{path}: level={level} does not exist; it has levels "
                              f"0..{len(datasets) - 1}")
        where = datasets[level]["path"]
        if where not in root:
            raise ReaderError(f"{path}: level {level} names array {where!r}, which is not in "
                              "the store (a partial copy?)")
        arr = root[where]
        names = [a["name"] if isinstance(a, dict) else a for a in ms.get("axes", [])]
        names = [n.lower() for n in names] or list("tczyx"[-arr.ndim:])
        scale, shift = np.ones(arr.ndim), np.zeros(arr.ndim)
        for transforms in (datasets[level].get("coordinateTransformations", []),
                           ms.get("coordinateTransformations", [])):
            for tr in transforms:
                if tr["type"] not in ("scale", "translation"):
                    continue
                values = np.asarray(tr[tr["type"]], float)
                if values.shape != (arr.ndim,):
                    raise ReaderError(f"{path}: the OME {tr['type']} {tr[tr['type']]} does not "
                                      f"have one value for each of the image's {arr.ndim} axes")
                if tr["type"] == "scale":
                    scale, shift = scale * values, shift * values
                else:
                    shift = shift + values
    if not {"x", "y", "z"} <= set(names):
        raise ReaderError(f"{path}: a volume needs z, y and x axes, this image has axes "
                          f"{names} with shape {arr.shape}")
    fixed = {}
    if "c" in names:
        c, n = names.index("c"), arr.shape[names.index("c")]
        if channel is None and n > 1:
            raise ReaderError(f"{path} has {n} channels; choose one with channel=0..{n - 1}")
        fixed[c] = int(channel or 0)
    axes = tuple(names.index(c) for c in "xyz")
    units = {unit_name(a.get("unit", "")) for a in ms.get("axes", [])
             if isinstance(a, dict) and a.get("type") == "space"}
    return arr, {"axes": axes, "time": names.index("t") if "t" in names else None,
                 "fixed": fixed, "spacing": tuple(float(scale[a]) for a in axes),
                 "origin": tuple(float(shift[a]) for a in axes),
                 "units": units.pop() if len(units) == 1 else "", "name": ms.get("name"),
                 "provenance": {"array": datasets[level]["path"], "level": level,
                                "axes": names, "ome": ms.get("version", "")}}
