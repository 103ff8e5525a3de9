"""volplot.readers.hdf5: datasets read lazily through a reoriented view."""

import h5py
import numpy as np
import pytest
from marked import MARK, SHAPE, marked

import volplot
from volplot.errors import ReaderError
from volplot.readers import info, load
from volplot.readers._common import LazyArray

pytestmark = pytest.mark.unit


def test_hdf5_zyx_with_element_size(tmp_path):
    with h5py.File(tmp_path / "a.h5", "w") as f:
        ds = f.create_dataset("exchange/data", data=marked().transpose(2, 1, 0))
        ds.attrs["element_size_um"] = (1.1, 0.7, 0.5)  # z, y, x like the data
        ds.attrs["origin"] = (3, 2, 1)
        f["other"] = np.zeros(3)
    v = load(tmp_path / "a.h5")
    assert isinstance(v.data, LazyArray)
    np.testing.assert_array_equal(v.array(), marked())
    assert v.spacing == (0.5, 0.7, 1.1) and v.origin == (1, 2, 3) and v.units == "µm"
    np.testing.assert_allclose(v.index_to_world(np.argwhere(v.array() == 9)[0]),
                               (3.0, 2.7, 5.2))
    assert v.data[4, 1, 2] == 9 and v.data[-2, 1:3, ::-1].shape == (2, 4)
    np.testing.assert_array_equal(v.data[::-2, ::3, 1], marked()[::-2, ::3, 1])
    assert v.provenance["dataset"] == "/exchange/data"
    meta = info(tmp_path / "a.h5")
    assert meta["shape"] == SHAPE and set(meta["datasets"]) == {"exchange/data", "other"}


def test_hdf5_xyz_order_passes_dataset_itself_and_time_series(tmp_path):
    with h5py.File(tmp_path / "a.h5", "w") as f:
        f["v"] = marked()
        f["t"] = np.stack([marked().transpose(2, 1, 0) * k for k in (1, 2)])
    v = load(tmp_path / "a.h5", dataset="v", order="xyz", spacing=(0.5, 0.7, 1.1))
    assert isinstance(v.data, h5py.Dataset) and v.data[MARK] == 9
    frames = load(tmp_path / "a.h5", dataset="/t", order="tzyx")
    assert [f.data[MARK] for f in frames] == [9, 18]


def test_hdf5_choice_and_corrupt_refused(tmp_path):
    with h5py.File(tmp_path / "a.h5", "w") as f:
        f["a"], f["b"], f["flat"] = marked(), marked(), np.zeros((4, 5))
    with pytest.raises(ReaderError, match=r"a\.h5: choose a dataset.*a \(6, 5, 4\) float32"):
        load(tmp_path / "a.h5")
    with pytest.raises(ReaderError, match=r"a\.h5 has no dataset 'c'"):
        load(tmp_path / "a.h5", dataset="c")
    with pytest.raises(ReaderError, match=r"3-D data.*\(4, 5\) in dataset /flat"):
        load(tmp_path / "a.h5", dataset="flat")
    (tmp_path / "t.h5").write_bytes((tmp_path / "a.h5").read_bytes()[:900])
    with pytest.raises(ReaderError, match=r"t\.h5: not a readable HDF5"):
        load(tmp_path / "t.h5")


def test_hdf5_large_dataset_slabs_and_vdb(tmp_path):
    a = np.random.default_rng(2).random((30, 8, 8)).astype(np.float32)
    with h5py.File(tmp_path / "big.h5", "w") as f:
        f.create_dataset("d", data=a.transpose(2, 1, 0), chunks=(4, 4, 4))
    v = load(tmp_path / "big.h5")
    assert not isinstance(v.data, np.ndarray)
    assert len(list(v.slabs(slab_bytes=8 * 8 * 4 * 4))) == 8
    v.write_vdb(tmp_path / "big.vdb")
    np.testing.assert_array_equal(volplot.read_vdb(tmp_path / "big.vdb").data, a)
