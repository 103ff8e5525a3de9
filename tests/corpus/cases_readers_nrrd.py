"""Corpus: NRRD (``.nrrd``, detached ``.nhdr``) — damaged headers (sizes, type, encoding,
field lengths), truncated and huge data, detached data files missing or folders, and
big-endian, gzip, ASCII and flipped-axis files read exactly."""

import gzip

import numpy as np

from corpus import case
from corpus._readers import call, exact
from volplot.errors import ReaderError

A = np.arange(24, dtype=np.float32).reshape(2, 3, 4)  # [x, y, z]; NRRD stores x fastest
FIELDS = {"type": "float", "dimension": "3", "sizes": "2 3 4", "encoding": "raw",
          "endian": "little"}


def _nrrd(tmp, name="v.nrrd", data=None, **fields):
    """An NRRD file: the header ``FIELDS`` changed by ``fields`` (None drops one; spaces in
    names are written as underscores), then ``data`` (default: ``A`` as raw float32)."""
    merged = {**FIELDS, **{k.replace("_", " "): v for k, v in fields.items()}}
    header = "NRRD0004\n" + "".join(f"{k}: {v}\n" for k, v in merged.items() if v is not None)
    path = tmp / name
    path.write_bytes(header.encode() + b"\n" + (A.tobytes("F") if data is None else data))
    return path


for entry in ("load", "info"):
    @case(f"nrrd: a header without sizes ({entry})", "raw-exception", raises=ReaderError,
          match=r"nosizes\.nrrd: the NRRD header lacks the required field\(s\) sizes")
    def _(tmp, entry=entry):
        return call(entry, _nrrd(tmp, "nosizes.nrrd", b"", sizes=None))

    @case(f"nrrd: a negative size ({entry})", "corrupt", raises=ReaderError,
          match=r"v\.nrrd: the NRRD header's sizes \[2, -3, 4\] do not match its dimension 3")
    def _(tmp, entry=entry):
        return call(entry, _nrrd(tmp, sizes="2 -3 4"))

    @case(f"nrrd: more sizes than dimensions ({entry})", "corrupt", raises=ReaderError,
          match=r"v\.nrrd: the NRRD header's sizes \[2, 3, 4\] do not match its dimension 4")
    def _(tmp, entry=entry):
        return call(entry, _nrrd(tmp, dimension="4"))

    @case(f"nrrd: a type that is not a number ({entry})", "corrupt", raises=ReaderError,
          match=r"v\.nrrd: NRRD type 'quaternion' is not a number type volplot reads")
    def _(tmp, entry=entry):
        return call(entry, _nrrd(tmp, type="quaternion"))

    @case(f"nrrd: spacings for two of three axes ({entry})", "raw-exception",
          raises=ReaderError, match=r"v\.nrrd: the NRRD field 'spacings' has 2 entries for 3 "
                                    r"axes; the header is damaged")
    def _(tmp, entry=entry):
        return call(entry, _nrrd(tmp, spacings="1 2"))

    @case(f"nrrd: a two-number space origin ({entry})", "raw-exception", raises=ReaderError,
          match=r"v\.nrrd: the NRRD space origin \[1\.0, 2\.0\] is not three numbers")
    def _(tmp, entry=entry):
        return call(entry, _nrrd(tmp, space_dimension="3", space_origin="(1,2)",
                                 space_directions="(1,0,0) (0,1,0) (0,0,1)"))


@case("nrrd: a header without encoding", "raw-exception", raises=ReaderError,
      match=r"v\.nrrd: the NRRD header lacks the required field\(s\) encoding")
def _(tmp):
    return call("info", _nrrd(tmp, encoding=None))


@case("nrrd: an unknown encoding", "message", raises=ReaderError,
      match=r"v\.nrrd: NRRD encoding 'zip' is not one pynrrd reads .*re-save the file")
def _(tmp):
    return call("load", _nrrd(tmp, encoding="zip"))


@case("nrrd: a file cut short in its data", "corrupt", raises=ReaderError,
      match=r"v\.nrrd: the data do not hold the 24 values its sizes \[2, 3, 4\] need; the file "
            r"is truncated")
def _(tmp):
    return call("load", _nrrd(tmp, data=A.tobytes("F")[:50]))


@case("nrrd: sizes claiming 10^15 voxels", "huge", peak_mib=32, raises=ReaderError,
      match=r"v\.nrrd has 100000×100000×100000 = 1e\+15 voxels .*more than the budget")
def _(tmp):
    return call("load", _nrrd(tmp, data=bytes(64), sizes="100000 100000 100000"))


@case("nrrd: gzip data under sizes claiming 10^15 voxels", "huge", peak_mib=32,
      raises=ReaderError, match=r"v\.nrrd has 100000×100000×100000 = 1e\+15 voxels")
def _(tmp):
    return call("load", _nrrd(tmp, data=gzip.compress(bytes(64)), encoding="gzip",
                              sizes="100000 100000 100000"))


@case("nrrd: random bytes after the magic line", "corrupt", raises=ReaderError,
      match=r"noise\.nrrd: not a readable NRRD file")
def _(tmp):
    path = tmp / "noise.nrrd"
    path.write_bytes(b"NRRD0004\n" + np.random.default_rng(2).bytes(200))
    return call("info", path)


@case("nrrd: damaged gzip data", "corrupt", raises=ReaderError,
      match=r"v\.nrrd: not a readable NRRD file .*decompressing")
def _(tmp):
    return call("load", _nrrd(tmp, data=b"\x1f\x8b" + bytes(20), encoding="gzip"))


@case("nrrd: a detached header whose data file is missing", "message", raises=ReaderError,
      match=r"v\.nhdr: not a readable NRRD file \(FileNotFoundError: .*gone\.raw")
def _(tmp):
    return call("load", _nrrd(tmp, "v.nhdr", b"", data_file="gone.raw"))


@case("nrrd: a detached header whose data file is a folder", "raw-exception",
      raises=ReaderError, match=r"v\.nhdr: not a readable NRRD file \(IsADirectoryError")
def _(tmp):
    (tmp / "data").mkdir()
    return call("load", _nrrd(tmp, "v.nhdr", b"", data_file="data"))


@case("nrrd: a NaN-filled file", "wrong-data", raises=ReaderError,
      match=r"v\.nrrd: 24 of 24 values are NaN or Inf")
def _(tmp):
    return call("load", _nrrd(tmp, data=np.full(24, np.nan, np.float32).tobytes()))


@case("nrrd: a 2-D image", "wrong-data", raises=ReaderError,
      match=r"v\.nrrd: a volume needs 3-D data, this file holds shape \(4, 6\)")
def _(tmp):
    return call("load", _nrrd(tmp, dimension="2", sizes="4 6"))


@case("nrrd: two non-spatial axes (5-D)", "wrong-data", raises=ReaderError,
      match=r"v\.nrrd: needs three spatial axes and at most one other")
def _(tmp):
    return call("load", _nrrd(tmp, dimension="5", sizes="2 3 2 2 1"))


@case("nrrd: big-endian with space directions and origin", "accepted",
      check=exact(A, spacing=(0.5, 2, 3), origin=(1, 2, 3)))
def _(tmp):
    return call("load", _nrrd(tmp, data=A.astype(">f4").tobytes("F"), endian="big",
                              space_dimension="3", space_origin="(1,2,3)",
                              space_directions="(0.5,0,0) (0,2,0) (0,0,3)"))


@case("nrrd: a negative spacing flips the axis", "accepted",
      check=exact(A[:, ::-1], spacing=(1, 2, 3), origin=(0, -4, 0)))
def _(tmp):
    return call("load", _nrrd(tmp, spacings="1 -2 3"))


@case("nrrd: gzip, ushort, axis mins", "accepted",
      check=exact(A, spacing=(0.5, 2, 3), origin=(1, 2, 3)))
def _(tmp):
    return call("load", _nrrd(tmp, data=gzip.compress(A.astype("<u2").tobytes("F")),
                              type="ushort", encoding="gzip", spacings="0.5 2 3",
                              axis_mins="1 2 3"))


@case("nrrd: ASCII data", "accepted", check=exact(A))
def _(tmp):
    text = " ".join(str(int(v)) for v in A.ravel("F")).encode()
    return call("load", _nrrd(tmp, data=text, type="int", encoding="ascii", endian=None))


@case("nrrd: a detached header with its data beside it", "accepted", check=exact(A))
def _(tmp):
    (tmp / "v.raw").write_bytes(A.tobytes("F"))
    return call("load", _nrrd(tmp, "v.nhdr", b"", data_file="v.raw"))
