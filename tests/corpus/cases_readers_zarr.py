"""Corpus: zarr v2 stores and OME-Zarr images (``.zarr`` folders) — damaged metadata and
chunks, unknown codecs, empty stores, huge arrays, OME metadata without levels or with
scales of the wrong length, level= and channel= that are not indices, and plain, big-endian,
Fortran-ordered and OME images read exactly."""

import json

import numpy as np
import zarr

from corpus import case
from corpus._readers import call, described, exact
from volplot.errors import ReaderError

A = np.arange(24, dtype=np.float32).reshape(2, 3, 4)  # [x, y, z]
ZYX = np.ascontiguousarray(A.transpose(2, 1, 0))
SPACE = [{"name": c, "type": "space", "unit": "micrometer"} for c in "zyx"]


def _plain(tmp, name="v.zarr", a=ZYX, **kw):
    z = zarr.open(str(tmp / name), mode="w", shape=a.shape, dtype=a.dtype,
                  **({"chunks": (2, 3, 2)} | kw))
    z[:] = a
    return tmp / name


def _ome(tmp, a=ZYX, axes=SPACE, transforms=None, **ms):
    group = zarr.open_group(str(tmp / "ome.zarr"), mode="w")
    group.create_dataset("0", data=a)
    level = {"path": "0", "coordinateTransformations": transforms or [{"type": "scale",
                                                                       "scale": [1, 1, 1]}]}
    group.attrs["multiscales"] = [{"version": "0.4", "axes": axes, "datasets": [level]} | ms]
    return tmp / "ome.zarr"


def _meta(path, **change):
    meta = json.loads((path / ".zarray").read_text())
    (path / ".zarray").write_text(json.dumps(meta | change))
    return path


for entry in ("load", "info"):
    @case(f"zarr: .zarray that is not JSON ({entry})", "corrupt", raises=ReaderError,
          match=r"v\.zarr: not a readable zarr file .*JSONDecodeError")
    def _(tmp, entry=entry):
        path = _plain(tmp)
        (path / ".zarray").write_text("{not json")
        return call(entry, path)


@case("zarr: a shape claiming 10^15 voxels", "huge", peak_mib=32, raises=ReaderError,
      warns=UserWarning, warn_match=r"chunks of the array are missing from the store",
      match=r"v\.zarr: the array \(LazyArray\) has 100000×100000×100000 = 1e\+15 voxels .*"
            r"more than the budget")
def _(tmp):
    return call("load", _meta(_plain(tmp), shape=[10**5] * 3))


@case("zarr: a shape claiming 10^15 voxels (info describes it)", "huge", peak_mib=32,
      check=described((10**5,) * 3, dtype="float32"))
def _(tmp):
    return call("info", _meta(_plain(tmp), shape=[10**5] * 3))


@case("zarr: a damaged chunk", "corrupt", raises=ReaderError,
      match=r"v\.zarr: array / has a damaged chunk: its Blosc header gives .* = None, a chunk "
            r"holds 48 bytes in 7 stored")
def _(tmp):
    path = _plain(tmp)
    (path / "0.0.0").write_bytes(b"garbage")
    return call("load", path)


@case("zarr: an unknown codec", "corrupt", raises=ReaderError,
      match=r"v\.zarr: not a readable zarr file .*codec not available: .*nosuchcodec")
def _(tmp):
    return call("load", _meta(_plain(tmp), compressor={"id": "nosuchcodec"}))


@case("zarr: an empty store folder", "message", raises=ReaderError,
      match=r"empty\.zarr: .*(no zarr array or group|no \.zarray or \.zgroup)")
def _(tmp):
    (tmp / "empty.zarr").mkdir()
    return call("load", tmp / "empty.zarr")


@case("zarr: OME metadata without datasets", "message", raises=ReaderError,
      match=r"ome\.zarr: .*no (datasets|levels|resolution levels)")
def _(tmp):
    path = _ome(tmp)
    group = zarr.open_group(str(path), mode="a")
    group.attrs["multiscales"] = [{"version": "0.4", "axes": SPACE, "datasets": []}]
    return call("load", path)


@case("zarr: an OME scale for two of three axes", "message", raises=ReaderError,
      match=r"ome\.zarr: .*scale \[2, 3\].*3 axes")
def _(tmp):
    return call("load", _ome(tmp, transforms=[{"type": "scale", "scale": [2, 3]}]))


@case("zarr: an OME level path that is not in the store", "message", raises=ReaderError,
      match=r"ome\.zarr: .*array 'missing'.*(not in|missing from) the store")
def _(tmp):
    path = _ome(tmp)
    group = zarr.open_group(str(path), mode="a")
    group.attrs["multiscales"] = [{"version": "0.4", "axes": SPACE,
                                   "datasets": [{"path": "missing"}]}]
    return call("load", path)


@case("zarr: level= beyond the levels", "parameters", raises=ReaderError,
      match=r"ome\.zarr: level=5 does not exist; it has levels 0\.\.0")
def _(tmp):
    return call("load", _ome(tmp), level=5)


@case("zarr: level= given as text", "raw-exception", raises=ReaderError,
      match=r"ome\.zarr: level='0' .*(whole number|an index)")
def _(tmp):
    return call("load", _ome(tmp), level="0")


@case("zarr: channel= given as text", "raw-exception", raises=ReaderError,
      match=r"ome\.zarr: .*channel='red'")
def _(tmp):
    axes = [{"name": "c", "type": "channel"}] + SPACE
    return call("load", _ome(tmp, a=np.stack([ZYX, ZYX + 1]), axes=axes,
                             transforms=[{"type": "scale", "scale": [1, 1, 1, 1]}]),
                channel="red")


@case("zarr: several channels without channel=", "message", raises=ReaderError,
      match=r"ome\.zarr has 2 channels; choose one with channel=0\.\.1")
def _(tmp):
    axes = [{"name": "c", "type": "channel"}] + SPACE
    return call("load", _ome(tmp, a=np.stack([ZYX, ZYX + 1]), axes=axes,
                             transforms=[{"type": "scale", "scale": [1, 1, 1, 1]}]))


@case("zarr: OME axes without x", "wrong-data", raises=ReaderError,
      match=r"ome\.zarr: a volume needs z, y and x axes, this image has axes \['c', 'z', 'y'\]")
def _(tmp):
    axes = [{"name": "c", "type": "channel"}] + SPACE[:2]
    return call("load", _ome(tmp, axes=axes))


@case("zarr: a NaN-filled array", "wrong-data", raises=ReaderError,
      match=r"v\.zarr: 24 of 24 values are NaN or Inf")
def _(tmp):
    return call("load", _plain(tmp, a=np.full((4, 3, 2), np.nan, np.float32)))


@case("zarr: a 2-D array", "wrong-data", raises=ReaderError,
      match=r"v\.zarr: a volume needs 3-D data, this file holds shape \(3, 4\)")
def _(tmp):
    return call("load", _plain(tmp, a=np.ones((3, 4), np.float32), chunks=(3, 4)))


@case("zarr: missing chunks read as the fill value, with a warning", "accepted",
      warns=UserWarning, warn_match=r"v\.zarr: 1 of 2 chunks of the array are missing",
      check=exact(np.where(np.arange(4)[None, None] < 2, A, 7.0)))
def _(tmp):
    path = _plain(tmp, chunks=(2, 3, 2), fill_value=7.0)
    (path / "1.0.0").unlink()
    return call("load", path)


@case("zarr: big-endian, Fortran-ordered, with spacing attributes", "accepted",
      check=exact(A, spacing=(0.5, 2, 3), origin=(1, 2, 3)))
def _(tmp):
    path = _plain(tmp, a=ZYX.astype(">f4"), order="F")
    zarr.open(str(path), mode="a").attrs.update(spacing=[3, 2, 0.5], origin=[3, 2, 1])
    return call("load", path)


@case("zarr: OME scale and translation", "accepted",
      check=exact(A, spacing=(0.5, 2, 3), origin=(1, 2, 3), units="µm"))
def _(tmp):
    return call("load", _ome(tmp, transforms=[{"type": "scale", "scale": [3, 2, 0.5]},
                                              {"type": "translation",
                                               "translation": [3, 2, 1]}]))


def _group(tmp, name, edit=None, attrs=None):
    """A group with one (2, 3, 4) array ``0``; ``edit`` merged into its .zarray, ``attrs``
    written as the group's .zattrs text."""
    root = zarr.open_group(str(tmp / name), mode="w")
    root.create_dataset("0", data=np.zeros((2, 3, 4), np.uint16), chunks=(2, 3, 4))
    meta = tmp / name / "0" / ".zarray"
    if edit:
        meta.write_text(json.dumps({**json.loads(meta.read_text()), **edit}))
    if attrs is not None:
        (tmp / name / ".zattrs").write_bytes(attrs)
    return tmp / name


for label, kw, match in [
    ("a group .zattrs that is not JSON", {"attrs": b"{"}, r"g\.zarr: not a readable zarr"),
    ("a group .zattrs that is not UTF-8", {"attrs": b"\xff\xfe{}"}, r"g\.zarr: not a readable"),
    ("an unknown codec", {"edit": {"compressor": {"id": "nope"}}}, r"g\.zarr: .*nope"),
    ("a misspelt codec option", {"edit": {"compressor": {"id": "zlib", "levle": 1}}},
     r"g\.zarr: not a readable zarr"),
    ("zarr_format 1", {"edit": {"zarr_format": 1}}, r"g\.zarr: not a readable zarr"),
    ("chunks of 0", {"edit": {"chunks": [0, 3, 4]}}, r"chunks \[0, 3, 4\]|chunks \(0, 3, 4\)"),
]:
    for entry in ("load", "info"):
        case(f"zarr: {label} ({entry})", "raw-exception", raises=ReaderError, match=match)(
            lambda tmp, kw=kw, entry=entry: call(entry, _group(tmp, "g.zarr", **kw)))


@case("zarr: a Blosc header claiming more than a chunk", "corrupt", raises=ReaderError,
      match=r"has a damaged chunk: its Blosc header gives \(bytes, compressed, block\) = "
            r"\(\d+, \d+, \d+\), a chunk holds 48 bytes")
def _(tmp):
    path = _plain(tmp)
    chunk = bytearray((path / "0.0.0").read_bytes())
    chunk[4:16] = b"    3,\n     "  # text over the sizes: a fuzzer's find that crashed c-blosc
    (path / "0.0.0").write_bytes(bytes(chunk))
    return call("load", path)
