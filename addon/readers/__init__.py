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

import contextlib
import errno
import glob as _glob
import importlib
import os
from pathlib import Path
from typing import TYPE_CHECKING

from ..errors import ReaderError
from . import isolated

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
    file is returned in that order; they must share one shape.
    """
    path = _user_path(path)
    if _is_pattern(path):
        found = [(p, v) for p in _matches(path) for v in _load_one(p, options)]
        _same_shape(path, [(p, v.shape) for p, v in found])
        return [v for _, v in found]
    path = Path(path)
    vols = _load_one(path, options)
    return vols[0] if len(vols) == 1 else vols


def _load_one(path: Path, options: dict) -> list:
    """One file's Volumes; every error names the file. Readers whose libraries a damaged
    file can hang or crash work in a child process first (readers.isolated)."""
    with _naming(path):
        reader = _reader(path)
        kind = reader.__name__.rsplit(".", 1)[-1]
        if isolated.wanted(kind):
            if "load" in isolated.ISOLATED[kind]:
                return isolated.run(kind, "load", path, options)
            isolated.run(kind, "info", path, options)
        return reader.load(path, **options)


@contextlib.contextmanager
def _naming(path: Path):
    """Re-raise a ReaderError naming ``path`` and, where the content is another format's,
    that format (a file with the wrong extension)."""
    try:
        yield
    except ReaderError as exc:
        text = str(exc) if str(path) in str(exc) else f"{path}: {exc}"
        hint = _wrong_suffix(path)
        if hint is None and text == str(exc):
            raise
        raise ReaderError(text + (hint or "")) from None


def _same_shape(pattern, shapes) -> None:
    """Refuse a glob whose frames differ in shape (not one time series)."""
    (first, shape), *rest = shapes
    for other, other_shape in rest:
        if tuple(other_shape) != tuple(shape):
            raise ReaderError(
                f"{pattern}: the files it matches are the frames of one time series and must "
                f"share one shape, but {first} is {tuple(shape)} and {other} is "
                f"{tuple(other_shape)}; narrow the pattern to one series")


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


def missing_libraries() -> dict[str, list[str]]:
    """{pip name: the suffixes it would read} for the reader libraries this Python lacks."""
    from ._common import LIBRARIES

    out: dict[str, list[str]] = {}
    for suffix in sorted(readable()[1]):
        out.setdefault(LIBRARIES[NEEDS[_FAMILIES[suffix]]][0], []).append(suffix)
    return out


def info(path, **options) -> dict:
    """What a file holds (shape [x, y, z], dtype, spacing, origin, units, arrays, value range
    where the header has it) without reading its voxel data."""
    path = _user_path(path)
    if _is_pattern(path):
        files = _matches(path)
        found = [_info_one(f, options) for f in files]
        _same_shape(path, [(f, d["shape"]) for f, d in zip(files, found)])
        return {**found[0], "pattern": str(path), "files": [str(f) for f in files]}
    return _info_one(Path(path), options)


def _info_one(path: Path, options: dict) -> dict:
    with _naming(path):
        reader = _reader(path)
        kind = reader.__name__.rsplit(".", 1)[-1]
        if isolated.wanted(kind):
            return isolated.run(kind, "info", path, options)
        return reader.info(path, **options)


def family(path) -> str:
    """The reader module name for a path (folders by content)."""
    path = Path(path)
    name = path.name.lower()
    _reachable(path)
    kind = _special(path)
    if kind:  # reading a pipe or a device would wait for ever or never end
        raise ReaderError(f"{path} is {kind}, not a file or folder; volplot reads regular "
                          "files and folders (copy the data into a file first)")
    if not os.access(path, os.R_OK | (os.X_OK if path.is_dir() else 0)):
        raise ReaderError(f"{path}: permission denied: this user may not read it; change its "
                          "permissions (chmod) or read it as its owner")
    suffix = _suffix(name)
    if path.is_dir():
        if name.endswith(".zarr") or any((path / f).exists() for f in (".zgroup", ".zarray")):
            return "zarr"
        if any(p.suffix.lower() in (".tif", ".tiff") for p in path.iterdir()):
            return "tiff"
        if suffix and _FAMILIES[suffix] != "dicom":
            raise ReaderError(f"{path} is a folder, but its name ends in {suffix} like a file's; "
                              f"pass the {suffix} file itself (volplot reads {_FOLDERS})")
        return "dicom"
    if suffix == ".zarr":
        raise ReaderError(f"{path} is a file, but a .zarr store is a folder (with .zarray or "
                          ".zgroup inside); pass the store's folder")
    if suffix:
        return _FAMILIES[suffix]
    from ._common import has_dicom_preamble  # (_common needs the Volume class)

    if has_dicom_preamble(path):
        return "dicom"
    raise ReaderError(f"{path}: cannot read {path.suffix or 'files without a suffix'}; "
                      f"volplot reads {', '.join(SUFFIXES)} and {_FOLDERS}")


def _user_path(path):
    """``path`` with a leading ``~`` expanded, as a shell would; bytes are decoded."""
    if isinstance(path, bytes):
        path = os.fsdecode(path)
    if not isinstance(path, (str, os.PathLike)):
        raise ReaderError(f"{path!r} is not a path; pass a file or folder name (a str or "
                          "pathlib.Path)")
    text = os.fspath(path)
    if not text:
        raise ReaderError("the path is empty; pass the file or folder to read")
    if "\0" in text:
        raise ReaderError(f"{text!r}: a path cannot contain a NUL character")
    return os.path.expanduser(text) if text.startswith("~") else path


def _reachable(path: Path) -> None:
    """Refuse a path that cannot be looked up, saying why (a link loop, a dangling link, no
    permission on a folder above it, a name too long) rather than only "does not exist"."""
    try:
        os.stat(path)
        return
    except OSError as exc:
        err = exc.errno
    if err == errno.ELOOP:
        why = "is a loop of symbolic links (it leads back to itself); point it at the data"
    elif err == errno.ENAMETOOLONG:
        why = "is a name too long for this file system"
    elif os.path.islink(path):
        why = f"is a symbolic link to {os.readlink(path)}, which does not exist"
    elif err == errno.EACCES:
        why = "cannot be reached: permission denied on a folder above it"
    else:
        why = f"does not exist; volplot reads {', '.join(SUFFIXES)} and {_FOLDERS}"
    raise ReaderError(f"{path} {why}")


def _suffix(name: str) -> str | None:
    """The longest volplot suffix ``name`` (lower case) ends in, or None."""
    return next((s for s in sorted(_FAMILIES, key=len, reverse=True) if name.endswith(s)),
                None)


#: How each format's files begin: (offset, bytes, what it is, the suffixes it may have;
#: "" for none, as DICOM files often have).
_MAGIC = ((0, b"\x93NUMPY", "a NumPy .npy file", (".npy",)),
          (0, b"\x89HDF\r\n\x1a\n", "an HDF5 file", (".h5", ".hdf5")),
          (0, b"II*\0", "a TIFF file", (".tif", ".tiff")),
          (0, b"MM\0*", "a TIFF file", (".tif", ".tiff")),
          (0, b"NRRD", "an NRRD file", (".nrrd", ".nhdr")),
          (0, b" BDV", "an OpenVDB file", (".vdb",)),
          (0, b"# vtk DataFile", "a legacy VTK file", (".vtk",)),
          (0, b"<?xml", "an XML file (VTK XML?)", (".vti", ".vtr", ".vts", ".vtu")),
          (344, b"n+1\0", "a NIfTI-1 file", (".nii",)),
          (4, b"n+2\0", "a NIfTI-2 file", (".nii",)),
          (128, b"DICM", "a DICOM file", (".dcm", "")),
          (208, b"MAP ", "an MRC file", (".mrc", ".map", ".ccp4", ".rec")),
          (0, b"\x1f\x8b", "gzip-compressed (a .nii.gz?)", (".nii.gz",)),
          (0, b"PK\x03\x04", "a zip archive (a NumPy .npz?)", (".npz",)))


def _wrong_suffix(path: Path) -> str | None:
    """A hint when the file's first bytes are another format's than its suffix says (the
    readers choose by suffix), else None."""
    if not os.path.isfile(path):
        return None
    try:
        with open(path, "rb") as f:
            head = f.read(512)
    except OSError:
        return None
    for offset, magic, what, suffixes in _MAGIC:
        if head[offset:offset + len(magic)] == magic:
            if (_suffix(path.name.lower()) or "") in suffixes:
                return None
            return f" (its content looks like {what}: rename it to end in " \
                   f"{' or '.join(s for s in suffixes if s)})"
    return None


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
