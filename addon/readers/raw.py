"""Headerless binary volumes (``.raw``, ``.bin``), memory-mapped.

Nothing in the file says how to read it, so the layout is required:
``shape=(nx, ny, nz)`` (always in x, y, z), ``dtype`` (e.g. ``"uint16"``), ``byte_order``
(``"<"`` little or ``">"`` big endian; not needed for 1-byte types) and ``order``: ``"zyx"``
when x varies fastest in the file (C-order ``[z, y, x]``, the usual layout of raw volumes
written by imaging tools; transposed as a view) or ``"xyz"`` when z varies fastest (C-order
``[x, y, z]``, what ``a.tofile()`` writes for a volplot array). ``offset`` skips header bytes.
A file whose size is not ``offset + nx*ny*nz*itemsize`` is refused. Spacing and origin come
from the options (default 1 and 0).
"""

from __future__ import annotations

import numpy as np

from ..errors import ReaderError
from ._common import build, describe, parse_order, reading, reorient

_USAGE = ("shape=(nx, ny, nz), dtype='uint16', byte_order='<' or '>', and order='zyx' (x "
          "fastest) or 'xyz' (z fastest)")


def load(path, shape=None, dtype=None, byte_order=None, order=None, offset: int = 0,
         **options) -> list:
    """The Volume of a raw file (memory-mapped)."""
    mm, axes, layout = _open(path, shape, dtype, byte_order, order, offset)
    return [build(reorient(mm, axes), path, "raw", provenance=layout, options=options)]


def info(path, shape=None, dtype=None, byte_order=None, order=None, offset: int = 0,
         **_) -> dict:
    """The layout as given, checked against the file size."""
    mm, axes, layout = _open(path, shape, dtype, byte_order, order, offset)
    return describe(path, "raw", [mm.shape[a] for a in axes], mm.dtype, **layout)


def _open(path, shape, dtype, byte_order, order, offset):
    if shape is None or dtype is None or order is None:
        raise ReaderError(f"{path}: a raw file has no header; pass {_USAGE}")
    try:
        dt = np.dtype(dtype)
    except (TypeError, ValueError, SyntaxError):  # numpy parses "i4, (2,)f4" with ast
        dt = None
    if dt is None or dt.kind not in "biuf":
        raise ReaderError(f"{path}: dtype {dtype!r} is not a numpy type of real numbers; pass "
                          "one such as 'uint8', 'int16', 'uint16' or 'float32'")
    if isinstance(dtype, str) and dtype[:1] in "<>":  # the dtype names its byte order ('>u2')
        if byte_order not in (None, dtype[0]):
            raise ReaderError(f"{path}: dtype {dtype!r} and byte_order={byte_order!r} disagree; "
                              "give the byte order once")
        byte_order = dtype[0]
    if dt.itemsize > 1:
        if byte_order not in ("<", ">"):
            raise ReaderError(f"{path}: pass byte_order='<' (little endian) or '>' (big endian) "
                              f"for {dt.name} data")
        dt = dt.newbyteorder(byte_order)
    shape, offset = _whole(path, "shape", shape), _whole(path, "offset", offset)
    if len(shape) != 3 or min(shape) < 1:
        raise ReaderError(f"{path}: shape must be (nx, ny, nz), three whole numbers ≥ 1; got "
                          f"{shape}")
    if len(offset) != 1 or offset[0] < 0:
        raise ReaderError(f"{path}: offset={offset[0] if len(offset) == 1 else offset} must be "
                          "one whole number ≥ 0 (the header bytes to skip)")
    offset = offset[0]
    _, _, axes = parse_order(order, 3, path)
    stored = tuple(shape["xyz".index(c)] for c in str(order).lower())
    expected = int(offset) + int(np.prod(shape)) * dt.itemsize
    actual = path.stat().st_size
    if actual != expected:
        raise ReaderError(
            f"{path} holds {actual} bytes but shape {shape} of {dt.name} after {offset} header "
            f"bytes needs {expected}; check shape, dtype and offset")
    with reading(path, "raw"):
        mm = np.memmap(path, dtype=dt, mode="r", offset=int(offset), shape=stored)
    layout = {"file_dtype": dt.str, "order": str(order).lower(), "offset": int(offset)}
    return mm, axes, layout


def _whole(path, name: str, value) -> tuple[int, ...]:
    """``value`` (a number or a sequence) as whole numbers; a ReaderError for anything
    else (2.5 would be truncated to 2 without a word)."""
    items = np.atleast_1d(np.asarray(value, dtype=object)).ravel()
    try:
        out = tuple(int(v) for v in items)
        exact = all(float(v) == n for v, n in zip(items, out)) and not isinstance(value, str)
    except (TypeError, ValueError, OverflowError):
        exact = False
    if not exact:
        raise ReaderError(f"{path}: {name}={value!r} is not whole numbers; pass {_USAGE}")
    return out
