"""Readers whose libraries a damaged file can hang or crash, run in a child process.

OpenVDB trusts the counts in a grid's tree (a damaged tile count hangs it, a damaged entry
count allocates gigabytes), libhdf5 loops for ever on some damaged string attributes, and
VTK's XML readers crash on a piece extent outside the whole extent; no Python-level bound
can stop C code (docs/robustness.md). So ``readers.load`` and ``readers.info`` read a .vdb
or VTK file in a child Python process, which sends the volumes (pickled as plain data) and
its warnings back, and those of an HDF5 file first read its header there (the voxels are
then read slab by slab here, lazily). The child has a time limit
(``VOLPLOT_READ_SECONDS``, default 60 s plus 30 s per GiB of file) and, on POSIX, a memory
limit (twice the voxel budget's bytes, at least 4 GiB); a child that runs past it, crashes
or runs out of memory is a ``ReaderError`` naming the file, and the process that asked is unharmed.
"""

from __future__ import annotations

import builtins
import os
import pickle
import subprocess
import sys
import warnings
from pathlib import Path

from .. import errors
from ..budget import BYTES_PER_VOXEL, max_voxels

#: Set in the child, so that it reads in-process.
CHILD = "VOLPLOT_READER_CHILD"
#: Reader module → the entry points that run wholly in the child (an HDF5 file's ``load``
#: runs ``info`` there first, then reads its voxels lazily here).
ISOLATED = {"vdb": ("load", "info"), "hdf5": ("info",), "vtk": ("load", "info")}

_CHILD_CODE = """
import importlib, pathlib, pickle, sys, warnings
job = pickle.load(sys.stdin.buffer)
if job["memory"]:
    import resource
    resource.setrlimit(resource.RLIMIT_AS, (job["memory"], job["memory"]))
sys.path[:0] = job["sys_path"]
sys.path.insert(0, job["root"])
package = importlib.import_module(job["package"])
reader = importlib.import_module(job["package"] + ".readers." + job["reader"])
with warnings.catch_warnings(record=True) as caught:
    warnings.simplefilter("always")
    try:
        result = getattr(reader, job["entry"])(pathlib.Path(job["file"]), **job["options"])
        if job["entry"] == "load":
            result = [{k: getattr(v, k) for k in job["fields"]} for v in result]
        out = ("ok", result)
    except package.errors.VolplotError as exc:
        out = ("error", (type(exc).__name__, str(exc)))
out += ([(w.category.__name__, str(w.message)) for w in caught],)
sys.stdout.buffer.write(pickle.dumps(out, protocol=pickle.HIGHEST_PROTOCOL))
"""


def wanted(reader: str) -> bool:
    """Whether this reader's work goes to a child (not in the child itself, and only where
    ``sys.executable`` is a Python that can run it)."""
    return reader in ISOLATED and os.environ.get(CHILD) != "1" and _python() is not None


def run(reader: str, entry: str, path: Path, options: dict):
    """``readers.<reader>.<entry>(path, **options)`` in a child process: its dict (info) or
    its list of Volume fields (load); the child's VolplotError raised here as the same
    class."""
    from ..volume import Volume

    package = __name__.rsplit(".readers.", 1)[0]
    job = {"sys_path": [p for p in sys.path if p], "root": str(Path(__file__).parents[2]),
           "package": _importable(package), "reader": reader, "entry": entry,
           "file": str(path), "options": options,
           "fields": [f for f in Volume.__dataclass_fields__], "memory": _memory()}
    seconds = _seconds(path)
    try:
        proc = subprocess.run([_python(), "-c", _CHILD_CODE], input=pickle.dumps(job),
                              capture_output=True, timeout=seconds,
                              env={**os.environ, CHILD: "1"})
    except subprocess.TimeoutExpired:
        raise errors.ReaderError(
            f"{path}: reading it did not finish in {seconds:.0f} s (its {reader} library hangs "
            "on some damaged files); the file is damaged, or set VOLPLOT_READ_SECONDS higher "
            "for a slow disk") from None
    if proc.returncode != 0 or not proc.stdout:
        raise errors.ReaderError(f"{path}: {_how(proc, reader)} (volplot read it in a separate "
                                 "process, so nothing else was harmed)")
    status, value, caught = pickle.loads(proc.stdout)
    for category, message in caught:  # the child's warnings, as if raised here
        kind = getattr(builtins, category, UserWarning)
        warnings.warn(message, kind if isinstance(kind, type) and issubclass(kind, Warning)
                      else UserWarning, stacklevel=4)
    if status == "error":
        name, message = value
        raise getattr(errors, name, errors.ReaderError)(message)
    return [Volume(**fields) for fields in value] if entry == "load" else value


def _python() -> str | None:
    exe = sys.executable or ""
    return exe if Path(exe).name.lower().startswith("python") else None


def _importable(package: str) -> str:
    """The library's package as the child can import it from the repository or extension
    root (``volplot`` through an installed finder, else its folder name ``addon``)."""
    return package if package == "volplot" else Path(__file__).parents[1].name


def _seconds(path: Path) -> float:
    text = os.environ.get("VOLPLOT_READ_SECONDS")
    if text:
        return float(text)
    return 60.0 + 30.0 * path.stat().st_size / 2**30


def _memory() -> int | None:
    """The child's address-space limit in bytes (POSIX; None on Windows: time only)."""
    try:
        import resource  # noqa: F401
    except ImportError:
        return None
    return max(4 * 2**30, 2 * max_voxels() * BYTES_PER_VOXEL)


def _how(proc, reader: str) -> str:
    """What became of a child that sent no result."""
    err = proc.stderr.decode(errors="replace").strip()
    if proc.returncode < 0:
        return f"its {reader} library crashed on it (signal {-proc.returncode}); it is damaged"
    if "MemoryError" in err or "bad_alloc" in err:
        return (f"its {reader} library ran out of memory on it (a damaged file claims more "
                "than it holds)")
    last = err.splitlines()[-1] if err else f"exit status {proc.returncode}"
    return f"reading it failed ({last})"
