"""Evaluate a vectorised ``f(x, y, z)`` on a regular grid, in slabs, on all cores.

The grid is never materialised as a meshgrid: ``f`` is called once per slab of x-planes with
broadcast coordinates (x of shape (n, 1, 1), y (1, m, 1), z (1, 1, k)), and each result is
written into its part of the output. Slabs are spread over a thread pool; numpy releases the
GIL inside its loops, so the threads run in parallel.

>>> values = evaluate_on_grid(lambda x, y, z: x + 10 * y + 100 * z, ((0, 1),) * 3, (2, 3, 4))
>>> values.shape, float(values[1, 2, 3])
((2, 3, 4), 111.0)
"""

from __future__ import annotations

import math
import numbers
import os
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from .budget import check_voxels
from .errors import VolplotError, VolumeError

#: output bytes per slab: small enough for f's temporaries to stay in cache (4-8 MiB measured
#: fastest on two cores with 2 MiB of L2 each; see bench/bench_expression.py --slabs)
DEFAULT_SLAB_BYTES = 4 << 20

Bounds = tuple[tuple[float, float], tuple[float, float], tuple[float, float]]


def grid_axes(bounds: Bounds, shape, dtype=np.float32) -> tuple[np.ndarray, ...]:
    """The x, y and z sample coordinates: ``n`` points from ``lo`` to ``hi``, both included.

    Sample ``i`` lies at ``lo + i * (hi - lo) / (n - 1)``; an axis with one sample is at ``lo``.

    >>> [a.tolist() for a in grid_axes(((0, 1), (0, 2), (5, 6)), (3, 2, 1))]
    [[0.0, 0.5, 1.0], [0.0, 2.0], [5.0]]
    """
    shape = _check_shape(shape)
    bounds = _check_bounds(bounds, shape)
    pairs = zip(bounds, shape, strict=True)
    return tuple(np.linspace(lo, hi, n).astype(dtype) for (lo, hi), n in pairs)


def evaluate_on_grid(f: Callable, bounds: Bounds, shape, dtype=np.float32,
                     threads: int | None = None,
                     slab_bytes: int = DEFAULT_SLAB_BYTES) -> np.ndarray:
    """Sample ``f(x, y, z)`` at the points of a regular grid; the result is indexed [x, y, z].

    ``f`` receives broadcast coordinate arrays of ``dtype`` (x: (n, 1, 1), y: (1, m, 1),
    z: (1, 1, k)) for one slab of x-planes at a time, from ``threads`` threads at once (default:
    all cores), and must return real numbers broadcastable to (n, m, k); a scalar is fine.
    ``slab_bytes`` bounds the output size of one call (at least one x-plane).

    >>> v = evaluate_on_grid(lambda x, y, z: x * y * z, ((0, 1), (0, 2), (0, 4)), (3, 3, 3))
    >>> float(v[2, 2, 2]), float(v[1, 1, 1])
    (8.0, 1.0)
    """
    if np.dtype(dtype).kind != "f":
        raise VolumeError(f"dtype must be a floating-point type such as float32, got {dtype!r}")
    out = np.empty(_check_shape(shape), dtype)
    return evaluate_into(f, out, bounds, threads, slab_bytes)


def evaluate_into(f: Callable, out: np.ndarray, bounds: Bounds, threads: int | None = None,
                  slab_bytes: int = DEFAULT_SLAB_BYTES) -> np.ndarray:
    """Like :func:`evaluate_on_grid`, writing into the float array ``out`` (returned)."""
    if not callable(f):
        raise VolumeError(f"f must be a function f(x, y, z), got {_describe(f)}")
    if not isinstance(out, np.ndarray) or out.ndim != 3 or out.dtype.kind != "f":
        raise VolumeError(f"out must be a 3-D floating-point numpy array, got {_describe(out)}")
    workers = _check_positive((os.cpu_count() or 1) if threads is None else threads, "threads")
    slab_bytes = _check_positive(slab_bytes, "slab_bytes")
    x, y, z = grid_axes(bounds, out.shape, out.dtype)
    x, y, z = x.reshape(-1, 1, 1), y.reshape(1, -1, 1), z.reshape(1, 1, -1)
    for axis in (x, y, z):
        axis.flags.writeable = False

    def fill(rows: slice) -> None:
        _fill(f, out[rows], x[rows], y, z)

    slabs = _slabs(out.shape, out.itemsize, slab_bytes, workers)
    if workers == 1 or len(slabs) == 1:
        for rows in slabs:
            fill(rows)
    else:
        with ThreadPoolExecutor(min(workers, len(slabs))) as pool:
            list(pool.map(fill, slabs))
    return out


def _slabs(shape: tuple[int, int, int], itemsize: int, slab_bytes: int,
           workers: int) -> list[slice]:
    """Runs of x-planes of about ``slab_bytes``, at least one plane, at least one per worker."""
    nx, ny, nz = shape
    rows = max(1, min(slab_bytes // max(1, ny * nz * itemsize), math.ceil(nx / workers)))
    return [slice(i, min(i + rows, nx)) for i in range(0, nx, rows)]


def _fill(f: Callable, dest: np.ndarray, x: np.ndarray, y: np.ndarray, z: np.ndarray) -> None:
    """Evaluate ``f`` on one slab and write it into ``dest``, checking what f returned."""
    try:
        value = f(x, y, z)
    except VolplotError:
        raise
    except Exception as exc:  # the user's code: name it, keep its traceback as the cause
        name = getattr(f, "__qualname__", type(f).__name__)
        raise VolumeError(f"the function {name} raised {type(exc).__name__}: {exc} (called as "
                          f"f(x, y, z) with x, y, z of shapes {x.shape}, {y.shape}, {z.shape})"
                          ) from exc
    array = _real_array(value, dest.shape)
    if array is None:
        raise VolumeError(
            f"f(x, y, z) returned {_describe(value)}; expected real numbers broadcastable to "
            f"the slab shape {dest.shape} (f is called with x, y, z of shapes {x.shape}, "
            f"{y.shape}, {z.shape}: combine them with numpy broadcasting)")
    dest[...] = array


def _real_array(value, shape: tuple[int, ...]) -> np.ndarray | None:
    """``value`` as an array of real numbers broadcastable to ``shape``, else None."""
    try:
        array = np.asarray(value)
        ok = array.dtype.kind in "biuf" and np.broadcast_shapes(array.shape, shape) == shape
    except (TypeError, ValueError):
        return None
    return array if ok else None


def _describe(value) -> str:
    if isinstance(value, np.ndarray):
        return f"an array of shape {value.shape} and dtype {value.dtype}"
    return f"{type(value).__name__} {value!r:.60}"


def _check_shape(shape) -> tuple[int, int, int]:
    try:
        items = tuple(shape)
    except TypeError:
        items = ()
    if len(items) != 3 or not all(isinstance(n, numbers.Integral) and not isinstance(n, bool)
                                  and n >= 1 for n in items):
        raise VolumeError(f"shape must be three positive integers (nx, ny, nz), got {shape!r}")
    check_voxels(items, "the sampling grid")
    return tuple(int(n) for n in items)


def _check_bounds(bounds, shape: tuple[int, int, int]) -> Bounds:
    message = f"bounds must be ((x0, x1), (y0, y1), (z0, z1)) of finite numbers, got {bounds!r}"
    try:
        pairs = tuple((float(lo), float(hi)) for lo, hi in bounds)
    except (TypeError, ValueError):
        raise VolumeError(message) from None
    if len(pairs) != 3 or not all(map(math.isfinite, sum(pairs, ()))):
        raise VolumeError(message)
    for axis, (lo, hi), n in zip("xyz", pairs, shape, strict=True):
        if n > 1 and not lo < hi:
            raise VolumeError(f"bounds along {axis} must have {axis}0 < {axis}1 for {n} "
                              f"samples, got ({lo:g}, {hi:g})")
    return pairs


def _check_positive(value, name: str) -> int:
    if not isinstance(value, numbers.Integral) or isinstance(value, bool) or value < 1:
        raise VolumeError(f"{name} must be a positive integer, got {value!r}")
    return int(value)
