"""volplot.readers.tiff: stacks, OME-TIFF, ImageJ hyperstacks and slice folders."""

import numpy as np
import pytest
import tifffile

from volplot.errors import ReaderError
from volplot.readers import info, load

pytestmark = pytest.mark.unit

SHAPE = (6, 5, 4)  # x, y, z
MARK = (4, 1, 2)


def zyx(value=9):
    a = np.zeros(SHAPE, np.uint16)
    a[MARK] = value
    return a.transpose(2, 1, 0)


def test_ome_tiff_physical_sizes(tmp_path):
    tifffile.imwrite(tmp_path / "a.ome.tif", zyx(), metadata={
        "axes": "ZYX", "PhysicalSizeX": 0.5, "PhysicalSizeY": 0.7, "PhysicalSizeZ": 1.1})
    v = load(tmp_path / "a.ome.tif", origin=(1, 2, 3))
    assert v.shape == SHAPE and v.data[MARK] == 9 and v.units == "µm"
    assert v.spacing == (0.5, 0.7, 1.1)
    np.testing.assert_allclose(v.index_to_world(np.argwhere(v.array() == 9)[0]),
                               (3.0, 2.7, 5.2))
    meta = info(tmp_path / "a.ome.tif")
    assert meta["kind"] == "OME-TIFF" and meta["shape"] == SHAPE


def test_imagej_hyperstack_spacing_channels_time(tmp_path):
    data = np.stack([np.stack([zyx(t + 1) + c for c in range(2)], axis=1) for t in range(3)])
    tifffile.imwrite(tmp_path / "h.tif", data, imagej=True, resolution=(2.0, 1 / 0.75),
                     metadata={"spacing": 1.1, "unit": "micron", "axes": "TZCYX"})
    with pytest.raises(ReaderError, match=r"h\.tif has 2 channels"):
        load(tmp_path / "h.tif")
    frames = load(tmp_path / "h.tif", channel=1)
    assert [int(f.data[MARK]) for f in frames] == [2, 3, 4] and frames[0].units == "µm"
    assert frames[0].spacing == pytest.approx((0.5, 0.75, 1.1), rel=1e-6)


def test_plain_stack_and_2d_refused(tmp_path):
    tifffile.imwrite(tmp_path / "p.tif", zyx(), photometric="minisblack")
    v = load(tmp_path / "p.tif", spacing=(0.5, 0.7, 1.1))
    assert v.data[MARK] == 9 and v.provenance["spacing_from"] == "none in file"
    tifffile.imwrite(tmp_path / "one.tif", np.zeros((5, 6), np.uint8))
    with pytest.raises(ReaderError, match=r"one\.tif.*3-D data.*\(5, 6\)"):
        load(tmp_path / "one.tif")
    (tmp_path / "t.tif").write_bytes((tmp_path / "p.tif").read_bytes()[:100])
    with pytest.raises(ReaderError, match=r"t\.tif"):
        load(tmp_path / "t.tif")
    (tmp_path / "m.tif").write_bytes(b"MM\x00\x2bgarbage" * 10)
    with pytest.raises(ReaderError, match=r"m\.tif: not a readable TIFF"):
        load(tmp_path / "m.tif")


def test_slice_folder_natural_order_and_mismatch(tmp_path):
    folder = tmp_path / "slices"
    folder.mkdir()
    for z, plane in enumerate(zyx()):
        tifffile.imwrite(folder / f"s{z * 5}.tif", plane + z)  # s0, s5, s10, s15
    v = load(folder, spacing=(0.5, 0.7, 1.1))
    assert v.shape == SHAPE and v.data[MARK] == 9 + 2
    assert [int(v.data[0, 0, k]) for k in range(4)] == [0, 1, 2, 3]
    assert info(folder)["slices"] == 4
    tifffile.imwrite(folder / "s20.tif", np.zeros((3, 3), np.uint16))
    with pytest.raises(ReaderError, match=r"s20\.tif: slice of shape \(3, 3\)"):
        load(folder)
