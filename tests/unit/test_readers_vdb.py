"""volplot.readers.vdb: pass-through to read_vdb with grid choice and fields."""

import numpy as np
import pytest

from volplot import Volume
from volplot.errors import ReaderError
from volplot.readers import info, load

pytestmark = pytest.mark.unit


def test_vdb_grid_choice_fields_and_info(tmp_path):
    a = np.zeros((6, 5, 4), np.float32)
    a[4, 1, 2] = 9
    v = Volume.from_array(a, spacing=(0.5, 0.7, 1.1), origin=(1, 2, 3), units="mm")
    v.with_field("temperature", a * 2).write_vdb(tmp_path / "a.vdb")
    d = load(tmp_path / "a.vdb")
    assert d.name == "density" and d.data[4, 1, 2] == 9 and "temperature" in d.fields
    t = load(tmp_path / "a.vdb", grid="temperature")
    assert t.data[4, 1, 2] == 18 and t.spacing == (0.5, 0.7, 1.1) and t.origin == (1, 2, 3)
    assert load(tmp_path / "a.vdb", units="cm").units == "cm"
    meta = info(tmp_path / "a.vdb")
    assert meta["grids"] == ["density", "temperature"] and meta["shape"] == (6, 5, 4)
    assert meta["spacing"] == (0.5, 0.7, 1.1) and meta["value_range"] == (0.0, 9.0)
    with pytest.raises(ReaderError, match=r"a\.vdb has no grid 'p'"):
        load(tmp_path / "a.vdb", grid="p")


def test_vdb_corrupt_refused(tmp_path):
    (tmp_path / "bad.vdb").write_bytes(b"\x20BDV" + b"\x00" * 40)
    with pytest.raises(ReaderError, match=r"bad\.vdb"):
        load(tmp_path / "bad.vdb")
