"""Corpus: sources that docs/formats.md says are read lazily stay lazy — a 32 MiB dataset of
each kind is loaded, its value range scanned and written as a grid with 2 MiB slabs, and
the peak of Python's and numpy's allocations stays below the dataset's size — and the
caches volplot keeps are bounded."""

import nibabel as nib
import numpy as np

import volplot
import volplot.volume
from corpus import case, holds

SHAPE = (128, 256, 256)  # 32 MiB as float32
BOUND = {"peak_mib": 24, "seconds": 60}


def _data(dtype=np.float32):
    a = np.random.default_rng(0).random(SHAPE, dtype=np.float32)
    return (a * 4000).astype(dtype) if np.dtype(dtype).kind in "iu" else a


def _lazily(write, expect=None, stored=np.float32, **options):
    """Write the dataset with ``write(tmp, a) -> path``; the call loads and converts it with
    2 MiB slabs and checks the read values (``expect(a)``: the [x, y, z] values)."""
    def make(tmp):
        a = _data(stored)
        path = write(tmp, a)
        want = (expect or (lambda a: a.transpose(2, 1, 0)))(a)
        lo, hi = float(want.min()), float(want.max())
        del a, want
        old = volplot.volume.SLAB_BYTES

        def call():
            volplot.volume.SLAB_BYTES = 2 * 2**20
            try:
                v = volplot.load(path, **options)
                holds(v.value_range == (lo, hi), (v.value_range, lo, hi))
                volplot.write_vdb(tmp / "out.vdb", v)
                return v.shape
            finally:
                volplot.volume.SLAB_BYTES = old
        return call
    return make


def _shape(want):
    return lambda shape, tmp: holds(tuple(shape) == want, shape)


def _h5(order_xyz):
    def write(tmp, a):
        import h5py

        with h5py.File(tmp / "a.h5", "w") as f:
            f.create_dataset("v", data=a, chunks=(32, 64, 64))
        return tmp / "a.h5"
    return write


def _zarr(chunks):
    def write(tmp, a):
        import zarr

        z = zarr.open(str(tmp / "a.zarr"), mode="w", shape=a.shape, chunks=chunks, dtype=a.dtype)
        z[:] = a
        return tmp / "a.zarr"
    return write


def _npy(tmp, a):
    np.save(tmp / "a.npy", a)
    return tmp / "a.npy"


def _raw(tmp, a):
    a.tofile(tmp / "a.raw")
    return tmp / "a.raw"


def _mrc(tmp, a):
    import mrcfile

    with mrcfile.new(tmp / "a.mrc") as m:
        m.set_data(a)
        m.voxel_size = 1.0
    return tmp / "a.mrc"


def _nii(scale=None, suffix=".nii"):
    def write(tmp, a):
        img = nib.Nifti1Image(a.transpose(2, 1, 0), np.eye(4))  # stored [x, y, z]
        if scale:
            img.header.set_slope_inter(*scale)
        img.to_filename(tmp / f"a{suffix}")
        return tmp / f"a{suffix}"
    return write


XYZ = SHAPE[::-1]
for label, write, options, expect in [
    ("HDF5 [z, y, x] chunked", _h5(False), {}, None),
    ("HDF5 order=xyz", _h5(True), {"order": "xyz"}, lambda a: a),
    ("zarr chunked along z", _zarr((128, 64, 64)), {}, None),
    ("zarr chunked along x", _zarr((128, 256, 16)), {}, None),
    ("zarr in thin x-chunks", _zarr((16, 16, 16)), {}, None),
    (".npy (memory-mapped)", _npy, {"order": "zyx"}, None),
    (".raw (memory-mapped)", _raw, {"shape": XYZ, "dtype": "float32", "byte_order": "<",
                                "order": "zyx"}, None),
    ("MRC (memory-mapped)", _mrc, {}, None),
    (".nii (memory-mapped)", _nii(), {}, None),
]:
    want = SHAPE if expect is not None and label.endswith("xyz") else XYZ
    case(f"lazy: {label}", "lazy", check=_shape(want), **BOUND)(
        _lazily(write, expect, **options))



def _scaled(a):
    return a.transpose(2, 1, 0).astype(np.float64) * 0.5 - 10


case("lazy: a scaled uint16 .nii", "lazy", check=_shape(XYZ), **BOUND)(
    _lazily(_nii((0.5, -10)), _scaled, stored=np.uint16))
case("lazy: a scaled uint16 .nii.gz is held as uint16, scaled slab by slab", "lazy",
     check=_shape(XYZ), peak_mib=24 + 16, seconds=120)(
    _lazily(_nii((0.5, -10), ".nii.gz"), _scaled, stored=np.uint16))


@case("cache: histograms keep at most 16 entries", "memory",
      check=lambda n, tmp: holds(n <= 16, n))
def _(tmp):
    from volplot import datastats

    def call():
        for k in range(40):
            datastats.histogram(np.full(1000, float(k)) + np.arange(1000), bins=8)
        return len(datastats._HIST_CACHE)
    return call


@case("cache: a volume's slabs are not kept", "memory", peak_mib=8,
      check=lambda n, tmp: holds(n == 64, n))
def _(tmp):
    v = volplot.Volume.from_array(np.lib.stride_tricks.as_strided(
        np.zeros(1, np.float32), (64, 256, 256), (0, 0, 0)))
    old = volplot.volume.SLAB_BYTES

    def call():
        volplot.volume.SLAB_BYTES = 2**20
        try:
            return sum(len(block) for _, block in v.slabs())  # 16 MiB in 1 MiB slabs
        finally:
            volplot.volume.SLAB_BYTES = old
    return call
