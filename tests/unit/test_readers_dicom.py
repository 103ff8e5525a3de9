"""volplot.readers.dicom: series sorting, spacing, gaps, rescale, multi-frame."""

import numpy as np
import pydicom
import pytest
from pydicom.dataset import FileDataset, FileMetaDataset
from pydicom.uid import CTImageStorage, ExplicitVRLittleEndian, generate_uid

from volplot.errors import ReaderError
from volplot.readers import info, load

pytestmark = pytest.mark.unit

COLS, ROWS = 6, 5  # x, y
MARK = (4, 1, 2)
SERIES = generate_uid()


def dataset(path, pixels, series=SERIES):
    meta = FileMetaDataset()
    meta.MediaStorageSOPClassUID = CTImageStorage
    meta.MediaStorageSOPInstanceUID = generate_uid()
    meta.TransferSyntaxUID = ExplicitVRLittleEndian
    ds = FileDataset(str(path), {}, file_meta=meta, preamble=b"\0" * 128)
    ds.SOPClassUID, ds.SOPInstanceUID = CTImageStorage, meta.MediaStorageSOPInstanceUID
    ds.Modality, ds.SeriesInstanceUID, ds.SeriesDescription = "CT", series, "test"
    ds.Rows, ds.Columns = pixels.shape[-2:]
    ds.SamplesPerPixel, ds.PhotometricInterpretation = 1, "MONOCHROME2"
    ds.BitsAllocated, ds.BitsStored, ds.HighBit, ds.PixelRepresentation = 16, 16, 15, 0
    ds.PixelData = np.ascontiguousarray(pixels, np.uint16).tobytes()
    return ds


def series(folder, zs=(3.0, 4.1, 5.2, 6.3), iop=(1, 0, 0, 0, 1, 0), axis=2, shuffle=True):
    """Slices at positions ``zs`` along world ``axis`` (files in shuffled order)."""
    folder.mkdir(exist_ok=True)
    order = np.random.default_rng(0).permutation(len(zs)) if shuffle else range(len(zs))
    for n, k in enumerate(order):
        img = np.zeros((ROWS, COLS), np.uint16)
        if k == MARK[2]:
            img[MARK[1], MARK[0]] = 1100
        ds = dataset(folder / f"im{n}.dcm", img)
        pos = [1.0, 2.0, 3.0]
        pos[axis] = zs[k]
        ds.ImagePositionPatient = pos
        ds.ImageOrientationPatient = list(iop)
        ds.PixelSpacing = [0.7, 0.5]  # row spacing (y), column spacing (x)
        ds.SliceThickness = 9.0  # not the spacing
        ds.RescaleSlope, ds.RescaleIntercept = 1, -1024
        ds.InstanceNumber = 100 - n
        ds.save_as(folder / f"im{n}.dcm", enforce_file_format=True)
    (folder / "notes.txt").write_text("not dicom")
    return folder


def test_series_sorted_by_position_and_rescaled_to_hu(tmp_path):
    v = load(series(tmp_path / "ct"))
    assert v.shape == (COLS, ROWS, 4) and v.data.dtype == np.float32
    assert v.spacing == pytest.approx((0.5, 0.7, 1.1)) and v.origin == (1, 2, 3)
    assert v.units == "mm" and v.provenance["value_units"] == "HU"
    assert v.background == -1000  # air outside the scan, transparent in CT presets
    assert v.data[MARK] == 1100 - 1024 and v.data[0, 0, 0] == -1024
    np.testing.assert_allclose(v.index_to_world(np.argwhere(v.array() == 76)[0]),
                               (3.0, 2.7, 5.2))
    meta = info(tmp_path / "ct")
    assert meta["shape"] == (COLS, ROWS, 4) and meta["slices"] == 4


def test_missing_slice_and_inconsistent_spacing_refused(tmp_path):
    series(tmp_path / "gap", zs=(3.0, 4.1, 6.3, 7.4))
    with pytest.raises(ReaderError, match=r"gap: 1 missing slice\(s\) between"):
        load(tmp_path / "gap")
    series(tmp_path / "odd", zs=(3.0, 4.1, 5.0, 6.3))
    with pytest.raises(ReaderError, match=r"odd: inconsistent slice spacing.*3\.0, 4\.1, 5\.0"):
        load(tmp_path / "odd")


def test_coronal_orientation_is_reoriented(tmp_path):
    # rows run along +x, columns along -z: slices stack along +y
    v = load(series(tmp_path / "cor", iop=(1, 0, 0, 0, 0, -1), axis=1))
    assert v.spacing == pytest.approx((0.5, 1.1, 0.7))
    assert v.origin == pytest.approx((1, 3, 3 - 0.7 * (ROWS - 1)))
    # file voxel (column 4, row 1, slice 2) sits at x = 1 + 4*0.5, y = 5.2, z = 3 - 1*0.7
    ijk = np.argwhere(v.array() == 76)[0]
    np.testing.assert_allclose(v.index_to_world(ijk), (3.0, 5.2, 2.3))
    assert v.provenance["reoriented"] == {"axes": [0, 2, 1], "flipped": ["z"]}


def test_multiframe_file(tmp_path):
    frames = np.zeros((4, ROWS, COLS), np.uint16)
    frames[MARK[2], MARK[1], MARK[0]] = 1100
    ds = dataset(tmp_path / "mf.dcm", frames)
    ds.NumberOfFrames = 4
    shared = pydicom.Dataset()
    shared.PlaneOrientationSequence = [pydicom.Dataset()]
    shared.PlaneOrientationSequence[0].ImageOrientationPatient = [1, 0, 0, 0, 1, 0]
    shared.PixelMeasuresSequence = [pydicom.Dataset()]
    shared.PixelMeasuresSequence[0].PixelSpacing = [0.7, 0.5]
    ds.SharedFunctionalGroupsSequence = [shared]
    per = []
    for k in (3, 1, 0, 2):  # stored out of order
        item = pydicom.Dataset()
        item.PlanePositionSequence = [pydicom.Dataset()]
        item.PlanePositionSequence[0].ImagePositionPatient = [1.0, 2.0, 3.0 + 1.1 * k]
        per.append(item)
    ds.PerFrameFunctionalGroupsSequence = per
    ds.PixelData = np.ascontiguousarray(frames[[3, 1, 0, 2]]).tobytes()
    ds.save_as(tmp_path / "mf.dcm", enforce_file_format=True)
    v = load(tmp_path / "mf.dcm")
    assert v.shape == (COLS, ROWS, 4) and v.data[MARK] == 1100
    assert v.spacing == pytest.approx((0.5, 0.7, 1.1)) and v.origin == (1, 2, 3)


def test_single_slice_corrupt_and_two_series_refused(tmp_path):
    folder = series(tmp_path / "ct", shuffle=False)
    with pytest.raises(ReaderError, match=r"im0\.dcm: a volume needs 3-D data.*one 2-D slice"):
        load(folder / "im0.dcm")
    (tmp_path / "t.dcm").write_bytes((folder / "im0.dcm").read_bytes()[:300])
    with pytest.raises(ReaderError, match=r"t\.dcm"):
        load(tmp_path / "t.dcm")
    other = dataset(folder / "x.dcm", np.zeros((ROWS, COLS)), series=generate_uid())
    other.ImagePositionPatient, other.ImageOrientationPatient = [0, 0, 0], [1, 0, 0, 0, 1, 0]
    other.PixelSpacing = [1, 1]
    other.save_as(folder / "x.dcm", enforce_file_format=True)
    with pytest.raises(ReaderError, match=r"ct holds several series; choose one with series="):
        load(folder)
    assert load(folder, series=SERIES).shape == (COLS, ROWS, 4)
