"""Bad input ends in a clear error, never a hang or a memory blow-up (issue: bad input and
faults; the start of its corpus, which tests/corpus continues). Every case runs under the
corpus's time and memory bound (``corpus.bounded``)."""

import os

import numpy as np
import pytest
from corpus import bounded

import volplot
import volplot.volume
from volplot.errors import ReaderError, VolumeError

MIB = 2**20


@pytest.fixture
def special_files(tmp_path):
    fifo = tmp_path / "scan.nii"
    os.mkfifo(fifo)
    return {"named pipe": fifo, "character device": "/dev/zero"}


@pytest.mark.parametrize("kind", ["named pipe", "character device"])
@pytest.mark.parametrize("entry", ["load", "info"])
def test_special_files_are_refused_before_opening(special_files, kind, entry):
    with bounded(), pytest.raises(ReaderError, match=f"is a {kind}, not a file or folder"):
        getattr(volplot.readers, entry)(special_files[kind])


def test_a_ragged_list_is_a_volume_error():
    with bounded(), pytest.raises(VolumeError, match="ragged"):
        volplot.Volume.from_array([[[1, 2], [3]], [[1, 2], [3, 4]]])


@pytest.mark.parametrize("suffix", [".h5", ".zarr"])
def test_lazy_sources_are_not_read_whole(tmp_path, monkeypatch, suffix):
    """A 32 MiB dataset read in 2 MiB slabs: the whole array is never in memory (the dtype
    used to be taken with np.asarray(a), which read all of it)."""
    a = np.random.default_rng(0).random((128, 256, 256), dtype=np.float32)
    path = tmp_path / f"big{suffix}"
    if suffix == ".h5":
        import h5py

        with h5py.File(path, "w") as f:
            f["v"] = a
    else:
        import zarr

        z = zarr.open(str(path), mode="w", shape=a.shape, chunks=(128, 64, 64), dtype="f4")
        z[:] = a
    monkeypatch.setattr(volplot.volume, "SLAB_BYTES", 2 * MIB)
    with bounded(peak_mib=24):
        v = volplot.load(path)
    assert v.shape == (256, 256, 128) or v.shape == a.shape[::-1]
    assert v.value_range == pytest.approx((float(a.min()), float(a.max())))


def test_a_leading_tilde_is_the_home_folder(tmp_path, monkeypatch):
    monkeypatch.setenv("HOME", str(tmp_path))
    np.save(tmp_path / "a.npy", np.ones((3, 4, 5), np.float32))
    with bounded():
        assert volplot.load("~/a.npy").shape == (3, 4, 5)
        assert volplot.readers.info("~/a.npy")["shape"] == (3, 4, 5)


HUGE = "more than the budget of"


def _huge_nifti(path):
    import nibabel as nib

    header = nib.Nifti1Header()
    header.set_data_shape((32767,) * 3)
    header.set_data_dtype(np.uint8)
    path.write_bytes(header.binaryblock + b"\0" * 4 + b"\1" * 64)  # 64 bytes of data
    return path


@pytest.mark.parametrize("case", ["broadcast view", "expression", "function", "nifti header",
                                  "plot"])
def test_claimed_huge_shapes_are_refused_before_allocating(tmp_path, case):
    calls = {
        "broadcast view": lambda: volplot.Volume.from_array(
            np.broadcast_to(np.float32(0), (10**5,) * 3)),
        "expression": lambda: volplot.Volume.from_expression("x + y", ((0, 1),) * 3,
                                                             (10**5,) * 3),
        "function": lambda: volplot.Volume.from_function(lambda x, y, z: x, ((0, 1),) * 3,
                                                         (4096, 4096, 4096 * 64)),
        "nifti header": lambda: volplot.load(_huge_nifti(tmp_path / "huge.nii")),
        "plot": lambda: volplot.as_volume("x * y", bounds=((0, 1),) * 3, shape=(50000,) * 3),
    }
    with bounded(), pytest.raises(volplot.VolplotError, match=HUGE):
        calls[case]()


def test_the_budget_is_configurable_and_checked_on_grid_files(tmp_path, monkeypatch):
    vol = volplot.Volume.from_array(np.ones((16, 16, 16), np.float32))
    path = tmp_path / "v.vdb"
    volplot.write_vdb(path, vol)
    monkeypatch.setenv("VOLPLOT_MAX_VOXELS", "1000")
    with bounded(), pytest.raises(VolumeError, match="16×16×16 = 4.1e\\+03 voxels"):
        volplot.read_vdb(path)
    with pytest.raises(VolumeError, match="16×16×16"):
        volplot.Volume.from_array(np.ones((16, 16, 16), np.float32))
    monkeypatch.setenv("VOLPLOT_MAX_VOXELS", "lots")
    with pytest.raises(VolumeError, match="not a number of voxels"):
        volplot.Volume.from_array(np.ones((4, 4, 4), np.float32))
    monkeypatch.setenv("VOLPLOT_MAX_VOXELS", "5e3")
    assert volplot.read_vdb(path).shape == (16, 16, 16)


def test_header_and_option_mistakes_are_reader_errors(tmp_path):
    nrrd = tmp_path / "nosizes.nrrd"
    nrrd.write_bytes(b"NRRD0004\ntype: float\ndimension: 3\nencoding: raw\n\n")
    raw = tmp_path / "x.raw"
    raw.write_bytes(bytes(100))
    with bounded():
        with pytest.raises(ReaderError, match="nosizes.nrrd: the NRRD header lacks .*sizes"):
            volplot.load(nrrd)
        with pytest.raises(ReaderError, match="nosizes.nrrd: the NRRD header lacks"):
            volplot.readers.info(nrrd)
        with pytest.raises(ReaderError, match="dtype 'floatish' is not a numpy type"):
            volplot.load(raw, shape=(2, 5, 10), dtype="floatish", order="zyx")


@pytest.mark.parametrize("opacity", [2.0, -0.5, [0.0, 3.0], ("sigmoid", {"high": 1.5})])
def test_opacity_beyond_one_is_refused_not_clipped(opacity):
    from volplot.errors import TransferFunctionError

    with bounded(), pytest.raises(TransferFunctionError, match="within 0 … 1|lie in \\[0, 1\\]"):
        volplot.TransferFunction.from_colormap("gray", 0.0, 1.0, opacity=opacity)


@pytest.mark.parametrize("change", [{"samples": 0}, {"samples": 2.5}, {"supersample": 0},
                                    {"step_rate": 0.0}, {"filter_width": -1.0},
                                    {"resolution": (0, 4)}, {"max_side": 0}])
def test_render_settings_refuse_what_cycles_would_quietly_change(change):
    from volplot.errors import RenderError
    from volplot.render_settings import preset

    name = next(iter(change))
    with bounded(), pytest.raises(RenderError, match=name):
        preset("preview", **change)


def test_a_palette_too_short_for_the_classes_says_so():
    from volplot.colormaps import categorical_palette

    with pytest.warns(UserWarning, match="'tab20' palette has 20 colours; classes 21–23"):
        assert len(categorical_palette(23, "tab20")) == 23
    assert len(categorical_palette(23, "glasbey")) == 23  # enough colours: no warning


def test_a_formula_that_divides_by_zero_is_named_with_the_point():
    with bounded(), pytest.raises(VolumeError, match=r"the expression '1/\(x-0.5\)' is NaN or "
                                                     r"infinite at x=0.5, y=0, z=0"):
        volplot.Volume.from_expression("1/(x-0.5)", ((0, 1),) * 3, (3, 3, 3))
    with pytest.raises(VolumeError, match="the function .*<lambda>.* is NaN or infinite"):
        volplot.Volume.from_function(lambda x, y, z: np.log(x + 0 * y * z), ((0, 1),) * 3,
                                     (3, 3, 3))
    v = volplot.Volume.from_expression("1/(x-0.5)", ((0, 1),) * 3, (3, 3, 3), nan=0.0)
    assert v.array()[1].max() == 0.0  # nan= still replaces, as asked


def test_a_tiff_with_two_series_asks_which(tmp_path):
    import tifffile

    path = tmp_path / "two.tif"
    tifffile.imwrite(path, np.zeros((4, 5, 6), np.uint8))
    tifffile.imwrite(path, np.ones((7, 5, 6), np.uint8), append=True)
    with bounded():
        for entry in (volplot.load, volplot.readers.info):
            with pytest.raises(ReaderError, match=r"two.tif holds 2 image series .*series=k"):
                entry(path)
        assert volplot.load(path, series=1).shape == (6, 5, 7)
        with pytest.raises(ReaderError, match="has no series 2"):
            volplot.load(path, series=2)


def test_a_damaged_slice_in_a_dicom_folder_is_named_not_skipped(tmp_path):
    import pydicom
    from pydicom.dataset import FileMetaDataset
    from pydicom.uid import ExplicitVRLittleEndian, generate_uid

    folder = tmp_path / "ct"
    folder.mkdir()
    series = generate_uid()
    for k in range(4):
        ds = pydicom.Dataset()
        ds.file_meta = FileMetaDataset()
        ds.file_meta.TransferSyntaxUID = ExplicitVRLittleEndian
        ds.SOPClassUID, ds.SOPInstanceUID = "1.2.840.10008.5.1.4.1.1.2", generate_uid()
        ds.file_meta.MediaStorageSOPClassUID = ds.SOPClassUID
        ds.file_meta.MediaStorageSOPInstanceUID = ds.SOPInstanceUID
        ds.SeriesInstanceUID, ds.Modality = series, "CT"
        ds.Rows = ds.Columns = 4
        ds.BitsAllocated, ds.BitsStored, ds.HighBit = 16, 16, 15
        ds.PixelRepresentation, ds.SamplesPerPixel = 0, 1
        ds.PhotometricInterpretation = "MONOCHROME2"
        ds.ImagePositionPatient, ds.ImageOrientationPatient = [0, 0, float(k)], [1, 0, 0, 0, 1, 0]
        ds.PixelSpacing = [1, 1]
        ds.PixelData = np.full((4, 4), k, np.uint16).tobytes()
        ds.save_as(folder / f"im{k}.dcm", enforce_file_format=True)
    (folder / "notes.txt").write_text("a note: skipped")
    assert volplot.load(folder).shape == (4, 4, 4)
    data = (folder / "im3.dcm").read_bytes()
    (folder / "im3.dcm").write_bytes(data[:140])  # the edge slice, truncated
    with bounded(), pytest.raises(ReaderError, match=r"im3.dcm: a damaged DICOM file in .*ct"):
        volplot.load(folder)


def test_missing_zarr_chunks_are_warned_about(tmp_path):
    import zarr

    z = zarr.open(str(tmp_path / "part.zarr"), mode="w", shape=(8, 8, 8), chunks=(4, 8, 8),
                  dtype="f4", fill_value=0)
    z[:4] = 1.0  # the second chunk was never written
    with bounded(), pytest.warns(UserWarning, match="1 of 2 chunks .* are missing"):
        v = volplot.load(tmp_path / "part.zarr")
    assert v.array().sum() == 4 * 8 * 8


@pytest.mark.parametrize("binary", [True, False])
def test_a_truncated_legacy_vtk_file_is_refused(tmp_path, binary):
    import pyvista as pv

    grid = pv.ImageData(dimensions=(10, 10, 10))
    grid.point_data["v"] = np.arange(1000, dtype=np.float32) + 1
    whole = tmp_path / "whole.vtk"
    grid.save(whole, binary=binary)
    data = whole.read_bytes()
    cut = tmp_path / "cut.vtk"
    cut.write_bytes(data[:len(data) // 2])
    assert volplot.load(whole).array().min() == 1.0
    with bounded(), pytest.raises(ReaderError, match="cut.vtk is truncated"):
        volplot.load(cut)


def test_a_truncated_tiff_is_refused_and_a_whole_one_read_exactly(tmp_path):
    import tifffile

    a = np.arange(7 * 64 * 64, dtype=np.uint16).reshape(7, 64, 64)
    tifffile.imwrite(tmp_path / "s.tif", a)
    data = (tmp_path / "s.tif").read_bytes()
    (tmp_path / "cut.tif").write_bytes(data[:len(data) - 3000])  # into the pixels
    with bounded():
        for entry in (volplot.load, volplot.readers.info):
            with pytest.raises(ReaderError, match="cut.tif is truncated: its pixels end"):
                entry(tmp_path / "cut.tif")
        v = volplot.load(tmp_path / "s.tif")
    assert np.array_equal(v.array(), a.transpose(2, 1, 0))


def test_slabs_of_a_chunked_store_follow_its_chunks_along_x():
    """Each x-slab is whole chunks, so each chunk is read once, not once per slab through it;
    a chunk too wide for twice the slab size keeps the budget's slabs instead."""
    class Store:
        def __init__(self, chunks):
            self.shape, self.dtype, self.chunks, self.reads = (96, 64, 64), np.dtype("f4"), \
                chunks, []

        def __getitem__(self, key):
            self.reads.append((key.start, key.stop))
            return np.zeros((key.stop - key.start, 64, 64), np.float32)

    per_x = 64 * 64 * 4
    narrow = Store((24, 64, 64))
    list(volplot.volume._slabs(narrow, narrow.shape, 16 * per_x))  # budget: 16 x-planes
    assert narrow.reads == [(0, 24), (24, 48), (48, 72), (72, 96)]
    wide = Store((48, 64, 64))  # 48 planes > 2 × 16: the budget's slabs
    list(volplot.volume._slabs(wide, wide.shape, 16 * per_x))
    assert wide.reads[:2] == [(0, 16), (16, 32)]
