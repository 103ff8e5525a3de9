"""Corpus: headerless ``.raw``/``.bin`` volumes — layouts that do not fit the file, layout
options that are not numbers (refused, never truncated), odd but valid layouts read exactly."""

import numpy as np

from corpus import case
from corpus._readers import call, described, exact
from volplot.errors import ReaderError

A = np.arange(24, dtype=np.uint16).reshape(2, 3, 4)  # [x, y, z]
LAYOUT = {"shape": (2, 3, 4), "dtype": "uint16", "byte_order": "<", "order": "zyx"}


def _raw(tmp, name="v.raw", a=A, byte_order="<", header=b""):
    """``a`` ([x, y, z]) written x fastest, as imaging tools write raw volumes."""
    path = tmp / name
    path.write_bytes(header + a.transpose(2, 1, 0).astype(a.dtype.newbyteorder(byte_order))
                     .tobytes())
    return path


def _layout(**change):
    return {**LAYOUT, **change}


for entry in ("load", "info"):
    @case(f"raw: a file shorter than its layout ({entry})", "corrupt", raises=ReaderError,
          match=r"v\.raw holds 48 bytes but shape \(2, 3, 5\) of uint16 after 0 header bytes "
                r"needs 60; check shape, dtype and offset")
    def _(tmp, entry=entry):
        return call(entry, _raw(tmp), **_layout(shape=(2, 3, 5)))

    @case(f"raw: no layout options ({entry})", "message", raises=ReaderError,
          match=r"v\.raw: a raw file has no header; pass shape=\(nx, ny, nz\), dtype=")
    def _(tmp, entry=entry):
        return call(entry, _raw(tmp))


@case("raw: a shape claiming 10^18 voxels", "huge", peak_mib=32, raises=ReaderError,
      match=r"v\.raw holds 48 bytes but shape \(1000000, 1000000, 1000000\) of uint8")
def _(tmp):
    return call("load", _raw(tmp), **_layout(shape=(10**6,) * 3, dtype="uint8"))


for label, change, match in [
    ("a fractional size", {"shape": (2.5, 3, 4)}, r"shape=\(2\.5, 3, 4\) is not whole numbers"),
    ("a shape given as text", {"shape": "2x3x4"}, r"shape='2x3x4' is not whole numbers"),
    ("a shape given as one number", {"shape": 24},
     r"shape must be \(nx, ny, nz\), three whole numbers ≥ 1; got \(24,\)"),
    ("a negative size", {"shape": (-2, 3, 4)}, r"shape must be .* ≥ 1; got \(-2, 3, 4\)"),
    ("a negative offset", {"offset": -8}, r"offset=-8 must be one whole number ≥ 0"),
    ("two offsets", {"offset": (8, 16)}, r"offset=\(8, 16\) must be one whole number ≥ 0"),
    ("an offset given as text", {"offset": "8 bytes"}, r"offset='8 bytes' is not whole numbers"),
    ("a byte order that is not < or >", {"byte_order": "big"},
     r"pass byte_order='<' \(little endian\) or '>' \(big endian\) for uint16 data"),
    ("a dtype that disagrees with byte_order", {"dtype": ">u2"},
     r"dtype '>u2' and byte_order='<' disagree; give the byte order once"),
    ("an order that names no axes", {"order": "abc"},
     r"order='abc' does not describe data with 3 axes"),
]:
    @case(f"raw: {label}", "parameters", raises=ReaderError, match=r"v\.raw: " + match)
    def _(tmp, change=change):
        return call("load", _raw(tmp), **_layout(**change))


for dtype in ("complex64", "S2", "U1", object):
    @case(f"raw: dtype {getattr(dtype, '__name__', dtype)}", "message", raises=ReaderError,
          match=r"v\.raw: dtype .* is not a numpy type of real numbers; pass one such as")
    def _(tmp, dtype=dtype):
        return call("load", _raw(tmp), **_layout(dtype=dtype, shape=(2, 3, 1)))


@case("raw: a NaN-filled float32 file", "wrong-data", raises=ReaderError,
      match=r"nan\.raw: 24 of 24 values are NaN or Inf")
def _(tmp):
    a = np.full((2, 3, 4), np.nan, np.float32)
    return call("load", _raw(tmp, "nan.raw", a), **_layout(dtype="float32"))


@case("raw: a big-endian file", "accepted", check=exact(A))
def _(tmp):
    return call("load", _raw(tmp, byte_order=">"), **_layout(byte_order=">"))


@case("raw: the byte order in the dtype ('>u2')", "accepted", check=exact(A))
def _(tmp):
    return call("load", _raw(tmp, byte_order=">"), **_layout(dtype=">u2", byte_order=None))


@case("raw: a header skipped with offset=, spacing and origin given", "accepted",
      check=exact(A, spacing=(0.25, 0.5, 2), origin=(1, -2, 3)))
def _(tmp):
    return call("load", _raw(tmp, header=b"HDR" * 10), **_layout(offset=30),
                spacing=(0.25, 0.5, 2), origin=(1, -2, 3))


@case("raw: z fastest (order='xyz'), 1 byte per voxel", "accepted", check=exact(A))
def _(tmp):
    (tmp / "v.bin").write_bytes(A.astype(np.uint8).tobytes())
    return call("load", tmp / "v.bin", shape=(2, 3, 4), dtype="uint8", order="xyz")


@case("raw: info gives the layout as read", "accepted",
      check=described((2, 3, 4), dtype=">u2", order="zyx", offset=0))
def _(tmp):
    return call("info", _raw(tmp, byte_order=">"), **_layout(byte_order=">"))
