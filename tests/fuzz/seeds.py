"""Seed inputs of the fuzz targets: small valid files written by each format's own library,
encoded as the targets read them (see targets.py). Generated at run time, never checked in.

    python tests/fuzz/seeds.py TARGET FOLDER   # writes FOLDER/seed-0, FOLDER/seed-1, ...
"""

from __future__ import annotations

import json
import re
import sys
import tempfile
from pathlib import Path

import numpy as np

#: Separates the parts of a zarr input: .zarray, .zattrs, chunk 0.0.0.
ZARR_SEP = b"\n\x00--\x00\n"
SHAPE = (4, 3, 2)  # x, y, z


def cube(dtype=np.float32) -> np.ndarray:
    """A small [x, y, z] array with distinct values."""
    return np.arange(np.prod(SHAPE)).reshape(SHAPE).astype(dtype)


def numpy(tmp: Path) -> list[bytes]:
    np.save(tmp / "a.npy", cube())
    np.save(tmp / "b.npy", np.stack([cube(np.int16)] * 2))  # a time series
    np.savez(tmp / "a.npz", a=cube(np.uint8))
    npy, series = (tmp / "a.npy").read_bytes(), (tmp / "b.npy").read_bytes()
    return [b"\0" + npy, b"\0" + series, b"\1" + (tmp / "a.npz").read_bytes(), b"\2" + npy]


def raw(tmp: Path) -> list[bytes]:
    out = []
    for dtype, order in (("uint8", "zyx"), ("<u2", "xyz"), (">f4", "zyx")):
        a = cube(np.dtype(dtype))
        options = {"shape": list(SHAPE), "dtype": dtype.lstrip("<>"), "order": order,
                   "byte_order": dtype[0] if dtype[0] in "<>" else None, "offset": 0}
        stored = a.transpose(2, 1, 0) if order == "zyx" else a
        out.append(json.dumps(options).encode() + b"\n" + np.ascontiguousarray(stored).tobytes())
    return out


def vdb(tmp: Path) -> list[bytes]:
    from volplot import Volume

    v = Volume.from_array(cube(), spacing=(0.5, 0.7, 1.1), origin=(1, 2, 3), units="mm")
    v.with_field("temperature", cube() * 2).write_vdb(tmp / "a.vdb")
    Volume.from_array(cube(np.int32), labels=True).write_vdb(tmp / "b.vdb")
    return [(tmp / n).read_bytes() for n in ("a.vdb", "b.vdb")]


def vtk(tmp: Path) -> list[bytes]:
    import pyvista as pv

    image = pv.ImageData(dimensions=SHAPE, spacing=(0.5, 0.7, 1.1), origin=(1, 2, 3))
    image.point_data["density"] = cube().ravel(order="F")
    image.cell_data["cells"] = np.arange(image.n_cells, dtype=np.float32)
    rect = pv.RectilinearGrid(np.array([0, 1, 3, 4.0]), np.arange(3.0), np.arange(2.0))
    rect.point_data["density"] = cube().ravel(order="F")
    mesh = image.cast_to_structured_grid()
    files = [(0, "a.vti", image, True), (0, "b.vti", image, False), (1, "a.vtk", image, True),
             (1, "b.vtk", image, False), (2, "a.vtr", rect, False), (3, "a.vts", mesh, False),
             (4, "a.vtu", mesh.cast_to_unstructured_grid(), False)]
    out = []
    for variant, name, data, binary in files:
        data.save(tmp / name, binary=binary)
        out.append(bytes([variant]) + (tmp / name).read_bytes())
    return out


def nifti(tmp: Path) -> list[bytes]:
    import gzip

    import nibabel as nib

    affine = np.diag([0.5, -0.7, 1.1, 1.0])
    affine[:3, 3] = (1, 2, 3)
    one = nib.Nifti1Image(cube(np.int16), affine)
    one.header.set_xyzt_units("mm")
    one.header["scl_slope"], one.header["scl_inter"] = 2.0, 1.0
    nib.save(one, tmp / "a.nii")
    nib.save(nib.Nifti2Image(np.stack([cube()] * 2, axis=-1), np.eye(4)), tmp / "b.nii")
    a, b = (tmp / "a.nii").read_bytes(), (tmp / "b.nii").read_bytes()
    return [b"\0" + a, b"\0" + b, b"\1" + a, b"\2" + gzip.compress(a, mtime=0)]


def dicom(tmp: Path) -> list[bytes]:
    """One enhanced multi-frame CT file (a single .dcm must be multi-frame)."""
    from pydicom.dataset import Dataset, FileDataset, FileMetaDataset
    from pydicom.sequence import Sequence
    from pydicom.uid import CTImageStorage, ExplicitVRLittleEndian, generate_uid

    def item(**elements):
        ds = Dataset()
        for key, value in elements.items():
            setattr(ds, key, value)
        return ds

    meta = FileMetaDataset()
    meta.MediaStorageSOPClassUID, meta.TransferSyntaxUID = CTImageStorage, ExplicitVRLittleEndian
    meta.MediaStorageSOPInstanceUID = generate_uid()
    ds = FileDataset("a.dcm", {}, file_meta=meta, preamble=b"\0" * 128)
    ds.SOPClassUID, ds.Modality, ds.SeriesInstanceUID = CTImageStorage, "CT", generate_uid()
    frames = np.ascontiguousarray(cube(np.uint16).transpose(2, 1, 0))  # [z, y, x]
    ds.NumberOfFrames, ds.Rows, ds.Columns = frames.shape
    ds.SamplesPerPixel, ds.PhotometricInterpretation = 1, "MONOCHROME2"
    ds.BitsAllocated, ds.BitsStored, ds.HighBit, ds.PixelRepresentation = 16, 16, 15, 0
    ds.SharedFunctionalGroupsSequence = Sequence([item(
        PlaneOrientationSequence=Sequence([item(ImageOrientationPatient=[1, 0, 0, 0, 1, 0])]),
        PixelMeasuresSequence=Sequence([item(PixelSpacing=[0.7, 0.5])]),
        PixelValueTransformationSequence=Sequence([item(RescaleSlope=1, RescaleIntercept=-1024)]),
    )])
    ds.PerFrameFunctionalGroupsSequence = Sequence([item(PlanePositionSequence=Sequence(
        [item(ImagePositionPatient=[1.0, 2.0, 3.0 + 1.1 * k])])) for k in range(len(frames))])
    ds.PixelData = frames.tobytes()
    ds.save_as(tmp / "a.dcm", enforce_file_format=True)
    return [(tmp / "a.dcm").read_bytes()]


def tiff(tmp: Path) -> list[bytes]:
    import tifffile

    zyx = np.ascontiguousarray(cube(np.uint16).transpose(2, 1, 0))
    gray = {"photometric": "minisblack"}  # not RGBA (4 samples in the last axis)
    tifffile.imwrite(tmp / "a.tif", zyx, **gray)
    tifffile.imwrite(tmp / "b.tif", np.stack([zyx] * 2), imagej=True, resolution=(2.0, 1.5),
                     metadata={"spacing": 1.1, "unit": "micron", "axes": "TZYX"}, **gray)
    tifffile.imwrite(tmp / "c.tif", zyx, metadata={"axes": "ZYX", "PhysicalSizeX": 0.5,
                                                   "PhysicalSizeZ": 1.1}, ome=True, **gray)
    return [(tmp / n).read_bytes() for n in ("a.tif", "b.tif", "c.tif")]


def nrrd(tmp: Path) -> list[bytes]:
    import nrrd as pynrrd

    directions = np.diag([0.5, -0.7, 1.1])
    headers = [
        {"encoding": "raw", "space": "left-posterior-superior", "space directions": directions,
         "space origin": [1.0, 2.0, 3.0], "space units": ["mm"] * 3},
        {"encoding": "ascii", "spacings": [0.5, 0.7, 1.1]},
        {"encoding": "gzip", "space directions": np.vstack([directions, [np.nan] * 3]),
         "kinds": ["space"] * 3 + ["list"]},
    ]
    out = []
    for k, header in enumerate(headers):
        data = np.stack([cube()] * 2, axis=-1) if k == 2 else cube(np.int16)
        pynrrd.write(str(tmp / f"{k}.nrrd"), data, header, index_order="F")
        out.append((tmp / f"{k}.nrrd").read_bytes())
    return out


def mrc(tmp: Path) -> list[bytes]:
    import mrcfile

    with mrcfile.new(str(tmp / "a.mrc")) as m:
        m.set_data(np.ascontiguousarray(cube().transpose(2, 1, 0)))
        m.voxel_size, m.header.origin = (0.5, 0.7, 1.1), (1, 2, 3)
    with mrcfile.new(str(tmp / "b.mrc")) as m:
        m.set_data(np.ascontiguousarray(cube(np.int16).transpose(0, 2, 1)))
        m.header.mapc, m.header.mapr, m.header.maps = 2, 3, 1
        m.header.nxstart, m.header.nystart, m.header.nzstart = 10, 20, 30
        m.voxel_size = 0.5
    with mrcfile.new(str(tmp / "c.mrc")) as m:
        m.set_data(np.stack([cube(np.uint8).transpose(2, 1, 0)] * 2))  # a volume stack
        m.voxel_size = 1.0
    return [(tmp / n).read_bytes() for n in ("a.mrc", "b.mrc", "c.mrc")]


def hdf5(tmp: Path) -> list[bytes]:
    import h5py

    with h5py.File(tmp / "a.h5", "w") as f:
        ds = f.create_dataset("group/volume", data=cube().transpose(2, 1, 0))
        ds.attrs["element_size_um"] = [1.1, 0.7, 0.5]
    with h5py.File(tmp / "b.h5", "w") as f:
        ds = f.create_dataset("series", data=np.stack([cube(np.uint8)] * 2), chunks=(1, 2, 3, 2),
                              compression="gzip")
        ds.attrs["spacing"], ds.attrs["origin"], ds.attrs["units"] = [1, 2, 3], [0, 1, 2], "mm"
    return [(tmp / n).read_bytes() for n in ("a.h5", "b.h5")]


def zarr(tmp: Path) -> list[bytes]:
    """Parts of the folder targets.zarr writes: the array's .zarray, the .zattrs of both the
    root group and the array, and its one chunk."""
    import zarr as zarr_

    out = []
    ome = {"multiscales": [{"version": "0.4", "axes": [
        {"name": c, "type": "space", "unit": "micrometer"} for c in "zyx"],
        "datasets": [{"path": "0", "coordinateTransformations": [
            {"type": "scale", "scale": [1.1, 0.7, 0.5]},
            {"type": "translation", "translation": [3.0, 2.0, 1.0]}]}]}]}
    plain = {"spacing": [1.1, 0.7, 0.5], "origin": [3, 2, 1], "units": "um"}
    for k, (attrs, compressor) in enumerate(((plain, None), (ome, None), (plain, "default"))):
        store = tmp / f"{k}.zarr"
        kw = {} if compressor else {"compressor": None}
        arr = zarr_.open(str(store / "0"), mode="w", shape=SHAPE[::-1], chunks=SHAPE[::-1],
                         dtype="<u2", **kw)
        arr[:] = cube(np.uint16).transpose(2, 1, 0)
        arr.attrs.update(attrs)
        out.append(ZARR_SEP.join((store / "0" / name).read_bytes()
                                 for name in (".zarray", ".zattrs", "0.0.0")))
    return out


def expression(tmp: Path) -> list[bytes]:
    texts = ["x**2 + y**2 + z**2 - x**4 - y**4 - z**4", "where(x > 0, sqrt(x), 0) * cos(pi*y)",
             "clip(hypot(x, y) - 0.5*z, 0, 1) + ((x < y) & ~(z >= 0.2))", "arctan2(y, x) % 1.5",
             "maximum(exp(-3*(x*x+y*y)), log10(abs(z) + 1e-3)) / 2 - sign(x)**3"]
    return [t.encode() for t in texts]


TARGETS = {f.__name__: f for f in (numpy, raw, vdb, vtk, nifti, dicom, tiff, nrrd, mrc, hdf5,
                                   zarr, expression)}


#: What the formats' writers vary from run to run (UUIDs, DICOM UIDs, dates, VTK's array
#: names from memory addresses), replaced byte for byte so that every machine's seeds, and
#: with ``tools/fuzz.py --seed`` its fuzzing inputs, are the same.
_VARYING = (
    (re.compile(rb"[0-9A-Fa-f]{8}-[0-9A-Fa-f]{4}-[0-9A-Fa-f]{4}-[0-9A-Fa-f]{4}-[0-9A-Fa-f]{12}"),
     lambda m: re.sub(rb"[0-9A-Fa-f]", b"0", m[0])),
    (re.compile(rb"(1\.2\.826\.0\.1\.3680043\.8\.498\.)([0-9.]+)"),  # pydicom's UIDs
     lambda m: m[1] + re.sub(rb"[0-9]", b"1", m[2])),
    (re.compile(rb"\d{4}-\d{2}-\d{2} \d{2}:\d{2}:\d{2}"), lambda m: b"2000-01-01 00:00:00"),
    (re.compile(rb"(Name=\"Array )0x[0-9a-f]+"), lambda m: m[1] + b"0x" + b"0" * (
        len(m[0]) - len(m[1]) - 2)),
)


def fixed(seed: bytes) -> bytes:
    """``seed`` with what varies between runs made constant (same length, same offsets)."""
    for pattern, replace in _VARYING:
        seed = pattern.sub(replace, seed)
    return seed


def write(target: str, folder) -> int:
    """Write the seeds of ``target`` into ``folder``; how many."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="volplot-seeds-") as tmp:
        seeds = [fixed(s) for s in TARGETS[target](Path(tmp))]
    for k, seed in enumerate(seeds):
        (folder / f"seed-{k}").write_bytes(seed)
    return len(seeds)


if __name__ == "__main__":
    print(write(sys.argv[1], sys.argv[2]), "seeds")
