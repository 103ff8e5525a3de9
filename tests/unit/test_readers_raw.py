"""volplot.readers.raw: headerless binary volumes, memory-mapped."""

import numpy as np
import pytest

import volplot
from volplot.errors import ReaderError
from volplot.readers import info, load

pytestmark = pytest.mark.unit

SHAPE = (6, 5, 4)
MARK = (4, 1, 2)


def write(path, order, byte_order="<", offset=0):
    a = np.zeros(SHAPE, np.uint16)
    a[MARK] = 700
    stored = a if order == "xyz" else a.transpose(2, 1, 0)
    path.write_bytes(b"H" * offset + np.ascontiguousarray(stored).astype(byte_order + "u2")
                     .tobytes())
    return a


@pytest.mark.parametrize("order,byte_order", [("zyx", "<"), ("xyz", ">")])
def test_raw_layouts(tmp_path, order, byte_order):
    a = write(tmp_path / "v.raw", order, byte_order, offset=16)
    v = load(tmp_path / "v.raw", shape=SHAPE, dtype="uint16", byte_order=byte_order,
             order=order, offset=16, spacing=(0.5, 0.7, 1.1), origin=(1, 2, 3))
    assert isinstance(v.data.source, np.memmap)  # uint16 read as float32 a slab at a time
    np.testing.assert_array_equal(v.array(), a)
    np.testing.assert_allclose(v.index_to_world(np.argwhere(v.array() == 700)[0]),
                               (3.0, 2.7, 5.2))
    assert v.provenance["order"] == order


def test_raw_size_mismatch_states_bytes(tmp_path):
    write(tmp_path / "v.raw", "zyx")
    with pytest.raises(ReaderError, match=r"v\.raw holds 240 bytes.*needs 480"):
        load(tmp_path / "v.raw", shape=SHAPE, dtype="float32", byte_order="<", order="zyx")
    with pytest.raises(ReaderError, match=r"v\.raw.*no header; pass shape="):
        load(tmp_path / "v.raw")
    with pytest.raises(ReaderError, match="byte_order"):
        load(tmp_path / "v.raw", shape=SHAPE, dtype="uint16", order="zyx")


def test_raw_large_file_slabs_and_vdb(tmp_path):
    a = np.random.default_rng(1).random((30, 8, 8)).astype(np.float32)
    np.ascontiguousarray(a.transpose(2, 1, 0)).tofile(tmp_path / "big.bin")
    v = load(tmp_path / "big.bin", shape=a.shape, dtype="float32", byte_order="<", order="zyx")
    assert isinstance(v.data, np.memmap)
    assert len(list(v.slabs(slab_bytes=8 * 8 * 4 * 4))) == 8
    v.write_vdb(tmp_path / "big.vdb")
    np.testing.assert_array_equal(volplot.read_vdb(tmp_path / "big.vdb").data, a)
    assert info(tmp_path / "big.bin", shape=a.shape, dtype="float32", byte_order="<",
                order="zyx")["shape"] == (30, 8, 8)
