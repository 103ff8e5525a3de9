"""volplot.readers.nrrd: space directions, origin, fastest-first axis order, series."""

import nrrd
import numpy as np
import pytest
from marked import MARK, SHAPE, marked

from volplot.errors import ReaderError
from volplot.readers import info, load

pytestmark = pytest.mark.unit


def test_nrrd_is_fastest_axis_first(tmp_path):
    header = {"space": "left-posterior-superior", "space directions": np.diag([0.5, 0.7, 1.1]),
              "space origin": [1.0, 2.0, 3.0], "space units": ["mm"] * 3}
    nrrd.write(str(tmp_path / "a.nrrd"), marked(), header)  # index_order="F": x fastest
    raw = np.frombuffer(__import__("gzip").decompress(
        (tmp_path / "a.nrrd").read_bytes().split(b"\n\n", 1)[1]), np.float32)
    assert np.argmax(raw) == 4 + 1 * 6 + 2 * 6 * 5  # the file really stores x fastest
    v = load(tmp_path / "a.nrrd")
    np.testing.assert_array_equal(v.array(), marked())
    assert v.spacing == (0.5, 0.7, 1.1) and v.origin == (1, 2, 3) and v.units == "mm"
    np.testing.assert_allclose(v.index_to_world(np.argwhere(v.array() == 9)[0]),
                               (3.0, 2.7, 5.2))
    assert info(tmp_path / "a.nrrd")["shape"] == SHAPE


def test_nrrd_flip_oblique_and_series(tmp_path):
    header = {"space": "RAS", "space directions": np.diag([0.5, -0.7, 1.1]),
              "space origin": [1.0, 2.0, 3.0]}
    nrrd.write(str(tmp_path / "f.nrrd"), marked(), header)
    v = load(tmp_path / "f.nrrd")
    np.testing.assert_allclose(v.index_to_world(np.argwhere(v.array() == 9)[0]),
                               (3.0, 2.0 - 0.7, 5.2))
    c, s = np.cos(0.4), np.sin(0.4)
    header["space directions"] = np.array([[c, s, 0], [-s, c, 0], [0, 0, 1.0]])
    nrrd.write(str(tmp_path / "o.nrrd"), marked(), header)
    with pytest.raises(ReaderError, match=r"o\.nrrd.*rotated"):
        load(tmp_path / "o.nrrd")
    series = np.stack([marked() * k for k in (1, 2)], axis=-1)
    header["space directions"] = np.array([[0.5, 0, 0], [0, 0.7, 0], [0, 0, 1.1], [np.nan] * 3])
    nrrd.write(str(tmp_path / "s.nrrd"), series, header)
    frames = load(tmp_path / "s.nrrd")
    assert [float(f.data[MARK]) for f in frames] == [9, 18]


def test_nrrd_corrupt_and_2d_refused(tmp_path):
    nrrd.write(str(tmp_path / "a.nrrd"), marked())
    (tmp_path / "t.nrrd").write_bytes((tmp_path / "a.nrrd").read_bytes()[:-10])
    with pytest.raises(ReaderError, match=r"t\.nrrd: the data do not hold the 120 values"):
        load(tmp_path / "t.nrrd")
    (tmp_path / "m.nrrd").write_bytes(b"NRRX0004\ntype: float\n")
    with pytest.raises(ReaderError, match=r"m\.nrrd: not a readable NRRD"):
        load(tmp_path / "m.nrrd")
    nrrd.write(str(tmp_path / "flat.nrrd"), np.zeros((4, 5)))
    with pytest.raises(ReaderError, match=r"flat\.nrrd.*3-D data.*\(4, 5\)"):
        load(tmp_path / "flat.nrrd")
