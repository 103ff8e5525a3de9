"""Read the volume files scientists have: ``load(path, **options)`` and ``info(path)``.

One module per file family (see docs/formats.md for the table); each returns Volumes indexed
``[x, y, z]`` with spacing, origin and units from the file's own metadata, and provenance
naming the file and reader. Every reader accepts ``spacing=``, ``origin=``, ``units=``,
``name=``, ``nan=`` and ``labels=`` (which override the file) plus its own options. Reader
libraries are imported on first use, so this package imports without any of them.

A DICOM series folder, a time series of NIfTI files (a list), a file's description:

>>> import volplot.readers as readers
>>> vol = readers.load("ct/")  # doctest: +SKIP
>>> frames = readers.load("frames/*.nii.gz")  # doctest: +SKIP
>>> readers.info("cells.ome.tif")["spacing"]  # doctest: +SKIP
"""

from __future__ import annotations

import glob as _glob
import importlib
import os
from pathlib import Path
from typing import TYPE_CHECKING

from ..errors import ReaderError

if TYPE_CHECKING:
    from ..volume import Volume

_FAMILIES = {
    ".npy": "numpy", ".npz": "numpy", ".raw": "raw", ".bin": "raw", ".vdb": "vdb",
    ".vti": "vtk", ".vtk": "vtk", ".vtr": "vtk", ".vts": "vtk", ".vtu": "vtk",
    ".nii": "nifti", ".nii.gz": "nifti", ".dcm": "dicom", ".tif": "tiff", ".tiff": "tiff",
    ".nrrd": "nrrd", ".nhdr": "nrrd", ".mrc": "mrc", ".map": "mrc", ".ccp4": "mrc",
    ".rec": "mrc", ".h5": "hdf5", ".hdf5": "hdf5", ".zarr": "zarr",
}
#: File name endings :func:`load` reads (folders: DICOM series, TIFF slices, .zarr).
SUFFIXES = tuple(_FAMILIES)
_FOLDERS = "folders: a DICOM series, numbered TIFF slices, a .zarr store"


def load(path, **options) -> Volume | list[Volume]:
    """A Volume, or a list of Volumes (frames in order) for a glob pattern or 4-D (time
    series) data; ``volplot.plot`` and ``as_volume`` take one with ``frame=``.

    Glob matches are sorted naturally (``f2`` before ``f10``) and every frame of every
    file is returned in that order.
    """
    path = _user_path(path)
    if _is_pattern(path):
        return [v for p in _matches(path) for v in _load_one(p, options)]
    path = Path(path)
    vols = _load_one(path, options)
    return vols[0] if len(vols) == 1 else vols


def _load_one(path: Path, options: dict) -> list:
    """One file's Volumes; every error names the file."""
    try:
        return _reader(path).load(path, **options)
    except ReaderError as exc:
        if str(path) in str(exc):
            raise
        raise ReaderError(f"{path}: {exc}") from None


#: The library each reader module needs (beyond numpy and Blender's OpenVDB).
NEEDS = {"vtk": "pyvista", "nifti": "nibabel", "dicom": "pydicom", "tiff": "tifffile",
         "nrrd": "nrrd", "mrc": "mrcfile", "hdf5": "h5py", "zarr": "zarr"}


def readable() -> tuple[tuple[str, ...], dict[str, str]]:
    """(the suffixes this Python can read, {suffix: why not} for the others): a reader
    whose library is not installed cannot read its files."""
    from importlib.util import find_spec

    from ._common import LIBRARIES

    ok, missing = [], {}
    for suffix, module in _FAMILIES.items():
        lib = NEEDS.get(module)
        if lib is None or find_spec(lib) is not None:
            ok.append(suffix)
        else:
            pip, version = LIBRARIES[lib]
            missing[suffix] = f"needs {pip} ({pip}=={version}), which this Python lacks"
    return tuple(ok), missing


def info(path, **options) -> dict:
    """What a file holds (shape [x, y, z], dtype, spacing, origin, units, arrays, value range
    where the header has it) without reading its voxel data."""
    path = _user_path(path)
    if _is_pattern(path):
        files = _matches(path)
        return {**_reader(files[0]).info(files[0], **options), "pattern": str(path),
                "files": [str(f) for f in files]}
    path = Path(path)
    return _reader(path).info(path, **options)


def family(path) -> str:
    """The reader module name for a path (folders by content)."""
    path = Path(path)
    name = path.name.lower()
    if not path.exists():
        raise ReaderError(f"{path} does not exist; volplot reads {', '.join(SUFFIXES)} and "
                          f"{_FOLDERS}")
    kind = _special(path)
    if kind:  # reading a pipe or a device would wait for ever or never end
        raise ReaderError(f"{path} is {kind}, not a file or folder; volplot reads regular "
                          "files and folders (copy the data into a file first)")
    if path.is_dir():
        if name.endswith(".zarr") or any((path / f).exists() for f in (".zgroup", ".zarray")):
            return "zarr"
        if any(p.suffix.lower() in (".tif", ".tiff") for p in path.iterdir()):
            return "tiff"
        return "dicom"
    for suffix in sorted(_FAMILIES, key=len, reverse=True):
        if name.endswith(suffix):
            return _FAMILIES[suffix]
    from ._common import has_dicom_preamble  # (_common needs the Volume class)

    if has_dicom_preamble(path):
        return "dicom"
    raise ReaderError(f"{path}: cannot read {path.suffix or 'files without a suffix'}; "
                      f"volplot reads {', '.join(SUFFIXES)} and {_FOLDERS}")


def _user_path(path):
    """``path`` with a leading ``~`` expanded, as a shell would."""
    text = os.fspath(path)
    return os.path.expanduser(text) if text.startswith("~") else path


def _special(path: Path) -> str | None:
    """What a path that is neither a regular file nor a folder is, or None."""
    import stat

    mode = path.stat().st_mode
    for test, kind in ((stat.S_ISFIFO, "a named pipe"), (stat.S_ISCHR, "a character device"),
                       (stat.S_ISBLK, "a block device"), (stat.S_ISSOCK, "a socket")):
        if test(mode):
            return kind
    return None


def _reader(path):
    return importlib.import_module(f".{family(path)}", __name__)


def _is_pattern(path) -> bool:
    text = os.fspath(path)
    return any(c in text for c in "*?[") and not os.path.exists(text)


def _matches(pattern) -> list[Path]:
    from ._common import natural_sorted

    files = natural_sorted(_glob.glob(os.fspath(pattern)))
    if not files:
        raise ReaderError(f"no files match {pattern}")
    return files




__all__ = ["SUFFIXES", "family", "info", "load", "readable"]
