"""TIFF stacks through tifffile: multi-page files, OME-TIFF, ImageJ hyperstacks and folders
of numbered 2-D slices.

Axes: TIFF stores images ``[z, y, x]`` (pages of rows), so the data are transposed to
``[x, y, z]``. The series' axis letters decide the rest: ``T`` is a time series (a list),
``C`` (channels) and ``S`` (RGB samples) need ``channel=`` when longer than 1, a generic
page axis (``Q``/``I``) is z, length-1 axes are dropped; 2-D images are refused.
Spacing and units: OME-TIFF ``PhysicalSizeX/Y/Z`` with their units (OME's default µm);
ImageJ files ``1/XResolution``, ``1/YResolution`` and the ``spacing`` entry (z) with
``unit``; plain TIFF files carry no usable spacing (their resolution tags are display dpi),
so spacing comes from the options (default 1). Origin is 0 unless given.

A folder of slices is sorted naturally (``s2.tif`` before ``s10.tif``), slice i is z = i,
all slices must be 2-D with one shape; x/y spacing comes from the first slice's metadata.
Data are read into memory.
"""

from __future__ import annotations

import struct

import numpy as np

from ..budget import check_voxels
from ..errors import ReaderError
from ._common import build, describe, frame_keys, natural_sorted, need, reading, reorient, unit_name


def _series(tif, path, series: int | None):
    """The image series to read: the only one, or ``series`` of several (never the first
    silently)."""
    _check_chain(tif, path)
    n = len(tif.series)
    if n == 0:
        raise ReaderError(f"{path}: no images in this TIFF file (its first page cannot be "
                          "found: damaged, or not a TIFF file)")
    if series is None:
        if n > 1:
            shapes = "; ".join(f"{k}: {s.axes} {tuple(s.shape)}" for k, s in enumerate(tif.series))
            raise ReaderError(f"{path} holds {n} image series ({shapes}); choose one with "
                              "series=k")
        series = 0
    if not 0 <= int(series) < n:
        raise ReaderError(f"{path} has no series {series}; it holds {n} (0 … {n - 1})")
    chosen = tif.series[int(series)]
    _check_complete(tif, chosen, path)
    check_voxels(chosen.shape, f"{path}: its image series")  # before tifffile allocates it
    return chosen


def _check_chain(tif, path) -> None:
    """Refuse a chain of pages that loops back (a damaged next-page offset): tifffile follows
    such a loop for ever unless it meets it at exactly its 100th page. Then have tifffile
    index every page: unindexed, its ``series`` can step past the last page for ever
    (tifffile 2026.3.3, on a damaged 509-byte file the fuzzer found)."""
    _walk_chain(tif, path)
    len(tif.pages)


def _walk_chain(tif, path) -> None:
    fmt, fh = tif.tiff, tif.filehandle
    try:
        offset = tif.pages.first.offset
    except IndexError:  # no first page: _series says so
        return
    seen = set()
    while 0 < offset < fh.size:
        if offset in seen:
            raise ReaderError(f"{path} is damaged: its chain of pages loops back to the page at "
                              f"byte {offset} after {len(seen)} pages; repair the file, or save "
                              "the pages before the loop as a new one")
        seen.add(offset)
        try:
            fh.seek(offset)
            (tags,) = struct.unpack(fmt.tagnoformat, fh.read(fmt.tagnosize))
            if tags > 4096:  # where tifffile stops too
                return
            fh.seek(offset + fmt.tagnosize + tags * fmt.tagsize)
            (offset,) = struct.unpack(fmt.offsetformat, fh.read(fmt.offsetsize))
        except struct.error:  # the chain ends in the file's last bytes
            return


def _check_complete(tif, series, path) -> None:
    """A truncated file: its pages' pixel data (or the pages themselves) end past the end
    of the file, which tifffile reads as zeros or drops with a log message."""
    size = tif.filehandle.size
    if getattr(series, "dataoffset", None) is not None:  # one contiguous block (ImageJ)
        end = int(series.dataoffset) + int(series.nbytes)
        if end > size:
            raise ReaderError(f"{path} is truncated: its pixels end at byte {end}, the file "
                              f"at {size}")
        return
    pages = [p for p in series.pages if p is not None]
    expected = int(np.prod(series.shape[:-2])) if len(series.shape) > 2 else 1
    if len(pages) < expected and not series.is_multifile:
        raise ReaderError(f"{path} is truncated: {len(pages)} of its {expected} pages are in "
                          "the file")
    for k, page in enumerate(pages):
        offsets, counts = getattr(page, "dataoffsets", ()), getattr(page, "databytecounts", ())
        end = max((o + c for o, c in zip(offsets, counts)), default=0)
        if end > size:
            raise ReaderError(f"{path} is truncated: page {k}'s pixels end at byte {end}, the "
                              f"file at {size}")


def load(path, channel: int | None = None, series: int | None = None, **options) -> list:
    """Volumes of a TIFF file or slice folder (one per time point); ``series`` picks one
    image series of a file holding several."""
    tifffile = need("tifffile")
    if path.is_dir():
        files = _slices(path)
        with reading(files[0], "TIFF"), tifffile.TiffFile(files[0]) as tif:
            spacing, units, how = _spacing(tif)
        data = _stack(files, tifffile)
        prov = {"slices": [f.name for f in files], "spacing_from": how}
        return [build(reorient(data, (2, 1, 0)), path, "tiff", spacing=spacing, units=units,
                      provenance=prov, options=options)]
    with reading(path, "TIFF"), tifffile.TiffFile(path) as tif:
        chosen = _series(tif, path, series)
        axes, time, fixed = _layout(chosen.axes, chosen.shape, path, channel)
        spacing, units, how = _spacing(tif)
        data = chosen.asarray()
    prov = {"axes": chosen.axes, "spacing_from": how}
    return [build(reorient(data, axes, fixed={**fixed, **f}), path, "tiff", spacing=spacing,
                  units=units, provenance={**prov, **({"frame": f[time]} if f else {})},
                  options=options)
            for f in frame_keys(chosen.shape, time)]


def info(path, channel: int | None = None, series: int | None = None, **_) -> dict:
    """Axes, shape, dtype and spacing from the TIFF tags and metadata (no pixels read)."""
    tifffile = need("tifffile")
    if path.is_dir():
        files = _slices(path)
        with reading(files[0], "TIFF"), tifffile.TiffFile(files[0]) as tif:
            page = tif.pages[0]
            spacing, units, how = _spacing(tif)
            return describe(path, "tiff", (page.shape[1], page.shape[0], len(files)),
                            page.dtype, spacing, (0.0, 0.0, 0.0), units, slices=len(files),
                            spacing_from=how)
    with reading(path, "TIFF"), tifffile.TiffFile(path) as tif:
        chosen = _series(tif, path, series)
        axes, time, _ = _layout(chosen.axes, chosen.shape, path, channel)
        spacing, units, how = _spacing(tif)
        kind = "OME-TIFF" if tif.is_ome else "ImageJ" if tif.is_imagej else "TIFF"
        return describe(path, "tiff", [chosen.shape[a] for a in axes], chosen.dtype, spacing,
                        (0.0, 0.0, 0.0), units, axes=chosen.axes, kind=kind,
                        frames=None if time is None else chosen.shape[time],
                        spacing_from=how)


def _layout(letters: str, shape, path, channel):
    """Stored axes of x, y, z, the time axis and the fixed (dropped) axes."""
    letters = letters.upper()
    if "Z" not in letters:
        generic = [i for i, c in enumerate(letters) if c in "QI" and shape[i] > 1]
        if len(generic) == 1:
            letters = letters[:generic[0]] + "Z" + letters[generic[0] + 1:]
    keep = {c: letters.index(c) for c in "XYZT" if c in letters}
    if not {"X", "Y", "Z"} <= set(keep):
        raise ReaderError(f"{path}: a volume needs 3-D data, this file holds shape "
                          f"{tuple(shape)} (axes {letters})")
    fixed = {}
    for i, c in enumerate(letters):
        if i in keep.values():
            continue
        if shape[i] > 1 and c not in "CS":
            raise ReaderError(f"{path}: cannot map TIFF axis {c} (axes {letters}, shape "
                              f"{tuple(shape)}) onto x, y, z, t")
        if shape[i] > 1 and (channel is None or not 0 <= int(channel) < shape[i]):
            given = "" if channel is None else f", not channel={channel}"
            raise ReaderError(f"{path} has {shape[i]} channels (axis {c}); choose one with "
                              f"channel=0..{shape[i] - 1}{given}")
        fixed[i] = int(channel or 0) if shape[i] > 1 else 0
    return (keep["X"], keep["Y"], keep["Z"]), keep.get("T"), fixed


def _spacing(tif):
    """(spacing, units, where from) of a TiffFile; spacing None when it has none."""
    if tif.is_ome:
        tifffile = need("tifffile")
        pixels = tifffile.xml2dict(tif.ome_metadata)["OME"]["Image"]
        pixels = (pixels[0] if isinstance(pixels, list) else pixels)["Pixels"]
        sizes = tuple(float(pixels.get(f"PhysicalSize{c}", 1.0)) for c in "XYZ")
        units = {unit_name(pixels.get(f"PhysicalSize{c}Unit", "µm")) for c in "XYZ"}
        return sizes, units.pop() if len(units) == 1 else "", "OME PhysicalSize"
    if tif.is_imagej:
        meta = tif.imagej_metadata or {}
        tags = tif.pages[0].tags
        xy = [tags[t].value if t in tags else (1, 1) for t in ("XResolution", "YResolution")]
        steps = [d / n if n else float("inf") for n, d in xy]  # pixels per unit: 0 is none
        sizes = (steps[0], steps[1], float(meta.get("spacing", 1.0)))
        return sizes, unit_name(meta.get("unit", "")), "ImageJ resolution and spacing"
    return None, "", "none in file"


def _slices(folder) -> list:
    files = natural_sorted(p for p in folder.iterdir() if p.suffix.lower() in (".tif", ".tiff"))
    if len(files) < 2:
        raise ReaderError(f"{folder}: a slice folder needs at least 2 .tif files, found "
                          f"{len(files)}")
    return files


def _stack(files, tifffile) -> np.ndarray:
    slices = []
    for f in files:
        with reading(f, "TIFF"), tifffile.TiffFile(f) as tif:
            _check_chain(tif, f)
            if tif.series:
                check_voxels((*tif.series[0].shape, len(files)), f"{f.parent}: its stack")
            img = tif.asarray()
        img = np.squeeze(img)
        if img.ndim != 2 or (slices and img.shape != slices[0].shape):
            raise ReaderError(f"{f}: slice of shape {img.shape}, but {files[0].name} has "
                              f"{slices[0].shape if slices else img.shape}; every slice must "
                              "be one 2-D image of the same shape")
        slices.append(img)
    return np.stack(slices)
