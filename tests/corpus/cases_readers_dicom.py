"""Corpus: DICOM series folders and files — damaged geometry tags (positions, orientations,
pixel spacings, frame counts, rescale values), slices dropped, missing or repeated, huge and
mismatched pixel claims, an unreadable slice, and rescaled, shuffled, anisotropic series
read exactly."""

import os

import numpy as np
import pydicom
import pydicom.config
from pydicom.dataset import FileDataset, FileMetaDataset
from pydicom.uid import CTImageStorage, ExplicitVRLittleEndian, generate_uid

from corpus import case
from corpus._readers import as_user, call, described, exact
from volplot.errors import ReaderError

ROWS, COLS = 3, 4  # y, x
A = np.arange(24, dtype=np.uint16).reshape(COLS, ROWS, 2)  # [x, y, z]


def _slice(plane, z, series, **tags):
    meta = FileMetaDataset()
    meta.MediaStorageSOPClassUID, meta.MediaStorageSOPInstanceUID = CTImageStorage, generate_uid()
    meta.TransferSyntaxUID = ExplicitVRLittleEndian
    ds = FileDataset("slice", {}, file_meta=meta, preamble=b"\0" * 128)
    ds.SOPClassUID, ds.SOPInstanceUID = CTImageStorage, meta.MediaStorageSOPInstanceUID
    ds.Modality, ds.SeriesInstanceUID = "MR", series
    ds.Rows, ds.Columns = plane.shape
    ds.SamplesPerPixel, ds.PhotometricInterpretation = 1, "MONOCHROME2"
    ds.BitsAllocated, ds.BitsStored, ds.HighBit, ds.PixelRepresentation = 16, 16, 15, 0
    ds.PixelData = np.ascontiguousarray(plane, np.uint16).tobytes()
    ds.ImagePositionPatient = [1.0, 2.0, z]
    ds.ImageOrientationPatient = [1, 0, 0, 0, 1, 0]
    ds.PixelSpacing = [0.5, 0.25]  # rows (y), columns (x)
    for key, value in tags.items():
        setattr(ds, key, value)
    return ds


def _series(tmp, a=A, zs=None, names=None, **tags):
    """``a`` ([x, y, z]) as one file per z slice at positions ``zs`` (default 3, 5, ...)."""
    folder = tmp / "ct"
    folder.mkdir()
    series = generate_uid()
    zs = zs or [3.0 + 2 * k for k in range(a.shape[2])]
    for k, z in enumerate(zs):
        name = names[k] if names else f"im{k}.dcm"
        _slice(a[:, :, k].T, z, series, **tags).save_as(folder / name, enforce_file_format=True)
    return folder


def _edit(path, **tags):
    """Rewrite one file's tags (None deletes one; a str is written as an LO value, so that
    a number tag can hold text)."""
    ds = pydicom.dcmread(path)
    for key, value in tags.items():
        tag = pydicom.datadict.tag_for_keyword(key)
        if tag in ds:
            del ds[tag]
        if isinstance(value, str):
            ds.add_new(tag, "LO", value)
        elif value is not None:
            setattr(ds, key, value)
    ds.save_as(path)
    return path.parent


for entry in ("load", "info"):
    @case(f"dicom: a slice without ImagePositionPatient ({entry})", "message",
          raises=ReaderError, match=r"ct: im1\.dcm: no ImagePositionPatient; volplot needs it")
    def _(tmp, entry=entry):
        return call(entry, _edit(_series(tmp) / "im1.dcm", ImagePositionPatient=None))

    @case(f"dicom: a two-number ImagePositionPatient ({entry})", "raw-exception",
          raises=ReaderError, match=r"ct: im0\.dcm: ImagePositionPatient is \[1\.0, 2\.0\], "
                                    r"not 3 numbers; the file is damaged")
    def _(tmp, entry=entry):
        folder = _series(tmp)
        with pydicom.config.disable_value_validation():
            return call(entry, _edit(folder / "im0.dcm", ImagePositionPatient=[1.0, 2.0]))

    @case(f"dicom: an image slice without Rows ({entry})", "wrong-data", raises=ReaderError,
          match=r"im1\.dcm: an image slice in .*ct without Rows \(its height\); the volume "
                r"would silently lose this slice")
    def _(tmp, entry=entry):
        return call(entry, _edit(_series(tmp, a=np.zeros((4, 3, 3), np.uint16)) / "im1.dcm",
                                 Rows=None))


@case("dicom: text in ImagePositionPatient", "corrupt", raises=ReaderError,
      match=r"ct: im1\.dcm: ImagePositionPatient is \['a', 'b', 'c'\], not 3 numbers")
def _(tmp):
    return call("load", _edit(_series(tmp) / "im1.dcm", ImagePositionPatient="a\\b\\c"))


@case("dicom: an all-zero ImageOrientationPatient", "corrupt", raises=ReaderError,
      match=r"ct: ImageOrientationPatient \[0\.0, 0\.0, 0\.0, 0\.0, 0\.0, 0\.0\] \(im0\.dcm\) "
            r"is not two perpendicular unit vectors")
def _(tmp):
    return call("load", _series(tmp, ImageOrientationPatient=[0] * 6))


@case("dicom: a single-number PixelSpacing", "corrupt", raises=ReaderError,
      match=r"ct: im0\.dcm: PixelSpacing is '0\.5', not 2 numbers")
def _(tmp):
    return call("load", _series(tmp, PixelSpacing="0.5"))


@case("dicom: text in RescaleSlope", "corrupt", raises=ReaderError,
      match=r"ct: im0\.dcm: RescaleSlope is 'steep', not a number; the file is damaged")
def _(tmp):
    return call("load", _edit(_series(tmp) / "im0.dcm", RescaleSlope="steep"))


@case("dicom: text in NumberOfFrames", "raw-exception", raises=ReaderError,
      match=r"mf\.dcm: NumberOfFrames 'many' is not a whole number; the file is damaged")
def _(tmp):
    path = _series(tmp) / "im0.dcm"
    _edit(path, NumberOfFrames="many")
    return call("load", path.rename(tmp / "mf.dcm"))


@case("dicom: Rows and Columns claiming 1.7e11 voxels", "huge", peak_mib=32,
      raises=ReaderError, match=r"ct has 65535×65535×40 = 1\.72e\+11 voxels .*more than the "
                                r"budget")
def _(tmp):
    return call("load", _series(tmp, a=np.zeros((1, 1, 40), np.uint16), Rows=65535,
                                Columns=65535))


@case("dicom: Rows claiming more pixels than the data hold", "corrupt", raises=ReaderError,
      match=r"ct: not a readable DICOM file .*number of bytes of pixel data is less than "
            r"expected")
def _(tmp):
    return call("load", _series(tmp, Rows=30))


@case("dicom: a damaged .dcm slice in a series", "wrong-data", raises=ReaderError,
      match=r"im2\.dcm: a damaged DICOM file in .*ct .*the volume would silently lose this "
            r"slice")
def _(tmp):
    folder = _series(tmp)
    (folder / "im2.dcm").write_bytes(np.random.default_rng(7).bytes(400))
    return call("info", folder)


@case("dicom: a missing slice", "wrong-data", raises=ReaderError,
      match=r"ct: 1 missing slice\(s\) between im1\.dcm \(at 5\.0000 mm\) and im2\.dcm")
def _(tmp):
    return call("load", _series(tmp, a=np.zeros((4, 3, 4), np.uint16), zs=[3, 5, 9, 11]))


@case("dicom: two slices at one position", "wrong-data", raises=ReaderError,
      match=r"ct: im1\.dcm and im2\.dcm lie at the same position 5\.0000 mm")
def _(tmp):
    return call("load", _series(tmp, a=np.zeros((4, 3, 3), np.uint16), zs=[3, 5, 5]))


@case("dicom: one 2-D slice", "wrong-data", raises=ReaderError,
      match=r"im0\.dcm: a volume needs 3-D data, this file holds one 2-D slice of shape "
            r"\(3, 4\); pass the folder of its series")
def _(tmp):
    return call("load", _series(tmp) / "im0.dcm")


@case("dicom: a slice this user may not read", "message", root=True, raises=ReaderError,
      match=r"im1: permission denied: this user may not read this file in ct")
def _(tmp):
    folder = _series(tmp, names=["im0", "im1"])  # no .dcm suffix: the preamble is read
    os.chmod(folder / "im1", 0)
    for f in (tmp, folder):
        f.chmod(0o755)
    return lambda: as_user(call("load", "ct"), tmp)


@case("dicom: rescaled, anisotropic, files named out of order", "accepted",
      check=exact(A.astype(np.float32) * 2 - 5, spacing=(0.25, 0.5, 2), origin=(1, 2, 3)))
def _(tmp):
    return call("load", _series(tmp, names=["b.dcm", "a.dcm"], RescaleSlope=2,
                                RescaleIntercept=-5))


@case("dicom: slices stored from head to foot", "accepted",
      check=exact(A[:, :, ::-1], spacing=(0.25, 0.5, 2), origin=(1, 2, 3)))
def _(tmp):
    return call("load", _series(tmp, zs=[5.0, 3.0]))


@case("dicom: info of a series", "accepted",
      check=described((4, 3, 2), dtype="uint16", spacing=(0.25, 0.5, 2.0),
                      origin=(1.0, 2.0, 3.0), units="mm", slices=2))
def _(tmp):
    return call("info", _series(tmp))
