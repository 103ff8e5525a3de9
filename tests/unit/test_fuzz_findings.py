"""Inputs the fuzzers (tests/fuzz) found, rebuilt by small generators: each is now a
ReaderError that names the file and the problem."""

import contextlib
import multiprocessing
import shutil
import signal
import struct
from concurrent.futures import ProcessPoolExecutor

import h5py
import numpy as np
import pydicom
import pytest
import pyvista as pv
import tifffile
from pydicom.dataset import FileDataset, FileMetaDataset
from pydicom.uid import CTImageStorage, ExplicitVRLittleEndian, generate_uid

from volplot import Volume
from volplot.errors import ReaderError
from volplot.readers import info, load


@contextlib.contextmanager
def within(seconds: int):
    """Fail instead of hanging the suite."""
    def stop(*_):
        raise TimeoutError(f"still reading after {seconds} s")

    old = signal.signal(signal.SIGALRM, stop)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)


def in_child(read, path):
    """``read(path)`` in a forked process: a native abort fails this test, not the suite."""
    with ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("fork")) as pool:
        return pool.submit(read, path).result()


@pytest.mark.parametrize("dtype", [", ", "@, "])
def test_raw_dtype_numpy_cannot_parse(tmp_path, dtype):
    # np.dtype raises SyntaxError for ", " and ValueError for "@, ", not TypeError
    (tmp_path / "v.raw").write_bytes(bytes(24))
    with pytest.raises(ReaderError, match=rf"v\.raw: dtype '{dtype}' is not a numpy type"):
        load(tmp_path / "v.raw", shape=(4, 3, 2), dtype=dtype, order="zyx")


def test_hdf5_dataset_name_not_utf8(tmp_path):
    with h5py.File(tmp_path / "a.h5", "w") as f:
        f.create_dataset(b"vol\xff", data=np.zeros((2, 3, 4), np.float32))
    for read in (load, info):
        with pytest.raises(ReaderError, match=r"a\.h5: the dataset name b'vol\\xff' is not UTF-8"):
            read(tmp_path / "a.h5")


def test_dicom_element_pydicom_cannot_decode(tmp_path):
    # pydicom decodes elements on first use: Rows with an unknown VR failed after reading
    meta = FileMetaDataset()
    meta.MediaStorageSOPClassUID, meta.TransferSyntaxUID = CTImageStorage, ExplicitVRLittleEndian
    meta.MediaStorageSOPInstanceUID = generate_uid()
    ds = FileDataset("a.dcm", {}, file_meta=meta, preamble=b"\0" * 128)
    ds.SOPClassUID, ds.Modality, ds.Rows, ds.Columns = CTImageStorage, "CT", 2, 3
    ds.BitsAllocated, ds.PixelData = 8, bytes(6)
    pydicom.dcmwrite(tmp_path / "a.dcm", ds, enforce_file_format=True)
    good = (tmp_path / "a.dcm").read_bytes()
    (tmp_path / "a.dcm").write_bytes(good.replace(b"\x28\x00\x10\x00US", b"\x28\x00\x10\x00FS"))
    for read in (load, info):
        with pytest.raises(ReaderError, match=r"a\.dcm: not a readable DICOM.*'FS' in tag "
                                              r"\(0028,0010\)"):
            read(tmp_path / "a.dcm")
    (tmp_path / "ct").mkdir()  # in a series folder: a damaged slice, never skipped
    shutil.copy(tmp_path / "a.dcm", tmp_path / "ct" / "a.dcm")
    with pytest.raises(ReaderError, match=r"a\.dcm: a damaged DICOM file in .*ct"):
        load(tmp_path / "ct")


def test_vtk_array_name_not_utf8(tmp_path):
    image = pv.ImageData(dimensions=(4, 3, 2))
    image.point_data["density"] = np.arange(24, dtype=np.float32)
    image.save(tmp_path / "a.vtk", binary=False)
    text = (tmp_path / "a.vtk").read_bytes()
    (tmp_path / "a.vtk").write_bytes(text.replace(b"SCALARS density", b"SCALARS dens\xffity"))
    for read in (load, info):
        with pytest.raises(ReaderError, match=r"a\.vtk: the array name b'dens\\xffity' is not "
                                              "UTF-8"):
            read(tmp_path / "a.vtk")


def looping_tiff(path):
    """Two pages that differ (tifffile walks them one by one), the last one's next-page
    offset pointing to itself."""
    with tifffile.TiffWriter(path) as tif:
        tif.write(np.zeros((3, 4), np.uint16), metadata=None)
        tif.write(np.zeros((5, 6), np.uint8), metadata=None)
    with tifffile.TiffFile(path) as tif:
        page = tif.pages[1]
        at = page.offset + 2 + 12 * len(page.tags)
    with open(path, "r+b") as f:
        f.seek(at)
        f.write(struct.pack("<I", page.offset))
    return path


def test_tiff_page_chain_loop(tmp_path):
    looping_tiff(tmp_path / "a.tif")
    for read in (load, info):
        with within(30), pytest.raises(ReaderError, match=r"a\.tif is damaged: its chain of "
                                                          "pages loops back to the page at byte"):
            read(tmp_path / "a.tif")
    (tmp_path / "slices").mkdir()
    tifffile.imwrite(tmp_path / "slices" / "s0.tif", np.zeros((3, 4), np.uint16))
    looping_tiff(tmp_path / "slices" / "s1.tif")
    with within(30), pytest.raises(ReaderError, match=r"s1\.tif is damaged: its chain"):
        load(tmp_path / "slices")


#: A damaged 509-byte TIFF (the fuzzer's, seed 1): three pages, a broken tag table.
#: tifffile 2026.3.3's ``series`` stepped past its last page for ever unless the pages were
#: indexed first.
UNINDEXED_SERIES = (
    "SUkqAAgAAAAOAAABBAABAAAABAAAAAEBBAABAAAAAwAAAAIBAwABAAAAEAAAAAABAAAABAAAAAEBBAABAAAA"
    "AwAAAAIBAwABAAAAEAAAAAMBAwABAAAAAQAAAAYBAwABAAAAAQAAAA4BAgBrAAAAtgAAABEBBAABAAAAgAEA"
    "ABUBAwABAAABAAAAAAABsAABAAAAAwAAABcBBAABAAAAGAAAABoBBQABAAAAYAEAABsBBQABAAAAaAEAACgB"
    "AwABAAAAAf8B1mNrPXRydWUKbW9kZT1ncmF5c2NhbGUKbG9vcD1mYWxzZQpzcGFjaW5nPTEuMQp1bml0PW1p"
    "Y3IDAAAAAgAAAAwAAAEEAAEAAAAEAAAAAQEEAAEAAAADAAAAAgEDAAEAAAAQAAAAAwEDAAEAAAABAAAABgED"
    "AAEAkZGRkZGRkZGRkZGRkZGRkQABAAAAdgIAABsoAQMAAQAAAAEAAAAsAwAAAgAAAAEAAAADAAAAAgAAAAwA"
    "AAEEAAEAAAAEAAAAAQEEAAEAAAADAAAAAgEDAAEAAAAQAAAAAwEDAAEAAAABAAAABgEDAAEAAAABAAAAEQEE"
    "AAEAAADIAQAAAAAAGgEFAAEAAAB2AgAAGwEFAAEAAAB+AgAAKAEDAAEAAAABAAA7AAAAAAIAAAABAAAAAwAA"
    "AAIAAAA="
)


def test_tiff_series_of_unindexed_pages(tmp_path):
    import base64

    path = tmp_path / "x.tif"
    path.write_bytes(base64.b64decode("".join(UNINDEXED_SERIES)))
    for read in (load, info):
        with within(30), pytest.raises(ReaderError, match=r"x\.tif: a volume needs 3-D data"):
            read(path)


def vdb_file(path, old: bytes, new: bytes):
    """A volplot .vdb with ``old`` replaced by ``new`` (same length: offsets stay valid)."""
    Volume.from_array(np.ones((4, 3, 2), np.float32), units="mm").write_vdb(path)
    data = path.read_bytes()
    assert data.count(old) == 1 and len(old) == len(new)
    path.write_bytes(data.replace(old, new))
    return path


def test_vdb_metadata_not_utf8(tmp_path):
    # OpenVDB's nanobind module aborted the process converting this text
    vdb_file(tmp_path / "a.vdb", b'"units": "mm"', b'"units": "m\xff"')
    for read in (load, info):
        with pytest.raises(ReaderError, match=r"a\.vdb is damaged: 'volplot' in the metadata "
                                              r"of grid 'density' .* is not UTF-8 text"):
            in_child(read, tmp_path / "a.vdb")


def test_vdb_transform_name_longer_than_its_grid(tmp_path):
    # OpenVDB allocated (and filled) the 2 GiB this length claims
    name = b"UniformScaleMap"
    vdb_file(tmp_path / "a.vdb", struct.pack("<I", len(name)) + name,
             struct.pack("<I", 2**31) + name)
    for read in (load, info):
        with pytest.raises(ReaderError, match=r"a\.vdb is damaged: 2147483648 bytes claimed at "
                                              "byte .* run past the end of their grid"):
            in_child(read, tmp_path / "a.vdb")


def test_vdb_metadata_size_not_its_type(tmp_path):
    # OpenVDB reads a vec2i's 8 bytes of the 12 given, and what follows is misread
    vdb_file(tmp_path / "a.vdb", b"file_bbox_max\x05\x00\x00\x00vec3i",
             b"file_bbox_max\x05\x00\x00\x00vec2i")
    for read in (load, info):
        with pytest.raises(ReaderError, match=r"a\.vdb is damaged: 'file_bbox_max' in the "
                                              "metadata of grid 'density' is a vec2i of 12 bytes"):
            in_child(read, tmp_path / "a.vdb")


def test_vdb_bounding_box_of_unknown_type(tmp_path):
    # OpenVDB gives metadata of a type it does not know as an opaque object
    vdb_file(tmp_path / "a.vdb", b"file_bbox_max\x05\x00\x00\x00vec3i",
             b"file_bbox_max\x05\x00\x00\x00vec6i")
    with pytest.raises(ReaderError, match=r"a\.vdb is damaged: grid 'density' has the bounding "
                                          "box .* not two points"):
        in_child(info, tmp_path / "a.vdb")


def test_vtk_fewer_values_than_points(tmp_path):
    # VTK keeps a short point array when cell data come first (else it drops it)
    image = pv.ImageData(dimensions=(4, 3, 2))
    image.cell_data["cells"] = np.arange(6, dtype=np.float32)
    image.point_data["density"] = np.arange(24, dtype=np.float32)
    image.save(tmp_path / "a.vtk", binary=True)
    data = (tmp_path / "a.vtk").read_bytes()
    (tmp_path / "a.vtk").write_bytes(data.replace(b"POINT_DATA 24", b"POINT_DATA 23"))
    with pytest.raises(ReaderError, match=r"a\.vtk: the point array 'density' holds 23 values, "
                                          "but its grid of 4×3×2 points needs 24"):
        load(tmp_path / "a.vtk", array="density")


@pytest.mark.parametrize("suffix", [".vti", ".vtr"])
def test_vtk_inverted_extent(tmp_path, suffix):
    image = pv.ImageData(dimensions=(4, 3, 2))
    image.point_data["density"] = np.arange(24, dtype=np.float32)
    mesh = image if suffix == ".vti" else image.cast_to_rectilinear_grid()
    mesh.save(tmp_path / f"a{suffix}", binary=False)
    text = (tmp_path / f"a{suffix}").read_text()
    (tmp_path / f"a{suffix}").write_text(text.replace('WholeExtent="0 3', 'WholeExtent="5 3'))
    for read in (load, info):
        with pytest.raises(ReaderError, match=r"its extent \(5, 3, 0, 2, 0, 1\) gives \(-1, 3, 2\) "
                                              "points per axis; the file is damaged"):
            read(tmp_path / f"a{suffix}")
