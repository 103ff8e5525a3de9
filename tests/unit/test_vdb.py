"""Volume ⇄ OpenVDB files: bit-identical round trips, metadata, pruning, atomic writes."""

import json

import numpy as np
import pytest

import volplot
from volplot import Volume, read_vdb, read_vdb_all, write_vdb
from volplot import vdb as vdbmod
from volplot.errors import VDBError, WriteError

ODD = (17, 31, 45)


@pytest.mark.parametrize("dtype", [np.bool_, np.uint8, np.int16, np.int32, np.float16,
                                   np.float32, np.float64])
def test_round_trip_is_bit_identical(tmp_path, dtype):
    rng = np.random.default_rng(7)
    a = (rng.standard_normal(ODD) * 50).astype(dtype)
    with np.errstate(all="ignore"):
        v = Volume.from_array(a, spacing=(0.7, 0.7, 1.1), origin=(-3, 2.5, 10), units="mm",
                              name="ct")
    write_vdb(tmp_path / "a.vdb", v)
    b = read_vdb(tmp_path / "a.vdb")
    assert b.data.dtype == np.float32 and b.shape == ODD
    np.testing.assert_array_equal(b.data, v.data)
    assert (b.spacing, b.origin, b.units, b.name) == ((0.7, 0.7, 1.1), (-3, 2.5, 10), "mm", "ct")
    assert b.value_range == v.value_range
    assert b.provenance["dtype"] == np.dtype(dtype).name


def test_labels_round_trip_as_int32_grid(tmp_path):
    a = np.random.default_rng(0).integers(-2**29, 2**29 + 1, ODD)  # volume.MAX_LABEL
    v = Volume.from_array(a, labels=True, name="labels")
    write_vdb(tmp_path / "l.vdb", v)
    info = vdbmod.openvdb_module().readAllGridMetadata(str(tmp_path / "l.vdb"))
    b = read_vdb(tmp_path / "l.vdb")
    assert b.data.dtype == np.int32
    np.testing.assert_array_equal(b.data, a)
    assert info[0].valueTypeName == "int32"


def test_transform_places_voxel_centres(tmp_path):
    v = Volume.from_array(np.zeros((4, 5, 6)), spacing=(0.5, 2.0, 3.0), origin=(1, -1, 0))
    grid = v.to_grid()
    for ijk in [(0, 0, 0), (3, 4, 5), (1, 2, 3)]:
        np.testing.assert_allclose(grid.transform.indexToWorld(ijk), v.index_to_world(ijk))


def test_metadata_in_file(tmp_path):
    v = Volume.from_expression("x*y*z", ((-1, 1),) * 3, (5, 6, 7), units="code units")
    write_vdb(tmp_path / "m.vdb", v)
    meta = vdbmod.vdb_info(tmp_path / "m.vdb")[0]
    info = json.loads(meta["volplot"])
    assert info["version"] == volplot.__version__
    assert info["units"] == meta["units"] == "code units"
    assert info["spacing"] == list(v.spacing) and info["shape"] == [5, 6, 7]
    assert info["provenance"]["expression"] == "x*y*z"
    assert (meta["value_min"], meta["value_max"]) == v.value_range


def test_several_named_grids(tmp_path):
    v = Volume.from_expression("x*x + y - z", ((-1, 1),) * 3, (8, 9, 10))
    v = v.with_gradient_magnitude().with_field("temperature", np.ones((8, 9, 10)) * 300)
    report = write_vdb(tmp_path / "g.vdb", v)
    assert set(report.active_voxels) == {"density", "gradient_magnitude", "temperature"}
    everything = read_vdb_all(tmp_path / "g.vdb")
    assert set(everything) == {"density", "gradient_magnitude", "temperature"}
    back = read_vdb(tmp_path / "g.vdb")
    np.testing.assert_array_equal(back.fields["gradient_magnitude"],
                                  v.fields["gradient_magnitude"])
    assert read_vdb(tmp_path / "g.vdb", "temperature").data.max() == 300
    with pytest.raises(VDBError, match="no grid 'pressure'"):
        read_vdb(tmp_path / "g.vdb", "pressure")


def test_pruning_keeps_every_voxel_above_tolerance(tmp_path):
    rng = np.random.default_rng(3)
    a = rng.random(ODD).astype(np.float32) * (rng.random(ODD) < 0.2)
    a[a > 0] += 0.01
    v = Volume.from_array(a)
    tol = 0.05
    report = write_vdb(tmp_path / "p.vdb", v, tolerance=tol)
    back = read_vdb(tmp_path / "p.vdb").data
    keep = np.abs(a) > tol
    assert report.active_voxels["density"] == int(keep.sum())
    np.testing.assert_array_equal(back[keep], a[keep])
    assert np.all(np.abs(back[~keep]) <= tol)


def test_sparse_volume_is_small(tmp_path):
    a = np.zeros((256, 256, 256), np.float32)
    r = np.linalg.norm(np.indices((128, 128, 128)) - 63.5, axis=0)
    a[64:192, 64:192, 64:192] = np.where(r < 58, 1 + np.cos(r / 5), 0)  # ~5% occupied
    occupied = np.count_nonzero(a) / a.size
    report = write_vdb(tmp_path / "s.vdb", Volume.from_array(a))
    assert 0.04 < occupied < 0.06
    assert report.active_voxels["density"] == np.count_nonzero(a)
    assert report.ratio < 0.1, str(report)


def test_memmap_is_written_slab_by_slab(tmp_path, monkeypatch):
    mm = np.lib.format.open_memmap(tmp_path / "a.npy", "w+", np.float32, ODD)
    mm[:] = np.random.default_rng(2).random(ODD)
    mm.flush()
    mm = np.load(tmp_path / "a.npy", mmap_mode="r")  # read-only, as users open them
    calls = []
    original = Volume.slabs

    def small_slabs(self, slab_bytes=31 * 45 * 4 * 3):
        for i0, block in original(self, slab_bytes):
            calls.append(i0)
            yield i0, block

    monkeypatch.setattr(Volume, "slabs", small_slabs)
    write_vdb(tmp_path / "mm.vdb", Volume.from_array(mm))
    assert calls == list(range(0, 17, 3))
    np.testing.assert_array_equal(read_vdb(tmp_path / "mm.vdb").data, mm)


def test_shell_activates_neighbours_without_changing_values(monkeypatch):
    a = np.zeros((10, 9, 8), np.float32)
    a[0, 0, 0], a[5, 4, 3], a[9, 8, 7] = 1, 2, 3
    monkeypatch.setattr(Volume, "slabs", lambda self, slab_bytes=0: (
        (i0, np.ascontiguousarray(self.data[i0:i0 + 3])) for i0 in range(0, 10, 3)))
    grid = vdbmod.to_grids(Volume.from_array(a), shell=True)[0]
    assert grid.activeVoxelCount() == 3 * 27 and grid.background == 0.0
    assert grid.evalActiveVoxelBoundingBox() == ((-1, -1, -1), (10, 9, 8))
    back = np.full((12, 11, 10), -7, np.float32)
    grid.copyToArray(back, (-1, -1, -1))
    np.testing.assert_array_equal(back[1:-1, 1:-1, 1:-1], a)
    assert set(np.unique(back)) == {0, 1, 2, 3}


def _dilated(mask):
    """26-neighbourhood dilation as the OR of the 27 shifts (independent of vdb._dilate)."""
    p = np.pad(mask, 1)
    out = np.zeros_like(mask)
    for dx, dy, dz in np.ndindex(3, 3, 3):
        out |= p[dx:dx + mask.shape[0], dy:dy + mask.shape[1], dz:dz + mask.shape[2]]
    return out


@pytest.mark.parametrize("background", [0.0, 2.5])
def test_shell_of_mixed_slabs_is_the_dilated_data(monkeypatch, background):
    """Slabs without background voxels (copied whole, shell filled as boxes) beside slabs
    with them (dilated): the active set is exactly the one-voxel dilation of the data."""
    rng = np.random.default_rng(3)
    a = (rng.random((40, 9, 11)) + 3).astype(np.float32)
    a[8:16][rng.random((8, 9, 11)) < 0.8] = background  # one slab mostly background
    a[24:26] = background  # background planes inside a slab
    a[39, 4, 5] = background
    monkeypatch.setattr(vdbmod, "_SHELL_SLAB_BYTES", 8 * 4 * 9 * 11)  # 8-plane slabs
    read = []
    original = Volume.slabs

    def counted(self, slab_bytes=None):
        for i0, block in original(self, slab_bytes):
            read.append(i0)
            yield i0, block

    monkeypatch.setattr(Volume, "slabs", counted)
    real_grid = vdbmod._new_grid
    seen_before_copy = []

    class Recording:
        def __init__(self, grid):
            object.__setattr__(self, "grid", grid)

        def __getattr__(self, name):
            return getattr(self.grid, name)

        def __setattr__(self, name, value):
            setattr(self.grid, name, value)

        def copyFromArray(self, block, ijk, tolerance):
            seen_before_copy.append(len(read))
            self.grid.copyFromArray(block, ijk, tolerance)

    monkeypatch.setattr(vdbmod, "_new_grid", lambda *args: Recording(real_grid(*args)))
    vol = Volume.from_array(a, background=background)
    grid = vdbmod._shell_grid(vdbmod.openvdb_module(), vol, background, 0.0)
    assert read == [0, 8, 16, 24, 32]
    assert seen_before_copy == [2, 3, 4, 5, 5]  # each slab copied with one read ahead
    expected = _dilated(np.pad(a != background, 1))
    active = np.zeros(expected.shape, bool)
    for item in grid.iterOnValues():
        (x0, y0, z0), (x1, y1, z1) = item["min"], item["max"]
        active[x0 + 1:x1 + 2, y0 + 1:y1 + 2, z0 + 1:z1 + 2] = True
    np.testing.assert_array_equal(active, expected)
    back = np.zeros(expected.shape, np.float32)
    grid.copyToArray(back, (-1, -1, -1))
    np.testing.assert_array_equal(back[1:-1, 1:-1, 1:-1], a)
    assert grid.background == background and set(np.unique(back[~active])) <= {background}


def test_vector_field_is_a_vec3_grid_with_its_shell(monkeypatch):
    """A field with a last axis of 3 (a label map's packed class indicators) becomes a
    Vec3SGrid: values exact, active set the dilation of voxels with any non-zero component,
    the same for slabs with and without background."""
    rng = np.random.default_rng(5)
    labels = rng.integers(0, 4, (24, 7, 9))
    labels[:8] = 0
    labels[8:16] = np.where(labels[8:16] == 0, 1, labels[8:16])  # a slab without background
    vol = Volume.from_array(labels, labels=True).with_class_indicators([1, 3])
    name, lazy = next(iter(vol.fields.items()))
    packed = np.asarray(lazy)
    assert name == "classes_1_3" and lazy.shape == packed.shape == (24, 7, 9, 3)
    np.testing.assert_array_equal(lazy[8:16], packed[8:16])  # slabs read from the labels
    np.testing.assert_array_equal(packed[..., 1], labels == 3)
    assert not packed[..., 2].any()
    monkeypatch.setattr(vdbmod, "_SHELL_SLAB_BYTES", 8 * 4 * 3 * 7 * 9)  # 8-plane slabs
    grid = vdbmod.to_grids(vol, shell=True)[1]
    assert grid.valueTypeName == "vec3s" and grid.name == name
    assert tuple(grid.background) == (0.0, 0.0, 0.0)
    expected = _dilated(np.pad(packed.any(axis=3), 1))
    active = np.zeros(expected.shape, bool)
    for item in grid.iterOnValues():
        (x0, y0, z0), (x1, y1, z1) = item["min"], item["max"]
        active[x0 + 1:x1 + 2, y0 + 1:y1 + 2, z0 + 1:z1 + 2] = True
    np.testing.assert_array_equal(active, expected)
    back = np.full(expected.shape + (3,), -1.0, np.float32)
    grid.copyToArray(back, (-1, -1, -1))
    np.testing.assert_array_equal(back[1:-1, 1:-1, 1:-1], packed)
    assert not back[~expected].any()  # the background is (0, 0, 0)


def test_write_is_atomic(tmp_path, monkeypatch):
    path = tmp_path / "keep.vdb"
    good = Volume.from_array(np.ones((4, 4, 4)))
    write_vdb(path, good)
    before = path.read_bytes()
    module = vdbmod.openvdb_module()

    class InterruptedWriteError(Exception):
        pass

    class Half:
        def __getattr__(self, name):
            return getattr(module, name)

        def write(self, filename, **kw):
            with open(filename, "wb") as f:
                f.write(b"half a file")
            raise InterruptedWriteError

    monkeypatch.setattr(vdbmod, "_MODULE", Half())
    with pytest.raises(InterruptedWriteError):
        write_vdb(path, Volume.from_array(np.zeros((4, 4, 4))))
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["keep.vdb"]


def test_write_refusals(tmp_path):
    v = Volume.from_array(np.ones((2, 2, 2)))
    with pytest.raises(VDBError, match=".vdb"):
        write_vdb(tmp_path / "a.npy", v)
    with pytest.raises(WriteError, match="missing does not exist; create it first"):
        write_vdb(tmp_path / "missing" / "a.vdb", v)
    write_vdb(tmp_path / "a.vdb", v)
    with pytest.raises(VDBError, match="overwrite=True"):
        write_vdb(tmp_path / "a.vdb", v, overwrite=False)
    with pytest.raises(VDBError, match="tolerance"):
        write_vdb(tmp_path / "b.vdb", v, tolerance=-1)


@pytest.mark.parametrize("content", [b"", b"not a vdb file at all", b"\x20BDV" + b"\0" * 64])
def test_corrupt_files_raise_clear_errors(tmp_path, content):
    path = tmp_path / "bad.vdb"
    path.write_bytes(content)
    with pytest.raises(VDBError, match="bad.vdb"):
        read_vdb(path)


def test_truncated_file(tmp_path):
    write_vdb(tmp_path / "t.vdb", Volume.from_array(np.random.default_rng(0).random((20,) * 3)))
    data = (tmp_path / "t.vdb").read_bytes()
    (tmp_path / "t.vdb").write_bytes(data[: len(data) // 2])
    with pytest.raises(VDBError, match="t.vdb"):
        read_vdb(tmp_path / "t.vdb")


def test_missing_module_names_the_fix(monkeypatch):
    import builtins
    import importlib

    monkeypatch.setattr(vdbmod, "_MODULE", None)
    monkeypatch.setattr(vdbmod, "_bpy_bundled_site_packages", lambda: [])
    real = importlib.import_module

    def no_vdb(name, *a, **k):
        if name in ("openvdb", "pyopenvdb"):
            raise ImportError(name)
        return real(name, *a, **k)

    monkeypatch.setattr(importlib, "import_module", no_vdb)
    monkeypatch.setattr(builtins, "__import__", builtins.__import__)
    monkeypatch.delitem(__import__("sys").modules, "bpy", raising=False)
    with pytest.raises(VDBError, match="pip install bpy"):
        vdbmod.openvdb_module()


def test_background_round_trips_and_is_not_stored_as_data(tmp_path):
    a = np.full((10, 10, 10), -1000, np.float32)
    a[3:6, 3:6, 3:6] = 40
    v = Volume.from_array(a, background=-1000, units="HU")
    report = write_vdb(tmp_path / "ct.vdb", v)
    assert report.active_voxels["density"] == 27
    back = read_vdb(tmp_path / "ct.vdb")
    assert back.background == -1000
    np.testing.assert_array_equal(back.data, a)


def test_memmap_write_memory_is_bounded_by_the_slab(tmp_path, monkeypatch):
    """A memmap 16× the slab size is checked and written with traced numpy memory of a few
    slabs, never the whole array."""
    import tracemalloc

    from volplot import volume as volume_module

    shape = (128, 128, 128)  # 8 MiB of float32
    mm = np.lib.format.open_memmap(tmp_path / "big.npy", "w+", np.float32, shape)
    mm[::4, ::4, ::4] = 1.0
    mm.flush()
    del mm
    monkeypatch.setattr(volume_module, "SLAB_BYTES", 2**19)  # 0.5 MiB
    tracemalloc.start()
    v = Volume.from_array(np.load(tmp_path / "big.npy", mmap_mode="r"))
    write_vdb(tmp_path / "big.vdb", v)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    assert peak < 8 * 2**20 / 4, peak
    assert read_vdb(tmp_path / "big.vdb").data[::4, ::4, ::4].min() == 1.0


def test_class_indicators_are_written_without_being_held(tmp_path, monkeypatch):
    """A label map's packed indicators (12 bytes a voxel per three classes) are computed
    slab by slab while their grids are written: traced numpy memory stays a fraction of one
    dense pack, and the file holds them exactly."""
    import tracemalloc

    rng = np.random.default_rng(2)
    labels = rng.integers(0, 10, (384, 64, 64)).astype(np.int32)  # 6 MiB
    monkeypatch.setattr(vdbmod, "_SHELL_SLAB_BYTES", 8 * 4 * 3 * 64 * 64)  # 8-plane slabs
    vol = Volume.from_array(labels, labels=True)
    pack = 12 * labels.size  # one dense pack of three classes: 18 MiB
    tracemalloc.start()
    write_vdb(tmp_path / "labels.vdb", vol.with_class_indicators(range(1, 10)), shell=True)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    assert peak < pack / 4, peak
    grids = {g.name: g for g in vdbmod.openvdb_module().readAll(str(tmp_path / "labels.vdb"))[0]}
    assert sorted(grids) == ["classes_1_2_3", "classes_4_5_6", "classes_7_8_9", "density"]
    back = np.zeros(labels.shape + (3,), np.float32)
    grids["classes_4_5_6"].copyToArray(back)
    np.testing.assert_array_equal(back, np.stack([labels == k for k in (4, 5, 6)], axis=-1))


def test_labels_without_int32_grids_round_trip_through_float(tmp_path, monkeypatch):
    """Debian's python3-openvdb 10 has no Int32Grid: labels go into a float grid and come
    back as integers."""
    module = vdbmod.openvdb_module()

    class NoInt32:
        def __getattr__(self, name):
            if name == "Int32Grid":
                raise AttributeError(name)
            return getattr(module, name)

    monkeypatch.setattr(vdbmod, "_MODULE", NoInt32())
    a = np.random.default_rng(5).integers(0, 7, ODD)
    write_vdb(tmp_path / "l.vdb", Volume.from_array(a, labels=True, name="labels"))
    info = module.readAllGridMetadata(str(tmp_path / "l.vdb"))[0]
    back = read_vdb(tmp_path / "l.vdb")
    assert info.valueTypeName == "float" and back.is_labels
    np.testing.assert_array_equal(back.data, a)
    big = Volume.from_array(np.full((2, 2, 2), 2**25), labels=True)
    with pytest.raises(VDBError, match="2\\*\\*24"):
        write_vdb(tmp_path / "big.vdb", big)
