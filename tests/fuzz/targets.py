"""The fuzz targets: how each turns one input of bytes into calls of volplot.

File targets write the bytes to one path per suffix in this process's temporary folder and
call ``volplot.readers.info`` and ``volplot.load`` on it. Where a reader reads several
suffixes, the first byte picks the variant (suffix, and how the rest becomes the file). The
raw input is a JSON line of reader options, then the file; the zarr input is the array's
``.zarray``, ``.zattrs`` and chunk ``0.0.0`` joined by ``seeds.ZARR_SEP``; the expression
input is its text.
"""

from __future__ import annotations

import contextlib
import functools
import gzip
import io
import json
import tempfile
import zipfile
from pathlib import Path

from seeds import ZARR_SEP

import volplot
from volplot import readers
from volplot.errors import VolplotError
from volplot.expression import compile_expression

WORK = Path(tempfile.mkdtemp(prefix="volplot-fuzz-"))
RAW_OPTIONS = ("shape", "dtype", "byte_order", "order", "offset")


def _write(name: str, payload: bytes) -> Path:
    path = WORK / name
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(payload)
    return path


def _read(path, **options) -> None:
    """info and load, each on its own: a VolplotError of one does not skip the other."""
    for call in (readers.info, volplot.load):
        with contextlib.suppress(VolplotError):
            call(path, **options)


def _npz(payload: bytes) -> bytes:
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as z:
        z.writestr("a.npy", payload)
    return buf.getvalue()


def files(*variants):
    """A target reading files of ``variants``: (suffix, packing of the bytes or None)."""
    def feed(data: bytes) -> None:
        if len(variants) > 1:
            if not data:
                return
            (suffix, pack), data = variants[data[0] % len(variants)], data[1:]
        else:
            suffix, pack = variants[0]
        _read(_write(f"input{suffix}", pack(data) if pack else data))
    return feed


def raw(data: bytes) -> None:
    head, _, body = data.partition(b"\n")
    try:
        options = json.loads(head)
    except ValueError:
        return
    if isinstance(options, dict):
        _read(_write("input.raw", body), **{k: options[k] for k in RAW_OPTIONS if k in options})


def zarr(data: bytes) -> None:
    """A group holding array ``0`` (its attributes also on the group, for OME-Zarr)."""
    zarray, zattrs, chunk = (data.split(ZARR_SEP, 2) + [b"", b""])[:3]
    _write("input.zarr/.zgroup", b'{"zarr_format": 2}')
    _write("input.zarr/.zattrs", zattrs)
    _write("input.zarr/0/.zattrs", zattrs)
    _write("input.zarr/0/.zarray", zarray)
    _read(_write("input.zarr/0/0.0.0", chunk).parent.parent)


def expression(data: bytes) -> None:
    text = data.decode("utf-8", "replace")
    compile_expression(text)
    volplot.Volume.from_expression(text, ((-1, 1),) * 3, (4, 4, 3))


TARGETS = {
    "numpy": files((".npy", None), (".npz", None), (".npz", _npz)),
    "raw": raw,
    "vdb": files((".vdb", None)),
    "vtk": files((".vti", None), (".vtk", None), (".vtr", None), (".vts", None), (".vtu", None)),
    "nifti": files((".nii", None), (".nii.gz", functools.partial(gzip.compress, mtime=0)),
                   (".nii.gz", None)),
    "dicom": files((".dcm", None)),
    "tiff": files((".tif", None)),
    "nrrd": files((".nrrd", None)),
    "mrc": files((".mrc", None)),
    "hdf5": files((".h5", None)),
    "zarr": zarr,
    "expression": expression,
}
