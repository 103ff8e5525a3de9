"""NumPy files: ``.npy`` (memory-mapped, never loaded whole) and ``.npz`` (one member).

Axes: the array is taken as ``[x, y, z]`` as stored (``order="xyz"``, volplot's own
convention); ``order="zyx"`` (or any permutation) names the stored axes instead, and the
array is transposed as a view. 4-D arrays are a time series along a leading ``t`` axis
(``"txyz"``; any position via ``order``). Spacing, origin and units: the files hold none,
so they come from the options (default spacing 1, origin 0).

``.npz`` members cannot be memory-mapped (they sit inside a zip archive): the chosen
member is read into memory. Pick it with ``array=``; a file with one member needs none.
"""

from __future__ import annotations

import math
import os

import numpy as np

from ..budget import check_voxels
from ..errors import ReaderError
from ._common import build, describe, frame_keys, need_3d, parse_order, reading, reorient


def load(path, array: str | None = None, order: str = "xyz", **options) -> list:
    """Volumes of a .npy/.npz file (one per frame)."""
    arr, name = _open(path, array)
    _, time, axes = parse_order(order, arr.ndim, path)
    prov = {"order": order, "array": name} if name else {"order": order}
    if path.suffix.lower() == ".npz":
        prov["note"] = ".npz members cannot be memory-mapped; read into memory"
    return [build(reorient(arr, axes, fixed=f), path, "numpy", name=name,
                  provenance={**prov, **({"frame": f[time]} if f else {})}, options=options)
            for f in frame_keys(arr.shape, time)]


def info(path, array: str | None = None, order: str = "xyz", **_) -> dict:
    """Shape and dtype from the .npy header (or the .npz member's header)."""
    arr, name = _open(path, array, header_only=True)
    _, time, axes = parse_order(order, arr.ndim, path)
    names = _members(path) if path.suffix.lower() == ".npz" else None
    return describe(path, "numpy", [arr.shape[a] for a in axes], arr.dtype, array=name,
                    arrays=names, frames=None if time is None else arr.shape[time])


def _open(path, array, header_only: bool = False):
    """The array (a memmap for .npy; for .npz the member, or with ``header_only`` an empty
    stand-in with its shape and dtype) and the member name."""
    _check_kind(path)
    if path.suffix.lower() == ".npy":
        _check_size(path)
        with reading(path, "NumPy .npy"):
            arr, name = np.load(path, mmap_mode="r", allow_pickle=False), None
    else:
        names = _members(path)
        if not names:
            raise ReaderError(f"{path} holds no arrays (a .npz is a zip of .npy files, as "
                              "numpy.savez writes)")
        if array is None and len(names) != 1:
            raise ReaderError(f"{path} holds arrays {names}; choose one with array=")
        name = names[0] if array is None else array
        if name not in names:
            raise ReaderError(f"{path} has no array {name!r}; it holds {names}")
        with reading(path, "NumPy .npz"), np.load(path, allow_pickle=False) as z:
            with z.zip.open(f"{name}.npy") as f:
                shape, dtype = _read_header(f)
            arr = np.broadcast_to(np.zeros((), dtype), shape)  # a stand-in
            if not header_only:  # the member is read whole: check the budget first
                check_voxels(shape, f"{path}: array {name!r}")
                arr = z[name]
    need_3d(arr.shape, path)
    return arr, name


def _check_kind(path) -> None:
    """Refuse a .npz named .npy and a .npy named .npz (np.load takes either)."""
    with reading(path, "NumPy"), open(path, "rb") as f:
        head = f.read(6)
    if path.suffix.lower() == ".npy" and head.startswith(b"PK\x03\x04"):
        raise ReaderError(f"{path} is a .npz archive (a zip of arrays), not a .npy file; "
                          "rename it to end in .npz")
    if path.suffix.lower() == ".npz" and head == b"\x93NUMPY":
        raise ReaderError(f"{path} is a .npy file, not a .npz archive; rename it to end in "
                          ".npy")


def _check_size(path) -> None:
    """Refuse a .npy file shorter than its header claims (np.memmap only says "mmap length
    is greater than file size")."""
    with reading(path, "NumPy .npy"), open(path, "rb") as f:
        shape, dtype = _read_header(f)
        need = f.tell() + math.prod(shape) * dtype.itemsize
        size = os.fstat(f.fileno()).st_size
    if 0 <= size < need:
        raise ReaderError(f"{path} is truncated: its header claims shape {shape} of {dtype}, "
                          f"{need} bytes with the header, but the file holds {size}")


def _read_header(f) -> tuple[tuple[int, ...], np.dtype]:
    version = np.lib.format.read_magic(f)
    read = (np.lib.format.read_array_header_1_0 if version == (1, 0)
            else np.lib.format.read_array_header_2_0)
    shape, _, dtype = read(f)
    return tuple(shape), dtype


def _members(path) -> list[str]:
    """The names of the arrays (.npy members) in a .npz archive."""
    with reading(path, "NumPy .npz"), np.load(path, allow_pickle=False) as z:
        return [n[:-4] for n in z.zip.namelist() if n.endswith(".npy")]
