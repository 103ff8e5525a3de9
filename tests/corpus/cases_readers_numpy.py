"""Corpus: NumPy ``.npy`` and ``.npz`` files — garbage, truncated and huge headers, pickles,
each named as the other, archives without arrays, odd layouts read exactly."""

import zipfile

import numpy as np

from corpus import case
from corpus._readers import call, described, exact, patched
from volplot.errors import ReaderError

A = np.arange(24, dtype=np.float32).reshape(2, 3, 4)  # [x, y, z]


def _npy_header(shape, descr="<f4") -> bytes:
    """A version 1.0 .npy header claiming ``shape``."""
    text = f"{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape}, }}".encode()
    text += b" " * (117 - len(text)) + b"\n"
    return b"\x93NUMPY\x01\x00" + len(text).to_bytes(2, "little") + text


def _save(tmp, name, a=A, **kw):
    path = tmp / name
    (np.savez if name.endswith(".npz") else np.save)(path, a, **kw)
    return path


for entry in ("load", "info"):
    @case(f"numpy: a .npy cut short in its data ({entry})", "corrupt", raises=ReaderError,
          match=r"cut\.npy is truncated: its header claims shape \(2, 3, 4\) of float32, "
                r"224 bytes with the header, but the file holds 200")
    def _(tmp, entry=entry):
        path = _save(tmp, "cut.npy")
        path.write_bytes(path.read_bytes()[:200])
        return call(entry, path)

    @case(f"numpy: a .npy header claiming 10^15 voxels ({entry})", "huge", peak_mib=32,
          raises=ReaderError, match=r"huge\.npy is truncated: its header claims shape "
                                    r"\(100000, 100000, 100000\)")
    def _(tmp, entry=entry):
        (tmp / "huge.npy").write_bytes(_npy_header((10**5,) * 3) + bytes(64))
        return call(entry, tmp / "huge.npy")

    @case(f"numpy: a .npz archive named .npy ({entry})", "wrong-data", raises=ReaderError,
          match=r"zip\.npy is a \.npz archive \(a zip of arrays\), not a \.npy file; rename")
    def _(tmp, entry=entry):
        return call(entry, _save(tmp, "zip.npz").rename(tmp / "zip.npy"))

    @case(f"numpy: a zip without arrays named .npz ({entry})", "corrupt", raises=ReaderError,
          match=r"notes\.npz holds no arrays \(a \.npz is a zip of \.npy files")
    def _(tmp, entry=entry):
        with zipfile.ZipFile(tmp / "notes.npz", "w") as z:
            z.writestr("readme.txt", "not an array")
        return call(entry, tmp / "notes.npz")


@case("numpy: random bytes named .npy", "corrupt", raises=ReaderError,
      match=r"noise\.npy: not a readable NumPy \.npy file .*magic string is not correct")
def _(tmp):
    (tmp / "noise.npy").write_bytes(np.random.default_rng(1).bytes(300))
    return call("load", tmp / "noise.npy")


@case("numpy: a .npy cut inside its header", "corrupt", raises=ReaderError,
      match=r"head\.npy: not a readable NumPy \.npy file .*EOF")
def _(tmp):
    path = _save(tmp, "head.npy")
    path.write_bytes(path.read_bytes()[:40])
    return call("info", path)


@case("numpy: a .npy header with a negative size", "corrupt", raises=ReaderError,
      match=r"neg\.npy: not a readable NumPy \.npy file .*negative dimensions")
def _(tmp):
    (tmp / "neg.npy").write_bytes(_npy_header((-1, 2, 2)) + bytes(64))
    return call("load", tmp / "neg.npy")


@case("numpy: a pickled object array", "corrupt", raises=ReaderError,
      match=r"obj\.npy: not a readable NumPy \.npy file .*Python objects")
def _(tmp):
    return call("load", _save(tmp, "obj.npy", np.full((2, 2, 2), None, object),
                              allow_pickle=True))


@case("numpy: a .npy file named .npz", "wrong-data", raises=ReaderError,
      match=r"plain\.npz is a \.npy file, not a \.npz archive; rename it to end in \.npy")
def _(tmp):
    return call("load", _save(tmp, "plain.npy").rename(tmp / "plain.npz"))


@case("numpy: a .npz member claiming 10^15 voxels", "huge", peak_mib=32, raises=ReaderError,
      match=r"big\.npz: array 'v' has 100000×100000×100000 = 1e\+15 voxels .*more than the "
            r"budget")
def _(tmp):
    with zipfile.ZipFile(tmp / "big.npz", "w") as z:
        z.writestr("v.npy", _npy_header((10**5,) * 3) + bytes(64))
    return call("load", tmp / "big.npz")


@case("numpy: a .npz member claiming 10^15 voxels (info describes it)", "huge",
      peak_mib=32, check=described((10**5,) * 3, dtype="float32", array="v"))
def _(tmp):
    with zipfile.ZipFile(tmp / "big.npz", "w") as z:
        z.writestr("v.npy", _npy_header((10**5,) * 3) + bytes(64))
    return call("info", tmp / "big.npz")


@case("numpy: a compressed .npz with damaged bytes", "corrupt", raises=ReaderError,
      match=r"bad\.npz: not a readable NumPy \.npz file")
def _(tmp):
    path = tmp / "bad.npz"
    np.savez_compressed(path, v=A)
    data = path.read_bytes()
    path.write_bytes(patched(data, 60, b"\xff" * 20))
    return call("load", path)


@case("numpy: a .npz with two arrays and no array=", "message", raises=ReaderError,
      match=r"two\.npz holds arrays \['a', 'b'\]; choose one with array=")
def _(tmp):
    np.savez(tmp / "two.npz", a=A, b=A)
    return call("info", tmp / "two.npz")


@case("numpy: a NaN-filled .npy", "wrong-data", raises=ReaderError,
      match=r"nan\.npy: 24 of 24 values are NaN or Inf .*pass nan='background'")
def _(tmp):
    return call("load", _save(tmp, "nan.npy", np.full((2, 3, 4), np.nan, np.float32)))


@case("numpy: a 2-D .npy", "wrong-data", raises=ReaderError,
      match=r"flat\.npy: a volume needs 3-D data, this file holds shape \(3, 4\)")
def _(tmp):
    return call("load", _save(tmp, "flat.npy", np.ones((3, 4), np.float32)))


@case("numpy: a 5-D .npy", "wrong-data", raises=ReaderError,
      match=r"five\.npy: 5-D data; volplot reads 3-D volumes and 4-D time series")
def _(tmp):
    return call("info", _save(tmp, "five.npy", np.ones((2,) * 5, np.float32)))


@case("numpy: spacing= that is not numbers", "raw-exception", raises=ReaderError,
      match=r"a\.npy: spacing='fine' is not three positive numbers; pass spacing=\(sx, sy, sz\)")
def _(tmp):
    return call("load", _save(tmp, "a.npy"), spacing="fine")


@case("numpy: origin= as a numpy array", "accepted", check=exact(A, origin=(1, 2, 3)))
def _(tmp):
    return call("load", _save(tmp, "a.npy"), origin=np.array([1.0, 2.0, 3.0]))


@case("numpy: a big-endian .npy", "accepted", check=exact(A, dtype=">f4"))
def _(tmp):
    return call("load", _save(tmp, "be.npy", A.astype(">f4")))


@case("numpy: a Fortran-ordered .npy", "accepted", check=exact(A))
def _(tmp):
    return call("load", _save(tmp, "f.npy", np.asfortranarray(A)))


@case("numpy: a single-voxel-thick uint16 .npy with spacing and origin", "accepted",
      check=exact(np.arange(5, dtype=np.float32).reshape(1, 1, 5), spacing=(0.5, 2, 4),
                  origin=(-1, 0, 8)))
def _(tmp):
    a = np.arange(5, dtype=np.uint16).reshape(1, 1, 5)
    return call("load", _save(tmp, "thin.npy", a), spacing=(0.5, 2, 4), origin=(-1, 0, 8))


@case("numpy: a [z, y, x] .npy read with order='zyx'", "accepted", check=exact(A))
def _(tmp):
    return call("load", _save(tmp, "zyx.npy", A.transpose(2, 1, 0)), order="zyx")
