"""Shared pieces of the readers: errors, optional imports, natural sort, axis orders,
orientation, lazy reoriented arrays and the one place where a Volume is built from a file."""

from __future__ import annotations

import contextlib
import importlib
import re
import warnings
from pathlib import Path

import numpy as np

from ..errors import ReaderError, VolplotError
from ..units import unit_name  # noqa: F401 (the readers import it from here)
from ..volume import DEFAULT_NAME, Volume

#: pip name and pinned version of each reader library (all imported lazily).
LIBRARIES = {
    "h5py": ("h5py", "3.16.0"), "zarr": ("zarr", "2.18.7"), "pyvista": ("pyvista", "0.49.0"),
    "vtk": ("vtk", "9.7.2"), "nibabel": ("nibabel", "5.4.2"), "pydicom": ("pydicom", "3.0.2"),
    "nrrd": ("pynrrd", "1.1.3"), "mrcfile": ("mrcfile", "1.5.4"),
    "tifffile": ("tifffile", "2026.3.3"),
}
#: Options every reader accepts; they override what the file says.
GENERAL_OPTIONS = ("spacing", "origin", "units", "name", "nan", "labels", "background")



def has_dicom_preamble(path) -> bool:
    """Whether a file starts as DICOM files do (128 bytes, then "DICM")."""
    with open(path, "rb") as f:
        return f.read(132)[128:] == b"DICM"


def need(module: str):
    """Import a reader library, or say how to get it."""
    try:
        return importlib.import_module(module)
    except ImportError:
        pip, version = LIBRARIES[module]
        raise ReaderError(
            f"reading this format needs {pip}: pip install {pip}=={version} into Blender's "
            "Python, or use the volplot venv"
        ) from None


@contextlib.contextmanager
def reading(path, what: str):
    """Re-raise any failure inside a library as a ReaderError that names the file."""
    try:
        yield
    except ReaderError:
        raise
    except VolplotError as exc:
        raise ReaderError(_named(path, str(exc))) from None
    except Exception as exc:  # libraries raise anything from struct.error to KeyError
        raise ReaderError(f"{path}: not a readable {what} file ({type(exc).__name__}: "
                          f"{exc})") from None


def _named(path, text: str) -> str:
    return text if str(path) in text else f"{path}: {text}"


def natural_key(path) -> list:
    """Sort key that orders ``slice2`` before ``slice10``."""
    return [int(t) if t.isdigit() else t.lower() for t in re.split(r"(\d+)", str(path))]


def natural_sorted(paths) -> list[Path]:
    """Paths in natural (human) order."""
    return sorted((Path(p) for p in paths), key=natural_key)


def need_3d(shape, path, extra: str = "") -> None:
    """Refuse data that is not a volume."""
    if len(shape) < 3:
        raise ReaderError(f"{path}: a volume needs 3-D data, this file holds shape "
                          f"{tuple(int(n) for n in shape)}{extra}")


def parse_order(order: str, ndim: int, path) -> tuple[str, int | None, tuple[int, int, int]]:
    """``order`` names the stored axes (for example 'zyx' or 'tzyx'); returns the full order,
    the time axis (or None) and, for x, y, z, the stored axis that holds it. A 3-letter order
    on 4-D data means a leading time axis."""
    if ndim > 4:
        raise ReaderError(f"{path}: {ndim}-D data; volplot reads 3-D volumes and 4-D time "
                          "series (save one volume or one series as its own array)")
    order = str(order).lower()
    if len(order) == 3 and ndim == 4:
        order = "t" + order
    if sorted(order) not in (sorted("xyz"), sorted("txyz")) or len(order) != ndim:
        raise ReaderError(f"{path}: order={order!r} does not describe data with {ndim} axes; "
                          "name each stored axis once, e.g. 'zyx', 'xyz' or 'tzyx'")
    time = order.index("t") if "t" in order else None
    return order, time, tuple(order.index(c) for c in "xyz")


def attr_geometry(attrs, order: str, path):
    """Spacing, origin and units from HDF5/zarr attributes given in stored axis order:
    ``element_size_um`` (ilastik, Fiji; µm) or ``spacing``, with ``origin`` and ``units``."""
    keys = {k.lower(): k for k in attrs}
    units = unit_name(attrs[keys["units"]]) if "units" in keys else ""
    spacing = None
    if "element_size_um" in keys:
        spacing, units = _by_axis(attrs[keys["element_size_um"]], order, path), "µm"
    elif "spacing" in keys:
        spacing = _by_axis(attrs[keys["spacing"]], order, path)
    origin = _by_axis(attrs[keys["origin"]], order, path) if "origin" in keys else None
    return spacing, origin, units


def _by_axis(values, order: str, path) -> tuple[float, float, float]:
    try:
        vals = [float(v) for v in np.ravel(values)]
    except (TypeError, ValueError):
        raise ReaderError(f"{path}: attribute value {values!r} is not a list of numbers (one "
                          "per stored axis); pass spacing= and origin=") from None
    letters = order if len(vals) == len(order) else order.replace("t", "")
    if len(vals) != len(letters):
        raise ReaderError(f"{path}: attribute values {vals} do not match the stored axes "
                          f"{order!r}; pass spacing= and origin=")
    return tuple(vals[letters.index(c)] for c in "xyz")


def frame_keys(shape, time: int | None) -> list[dict]:
    """One ``fixed`` mapping per frame for :func:`reorient` (``[{}]`` without a time axis)."""
    return [{}] if time is None else [{time: t} for t in range(int(shape[time]))]


def axis_aligned(matrix, translation, shape, path, oblique: str = "refuse"):
    """Fit an index→world affine onto volplot's axis-aligned grid.

    ``matrix`` column ``a`` is the world step per index along data axis ``a``. A signed
    permutation of a diagonal (flips, axis swaps) is applied to the data exactly: returns
    ``(axes, flips, spacing, origin, notes)`` for :func:`reorient`, with ``origin`` the world
    position of the reoriented voxel (0, 0, 0). A rotated (oblique) matrix is refused unless
    ``oblique="index"``: then the voxel grid is kept, spacing is the column lengths, origin
    the translation, and the matrix is recorded but NOT applied (with a warning).
    """
    a = np.asarray(matrix, float)
    t = np.asarray(translation, float)
    norms = np.linalg.norm(a, axis=0)
    if a.shape != (3, 3) or not np.all(np.isfinite(a)) or np.any(norms <= 0):
        raise ReaderError(f"{path}: the voxel-to-world matrix {a.tolist()} is degenerate; pass "
                          "spacing=(sx, sy, sz) and origin=(x, y, z)")
    unit = a / norms
    world_of = np.argmax(np.abs(unit), axis=0)
    tilt = float(np.max(1.0 - np.max(np.abs(unit), axis=0)))
    notes = {"affine": np.vstack([np.column_stack([a, t]), [0, 0, 0, 1]]).round(9).tolist()}
    if sorted(world_of) != [0, 1, 2] or tilt > 1e-4:
        if oblique != "index":
            raise ReaderError(
                f"{path}: the voxel axes are rotated against the world axes (direction "
                f"columns {unit.round(4).tolist()}); volplot grids are axis-aligned. Resample "
                "the file onto an axis-aligned grid first, or pass oblique='index' to keep the "
                "voxel grid (spacing = axis lengths, origin = translation, rotation not applied)")
        msg = f"{path}: oblique orientation not applied (voxel grid kept; affine in provenance)"
        warnings.warn(msg, stacklevel=3)
        notes["warnings"] = [msg]
        return (0, 1, 2), (False,) * 3, tuple(norms), tuple(t), notes
    axes = tuple(int(np.flatnonzero(world_of == w)[0]) for w in range(3))
    flips = tuple(bool(a[w, axes[w]] < 0) for w in range(3))
    spacing = tuple(float(norms[axes[w]]) for w in range(3))
    origin = tuple(float(t[w] + (a[w, axes[w]] * (shape[axes[w]] - 1) if flips[w] else 0))
                   for w in range(3))
    if axes != (0, 1, 2) or any(flips):
        notes["reoriented"] = {"axes": list(axes), "flipped": [c for c, f in zip("xyz", flips)
                                                               if f]}
    return axes, flips, spacing, origin, notes


def reorient(source, axes=(0, 1, 2), flips=(False,) * 3, fixed: dict | None = None,
             dtype=None):
    """``source`` seen as ``[x, y, z]``: output axis ``w`` is stored axis ``axes[w]``, reversed
    where ``flips[w]``; stored axes in ``fixed`` are held at one index (a time frame).
    numpy arrays and memmaps give a view; other sliceable arrays a :class:`LazyArray` (whose
    ``dtype`` is the source's unless given, e.g. for nibabel's scaled proxies)."""
    fixed = fixed or {}
    if isinstance(source, np.ndarray):
        key = tuple(fixed.get(a, slice(None)) for a in range(source.ndim))
        view = source[key]
        rest = [a for a in range(source.ndim) if a not in fixed]
        view = view.transpose([rest.index(a) for a in axes])
        return view[tuple(slice(None, None, -1) if f else slice(None) for f in flips)]
    if tuple(axes) == (0, 1, 2) and not any(flips) and not fixed and dtype is None:
        return source
    return LazyArray(source, axes, flips, fixed, dtype)


class LazyArray:
    """A lazily read, reoriented view of an h5py/zarr/nibabel array: ``shape``, ``dtype`` and
    ``__getitem__`` in ``[x, y, z]``; each read fetches only the requested block. Slabs along
    x of a ``[z, y, x]`` store read a column through every chunk: slower, but bounded in
    memory."""

    def __init__(self, source, axes, flips=(False,) * 3, fixed=None, dtype=None):
        self.source, self.axes, self.flips = source, tuple(axes), tuple(flips)
        self.fixed = dict(fixed or {})
        self.shape = tuple(int(source.shape[a]) for a in self.axes)
        self.dtype = np.dtype(dtype if dtype is not None else source.dtype)
        self.ndim = 3

    def __getitem__(self, key):
        key = _expand(key)
        src: list = [slice(None)] * len(self.source.shape)
        for a, i in self.fixed.items():
            src[a] = i
        reverse, squeeze = [], []
        for w, k in enumerate(key):
            n = self.shape[w]
            if isinstance(k, slice):
                r = range(*k.indices(n))
            else:
                i = int(k) + n if int(k) < 0 else int(k)
                if not 0 <= i < n:
                    raise IndexError(f"index {k} is out of bounds for axis {w} of size {n}")
                r = range(i, i + 1)
                squeeze.append(w)
            if self.flips[w]:
                r = range(n - 1 - r.start, n - 1 - r.stop, -r.step) if len(r) else range(0)
            lo, hi = (min(r[0], r[-1]), max(r[0], r[-1])) if len(r) else (0, -1)
            src[self.axes[w]] = slice(lo, hi + 1, abs(r.step) if len(r) > 1 else 1)
            reverse.append(len(r) > 1 and r.step < 0)
        block = np.asarray(self.source[tuple(src)])
        rest = [a for a in range(len(self.source.shape)) if a not in self.fixed]
        block = block.transpose([rest.index(a) for a in self.axes])
        block = block[tuple(slice(None, None, -1) if r else slice(None) for r in reverse)]
        return block.reshape([n for w, n in enumerate(block.shape) if w not in squeeze])

    @property
    def chunks(self) -> tuple | None:
        """The store's chunk shape in ``[x, y, z]`` (None when it is not chunked)."""
        chunks = getattr(self.source, "chunks", None)
        return tuple(int(chunks[a]) for a in self.axes) if chunks else None

    def __array__(self, dtype=None):
        return np.asarray(self[...], dtype=dtype)

    def __repr__(self) -> str:
        return f"LazyArray({type(self.source).__name__}, shape={self.shape}, dtype={self.dtype})"


def _expand(key) -> tuple:
    key = key if isinstance(key, tuple) else (key,)
    if any(k is Ellipsis for k in key):
        i = key.index(Ellipsis)
        key = key[:i] + (slice(None),) * (3 - len(key) + 1) + key[i + 1:]
    if len(key) > 3 or any(k is None or isinstance(k, (list, np.ndarray)) for k in key):
        raise IndexError("a lazy volume takes integers and slices on at most 3 axes")
    return key + (slice(None),) * (3 - len(key))


def build(data, path, reader: str, *, spacing=None, origin=None, units: str = "",
          name: str | None = None, provenance: dict | None = None, fields: dict | None = None,
          options: dict | None = None, background: float = 0.0) -> Volume:
    """The Volume of one ``[x, y, z]`` array from a file: user ``options`` (spacing, origin,
    units, name, nan, labels, background) override the file's own values, which provenance
    keeps."""
    opts = dict(options or {})
    unknown = sorted(set(opts) - set(GENERAL_OPTIONS))
    if unknown:
        raise ReaderError(f"{path}: unknown option(s) {', '.join(unknown)} for the {reader} "
                          f"reader; every reader takes {', '.join(GENERAL_OPTIONS)}")
    prov = {"source": "file", "file": str(path), "reader": reader, **(provenance or {})}
    geometry = {"spacing": spacing, "origin": origin, "units": units}
    for key, value in geometry.items():
        if opts.get(key) is not None:
            prov[f"{key}_in_file"] = None if value is None else _plain(value)
            geometry[key] = opts[key]
    for key in ("spacing", "origin"):
        _check_triple(path, key, geometry[key], given=opts.get(key) is not None)
    spacing = geometry["spacing"] if geometry["spacing"] is not None else (1.0, 1.0, 1.0)
    with reading(path, reader):
        vol = Volume.from_array(
            data, spacing=spacing,
            origin=geometry["origin"] if geometry["origin"] is not None else (0.0, 0.0, 0.0),
            name=opts.get("name") or name or DEFAULT_NAME, units=geometry["units"] or "",
            nan=opts.get("nan"), labels=bool(opts.get("labels", False)), provenance=prov,
            background=opts["background"] if opts.get("background") is not None else background)
        for field_name, values in (fields or {}).items():
            vol = vol.with_field(field_name, values)
    return vol


def _check_triple(path, key: str, value, given: bool) -> None:
    """Refuse a spacing or origin (the file's, or the caller's if ``given``) that is not
    three finite numbers (spacing: all positive)."""
    if value is None:
        return
    try:
        v = np.asarray(value, float)
        ok = v.shape == (3,) and np.all(np.isfinite(v)) and (key == "origin" or np.all(v > 0))
    except (TypeError, ValueError):
        ok = False
    if not ok:
        what = "three positive numbers" if key == "spacing" else "three finite numbers"
        where = f"{key}={value!r} is" if given else f"the file gives {key} {_plain(value)},"
        raise ReaderError(f"{path}: {where} not {what}; pass {key}="
                          f"{'(sx, sy, sz)' if key == 'spacing' else '(x, y, z)'}")


def describe(path, reader: str, shape, dtype, spacing=None, origin=None, units: str = "",
             **extra) -> dict:
    """The dictionary :func:`volplot.readers.info` returns (shape in [x, y, z])."""
    out = {"file": str(path), "reader": reader, "shape": tuple(int(n) for n in shape),
           "dtype": str(dtype),
           "spacing": None if spacing is None else tuple(float(v) for v in spacing),
           "origin": None if origin is None else tuple(float(v) for v in origin),
           "units": units}
    out.update({k: v for k, v in extra.items() if v is not None})
    return out


def _plain(value):
    try:
        arr = np.asarray(value)
    except ValueError:  # ragged
        return value
    return arr.tolist() if arr.ndim else arr.item()
