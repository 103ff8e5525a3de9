"""DICOM series through pydicom: a folder of single-frame slices or one multi-frame file.

Axes: each slice's pixel array is ``[row, column]`` = ``[y, x]``; slices are stacked along
z, so the stack ``[z, y, x]`` is transposed to ``[x, y, z]``. Slices are ordered by
``ImagePositionPatient`` projected on the slice normal (row direction × column direction,
from ``ImageOrientationPatient``), never by file name or InstanceNumber. Spacing: x is the
column spacing (``PixelSpacing[1]``), y the row spacing (``PixelSpacing[0]``), z the
difference of slice positions (``SliceThickness`` is not spacing). World space is DICOM's
patient LPS in mm; a non-axial but axis-aligned orientation (sagittal, coronal, flipped) is
applied by transposing/flipping the data as for NIfTI, oblique ones are refused unless
``oblique="index"``. Refused: unequal slice steps (positions reported), missing slices
(gaps of whole steps), repeated positions, in-plane shifts (gantry tilt), mixed
orientations, pixel spacings or sizes, and several series in one folder unless ``series=``
(a SeriesInstanceUID) is given.

Values: ``RescaleSlope``/``RescaleIntercept`` (per slice) are applied in float32, giving
Hounsfield units for CT. ``Volume.units`` is the world length unit ("mm"); the value unit
("HU" for CT, else ``RescaleType``) is ``provenance["value_units"]``.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from ..budget import check_voxels
from ..errors import ReaderError
from ._common import (
    axis_aligned,
    build,
    describe,
    has_dicom_preamble,
    natural_sorted,
    need,
    reading,
    reorient,
)


def load(path, series: str | None = None, oblique: str = "refuse", **options) -> list:
    """The Volume of a DICOM series folder or multi-frame file."""
    slices, ds0 = _slices(path, series, pixels=True)
    order, (axes, flips, spacing, origin, notes) = _geometry(slices, path, oblique)
    slices = [slices[i] for i in order]
    with reading(path, "DICOM"):
        check_voxels((int(ds0.Columns), int(ds0.Rows), len(slices)), str(path))
        planes = [_pixels(s) for s in slices]
    rescaled = any("slope" in s for s in slices)
    if rescaled:
        planes = [p.astype(np.float32) * np.float32(s.get("slope", 1.0))
                  + np.float32(s.get("intercept", 0.0)) for p, s in zip(planes, slices)]
    stack = np.stack(planes)  # [z, y, x]
    prov = {**notes, **_describe_series(ds0, len(slices)),
            "value_units": _value_units(ds0) if rescaled else ""}
    air = -1000.0 if prov["value_units"] == "HU" else 0.0  # CT: the field outside is air
    return [build(reorient(stack, [2 - a for a in axes], flips), path, "dicom",
                  spacing=spacing, origin=origin, units="mm", provenance=prov,
                  options=options, background=air)]


def info(path, series: str | None = None, oblique: str = "refuse", **_) -> dict:
    """Geometry of the series from the headers alone (pixel data not read)."""
    slices, ds0 = _slices(path, series, pixels=False)
    _, (axes, _, spacing, origin, notes) = _geometry(slices, path, oblique)
    shape = (int(ds0.Columns), int(ds0.Rows), len(slices))
    return describe(path, "dicom", [shape[a] for a in axes], _dtype(ds0, slices), spacing, origin,
                    "mm", **_describe_series(ds0, len(slices)), **notes)


# ------------------------------------------------------------------------------ slices

def _slices(path: Path, series, pixels: bool):
    """Per-slice geometry dicts (and the first dataset) of a folder or multi-frame file."""
    pydicom = need("pydicom")
    if path.is_dir():
        found = {}
        for f in natural_sorted(p for p in path.iterdir() if p.is_file()):
            if not os.access(f, os.R_OK):  # never skipped: the volume would lose a slice
                raise ReaderError(f"{f}: permission denied: this user may not read this file "
                                  f"in {path}; change its permissions (chmod) or remove it")
            looks_dicom = f.suffix.lower() == ".dcm" or has_dicom_preamble(f)
            try:
                ds = _dcmread(pydicom, f, pixels)
                if looks_dicom and len(ds) == 0:  # the header ends before any element
                    raise ValueError("no data elements after the file header (truncated)")
            except Exception as exc:  # not DICOM (notes, DICOMDIR indexes): skipped
                if looks_dicom:  # a damaged slice: never dropped without a word
                    raise ReaderError(
                        f"{f}: a damaged DICOM file in {path} ({type(exc).__name__}: {exc}); "
                        "the volume would silently lose this slice: repair or remove the "
                        "file") from None
                continue
            if "Rows" in ds:
                found.setdefault(str(ds.get("SeriesInstanceUID", "")), []).append((f, ds))
            elif "ImagePositionPatient" in ds or "PixelData" in ds:  # an image, damaged
                raise ReaderError(f"{f}: an image slice in {path} without Rows (its height); "
                                  "the volume would silently lose this slice: repair or remove "
                                  "the file")
        if not found:
            raise ReaderError(f"{path}: no DICOM image files in this folder")
        if series is None and len(found) > 1:
            listing = "; ".join(f"{uid} ({len(v)} files, {v[0][1].get('SeriesDescription', '')!r})"
                                for uid, v in found.items())
            raise ReaderError(f"{path} holds several series; choose one with series=: {listing}")
        if series is not None and series not in found:
            raise ReaderError(f"{path} has no series {series!r}; it holds {sorted(found)}")
        files = found[series if series is not None else next(iter(found))]
    else:
        with reading(path, "DICOM"):
            files = [(path, _dcmread(pydicom, path, pixels))]
    if len(files) == 1:
        f, ds = files[0]
        if _frames(ds, f) < 2:
            raise ReaderError(f"{f}: a volume needs 3-D data, this file holds one 2-D slice "
                              f"of shape ({ds.get('Rows')}, {ds.get('Columns')}); pass the "
                              "folder of its series")
        with reading(f, "DICOM multi-frame"):
            return [_frame(ds, i, f) for i in range(_frames(ds, f))], ds
    with reading(path, "DICOM"):
        return [_slice(ds, f.name) for f, ds in files], files[0][1]


def _dcmread(pydicom, f, pixels: bool):
    """A dataset with every element decoded now: pydicom decodes each on first use, so a
    damaged element would otherwise fail later, anywhere."""
    ds = pydicom.dcmread(f, stop_before_pixels=not pixels)
    _decode(ds)
    return ds


def _decode(ds) -> None:
    for element in ds:  # iterating converts each raw element
        if element.VR == "SQ":
            for item in element.value:
                _decode(item)


def _slice(ds, name: str) -> dict:
    out = {"file": name, "ds": ds, "pos": _floats(ds, "ImagePositionPatient", name),
           "iop": _floats(ds, "ImageOrientationPatient", name),
           "pixel": _floats(ds, "PixelSpacing", name), "size": (int(ds.Rows), int(ds.Columns))}
    if "RescaleSlope" in ds or "RescaleIntercept" in ds:
        out["slope"] = _number(ds, "RescaleSlope", 1.0, name)
        out["intercept"] = _number(ds, "RescaleIntercept", 0.0, name)
    return out


_FRAME_TAGS = {"ImagePositionPatient": "PlanePositionSequence",
               "ImageOrientationPatient": "PlaneOrientationSequence",
               "PixelSpacing": "PixelMeasuresSequence",
               "RescaleSlope": "PixelValueTransformationSequence",
               "RescaleIntercept": "PixelValueTransformationSequence"}


def _frame(ds, i: int, f) -> dict:
    """Frame ``i`` of an enhanced multi-frame file: per-frame groups, then shared, then top."""
    pydicom = need("pydicom")
    groups = [seq[i if name.startswith("Per") else 0] for name in
              ("PerFrameFunctionalGroupsSequence", "SharedFunctionalGroupsSequence")
              if (seq := ds.get(name))]
    flat = pydicom.Dataset()
    flat.Rows, flat.Columns = ds.Rows, ds.Columns
    for tag, seq in _FRAME_TAGS.items():
        items = [g.get(seq)[0] for g in groups if g.get(seq)] + [ds]
        value = next((item.get(tag) for item in items if tag in item), None)
        if value is not None:
            setattr(flat, tag, value)
    out = _slice(flat, f"{f.name}[frame {i}]")
    out["ds"], out["frame"] = ds, i
    return out


def _pixels(s) -> np.ndarray:
    arr = s["ds"].pixel_array
    return arr[s["frame"]] if "frame" in s else arr


# ---------------------------------------------------------------------------- geometry
def _geometry(slices, path, oblique):
    """Slice order and the axis-aligned geometry of the stack; refuses gaps and unequal steps."""
    first = slices[0]
    for key in ("iop", "pixel", "size"):
        bad = [s["file"] for s in slices if not np.allclose(s[key], first[key], atol=1e-4)]
        if bad:
            raise ReaderError(f"{path}: slices differ in {_NAMES[key]} ({first['file']}: "
                              f"{np.round(first[key], 5).tolist()}; differs in {bad[:5]})")
    row, col = first["iop"][:3], first["iop"][3:]
    if max(abs(np.linalg.norm(row) - 1), abs(np.linalg.norm(col) - 1), abs(row @ col)) > 1e-3:
        raise ReaderError(f"{path}: ImageOrientationPatient {first['iop'].tolist()} "
                          f"({first['file']}) is not two perpendicular unit vectors; the file "
                          "is damaged")
    normal = np.cross(row, col)
    pos = np.array([s["pos"] for s in slices])
    depth = pos @ normal
    order = np.argsort(depth, kind="stable")
    depth, pos = depth[order], pos[order]
    files = [slices[i]["file"] for i in order]
    steps = np.diff(depth)
    if np.any(steps < 1e-4):
        i = int(np.argmin(steps))
        raise ReaderError(f"{path}: {files[i]} and {files[i + 1]} lie at the same position "
                          f"{depth[i]:.4f} mm along the slice normal; remove the duplicate")
    step = float(np.median(steps))
    tol = 0.01 * step + 1e-4
    for i, d in enumerate(steps):
        if abs(d - step) <= tol:
            continue
        k = d / step
        if abs(k - round(k)) * step <= tol:
            raise ReaderError(
                f"{path}: {round(k) - 1} missing slice(s) between {files[i]} (at {depth[i]:.4f} "
                f"mm) and {files[i + 1]} (at {depth[i + 1]:.4f} mm); the series steps by "
                f"{step:.4f} mm")
        raise ReaderError(f"{path}: inconsistent slice spacing ({np.round(steps, 4).tolist()} "
                          f"mm); slice positions along the normal: "
                          f"{np.round(depth, 4).tolist()}")
    shift = (pos - pos[0]) @ np.stack([row, col], 1)
    if np.max(np.abs(shift)) > tol:
        raise ReaderError(f"{path}: slice positions shift within the slice plane by up to "
                          f"{np.max(np.abs(shift)):.4f} mm (gantry tilt); volplot needs "
                          "slices stacked along their normal")
    dy, dx = first["pixel"]
    matrix = np.column_stack([row * dx, col * dy, normal * step])
    shape = (first["size"][1], first["size"][0], len(slices))
    return order, axis_aligned(matrix, pos[0], shape, path, oblique)


_NAMES = {"iop": "ImageOrientationPatient", "pixel": "PixelSpacing", "size": "Rows/Columns"}


def _frames(ds, f) -> int:
    value = ds.get("NumberOfFrames", 1)
    try:
        return int(value)
    except (TypeError, ValueError):
        raise ReaderError(f"{f}: NumberOfFrames {value!r} is not a whole number; the file is "
                          "damaged") from None


def _number(ds, tag, default: float, f) -> float:
    value = ds.get(tag, default)
    try:
        out = float(value)
    except (TypeError, ValueError):
        out = float("nan")
    if not np.isfinite(out):
        raise ReaderError(f"{f}: {tag} is {value!r}, not a number; the file is damaged")
    return out


#: How many numbers each geometry tag holds.
_COUNTS = {"ImagePositionPatient": 3, "ImageOrientationPatient": 6, "PixelSpacing": 2}


def _floats(ds, tag, f) -> np.ndarray:
    if tag not in ds:
        raise ReaderError(f"{f}: no {tag}; volplot needs it to place the slice")
    value = ds.get(tag)
    items = list(value) if hasattr(value, "__iter__") and not isinstance(value, str) else [value]
    try:
        out = np.array([float(v) for v in items], float)
    except (TypeError, ValueError):
        out = np.zeros(0)
    if len(out) != _COUNTS[tag] or not np.all(np.isfinite(out)):
        raise ReaderError(f"{f}: {tag} is {value!r}, not {_COUNTS[tag]} numbers; the file is "
                          "damaged")
    return out


def _value_units(ds) -> str:
    return "HU" if ds.get("Modality") == "CT" else str(ds.get("RescaleType", ""))


def _describe_series(ds, n: int) -> dict:
    return {"modality": str(ds.get("Modality", "")), "slices": n,
            "series_uid": str(ds.get("SeriesInstanceUID", "")),
            "series_description": str(ds.get("SeriesDescription", ""))}


def _dtype(ds, slices) -> str:
    if any("slope" in s for s in slices):
        return "float32"
    return f"{'int' if ds.get('PixelRepresentation', 0) else 'uint'}{ds.get('BitsAllocated', 16)}"
