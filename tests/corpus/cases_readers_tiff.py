"""Corpus: TIFF stacks and slice folders — truncated and damaged files, images that are not
volumes, channels out of range, zero resolutions, mismatched or damaged slices, and
big-endian, ImageJ, OME and naturally ordered slices read exactly."""

import numpy as np
import tifffile

from corpus import case
from corpus._readers import call, described, exact, frames
from volplot.errors import ReaderError

A = np.arange(24, dtype=np.uint16).reshape(2, 3, 4)  # [x, y, z]
ZYX = np.ascontiguousarray(A.transpose(2, 1, 0))


def _tif(tmp, name="v.tif", a=ZYX, **kw):
    path = tmp / name
    tifffile.imwrite(path, a, **({"photometric": "minisblack"} | kw))
    return path


def _slices(tmp, shapes=((3, 4),) * 3):
    folder = tmp / "slices"
    folder.mkdir()
    for k, shape in enumerate(shapes):
        tifffile.imwrite(folder / f"s{k}.tif", np.full(shape, k, np.uint8))
    return folder


for entry in ("load", "info"):
    @case(f"tiff: a TIFF header followed by noise ({entry})", "message", raises=ReaderError,
          match=r"v\.tif: no images in this TIFF file \(its first page cannot be found")
    def _(tmp, entry=entry):
        (tmp / "v.tif").write_bytes(b"II*\0" + np.random.default_rng(6).bytes(500))
        return call(entry, tmp / "v.tif")

    @case(f"tiff: a file cut inside its pixels ({entry})", "wrong-data", raises=ReaderError,
          match=r"v\.tif is truncated")
    def _(tmp, entry=entry):
        path = _tif(tmp, a=np.ones((8, 64, 64), np.uint16))
        path.write_bytes(path.read_bytes()[:40000])
        return call(entry, path)

    @case(f"tiff: a single 2-D image ({entry})", "wrong-data", raises=ReaderError,
          match=r"v\.tif: a volume needs 3-D data, this file holds shape \(3, 4\) \(axes YX\)")
    def _(tmp, entry=entry):
        return call(entry, _tif(tmp, a=np.ones((3, 4), np.uint8)))



def _zero_resolution(tmp):
    return _tif(tmp, a=ZYX.astype(np.float32), imagej=True, resolution=(0, 1),
                metadata={"axes": "ZYX", "spacing": 3.0})


@case("tiff: an ImageJ file with zero resolution", "message", raises=ReaderError,
      match=r"v\.tif: the file gives spacing \[inf, 1\.0, 3\.0\], not three positive numbers; "
            r"pass spacing=")
def _(tmp):
    return call("load", _zero_resolution(tmp))


@case("tiff: an ImageJ file with zero resolution, spacing= given", "accepted",
      check=exact(A, spacing=(1, 1, 1)))
def _(tmp):
    return call("load", _zero_resolution(tmp), spacing=(1, 1, 1))


@case("tiff: a file cut inside its header", "corrupt", raises=ReaderError,
      match=r"v\.tif: not a readable TIFF file")
def _(tmp):
    path = _tif(tmp)
    path.write_bytes(path.read_bytes()[:6])
    return call("load", path)


@case("tiff: a PNG named .tif", "corrupt", raises=ReaderError,
      match=r"v\.tif: not a readable TIFF file .*not a TIFF file")
def _(tmp):
    (tmp / "v.tif").write_bytes(b"\x89PNG\r\n\x1a\n" + bytes(100))
    return call("load", tmp / "v.tif")


@case("tiff: damaged Deflate strips", "corrupt", raises=ReaderError,
      match=r"v\.tif: not a readable TIFF file")
def _(tmp):
    path = _tif(tmp, compression="zlib")
    data = bytearray(path.read_bytes())
    data[16:40] = bytes(24)
    path.write_bytes(bytes(data))
    return call("load", path)


@case("tiff: an RGB stack without channel=", "message", raises=ReaderError,
      match=r"v\.tif has 3 channels \(axis S\); choose one with channel=0\.\.2")
def _(tmp):
    return call("load", _tif(tmp, a=np.ones((4, 3, 5, 3), np.uint8), photometric="rgb"))


@case("tiff: channel= beyond the channels", "raw-exception", raises=ReaderError,
      match=r"v\.tif has 3 channels \(axis S\); choose one with channel=0\.\.2, not channel=9")
def _(tmp):
    return call("load", _tif(tmp, a=np.ones((4, 3, 5, 3), np.uint8), photometric="rgb"),
                channel=9)


@case("tiff: a negative channel=", "parameters", raises=ReaderError,
      match=r"v\.tif has 2 channels \(axis C\); choose one with channel=0\.\.1, not channel=-1")
def _(tmp):
    path = _tif(tmp, a=np.ones((2, 4, 3, 2), np.uint8), ome=True, metadata={"axes": "CZYX"})
    return call("load", path, channel=-1)


@case("tiff: pages of two sizes", "wrong-data", raises=ReaderError,
      match=r"v\.tif holds 2 image series \(0: YX \(3, 4\); 1: YX \(5, 6\)\); choose one with "
            r"series=k")
def _(tmp):
    path = _tif(tmp, a=np.ones((3, 4), np.uint8))
    tifffile.imwrite(path, np.ones((5, 6), np.uint8), append=True)
    return call("load", path)


@case("tiff: a NaN-filled float stack", "wrong-data", raises=ReaderError,
      match=r"v\.tif: 24 of 24 values are NaN or Inf")
def _(tmp):
    return call("load", _tif(tmp, a=np.full((4, 3, 2), np.nan, np.float32)))


@case("tiff: a slice folder with a slice of another size", "wrong-data", raises=ReaderError,
      match=r"s3\.tif: slice of shape \(5, 4\), but s0\.tif has \(3, 4\); every slice must be")
def _(tmp):
    return call("load", _slices(tmp, ((3, 4),) * 3 + ((5, 4),)))


@case("tiff: a slice folder with a damaged slice", "corrupt", raises=ReaderError,
      match=r"s1\.tif: not a readable TIFF file")
def _(tmp):
    folder = _slices(tmp)
    (folder / "s1.tif").write_bytes(b"garbage")
    return call("load", folder)


@case("tiff: a slice folder with a folder named like a slice", "raw-exception",
      raises=ReaderError, match=r"s3\.tif: not a readable TIFF file \(IsADirectoryError")
def _(tmp):
    folder = _slices(tmp)
    (folder / "s3.tif").mkdir()
    return call("load", folder)


@case("tiff: a slice folder with one slice", "message", raises=ReaderError,
      match=r"slices: a slice folder needs at least 2 \.tif files, found 1")
def _(tmp):
    return call("load", _slices(tmp, ((3, 4),)))


@case("tiff: a big-endian stack", "accepted", check=exact(A))
def _(tmp):
    return call("load", _tif(tmp, byteorder=">"))


@case("tiff: ImageJ resolution, spacing and unit", "accepted",
      check=exact(A, spacing=(0.5, 2, 3), units="µm"))
def _(tmp):
    return call("load", _tif(tmp, a=ZYX.astype(np.float32), imagej=True,
                             resolution=(2.0, 0.5), metadata={"axes": "ZYX", "spacing": 3.0,
                                                              "unit": "micron"}))


@case("tiff: OME-TIFF physical sizes (info)", "accepted",
      check=described((2, 3, 4), spacing=(0.5, 2.0, 3.0), units="µm", kind="OME-TIFF"))
def _(tmp):
    return call("info", _tif(tmp, ome=True, metadata={
        "axes": "ZYX", "PhysicalSizeX": 0.5, "PhysicalSizeY": 2.0, "PhysicalSizeZ": 3.0}))


@case("tiff: an OME time series", "accepted", check=frames(A, A + 1))
def _(tmp):
    return call("load", _tif(tmp, a=np.stack([ZYX, ZYX + 1]), ome=True,
                             metadata={"axes": "TZYX"}))


@case("tiff: slices in natural order (s2 before s10)", "accepted",
      check=exact(np.broadcast_to(np.array([1, 2, 10], np.float32), (4, 3, 3))))
def _(tmp):
    folder = tmp / "slices"
    folder.mkdir()
    for k in (10, 1, 2):
        tifffile.imwrite(folder / f"s{k}.tif", np.full((3, 4), k, np.uint8))
    return call("load", folder)


def _claiming(path, width=60000, height=60000):
    """Overwrite the pages' ImageWidth and ImageLength in place: a small compressed file
    whose header claims far more pixels than it holds."""
    with tifffile.TiffFile(path, mode="r+b") as tif:
        for page in tif.pages:
            page.tags["ImageWidth"].overwrite(width)
            page.tags["ImageLength"].overwrite(height)
    return path


@case("tiff: compressed pages claiming 2×60000×60000 pixels", "huge", peak_mib=32,
      raises=ReaderError, match=r"v\.tif: its image series has 2×60000×60000 = 7\.2e\+09 voxels "
                                r".*more than the budget")
def _(tmp):
    return call("load", _claiming(_tif(tmp, a=np.ones((2, 16, 16), np.uint8),
                                       compression="zlib")))


@case("tiff: a slice folder whose slices claim 60000×60000 pixels", "huge", peak_mib=32,
      raises=ReaderError, match=r"slices: its stack has 60000×60000×3 = 1\.08e\+10 voxels")
def _(tmp):
    folder = tmp / "slices"
    folder.mkdir()
    for k in range(3):
        tifffile.imwrite(folder / f"s{k}.tif", np.full((16, 16), k, np.uint8),
                         compression="zlib")
        _claiming(folder / f"s{k}.tif")
    return call("load", folder)
