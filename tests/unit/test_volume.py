"""Volume construction: dtypes, NaN policy, geometry, provenance, lazy sources."""

import warnings

import numpy as np
import pytest

from volplot import Volume
from volplot.errors import VolumeError

ODD = (17, 31, 45)


@pytest.mark.parametrize("dtype", [np.bool_, np.int8, np.uint8, np.int16, np.uint16, np.int32,
                                   np.float16, np.float32])
def test_exact_dtypes_keep_values(dtype):
    rng = np.random.default_rng(1)
    a = (rng.random(ODD) * 100).astype(dtype)
    v = Volume.from_array(a)
    assert v.data.dtype == np.float32 and v.array().dtype == np.float32
    np.testing.assert_array_equal(v.array().astype(np.float64), a.astype(np.float64))
    assert v.provenance["dtype"] == np.dtype(dtype).name
    assert v.value_range == (float(a.min()), float(a.max()))


def test_float64_rounding_is_recorded_with_a_warning():
    a = np.full((3, 3, 3), 0.1)
    with pytest.warns(UserWarning, match="rounded to float32"):
        v = Volume.from_array(a)
    assert v.provenance["warnings"] and "float32" in v.provenance["warnings"][0]
    assert v.value_range[0] == float(np.float32(0.1))


def test_float64_exact_values_give_no_warning():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        v = Volume.from_array(np.arange(27.0).reshape(3, 3, 3))
    assert "warnings" not in v.provenance


def test_large_integers_need_labels():
    a = np.zeros((2, 2, 2), np.int64)
    a[0, 0, 0] = 2**24 + 1
    with pytest.raises(VolumeError, match="labels=True"):
        Volume.from_array(a)
    v = Volume.from_array(a, labels=True)
    assert v.data.dtype == np.int32 and v.is_labels and int(v.data[0, 0, 0]) == 2**24 + 1


def test_labels_refuse_floats():
    with pytest.raises(VolumeError, match="integer"):
        Volume.from_array(np.zeros((2, 2, 2)), labels=True)


def test_nan_refused_with_count_and_location():
    a = np.zeros((4, 5, 6), np.float32)
    a[1, 2, 3] = np.nan
    a[2, 4, 5] = np.inf
    with pytest.raises(VolumeError) as err:
        Volume.from_array(a)
    msg = str(err.value)
    assert "2 of 120" in msg and "(1, 2, 3)" in msg and "nan='background'" in msg


@pytest.mark.parametrize("nan, expected", [("background", 0.0), (-5.0, -5.0)])
def test_nan_replaced_explicitly_and_recorded(nan, expected):
    a = np.ones((3, 3, 3), np.float32)
    a[0, 1, 2] = np.nan
    v = Volume.from_array(a, nan=nan)
    assert v.data[0, 1, 2] == expected and v.data[1, 1, 1] == 1.0
    assert v.provenance["nan"] == {"replaced": 1, "with": nan}
    assert v.value_range == (min(expected, 1.0), 1.0)


@pytest.mark.parametrize("bad", [np.zeros((3, 3)), np.zeros((2, 3, 4, 5)), np.zeros((0, 3, 3)),
                                 np.zeros((3, 3, 3), complex), np.array([["a"]])])
def test_bad_arrays_are_refused(bad):
    with pytest.raises(VolumeError):
        Volume.from_array(bad)


@pytest.mark.parametrize("kw", [{"spacing": (1, 0, 1)}, {"spacing": (1, 2)},
                                {"origin": (0, np.nan, 0)}, {"name": ""}, {"nan": "zero"}])
def test_bad_options_are_refused(kw):
    with pytest.raises(VolumeError):
        Volume.from_array(np.ones((2, 2, 2)), **kw)


def test_geometry_conventions():
    v = Volume.from_array(np.zeros((11, 21, 31)), spacing=(0.7, 0.7, 1.1), origin=(1, 2, 3))
    np.testing.assert_allclose(v.bounds, [[1, 2, 3], [8, 16, 36]])
    np.testing.assert_allclose(v.index_to_world((10, 20, 30)), (8, 16, 36))
    np.testing.assert_allclose(v.world_to_index(v.index_to_world((1.5, 2, 3))), (1.5, 2, 3))
    diag = np.linalg.norm([7, 14, 33])
    assert v.default_unit_distance == pytest.approx(diag / (np.mean([11, 21, 31]) - 1))


def test_from_function_samples_bounds_inclusively():
    v = Volume.from_function(lambda x, y, z: x + 10 * y + 100 * z, ((0, 1), (0, 2), (-1, 1)),
                             (3, 5, 9))
    assert v.spacing == (0.5, 0.5, 0.25) and v.origin == (0.0, 0.0, -1.0)
    assert v.data[2, 4, 8] == pytest.approx(1 + 20 + 100)
    assert v.provenance["source"] == "function"


def test_from_expression_matches_numpy_and_records_text():
    text = "x**2 + y**2 + z**2 - x**4 - y**4 - z**4"
    v = Volume.from_expression(text, ((-1, 1),) * 3, (9, 10, 11))
    x, y, z = np.meshgrid(*[np.linspace(-1, 1, n) for n in (9, 10, 11)], indexing="ij")
    np.testing.assert_allclose(v.data, x**2 + y**2 + z**2 - x**4 - y**4 - z**4, atol=2e-7)
    assert v.provenance["expression"] == text


def test_memmap_source_stays_lazy(tmp_path):
    mm = np.lib.format.open_memmap(tmp_path / "a.npy", "w+", np.float32, ODD)
    mm[:] = np.arange(np.prod(ODD), dtype=np.float32).reshape(ODD)
    v = Volume.from_array(mm)
    assert v.data is mm and v.provenance["lazy"] == "memmap"
    blocks = list(v.slabs(slab_bytes=31 * 45 * 4 * 4))
    assert [i0 for i0, _ in blocks] == [0, 4, 8, 12, 16]
    np.testing.assert_array_equal(np.concatenate([b for _, b in blocks]), mm)
    assert v.value_range == (0.0, float(np.prod(ODD) - 1))


def test_gradient_magnitude_in_world_units():
    v = Volume.from_function(lambda x, y, z: 3 * x + 4 * z + 0 * y, ((0, 2), (0, 1), (0, 3)),
                             (5, 4, 7)).with_gradient_magnitude()
    np.testing.assert_allclose(v.fields["gradient_magnitude"], 5.0, rtol=1e-5)


def test_with_field_checks_shape():
    v = Volume.from_array(np.zeros((2, 3, 4)))
    assert v.with_field("temperature", np.ones((2, 3, 4))).fields["temperature"].sum() == 24
    with pytest.raises(VolumeError, match="shape"):
        v.with_field("temperature", np.ones((2, 3, 5)))


def test_nan_background_uses_the_volume_background():
    a = np.zeros((2, 2, 2), np.float32)
    a[0, 0, 0] = np.nan
    v = Volume.from_array(a, nan="background", background=-1000)
    assert v.data[0, 0, 0] == -1000 and v.background == -1000
    with pytest.raises(VolumeError, match="background"):
        Volume.from_array(a, background=np.inf)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_found_in_any_chunk_of_a_large_array(bad):
    a = np.random.default_rng(0).random((64, 64, 40)).astype(np.float32)  # > one chunk
    a[-1, -1, -1] = bad
    with pytest.raises(VolumeError, match="index \\(63, 63, 39\\)"):
        Volume.from_array(a)
    a[-1, -1, -1] = 0.5
    assert Volume.from_array(a).value_range == (float(a.min()), float(a.max()))


def test_downsampled_keeps_the_box_and_labels(tmp_path):
    a = np.arange(9 * 7 * 5).reshape(9, 7, 5) % 3
    v = Volume.from_array(a, spacing=(1.0, 2.0, 3.0), origin=(1, 1, 1), labels=True)
    d = v.downsampled(2)
    assert d.shape == (5, 4, 3) and d.spacing == (2.0, 4.0, 6.0) and d.is_labels
    assert np.array_equal(d.array(), a[::2, ::2, ::2]) and d.origin == v.origin
    assert v.downsampled(1) is v
    with pytest.raises(VolumeError, match="whole number"):
        v.downsampled(0)


def test_lazy_arrays_keep_labels_and_replace_nan_when_asked(tmp_path):
    np.save(tmp_path / "lab.npy", (np.arange(64).reshape(4, 4, 4) % 5).astype(np.int16))
    lab = Volume.from_array(np.load(tmp_path / "lab.npy", mmap_mode="r"), labels=True)
    assert lab.is_labels and lab.array().dtype == np.int32
    a = np.ones((4, 4, 4), np.float32)
    a[1, 2, 3] = np.nan
    np.save(tmp_path / "nan.npy", a)
    v = Volume.from_array(np.load(tmp_path / "nan.npy", mmap_mode="r"), nan=0.0)
    assert v.array()[1, 2, 3] == 0.0 and v.array().sum() == 63


def test_a_misspelt_path_is_said_to_be_no_file_rather_than_a_bad_expression(tmp_path):
    from volplot.errors import ExpressionError
    from volplot.volume import as_volume

    for text in ("scan_dir", "data/brain_t1", str(tmp_path / "missing")):
        with pytest.raises(ExpressionError, match=r"is no file or folder .*check the path"):
            as_volume(text, bounds=((-1, 1),) * 3, shape=(4, 4, 4))
    with pytest.raises(ExpressionError, match=r"unknown name 'q'") as raised:
        as_volume("x*y + q", bounds=((-1, 1),) * 3, shape=(4, 4, 4))
    assert "file" not in str(raised.value)  # an expression with a typo is not a path


@pytest.mark.parametrize("spacing, units, expected", [
    ((1, 1, 1), "", "voxels"),       # an array's own indices
    ((1, 1, 1), "mm", "mm"),
    ((0.5, 0.5, 0.5), "", ""),       # plain coordinates (an expression's bounds)
    ((1, 1, 2), "", ""),             # anisotropic: a length is no count of voxels
])
def test_figures_give_lengths_in_units_or_in_voxels(spacing, units, expected):
    v = Volume.from_array(np.zeros((3, 3, 3)), spacing=spacing, units=units)
    assert v.length_units == expected


def test_units_are_spelt_one_way_and_unnamed_values_are_not_called_density():
    v = Volume.from_array(np.zeros((3, 3, 3)), units="um")
    assert v.units == "µm" and v.quantity == "value"
    assert Volume.from_array(np.zeros((3, 3, 3), np.int32), labels=True).quantity == "class"
    assert Volume.from_array(np.zeros((3, 3, 3)), name="T1").quantity == "T1"


@pytest.mark.parametrize("dtype", [np.float64, np.int16])
def test_an_array_of_another_dtype_is_converted_a_slab_at_a_time(monkeypatch, tmp_path, dtype):
    """A float64 (or integer) array in memory is read through slabs: no float32 copy of it is
    held, and checking it makes no whole-array temporaries (a 1024³ float64 array is 8 GiB:
    its copy and the precision check's temporaries, 28 GiB more, did not fit 24 GiB)."""
    import tracemalloc

    import volplot.volume

    monkeypatch.setattr(volplot.volume, "SLAB_BYTES", 2**17)  # 8 slabs of this array
    a = (np.random.default_rng(2).random((64, 64, 64)) * 1000).astype(dtype)
    rounded = dtype is np.float64
    tracemalloc.start()
    with pytest.warns(UserWarning, match="rounded") if rounded else warnings.catch_warnings():
        v = Volume.from_array(a)
    kept, peak = tracemalloc.get_traced_memory()
    v.write_vdb(tmp_path / "a.vdb")
    _, write_peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    assert kept < 0.05 * a.nbytes and peak < 0.75 * a.nbytes, (kept, peak, a.nbytes)
    assert write_peak < 0.75 * a.nbytes, (write_peak, a.nbytes)
    f32 = a.astype(np.float32)
    assert v.data.dtype == np.float32 and v.value_range == (float(f32.min()), float(f32.max()))
    back = volplot.read_vdb(tmp_path / "a.vdb").array()
    np.testing.assert_array_equal(back, f32)
    np.testing.assert_array_equal(v.array(), f32)


def test_an_int32_array_is_a_label_map_only_when_asked(tmp_path):
    """int32 data read lazily kept its dtype, and an int32 volume counts as labels: a memmap
    of int32 values became a label map without labels=True."""
    np.save(tmp_path / "a.npy", np.arange(8 * 8 * 8, dtype=np.int32).reshape(8, 8, 8))
    for source in (np.load(tmp_path / "a.npy", mmap_mode="r"), np.load(tmp_path / "a.npy")):
        assert not Volume.from_array(source).is_labels
        assert Volume.from_array(source, labels=True).is_labels
