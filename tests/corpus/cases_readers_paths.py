"""Corpus: paths before any reader runs — missing files, folders named like files and files
named like folders, unknown and empty files of every extension, symbolic link loops,
globs, unreadable files (as another user), special files and non-path arguments."""

import os
import re
import socket

import numpy as np

from corpus import case
from corpus._readers import as_user, call, described, exact, frames
from volplot.errors import ReaderError

A = np.arange(24, dtype=np.float32).reshape(2, 3, 4)


def _npy(path, a=A):
    np.save(path, a)
    return path


for entry in ("load", "info"):
    @case(f"paths: a missing file ({entry})", "message", raises=ReaderError,
          match=r"nope\.nii does not exist; volplot reads .*\.nii\.gz.*folders")
    def _(tmp, entry=entry):
        return call(entry, tmp / "nope.nii")

    @case(f"paths: a folder named like a .nii file ({entry})", "message", raises=ReaderError,
          match=r"scan\.nii is a folder, but its name ends in \.nii like a file's; pass the "
                r"\.nii file itself")
    def _(tmp, entry=entry):
        (tmp / "scan.nii").mkdir()
        return call(entry, tmp / "scan.nii")

    @case(f"paths: an unknown extension ({entry})", "message", raises=ReaderError,
          match=r"cells\.czi: cannot read \.czi; volplot reads \.npy")
    def _(tmp, entry=entry):
        (tmp / "cells.czi").write_bytes(b"ZISRAWFILE" + bytes(100))
        return call(entry, tmp / "cells.czi")

    @case(f"paths: a loop of symbolic links ({entry})", "message", raises=ReaderError,
          match=r"a\.nii is a loop of symbolic links")
    def _(tmp, entry=entry):
        os.symlink(tmp / "b.nii", tmp / "a.nii")
        os.symlink(tmp / "a.nii", tmp / "b.nii")
        return call(entry, tmp / "a.nii")

    @case(f"paths: a glob matching nothing ({entry})", "message", raises=ReaderError,
          match=r"no files match .*frame\*\.npy")
    def _(tmp, entry=entry):
        _npy(tmp / "other.npy")
        return call(entry, str(tmp / "frame*.npy"))

    @case(f"paths: a glob of files with different shapes ({entry})", "wrong-data",
          raises=ReaderError, match=r"f\*\.npy: the files it matches are the frames of one "
                                    r"time series and must share one shape, but .*f1\.npy is "
                                    r"\(2, 3, 4\) and .*f2\.npy is \(2, 3, 5\)")
    def _(tmp, entry=entry):
        _npy(tmp / "f1.npy")
        _npy(tmp / "f2.npy", np.zeros((2, 3, 5), np.float32))
        return call(entry, str(tmp / "f*.npy"))

    @case(f"paths: a file this user may not read ({entry})", "message", root=True,
          raises=ReaderError, match=r"secret\.npy: permission denied: this user may not "
                                    r"read it; change its permissions")
    def _(tmp, entry=entry):
        os.chmod(_npy(tmp / "secret.npy"), 0)
        tmp.chmod(0o755)
        return lambda: as_user(call(entry, "secret.npy"), tmp)


for suffix in (".npy", ".npz", ".raw", ".vdb", ".vti", ".vtk", ".vtr", ".vts", ".vtu", ".nii",
               ".nii.gz", ".dcm", ".tif", ".nrrd", ".nhdr", ".mrc", ".h5"):
    @case(f"paths: an empty {suffix} file", "corrupt", raises=ReaderError,
          match="empty" + re.escape(suffix))
    def _(tmp, suffix=suffix):
        (tmp / f"empty{suffix}").write_bytes(b"")
        return call("load", tmp / f"empty{suffix}")


@case("paths: a .zarr that is a file, not a folder", "message", raises=ReaderError,
      match=r"cells\.zarr is a file, but a \.zarr store is a folder .*pass the store's folder")
def _(tmp):
    (tmp / "cells.zarr").write_bytes(b'{"zarr_format": 2}')
    return call("info", tmp / "cells.zarr")


@case("paths: a symbolic link to a missing file", "message", raises=ReaderError,
      match=r"link\.npy is a symbolic link to .*gone\.npy, which does not exist")
def _(tmp):
    os.symlink(tmp / "gone.npy", tmp / "link.npy")
    return call("load", tmp / "link.npy")


@case("paths: a file used as a folder", "message", raises=ReaderError,
      match=r"a\.npy/b\.npy does not exist")
def _(tmp):
    return call("load", _npy(tmp / "a.npy") / "b.npy")


@case("paths: an empty folder", "message", raises=ReaderError,
      match=r"empty: no DICOM image files in this folder")
def _(tmp):
    (tmp / "empty").mkdir()
    return call("load", tmp / "empty")


@case("paths: a folder above the file this user may not enter", "message", root=True,
      raises=ReaderError, match=r"locked/a\.npy cannot be reached: permission denied on a "
                                r"folder above it")
def _(tmp):
    (tmp / "locked").mkdir(mode=0o700)
    _npy(tmp / "locked" / "a.npy")
    tmp.chmod(0o755)
    return lambda: as_user(call("load", "locked/a.npy"), tmp)


@case("paths: a UNIX socket named like a .nii file", "special-file", raises=ReaderError,
      match=r"sock\.nii is a socket, not a file or folder")
def _(tmp):
    with socket.socket(socket.AF_UNIX) as s:
        s.bind(str(tmp / "sock.nii"))
    return call("info", tmp / "sock.nii")


@case("paths: /dev/null named as a file to load", "special-file", raises=ReaderError,
      match=r"/dev/null is a character device, not a file or folder")
def _(tmp):
    return call("load", "/dev/null")


for label, arg, match in [("None", None, r"None is not a path"),
                          ("a number", 7, r"7 is not a path; pass a file or folder name"),
                          ("an empty string", "", r"the path is empty"),
                          ("a NUL character", "a\0b.npy", r"a path cannot contain a NUL")]:
    @case(f"paths: {label} as the path", "raw-exception", raises=ReaderError, match=match)
    def _(tmp, arg=arg):
        return call("load", arg)


@case("paths: a file name too long for the file system", "raw-exception", raises=ReaderError,
      match=r"a{200}.*\.npy is a name too long for this file system")
def _(tmp):
    return call("info", tmp / ("a" * 300 + ".npy"))


@case("paths: a path given as bytes", "accepted", check=exact(A))
def _(tmp):
    return call("load", os.fsencode(_npy(tmp / "a.npy")))


@case("paths: a glob's frames in natural order (f2 before f10)", "accepted",
      check=frames(A + 2, A + 10))
def _(tmp):
    for t in (10, 2):
        _npy(tmp / f"f{t}.npy", A + t)
    return call("load", str(tmp / "f*.npy"))


def _named_in_order(d, tmp):
    described((2, 3, 4), pattern=str(tmp / "f*.npy"))(d, tmp)
    assert d["files"] == [str(tmp / "f2.npy"), str(tmp / "f10.npy")], d["files"]


@case("paths: info of a glob names every file", "accepted", check=_named_in_order)
def _(tmp):
    for t in (10, 2):
        _npy(tmp / f"f{t}.npy", A + t)
    return call("info", str(tmp / "f*.npy"))
