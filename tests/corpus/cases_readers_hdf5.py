"""Corpus: HDF5 (``.h5``) — truncated and damaged files, no or several volume datasets,
empty dataspaces, huge lazy datasets, attributes that are not numbers, and big-endian,
chunked, attributed and 4-D datasets read exactly."""

import h5py
import numpy as np

from corpus import case
from corpus._readers import call, described, exact, frames, patched
from volplot.errors import ReaderError

A = np.arange(24, dtype=np.float32).reshape(2, 3, 4)  # [x, y, z]
ZYX = np.ascontiguousarray(A.transpose(2, 1, 0))


def _h5(tmp, name="v.h5", **datasets):
    """A file with these datasets: ``name=array`` or ``name=(array, attrs)``."""
    path = tmp / name
    with h5py.File(path, "w") as f:
        for key, value in (datasets or {"v": ZYX}).items():
            data, attrs = value if isinstance(value, tuple) else (value, {})
            ds = f.create_dataset(key, data=data)
            ds.attrs.update(attrs)
    return path


for entry in ("load", "info"):
    @case(f"hdf5: a file cut in half ({entry})", "corrupt", raises=ReaderError,
          match=r"v\.h5: not a readable HDF5 file .*truncated file")
    def _(tmp, entry=entry):
        path = _h5(tmp)
        data = path.read_bytes()
        path.write_bytes(data[:len(data) // 2])
        return call(entry, path)

    @case(f"hdf5: no dataset with 3 axes ({entry})", "message", raises=ReaderError,
          match=r"v\.h5 holds no dataset with 3 or more axes \(a volume\); it holds "
                r"img \(3, 4\) float64")
    def _(tmp, entry=entry):
        return call(entry, _h5(tmp, img=np.ones((3, 4))))

    @case(f"hdf5: a spacing attribute that is text ({entry})", "message", raises=ReaderError,
          match=r"v\.h5: attribute value '1 2 3' is not a list of numbers .*pass spacing=")
    def _(tmp, entry=entry):
        return call(entry, _h5(tmp, v=(ZYX, {"spacing": "1 2 3"})))


@case("hdf5: random bytes named .h5", "corrupt", raises=ReaderError,
      match=r"noise\.h5: not a readable HDF5 file .*signature not found")
def _(tmp):
    (tmp / "noise.h5").write_bytes(np.random.default_rng(4).bytes(3000))
    return call("load", tmp / "noise.h5")


@case("hdf5: damaged bytes in the superblock area", "corrupt", raises=ReaderError,
      match=r"v\.h5: not a readable HDF5 file")
def _(tmp):
    path = _h5(tmp)
    path.write_bytes(patched(path.read_bytes(), 100, b"\xff" * 200))
    return call("load", path)


@case("hdf5: a damaged compressed chunk", "corrupt", raises=ReaderError,
      match=r"v\.h5: not a readable hdf5 file .*filter returned failure")
def _(tmp):
    path = tmp / "v.h5"
    with h5py.File(path, "w") as f:
        f.create_dataset("v", data=np.random.default_rng(5).random((16, 16, 16)),
                         chunks=(8, 8, 8), compression="gzip")
    data = path.read_bytes()
    path.write_bytes(patched(data, len(data) - 300, b"\x00\xff" * 50))
    return call("load", path)


@case("hdf5: a chunked dataset claiming 10^15 voxels", "huge", peak_mib=32,
      raises=ReaderError, match=r"v\.h5: the array \(LazyArray\) has 100000×100000×100000 = "
                                r"1e\+15 voxels .*more than the budget")
def _(tmp):
    with h5py.File(tmp / "v.h5", "w") as f:
        f.create_dataset("v", shape=(10**5,) * 3, dtype="f4", chunks=(16, 16, 16))
    return call("load", tmp / "v.h5")


@case("hdf5: a dataset claiming 10^15 voxels (info describes it)", "huge", peak_mib=32,
      check=described((10**5,) * 3, dtype="float32", dataset="/v"))
def _(tmp):
    with h5py.File(tmp / "v.h5", "w") as f:
        f.create_dataset("v", shape=(10**5,) * 3, dtype="f4", chunks=(16, 16, 16))
    return call("info", tmp / "v.h5")


@case("hdf5: two volumes and no dataset=", "message", raises=ReaderError,
      match=r"v\.h5: choose a dataset with dataset=; it holds a \(4, 3, 2\) float32, "
            r"b \(4, 3, 2\) float32")
def _(tmp):
    return call("load", _h5(tmp, a=ZYX, b=ZYX))


@case("hdf5: dataset= naming a missing dataset", "message", raises=ReaderError,
      match=r"v\.h5 has no dataset 'raw'; it holds v \(4, 3, 2\) float32")
def _(tmp):
    return call("load", _h5(tmp), dataset="raw")


@case("hdf5: a dataset with an empty (null) dataspace", "raw-exception", raises=ReaderError,
      match=r"v\.h5: a volume needs 3-D data, this file holds shape \(\) in dataset /v")
def _(tmp):
    with h5py.File(tmp / "v.h5", "w") as f:
        f.create_dataset("v", data=h5py.Empty("f4"))
    return call("load", tmp / "v.h5", dataset="v")


@case("hdf5: a 5-D dataset", "wrong-data", raises=ReaderError,
      match=r"v\.h5: 5-D data; volplot reads 3-D volumes and 4-D time series")
def _(tmp):
    return call("info", _h5(tmp, v=np.ones((2,) * 5, np.float32)))


@case("hdf5: a NaN-filled dataset", "wrong-data", raises=ReaderError,
      match=r"v\.h5: 24 of 24 values are NaN or Inf")
def _(tmp):
    return call("load", _h5(tmp, v=np.full((4, 3, 2), np.nan, np.float32)))


@case("hdf5: a string dataset", "wrong-data", raises=ReaderError,
      match=r"v\.h5: array dtype \|S1 is not real numbers")
def _(tmp):
    return call("load", _h5(tmp, v=np.full((2, 2, 2), b"a")))


@case("hdf5: spacing attributes for two of three axes", "message", raises=ReaderError,
      match=r"v\.h5: attribute values \[1\.0, 2\.0\] do not match the stored axes 'zyx'")
def _(tmp):
    return call("load", _h5(tmp, v=(ZYX, {"element_size_um": (1.0, 2.0)})))


@case("hdf5: a negative spacing attribute", "message", raises=ReaderError,
      match=r"v\.h5: the file gives spacing \[2\.0, -1\.0, 3\.0\], not three positive")
def _(tmp):
    return call("load", _h5(tmp, v=(ZYX, {"spacing": (3.0, -1.0, 2.0)})))


@case("hdf5: element_size_um and origin attributes ([z, y, x])", "accepted",
      check=exact(A, spacing=(0.5, 2, 3), origin=(1, 2, 3), units="µm"))
def _(tmp):
    return call("load", _h5(tmp, v=(ZYX, {"element_size_um": (3.0, 2.0, 0.5),
                                          "origin": (3.0, 2.0, 1.0)})))


@case("hdf5: a big-endian int32 dataset", "accepted", check=exact(A))
def _(tmp):
    return call("load", _h5(tmp, v=ZYX.astype(">i4")))


@case("hdf5: an [x, y, z] chunked, compressed dataset (order='xyz')", "accepted",
      check=exact(A))
def _(tmp):
    with h5py.File(tmp / "v.h5", "w") as f:
        f.create_dataset("g/v", data=A, chunks=(1, 3, 2), compression="gzip")
    return call("load", tmp / "v.h5", dataset="/g/v", order="xyz")


@case("hdf5: a 4-D dataset is a time series", "accepted", check=frames(A, A + 1))
def _(tmp):
    return call("load", _h5(tmp, v=np.stack([ZYX, ZYX + 1])))
