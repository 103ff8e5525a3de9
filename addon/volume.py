"""`Volume`: a scalar field sampled on a regular grid, indexed ``[x, y, z]``.

Voxel ``(i, j, k)`` is a point sample at ``origin + (i, j, k) * spacing`` in world units.
Values reach the grid exactly as given: nothing is shifted, rescaled or zeroed silently.

Example::

    >>> import numpy as np, volplot
    >>> v = volplot.Volume.from_array(np.ones((4, 5, 6)), spacing=(0.7, 0.7, 1.1), units="mm")
    >>> v.shape, v.value_range
    ((4, 5, 6), (1.0, 1.0))
"""

from __future__ import annotations

import dataclasses
import os
import re
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .budget import check_voxels
from .errors import ExpressionError, VolumeError
from .units import unit_name

#: The name of a volume no one named (Blender's own name for a volume grid).
DEFAULT_NAME = "density"

#: Largest integer magnitude float32 holds exactly.
FLOAT32_EXACT_INT = 2**24
#: Bytes of float32 read per slab when a source is converted or written piecewise.
SLAB_BYTES = 64 * 2**20
#: Largest label value (magnitude): int32 grids, with room for OpenVDB's value arithmetic
#: (differences of two values, the background or the shell's sentinel stay within int32).
MAX_LABEL = 2**29

Bounds = tuple[tuple[float, float], tuple[float, float], tuple[float, float]]


@dataclass(eq=False)
class Volume:
    """A field on a regular grid plus what a plot needs to label it.

    ``data`` is float32 (or int32 for label volumes) indexed ``[x, y, z]``; it may be a
    lazy slab source (a numpy memmap, zarr, h5py or dask array, or :class:`Converted` data
    of another dtype) that is read one x-slab at a time when written. ``fields`` holds
    extra named grids of the same shape (for example
    ``gradient_magnitude`` or a second quantity that drives colour), or of that shape
    plus a last axis of 3 (vector grids: a label map's class indicators, computed from the
    labels when read). ``background`` is the value of the field everywhere outside the
    array (the grid background): choose one the transfer function makes transparent, such
    as −1000 for CT data in Hounsfield units.
    """

    data: Any
    spacing: tuple[float, float, float] = (1.0, 1.0, 1.0)
    origin: tuple[float, float, float] = (0.0, 0.0, 0.0)
    name: str = DEFAULT_NAME
    units: str = ""
    value_range: tuple[float, float] = (0.0, 0.0)
    provenance: dict = field(default_factory=dict)
    fields: dict[str, np.ndarray] = field(default_factory=dict)
    background: float = 0.0
    labels: bool = False  # integer classes (a lazily read label array keeps its own dtype)

    # ----------------------------------------------------------------- constructors
    @classmethod
    def from_array(
        cls,
        a,
        spacing=(1.0, 1.0, 1.0),
        origin=(0.0, 0.0, 0.0),
        name: str = DEFAULT_NAME,
        units: str = "",
        nan: str | float | None = None,
        labels: bool = False,
        provenance: dict | None = None,
        background: float = 0.0,
    ) -> Volume:
        """Wrap a 3-D array indexed ``[x, y, z]``.

        Any real dtype: bool and integers keep exact values (float32 holds integers up to
        2**24; beyond that pass ``labels=True`` to keep an int32 grid). float64 is converted
        to float32 and a warning is recorded when values lose precision. NaN and Inf are
        refused unless ``nan="background"`` (replace by ``background``) or ``nan=<value>``.
        numpy memmaps and other sliceable arrays (zarr, h5py, dask) are not loaded: they are
        checked and written slab by slab. Data of another dtype is not copied either: the
        volume reads it through :class:`Converted`, a slab at a time (a float64 array in
        memory is not held a second time as float32).

        >>> Volume.from_array(np.arange(8).reshape(2, 2, 2), labels=True).data.dtype
        dtype('int32')
        """
        shape = _check_shape(a)
        spacing = _triple(spacing, "spacing", positive=True)
        origin = _triple(origin, "origin")
        dtype = np.dtype(a.dtype if hasattr(a, "dtype") else np.asarray(a).dtype)  # lazy
        if dtype.kind not in "biuf":
            raise VolumeError(
                f"array dtype {dtype} is not real numbers; pass bool, integer or float data "
                "(complex data: pass np.abs(a) or a.real)"
            )
        background = float(background)
        if not np.isfinite(background):
            raise VolumeError(f"background must be a finite number, got {background}")
        if labels and (background != int(background) or abs(background) > MAX_LABEL):
            raise VolumeError(f"a label map's background must be a class: a whole number "
                              f"within ±2**29, got {background}")
        nan_value = _nan_replacement(nan, background)
        prov = {"source": "array", "shape": list(shape), "dtype": str(dtype)}
        prov.update(provenance or {})
        lazy = _is_lazy(a)
        target = np.int32 if labels else np.float32
        if labels and dtype.kind == "f":
            raise VolumeError(
                f"labels=True needs integer or bool data, got {dtype}; round it first "
                "(np.rint(a).astype(int)) if the values are class numbers"
            )
        if lazy:
            prov["lazy"] = type(a).__name__
        else:
            a = np.asarray(a)
        report = _Scan()
        for _, slab in _slabs(a, shape):  # views of an array in memory: no copies
            report.add(slab, dtype, target)
        report.finish(shape, nan, prov)
        if report.bad:  # replacing values needs a copy: read it into memory
            data = np.empty(shape, target)
            for i0, slab in _slabs(a, shape):
                data[i0:i0 + len(slab)] = _convert(slab, target, nan_value)
            if lazy:
                prov["lazy"] = f"{prov['lazy']} (read into memory to replace NaN/Inf)"
        elif dtype != target:  # float64, integers, bool: converted a slab at a time when read
            data = Converted(a, target)
        else:
            data = a if lazy else np.ascontiguousarray(a)
        vmin, vmax = report.range(nan_value)
        return cls(
            data=data,
            spacing=spacing,
            origin=origin,
            name=_check_name(name),
            units=unit_name(units),
            value_range=(vmin, vmax),
            provenance=prov,
            background=background,
            labels=bool(labels),
        )

    @classmethod
    def from_function(
        cls, f: Callable, bounds: Bounds, shape, name: str = DEFAULT_NAME, units: str = "", **kw
    ) -> Volume:
        """Sample a vectorised callable ``f(x, y, z)`` at the grid points of ``bounds``.

        Sample ``i`` along x lies at ``x0 + i * (x1 - x0) / (nx - 1)`` (both ends included).
        Evaluated in slabs with broadcast coordinate axes, on all cores.

        >>> v = Volume.from_function(lambda x, y, z: x + 0 * y * z, ((0, 1),) * 3, (3, 3, 3))
        >>> float(v.data[2, 0, 0])
        1.0
        """
        from .gridfunc import evaluate_on_grid

        values = evaluate_on_grid(f, bounds, shape)
        how = {"source": "function", "function": getattr(f, "__qualname__", repr(f))}
        return cls._from_samples(values, bounds, how, name, units, **kw)

    @classmethod
    def from_expression(
        cls, text: str, bounds: Bounds, shape, name: str = DEFAULT_NAME, units: str = "", **kw
    ) -> Volume:
        """Sample an expression in x, y, z (whitelist parser, never ``eval``).

        >>> v = Volume.from_expression("x**2 + y**2 + z**2 - x**4 - y**4 - z**4",
        ...                            ((-1, 1),) * 3, (32, 32, 32))
        >>> v.shape
        (32, 32, 32)
        """
        from .expression import compile_expression
        from .gridfunc import evaluate_on_grid

        values = evaluate_on_grid(compile_expression(text), bounds, shape)
        how = {"source": "expression", "expression": text,
               "options": {"name": name, "units": units, **kw}}  # what remakes it
        return cls._from_samples(values, bounds, how, name, units, **kw)

    @classmethod
    def _from_samples(cls, values, bounds, how, name, units, **kw) -> Volume:
        shape = values.shape
        lo = [float(b[0]) for b in bounds]
        spacing = [
            (float(b[1]) - float(b[0])) / (n - 1) if n > 1 else 1.0 for b, n in zip(bounds, shape)
        ]
        how["bounds"] = [[float(b[0]), float(b[1])] for b in bounds]
        try:
            return cls.from_array(values, spacing=spacing, origin=lo, name=name, units=units,
                                  provenance=how, **kw)
        except VolumeError as exc:
            if not np.all(np.isfinite(values)):  # say which formula, and where
                first = np.argwhere(~np.isfinite(values))[0]
                at = ", ".join(f"{c}={lo[a] + first[a] * spacing[a]:.4g}"
                               for a, c in enumerate("xyz"))
                what = (f"the expression {how['expression']!r}" if "expression" in how
                        else f"the function {how.get('function')}")
                raise VolumeError(f"{what} is NaN or infinite at {at} (a division by zero, "
                                  f"a log of 0 or below, …): {exc}") from None
            raise

    # ------------------------------------------------------------------- geometry
    @property
    def shape(self) -> tuple[int, int, int]:
        """Number of samples along x, y, z."""
        return tuple(int(n) for n in self.data.shape)

    @property
    def is_labels(self) -> bool:
        """True for integer class volumes (kept as an int32 grid)."""
        return self.labels or np.dtype(self.data.dtype) == np.int32

    @property
    def bounds(self) -> np.ndarray:
        """World positions of the first and last voxel centres, shape (2, 3)."""
        lo = np.asarray(self.origin, float)
        hi = lo + (np.asarray(self.shape) - 1) * np.asarray(self.spacing, float)
        return np.stack([lo, hi])

    @property
    def quantity(self) -> str:
        """What a figure calls the values: the volume's name, or where no one named it
        "value" ("class" for a label map) rather than Blender's grid name "density"."""
        if self.name != DEFAULT_NAME:
            return self.name
        return "class" if self.is_labels else "value"

    @property
    def length_units(self) -> str:
        """The unit figures give world lengths in: ``units``; without units, "voxels" where
        the spacing is 1 (a length counts voxels), else "" (plain coordinates).

        >>> Volume.from_array(np.ones((2, 2, 2))).length_units
        'voxels'
        """
        if self.units:
            return self.units
        return "voxels" if all(s == 1 for s in self.spacing) else ""

    @property
    def default_unit_distance(self) -> float:
        """Opacity unit distance as in VTK/PyVista (see :func:`default_unit_distance`)."""
        return default_unit_distance(self.shape, self.spacing)

    def index_to_world(self, ijk) -> np.ndarray:
        """World position of (fractional) voxel indices ``(..., 3)``."""
        return np.asarray(self.origin) + np.asarray(ijk, float) * np.asarray(self.spacing)

    def world_to_index(self, xyz) -> np.ndarray:
        """Fractional voxel indices of world positions ``(..., 3)``."""
        return (np.asarray(xyz, float) - np.asarray(self.origin)) / np.asarray(self.spacing)

    # ----------------------------------------------------------------------- data
    def array(self) -> np.ndarray:
        """The values in memory (reads a lazy source whole)."""
        if isinstance(self.data, np.ndarray) and not isinstance(self.data, np.memmap):
            return self.data
        target = np.int32 if self.is_labels else np.float32
        return np.ascontiguousarray(np.asarray(self.data[...]), dtype=target)

    def slabs(self, slab_bytes: int | None = None):
        """Yield ``(i0, block)``: writable C-contiguous x-slabs in the grid's dtype, bounded in
        size (OpenVDB's copyFromArray refuses read-only arrays such as memmap slices)."""
        target = np.int32 if self.is_labels else np.float32
        for i0, block in _slabs(self.data, self.shape, slab_bytes or SLAB_BYTES):
            yield i0, np.require(block, target, ["C", "W"])

    def downsampled(self, factor: int) -> Volume:
        """Every ``factor``-th voxel along each axis (a preview of a large grid): the same
        world box, ``factor`` × the spacing, label values kept exactly.

        >>> Volume.from_array(np.ones((9, 9, 5))).downsampled(2).shape
        (5, 5, 3)
        """
        k = int(factor)
        if k < 1:
            raise VolumeError(f"downsample factor must be a whole number ≥ 1, got {factor}")
        if k == 1:
            return self
        prov = {**self.provenance, "downsampled": k}
        return Volume.from_array(self.array()[::k, ::k, ::k],
                                 spacing=tuple(s * k for s in self.spacing), origin=self.origin,
                                 name=self.name, units=self.units, labels=self.is_labels,
                                 provenance=prov, background=self.background)

    def with_gradient_magnitude(self, name: str = "gradient_magnitude") -> Volume:
        """Add |∇f| by central differences in world units (one-sided at the faces)."""
        a = self.array().astype(np.float32, copy=False)
        grads = np.gradient(a, *[float(s) for s in self.spacing])
        mag = np.sqrt(sum(g.astype(np.float32) ** 2 for g in grads)).astype(np.float32)
        return self._with_fields(name, mag)

    def with_field(self, name: str, values) -> Volume:
        """Add a second named grid of the same shape (for example temperature)."""
        other = Volume.from_array(values)
        if other.shape != self.shape:
            raise VolumeError(f"field {name!r} has shape {other.shape}, the volume {self.shape}; "
                              "resample it onto the same grid first")
        return self._with_fields(name, other.array())

    def with_class_indicators(self, classes) -> Volume:
        """Add the indicator grids of label classes ``classes`` (``material.class_grids``:
        vector grids whose components are 1 where the label is that class, 0 elsewhere),
        which label maps render from. They are computed from the labels slab by slab
        whenever they are read (ClassIndicators), never held whole."""
        from .material import class_grids

        fields = {name: ClassIndicators(self.data, ks) for name, ks in class_grids(classes)}
        return dataclasses.replace(self, provenance=dict(self.provenance),
                                   fields={**self.fields, **fields})

    def _with_fields(self, name: str, values: np.ndarray) -> Volume:
        return dataclasses.replace(self, provenance=dict(self.provenance),
                                   fields={**self.fields, _check_name(name): values})

    def write_vdb(self, path, **kw):
        """Write this volume (and its fields) to a .vdb file; see :func:`volplot.vdb.write_vdb`."""
        from .vdb import write_vdb

        return write_vdb(path, self, **kw)

    def to_grid(self, **kw):
        """The OpenVDB grid of the primary field; see :func:`volplot.vdb.to_grids`."""
        from .vdb import to_grids

        return to_grids(self, **kw)[0]

    def __repr__(self) -> str:
        return (f"Volume(name={self.name!r}, shape={self.shape}, spacing={self.spacing}, "
                f"origin={self.origin}, units={self.units!r}, range={self.value_range})")


def as_volume(source, bounds: Bounds | None = None, shape=None, frame: int | None = None,
              **options) -> Volume:
    """A Volume from whatever a scientist has: a Volume, an array, a callable f(x, y, z),
    an expression string, or a path to a volume file.

    A time series (a 4-D file, a glob pattern or a list of Volumes) gives the Volume of
    ``frame``; without ``frame`` it raises :class:`VolumeError` saying how many frames
    there are (``volplot.load`` returns them all as a list).

    >>> as_volume("x*y*z", bounds=((-1, 1),) * 3, shape=(8, 8, 8)).shape
    (8, 8, 8)
    """
    if isinstance(source, (str, os.PathLike)) and _looks_like_path(source):
        source = _load_file(source, **options)
    elif isinstance(source, (str, Volume)) or callable(source):
        pass
    elif isinstance(source, (list, tuple)) and source and all(
            isinstance(v, Volume) for v in source):
        source = list(source)
    elif source is None or np.ndim(source) == 0:
        raise VolumeError(f"a plot needs a Volume, a 3-D array, a function f(x, y, z), an "
                          f"expression string or a file path; got {type(source).__name__} "
                          f"{source!r:.40}")
    else:
        source = Volume.from_array(source, **options)
    if isinstance(source, list):
        return _pick_frame(source, frame)
    if frame not in (None, 0):
        raise VolumeError(f"frame={frame}: the source is a single volume, not a time series; "
                          "leave frame out")
    if isinstance(source, str) or callable(source):
        if bounds is None or shape is None:
            raise VolumeError("an expression or function needs bounds=((x0, x1), (y0, y1), "
                              "(z0, z1)) and shape=(nx, ny, nz) to be sampled")
        if callable(source):
            return Volume.from_function(source, bounds, shape, **options)
        try:
            return Volume.from_expression(source, bounds, shape, **options)
        except ExpressionError as exc:
            if re.fullmatch(r"[\w.~/\\:-]+", source) and source not in "xyz":  # a path?
                raise ExpressionError(
                    f"{source!r} is no file or folder (looked in {os.getcwd()}), and not an "
                    f"expression either ({exc}); check the path") from None
            raise
    return source


def _pick_frame(frames: list[Volume], frame: int | None) -> Volume:
    n = len(frames)
    if frame is None:
        raise VolumeError(f"the source is a time series of {n} frames; pass frame=k "
                          f"(0 to {n - 1}) to plot one, or use volplot.load() for the list")
    if not isinstance(frame, (int, np.integer)) or not -n <= frame < n:
        raise VolumeError(f"frame={frame!r} is not a frame of this {n}-frame time series; "
                          f"use 0 to {n - 1}")
    return frames[frame]


from .readers import SUFFIXES as _FILE_SUFFIXES  # noqa: E402


def _looks_like_path(source) -> bool:
    text = os.fspath(source)
    return isinstance(source, os.PathLike) or text.lower().endswith(_FILE_SUFFIXES) or (
        os.sep in text and os.path.exists(text))


def _load_file(path, **options) -> Volume | list[Volume]:
    from .readers import load

    return load(path, **options)


def default_unit_distance(shape, spacing=1.0):
    """VTK/PyVista's default opacity unit distance: diagonal / (mean dimension − 1).

    The diagonal runs between the first and last voxel centres (world units).

    >>> round(default_unit_distance((65, 65, 65), 1.0), 4)  # √3 · 64 / 64
    1.7321
    """
    n = np.asarray(shape, dtype=np.float64)
    diagonal = float(np.linalg.norm((n - 1) * np.broadcast_to(spacing, n.shape)))
    if n.mean() <= 1 or diagonal <= 0:
        raise VolumeError(f"no default unit distance for a volume of shape {shape}")
    return diagonal / (n.mean() - 1)


# ---------------------------------------------------------------------- helpers
class _Scan:
    """Accumulates range, non-finite count and float64 precision loss over slabs."""

    def __init__(self):
        self.lo, self.hi = np.inf, -np.inf
        self.bad = 0
        self.first_bad: tuple | None = None
        self.bad_box: list | None = None
        self.max_loss = 0.0
        self.offset = 0

    def add(self, block: np.ndarray, dtype: np.dtype, target) -> None:
        block = np.asarray(block)
        self.offset += block.shape[0]
        if not block.size:
            return
        vals = block
        lo, hi = _extremes(block)  # NaN and ±Inf show up in the extremes
        if dtype.kind == "f" and not (np.isfinite(lo) and np.isfinite(hi)):
            finite = np.isfinite(block)
            self._record_bad(~finite, self.offset - block.shape[0])
            vals = block[finite]
            if not vals.size:
                return
            lo, hi = vals.min(), vals.max()
        if dtype.kind == "f" and dtype.itemsize > 4:
            if max(abs(lo), abs(hi)) > np.finfo(np.float32).max:
                raise VolumeError("float64 values exceed the float32 range (±3.4e38); "
                                  "rescale the data and record the factor in units")
            loss = vals.astype(np.float32).astype(np.float64)
            loss -= vals
            self.max_loss = max(self.max_loss, float(np.abs(loss, out=loss).max()))
        # rounding to the grid dtype is monotonic: round the extremes
        self.lo = min(self.lo, float(np.asarray(lo).astype(target)))
        self.hi = max(self.hi, float(np.asarray(hi).astype(target)))
        big = max(abs(int(lo)), abs(int(hi))) if dtype.kind in "biu" else 0
        if dtype.kind in "iu" and target is np.float32 and big > FLOAT32_EXACT_INT:
            raise VolumeError(
                f"integer values up to {big:.0f} are not exact in float32 (limit 2**24); pass "
                "labels=True to keep an int32 grid, or convert to float if rounding is acceptable"
            )
        if dtype.kind in "iu" and target is np.int32 and big > MAX_LABEL:
            raise VolumeError(f"label values reach {big}; volplot keeps classes within ±2**29 "
                              "(int32 with room for OpenVDB's comparisons); renumber them")

    def _record_bad(self, mask: np.ndarray, offset: int) -> None:
        idx = np.argwhere(mask)
        idx[:, 0] += offset
        self.bad += len(idx)
        if self.first_bad is None:
            self.first_bad = tuple(int(v) for v in idx[0])
        lo, hi = idx.min(0), idx.max(0)
        if self.bad_box is None:
            self.bad_box = [lo, hi]
        else:
            self.bad_box = [np.minimum(self.bad_box[0], lo), np.maximum(self.bad_box[1], hi)]

    def finish(self, shape, nan, prov: dict) -> None:
        if self.bad and nan is None:
            lo, hi = (tuple(int(v) for v in b) for b in self.bad_box)
            raise VolumeError(
                f"{self.bad} of {int(np.prod(shape))} values are NaN or Inf (first at index "
                f"{self.first_bad}, all within index box {lo}..{hi}); pass nan='background' to "
                "replace them by the background value, or nan=<value> to replace them by a value "
                "(--nan background or --nan VALUE on the command line)"
            )
        if self.bad:
            prov["nan"] = {"replaced": self.bad, "with": nan}
        if self.max_loss > 0:
            msg = (f"float64 values rounded to float32 (max absolute change {self.max_loss:.3g}); "
                   "the grid stores float32")
            prov.setdefault("warnings", []).append(msg)
            warnings.warn(msg, stacklevel=4)

    def range(self, nan_value) -> tuple[float, float]:
        lo, hi = self.lo, self.hi
        if self.bad and nan_value is not None:
            lo, hi = min(lo, nan_value), max(hi, nan_value)
        if not np.isfinite(lo):
            lo = hi = float(nan_value or 0.0)
        return float(lo), float(hi)


def _extremes(block: np.ndarray, chunk: int = 2**16):
    """(min, max) in one sweep over memory: both reductions run on each cache-sized chunk
    (a third faster than two whole-array passes on large arrays)."""
    flat = block.reshape(-1)
    if flat.size <= chunk:
        return flat.min(), flat.max()
    lows, highs = zip(*((c.min(), c.max()) for c in
                        (flat[i:i + chunk] for i in range(0, flat.size, chunk))))
    return np.min(lows), np.max(highs)


def _nan_replacement(nan, background: float) -> float | None:
    if nan is None:
        return None
    if isinstance(nan, str):
        if nan != "background":
            raise VolumeError(f"nan={nan!r} is not an option; use None (refuse), 'background' "
                              "or a number")
        return background
    value = float(nan)
    if not np.isfinite(value):
        raise VolumeError("nan=<value> must be a finite number")
    return value


def _convert(arr: np.ndarray, target, nan_value: float | None) -> np.ndarray:
    out = arr.astype(target)
    out[~np.isfinite(arr)] = nan_value
    return out


class Converted:
    """``source`` read as ``dtype``: each read converts only the block asked for, so the
    source is never held a second time in the grid's dtype."""

    def __init__(self, source, dtype):
        self.source, self.dtype = source, np.dtype(dtype)
        self.shape, self.ndim = tuple(source.shape), len(source.shape)
        if getattr(source, "chunks", None):  # a chunked store: read it chunk-aligned
            self.chunks = source.chunks

    def __getitem__(self, key):
        return np.asarray(self.source[key]).astype(self.dtype)

    def __array__(self, dtype=None):
        return self[...] if dtype is None else self[...].astype(dtype, copy=False)


def _is_lazy(a) -> bool:
    if isinstance(a, np.memmap):
        return True
    return not isinstance(a, np.ndarray) and hasattr(a, "shape") and hasattr(a, "__getitem__")


def _check_shape(a) -> tuple[int, int, int]:
    if hasattr(a, "shape"):  # a lazy source's shape, without reading it
        shape = tuple(int(n) for n in a.shape)
    else:
        try:
            shape = np.shape(a)
        except ValueError:  # numpy: "inhomogeneous shape"
            raise VolumeError("the nested lists are ragged (rows of different lengths); "
                              "pass a rectangular 3-D array") from None
    if len(shape) != 3:
        raise VolumeError(
            f"a volume needs a 3-D array indexed [x, y, z], got shape {shape}; "
            + ("add an axis (a[..., None]) for a single slice" if len(shape) == 2 else
               "pass one frame (a[t]) of a time series")
        )
    if min(shape) < 1:
        raise VolumeError(f"array shape {shape} has an empty axis")
    check_voxels(shape, f"the array ({type(a).__name__})")
    return shape


class ClassIndicators:
    """The indicators of up to three label classes as a lazy (nx, ny, nz, 3) float32 array:
    component c is 1 where ``labels`` equals ``classes[c]``, 0 elsewhere. Read as x-slabs
    (``a[i0:i1]``), or whole (``a[...]``, ``np.asarray(a)``)."""

    ndim = 4
    dtype = np.dtype(np.float32)

    def __init__(self, labels, classes):
        self.labels, self.classes = labels, tuple(int(k) for k in classes)
        self.shape = tuple(int(n) for n in labels.shape) + (3,)

    def __getitem__(self, key):
        if isinstance(key, slice) and key.step in (None, 1):
            return self._block(np.asarray(self.labels[key]))
        return self._block(np.asarray(self.labels[...]))[key]

    def __array__(self, dtype=None, copy=None):
        out = self[...]
        return out if dtype is None else out.astype(dtype)

    def _block(self, labels: np.ndarray) -> np.ndarray:
        out = np.zeros(labels.shape + (3,), np.float32)
        for c, k in enumerate(self.classes):
            out[..., c] = labels == k
        return out


def _slabs(a, shape, slab_bytes: int | None = None):
    """``(i0, block)`` x-slabs of about ``slab_bytes`` (as float32). A chunked store (zarr,
    HDF5) is cut at its chunk boundaries along x, so that each chunk is read once instead of
    once per slab through it, unless a chunk-wide slab would exceed twice the size."""
    budget = slab_bytes or SLAB_BYTES
    per_x = max(1, int(np.prod(shape[1:])) * 4)
    step = max(1, budget // per_x)
    chunks = getattr(a, "chunks", None)  # [x, y, z] (LazyArray) or the store's own
    cx = int(chunks[0]) if chunks else 0
    if 1 < cx < shape[0] and step % cx and cx * per_x <= 2 * budget:
        step = max(cx, step // cx * cx)
    for i0 in range(0, shape[0], step):
        yield i0, np.asarray(a[i0:i0 + step])


def _triple(v, what: str, positive: bool = False) -> tuple[float, float, float]:
    try:
        vals = np.asarray(v, float)
    except (TypeError, ValueError):
        vals = np.full(1, np.nan)
    vals = np.broadcast_to(vals, (3,)) if vals.ndim == 0 else vals
    if vals.shape != (3,) or not np.all(np.isfinite(vals)):
        raise VolumeError(f"{what} must be three finite numbers (x, y, z), got {v!r}")
    if positive and np.any(vals <= 0):
        raise VolumeError(f"{what} must be positive, got {v!r}")
    return tuple(float(x) for x in vals)


def _check_name(name) -> str:
    name = str(name)
    if not name or not name.isprintable() or len(name) > 64:
        raise VolumeError(f"grid name {name!r} must be 1–64 printable characters")
    return name


__all__ = ["Volume", "as_volume"]
