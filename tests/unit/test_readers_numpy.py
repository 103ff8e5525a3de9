"""volplot.readers: .npy (memory-mapped), .npz, glob time series, dispatch and errors."""

import numpy as np
import pytest
from marked import MARK, SHAPE, marked

import volplot
from volplot.errors import ReaderError
from volplot.readers import info, load

pytestmark = pytest.mark.unit


def test_npy_is_memory_mapped_and_placed(tmp_path):
    np.save(tmp_path / "a.npy", marked())
    v = load(tmp_path / "a.npy", spacing=(0.5, 0.7, 1.1), origin=(1, 2, 3), units="mm")
    assert isinstance(v.data, np.memmap)
    np.testing.assert_array_equal(v.array(), marked())
    assert v.spacing == (0.5, 0.7, 1.1) and v.origin == (1, 2, 3) and v.units == "mm"
    np.testing.assert_allclose(v.index_to_world(np.argwhere(v.array() == 9)[0]),
                               (1 + 4 * 0.5, 2 + 0.7, 3 + 2 * 1.1))
    assert v.provenance["reader"] == "numpy" and v.provenance["file"].endswith("a.npy")


def test_npy_order_zyx_is_a_transposed_view(tmp_path):
    np.save(tmp_path / "z.npy", marked().transpose(2, 1, 0))
    v = load(tmp_path / "z.npy", order="zyx")
    assert isinstance(v.data, np.memmap) and v.shape == SHAPE
    assert v.data[MARK] == 9


def test_npy_large_file_is_read_in_slabs_and_written(tmp_path):
    a = np.random.default_rng(0).random((40, 16, 16)).astype(np.float32)
    np.save(tmp_path / "big.npy", a)
    v = load(tmp_path / "big.npy")
    blocks = list(v.slabs(slab_bytes=16 * 16 * 4 * 8))
    assert len(blocks) == 5 and max(b.nbytes for _, b in blocks) == 16 * 16 * 4 * 8
    v.write_vdb(tmp_path / "big.vdb")
    np.testing.assert_array_equal(volplot.read_vdb(tmp_path / "big.vdb").data, a)


def test_npz_member_by_name(tmp_path):
    np.savez(tmp_path / "a.npz", rho=marked(), T=np.ones(SHAPE))
    v = load(tmp_path / "a.npz", array="rho")
    assert v.name == "rho" and v.data[MARK] == 9
    assert "memory-mapped" in v.provenance["note"]
    with pytest.raises(ReaderError, match=r"a\.npz.*\['rho', 'T'\]"):
        load(tmp_path / "a.npz")
    with pytest.raises(ReaderError, match="no array 'p'"):
        load(tmp_path / "a.npz", array="p")
    assert info(tmp_path / "a.npz", array="T")["arrays"] == ["rho", "T"]


def test_npy_2d_and_corrupt_files_refused(tmp_path):
    np.save(tmp_path / "flat.npy", np.zeros((4, 5)))
    with pytest.raises(ReaderError, match=r"flat\.npy.*3-D data.*\(4, 5\)"):
        load(tmp_path / "flat.npy")
    (tmp_path / "bad.npy").write_bytes(b"\x93NUMPY garbage")
    with pytest.raises(ReaderError, match=r"bad\.npy"):
        load(tmp_path / "bad.npy")
    np.save(tmp_path / "t.npy", marked())
    (tmp_path / "t.npy").write_bytes((tmp_path / "t.npy").read_bytes()[:-20])
    with pytest.raises(ReaderError, match=r"t\.npy"):
        load(tmp_path / "t.npy")


def test_4d_npy_is_a_time_series(tmp_path):
    np.save(tmp_path / "s.npy", np.stack([marked(value=t + 1) for t in range(3)]))
    frames = load(tmp_path / "s.npy")
    assert [f.data[MARK] for f in frames] == [1, 2, 3]
    assert [f.provenance["frame"] for f in frames] == [0, 1, 2]
    assert info(tmp_path / "s.npy")["frames"] == 3


def test_glob_returns_frames_in_natural_order(tmp_path):
    for t in (1, 2, 10):
        np.save(tmp_path / f"f{t}.npy", marked(value=t))
    frames = load(str(tmp_path / "f*.npy"))
    assert [float(f.data[MARK]) for f in frames] == [1, 2, 10]
    assert info(str(tmp_path / "f*.npy"))["files"][-1].endswith("f10.npy")
    with pytest.raises(ReaderError, match="no files match"):
        load(str(tmp_path / "g*.npy"))


def test_unknown_missing_and_misspelt(tmp_path):
    (tmp_path / "a.xyz").write_text("1 2 3")
    with pytest.raises(ReaderError, match=r"a\.xyz.*\.nii\.gz"):
        load(tmp_path / "a.xyz")
    with pytest.raises(ReaderError, match=r"nope\.npy does not exist.*\.mrc"):
        load(tmp_path / "nope.npy")
    np.save(tmp_path / "a.npy", marked())
    with pytest.raises(ReaderError, match="unknown option.*spcing"):
        load(tmp_path / "a.npy", spcing=2)


def test_as_volume_and_cli_info_use_the_readers(tmp_path, capsys):
    from volplot.cli import main

    np.save(tmp_path / "a.npy", marked())
    assert volplot.as_volume(tmp_path / "a.npy").data[MARK] == 9
    assert main(["info", str(tmp_path / "a.npy")]) == 0
    out = capsys.readouterr().out
    assert "shape: (6, 5, 4)" in out and "dtype: float32" in out
    assert main(["info", str(tmp_path / "missing.npy")]) == 2


def test_missing_reader_libraries_are_listed_once_each_with_their_formats(monkeypatch):
    """The import dialog names each missing library once, with the formats it reads (it
    listed every suffix, with the pinned version, cut off in the sidebar)."""
    import importlib.util

    import volplot.readers as readers

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: None if name in ("pyvista", "nrrd") else real(name, *a))
    assert readers.missing_libraries() == {
        "pynrrd": [".nhdr", ".nrrd"], "pyvista": [".vti", ".vtk", ".vtr", ".vts", ".vtu"]}
