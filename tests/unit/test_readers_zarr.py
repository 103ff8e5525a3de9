"""volplot.readers.zarr: plain zarr arrays and OME-Zarr, read lazily."""

import numpy as np
import pytest
import zarr
from marked import MARK, SHAPE, marked

import volplot
from volplot.errors import ReaderError
from volplot.readers import info, load

pytestmark = pytest.mark.unit


def ome(path, data, axes, scale, translation, root_scale=None):
    g = zarr.open_group(str(path), mode="w")
    g.create_dataset("0", data=data, chunks=(2,) * data.ndim)
    ms = {"version": "0.4", "axes": axes, "datasets": [{"path": "0", "coordinateTransformations": [
        {"type": "scale", "scale": scale}, {"type": "translation", "translation": translation}]}]}
    if root_scale:
        ms["coordinateTransformations"] = [{"type": "scale", "scale": root_scale}]
    g.attrs["multiscales"] = [ms]


SPACE = [{"name": n, "type": "space", "unit": "micrometer"} for n in "zyx"]


def test_ome_zarr_level0_geometry(tmp_path):
    ome(tmp_path / "a.zarr", marked().transpose(2, 1, 0), SPACE, [0.55, 0.35, 0.25],
        [3, 2, 1], root_scale=[2, 2, 2])
    v = load(tmp_path / "a.zarr")
    assert not isinstance(v.data, np.ndarray)
    np.testing.assert_array_equal(v.array(), marked())
    np.testing.assert_allclose(v.spacing, (0.5, 0.7, 1.1))
    np.testing.assert_allclose(v.origin, (2, 4, 6))
    assert v.units == "µm"
    np.testing.assert_allclose(v.index_to_world(np.argwhere(v.array() == 9)[0]),
                               (4.0, 4.7, 8.2))
    assert info(tmp_path / "a.zarr")["shape"] == SHAPE


def test_ome_zarr_channels_and_time(tmp_path):
    data = np.stack([np.stack([marked().transpose(2, 1, 0) * (t + 1) + c for c in range(2)])
                     for t in range(3)])  # t, c, z, y, x
    axes = [{"name": "t", "type": "time"}, {"name": "c", "type": "channel"}, *SPACE]
    ome(tmp_path / "s.zarr", data, axes, [1, 1, 1.1, 0.7, 0.5], [0] * 5)
    with pytest.raises(ReaderError, match=r"s\.zarr has 2 channels; choose one with channel="):
        load(tmp_path / "s.zarr")
    frames = load(tmp_path / "s.zarr", channel=1)
    assert [float(f.data[MARK]) for f in frames] == [10, 19, 28]
    assert frames[0].spacing == (0.5, 0.7, 1.1)


def test_plain_zarr_array_with_attrs_and_errors(tmp_path):
    z = zarr.open(str(tmp_path / "p.zarr"), mode="w", shape=(4, 5, 6), chunks=(2, 2, 2),
                  dtype="f4")
    z[:] = marked().transpose(2, 1, 0)
    z.attrs["spacing"] = [1.1, 0.7, 0.5]
    z.attrs["units"] = "mm"
    v = load(tmp_path / "p.zarr")
    assert v.data[MARK] == 9 and v.spacing == (0.5, 0.7, 1.1) and v.units == "mm"
    g = zarr.open_group(str(tmp_path / "g.zarr"), mode="w")
    g["a"], g["b"], g["flat"] = marked(), marked(), np.zeros((4, 5))
    with pytest.raises(ReaderError, match=r"g\.zarr: choose an array"):
        load(tmp_path / "g.zarr")
    assert load(tmp_path / "g.zarr", array="b", order="xyz").data[MARK] == 9
    with pytest.raises(ReaderError, match=r"g\.zarr.*3-D data.*\(4, 5\)"):
        load(tmp_path / "g.zarr", array="flat")
    (tmp_path / "bad.zarr").mkdir()
    (tmp_path / "bad.zarr" / ".zarray").write_text("{not json")
    with pytest.raises(ReaderError, match=r"bad\.zarr: not a readable zarr"):
        load(tmp_path / "bad.zarr")


def test_zarr_large_array_slabs_and_vdb(tmp_path):
    a = np.random.default_rng(3).random((30, 8, 8)).astype(np.float32)
    z = zarr.open(str(tmp_path / "big.zarr"), mode="w", shape=(8, 8, 30), chunks=(4, 4, 4),
                  dtype="f4")
    z[:] = a.transpose(2, 1, 0)
    v = load(tmp_path / "big.zarr")
    assert not isinstance(v.data, np.ndarray)
    assert len(list(v.slabs(slab_bytes=8 * 8 * 4 * 4))) == 8
    v.write_vdb(tmp_path / "big.vdb")
    np.testing.assert_array_equal(volplot.read_vdb(tmp_path / "big.vdb").data, a)
