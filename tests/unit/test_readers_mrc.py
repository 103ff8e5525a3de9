"""volplot.readers.mrc: voxel size in Å, origin, axis maps, memory mapping."""

import mrcfile
import numpy as np
import pytest
from marked import MARK, SHAPE, marked

from volplot.errors import ReaderError
from volplot.readers import info, load

pytestmark = pytest.mark.unit


def test_mrc_zyx_voxel_size_and_origin(tmp_path):
    with mrcfile.new(str(tmp_path / "a.mrc")) as m:
        m.set_data(np.ascontiguousarray(marked().transpose(2, 1, 0)))
        m.voxel_size = (0.5, 0.7, 1.1)
        m.header.origin = (1, 2, 3)
    v = load(tmp_path / "a.mrc")
    assert isinstance(v.data, np.memmap) and v.units == "Å"
    np.testing.assert_array_equal(v.array(), marked())
    np.testing.assert_allclose(v.spacing, (0.5, 0.7, 1.1), rtol=1e-6)
    assert v.origin == (1, 2, 3)
    np.testing.assert_allclose(v.index_to_world(np.argwhere(v.array() == 9)[0]),
                               (3.0, 2.7, 5.2), rtol=1e-6)
    meta = info(tmp_path / "a.mrc")
    assert meta["shape"] == SHAPE and meta["value_range"] == (0.0, 9.0)


def test_mrc_axis_map_and_nstart_origin(tmp_path):
    # columns run along Y, rows along Z, sections along X: data[x, z, y]
    with mrcfile.new(str(tmp_path / "p.map")) as m:
        m.set_data(np.ascontiguousarray(marked().transpose(0, 2, 1)))
        m.header.mapc, m.header.mapr, m.header.maps = 2, 3, 1
        m.header.mx, m.header.my, m.header.mz = SHAPE
        m.header.cella = (3.0, 3.5, 4.4)  # voxel 0.5, 0.7, 1.1
        m.header.nxstart, m.header.nystart, m.header.nzstart = 10, 20, 30  # cols, rows, secs
    v = load(tmp_path / "p.map")
    assert v.shape == SHAPE and v.data[MARK] == 9
    # origin = start * voxel: X starts at nzstart (sections), Y at nxstart, Z at nystart
    np.testing.assert_allclose(v.origin, (30 * 0.5, 10 * 0.7, 20 * 1.1), rtol=1e-6)


def test_mrc_corrupt_and_2d_refused(tmp_path):
    with mrcfile.new(str(tmp_path / "a.mrc")) as m:
        m.set_data(marked())
    (tmp_path / "t.mrc").write_bytes((tmp_path / "a.mrc").read_bytes()[:-40])
    with pytest.raises(ReaderError, match=r"t\.mrc is truncated: its header claims 4×5×6"):
        load(tmp_path / "t.mrc")
    (tmp_path / "m.mrc").write_bytes(b"\x00" * 2048)
    with pytest.raises(ReaderError, match=r"m\.mrc: not a readable MRC"):
        load(tmp_path / "m.mrc")
    with mrcfile.new(str(tmp_path / "f.mrc")) as m:
        m.set_data(np.zeros((4, 5), np.float32))
    with pytest.raises(ReaderError, match=r"f\.mrc.*3-D data.*\(4, 5\)"):
        load(tmp_path / "f.mrc")
