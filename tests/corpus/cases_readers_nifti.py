"""Corpus: NIfTI-1/2 (``.nii``, ``.nii.gz``) — truncated, foreign, negative and huge
headers, gzip trouble, images that are not volumes, and scaled, big-endian, flipped, NIfTI-2
and 4-D images read exactly."""

import gzip

import nibabel as nib
import numpy as np

from corpus import case, holds
from corpus._readers import call, exact, frames, patched
from volplot.errors import ReaderError

A = np.arange(24, dtype=np.float32).reshape(2, 3, 4)  # [x, y, z]
AFFINE = np.array([[0.5, 0, 0, 1], [0, 2, 0, 2], [0, 0, 3, 3], [0, 0, 0, 1.0]])


def _nii(tmp, name="v.nii", a=A, affine=AFFINE, image=nib.Nifti1Image, scale=None):
    img = image(a, affine)
    if scale is not None:
        img.header.set_slope_inter(*scale)
    nib.save(img, tmp / name)
    return tmp / name


def _huge_header() -> bytes:
    header = nib.Nifti1Header()
    header.set_data_shape((32767,) * 3)
    header.set_data_dtype(np.uint8)
    return header.binaryblock + b"\0" * 4 + b"\1" * 64  # 64 bytes of data


for entry in ("load", "info"):
    @case(f"nifti: a .nii cut short in its data ({entry})", "corrupt", raises=ReaderError,
          match=r"v\.nii is truncated: its header needs 448 bytes, the file has 392")
    def _(tmp, entry=entry):
        path = _nii(tmp)
        path.write_bytes(path.read_bytes()[:352 + 40])
        return call(entry, path)

    @case(f"nifti: a header with a negative size ({entry})", "corrupt", raises=ReaderError,
          match=r"v\.nii: .*-3")
    def _(tmp, entry=entry):
        path = _nii(tmp)
        dims = np.array([3, 2, -3, 4, 1, 1, 1, 1], "<i2").tobytes()
        path.write_bytes(patched(path.read_bytes(), 40, dims))
        return call(entry, path)


@case("nifti: random bytes named .nii", "corrupt", raises=ReaderError,
      match=r"noise\.nii: not a readable NIfTI file .*Cannot work out file type")
def _(tmp):
    (tmp / "noise.nii").write_bytes(np.random.default_rng(10).bytes(400))
    return call("load", tmp / "noise.nii")


@case("nifti: an unknown datatype code", "corrupt", raises=ReaderError,
      match=r"v\.nii: not a readable NIfTI file .*data code 999 not recognized")
def _(tmp):
    path = _nii(tmp)
    path.write_bytes(patched(path.read_bytes(), 70, np.array([999], "<i2").tobytes()))
    return call("load", path)


@case("nifti: a .nii.gz cut short", "corrupt", raises=ReaderError,
      match=r"v\.nii\.gz: not a readable NIfTI file")
def _(tmp):
    path = _nii(tmp, "v.nii.gz")
    path.write_bytes(path.read_bytes()[:100])
    return call("load", path)


@case("nifti: an uncompressed file named .nii.gz", "message", raises=ReaderError,
      match=r"v\.nii\.gz: not a readable NIfTI file .*is not a gzip file")
def _(tmp):
    return call("load", _nii(tmp).rename(tmp / "v.nii.gz"))


@case("nifti: an MRC map named .nii", "wrong-data", raises=ReaderError,
      match=r"map\.nii: not a readable NIfTI file .*\(its content looks like an MRC file: "
            r"rename it to end in \.mrc")
def _(tmp):
    import mrcfile

    with mrcfile.new(tmp / "map.mrc") as m:
        m.set_data(A)
    return call("load", (tmp / "map.mrc").rename(tmp / "map.nii"))


@case("nifti: a .nii header claiming 32767³ voxels", "huge", peak_mib=32, raises=ReaderError,
      match=r"huge\.nii: .*more than the budget")
def _(tmp):
    (tmp / "huge.nii").write_bytes(_huge_header())
    return call("load", tmp / "huge.nii")


@case("nifti: a .nii.gz header claiming 32767³ voxels", "huge", peak_mib=32,
      raises=ReaderError, match=r"huge\.nii\.gz: .*more than the budget")
def _(tmp):
    (tmp / "huge.nii.gz").write_bytes(gzip.compress(_huge_header()))
    return call("load", tmp / "huge.nii.gz")


@case("nifti: a NaN-filled image", "wrong-data", raises=ReaderError,
      match=r"v\.nii: 24 of 24 values are NaN or Inf")
def _(tmp):
    return call("load", _nii(tmp, a=np.full((2, 3, 4), np.nan, np.float32)))


@case("nifti: a 2-D image", "wrong-data", raises=ReaderError,
      match=r"v\.nii: a volume needs 3-D data, this file holds shape \(3, 4\)")
def _(tmp):
    return call("info", _nii(tmp, a=np.ones((3, 4), np.float32)))


@case("nifti: a 5-D image", "wrong-data", raises=ReaderError,
      match=r"v\.nii: 5-D image \(2, 2, 2, 2, 2\); volplot reads 3-D volumes and 4-D")
def _(tmp):
    return call("load", _nii(tmp, a=np.ones((2,) * 5, np.float32)))


@case("nifti: uint16 with scl_slope and scl_inter", "accepted",
      check=exact(A * 2 - 5, spacing=(0.5, 2, 3), origin=(1, 2, 3)))
def _(tmp):
    return call("load", _nii(tmp, a=A.astype(np.uint16), scale=(2.0, -5.0)))


@case("nifti: a scaled .nii.gz", "accepted", check=exact(A * 2 - 5, spacing=(0.5, 2, 3),
                                                         origin=(1, 2, 3)))
def _(tmp):
    return call("load", _nii(tmp, "v.nii.gz", a=A.astype(np.int16), scale=(2.0, -5.0)))


@case("nifti: a big-endian image", "accepted",
      check=exact(A, spacing=(0.5, 2, 3), origin=(1, 2, 3)))
def _(tmp):
    return call("load", _nii(tmp, a=A.astype(">f4")))


@case("nifti: a NIfTI-2 image", "accepted", check=exact(A, spacing=(0.5, 2, 3),
                                                        origin=(1, 2, 3)))
def _(tmp):
    return call("load", _nii(tmp, image=nib.Nifti2Image))


@case("nifti: a flipped x axis (LAS)", "accepted",
      check=exact(A[::-1], spacing=(0.5, 2, 3), origin=(0.5, 2, 3)))
def _(tmp):
    flipped = np.array([[-0.5, 0, 0, 1], [0, 2, 0, 2], [0, 0, 3, 3], [0, 0, 0, 1]])
    return call("load", _nii(tmp, affine=flipped))  # voxel x = 1 lies at 0.5


@case("nifti: a 4-D time series", "accepted", check=frames(A, A + 1))
def _(tmp):
    return call("load", _nii(tmp, a=np.stack([A, A + 1], axis=-1)))


for entry in ("load", "info"):
    @case(f"nifti: an xyzt_units code NIfTI does not define ({entry})", "accepted",
          check=lambda r, tmp, entry=entry: holds(
              (r.units if entry == "load" else r["units"]) == "", r))
    def _(tmp, entry=entry):
        path = _nii(tmp)
        path.write_bytes(patched(path.read_bytes(), 123, bytes([0xF7])))  # xyzt_units byte
        return call(entry, path)
