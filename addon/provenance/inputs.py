"""The recipe's input: a file, folder or glob pattern fingerprinted by size and SHA-256, an
expression, or the hash of an in-memory array; and finding that input again."""

from __future__ import annotations

import glob
import hashlib
import os
import warnings
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..errors import ExpressionError, ProvenanceError
from .jsonable import plain

if TYPE_CHECKING:
    from .recipe import Recipe

#: Bytes read at a time when hashing files and arrays.
CHUNK = 1 << 20
_GLOB = "*?["
#: Why a recipe of an in-memory input cannot be remade.
NOT_REMAKEABLE = ("an in-memory input: this output cannot be remade from its sidecar "
                  "alone; save the data to a file and plot the file to make it remakeable")


def file_sha256(path) -> str:
    """The SHA-256 hex digest of a file, read in 1 MiB chunks.

    >>> import pathlib, tempfile
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "a"
    >>> _ = p.write_bytes(b"abc")
    >>> file_sha256(p)[:16]
    'ba7816bf8f01cfea'
    """
    return _file_digest(path).hexdigest()


def _file_digest(path):
    h = hashlib.sha256()
    buf = bytearray(CHUNK)
    view = memoryview(buf)
    with open(path, "rb", buffering=0) as f:
        while n := f.readinto(buf):
            h.update(view[:n])
    return h


def _members_digest(files, base: Path) -> tuple[str, int]:
    """(SHA-256 over each file's relative name and content digest, total size)."""
    h = hashlib.sha256(b"volplot folder 1\0")
    total = 0
    for f in files:
        rel = Path(os.path.relpath(f, base)).as_posix()
        h.update(rel.encode("utf-8") + b"\0" + _file_digest(f).digest())
        total += os.path.getsize(f)
    return h.hexdigest(), total


def _folder_files(folder: Path) -> list[Path]:
    """Every regular file under ``folder``, sorted by relative path (a stable order)."""
    out = []
    for root, dirs, files in os.walk(folder):
        dirs.sort()
        out += [Path(root, f) for f in files if os.path.isfile(os.path.join(root, f))]
    return sorted(out, key=lambda p: Path(os.path.relpath(p, folder)).as_posix())


def _pattern_files(pattern: str) -> list[Path]:
    from ..readers._common import natural_sorted

    return [p for p in natural_sorted(glob.glob(pattern)) if p.is_file()]


def _pattern_base(pattern: str) -> Path:
    """The folder part of a glob pattern before its first wildcard."""
    parts = Path(pattern).parts
    keep = []
    for part in parts[:-1]:
        if any(c in part for c in _GLOB):
            break
        keep.append(part)
    return Path(*keep) if keep else Path(".")


def _fingerprint(path: Path, kind: str) -> dict:
    """size, sha256 (and files) of a file, a folder or a glob pattern's matches."""
    if kind == "file":
        return {"size": path.stat().st_size, "sha256": file_sha256(path)}
    if kind == "folder":
        files, base = _folder_files(path), path
    else:
        files, base = _pattern_files(str(path)), _pattern_base(str(path))
    digest, total = _members_digest(files, base)
    return {"files": len(files), "size": total, "sha256": digest}


def relative(path: Path, folder: Path) -> str:
    """``path`` relative to ``folder`` when they share a folder below the file-system root
    (POSIX separators), else absolute."""
    try:
        rel = os.path.relpath(path, folder)
        common = os.path.commonpath([path, folder])
    except ValueError:  # different drives
        return Path(path).as_posix()
    if Path(common).parent == Path(common):  # only the root in common
        return Path(path).as_posix()
    return Path(rel).as_posix()


def _describe_path(path: Path, kind: str, folder: Path, frame, options) -> dict:
    absolute = Path(os.path.abspath(path))
    return {"path": relative(absolute, folder), "absolute": absolute.as_posix(),
            "kind": kind, **_fingerprint(absolute, kind), "options": plain(options),
            "frame": None if frame is None else int(frame)}


def _array_digest(a) -> str:
    """SHA-256 of an array's elements in C order, hashed slab by slab (no full copy)."""
    h = hashlib.sha256()
    shape = tuple(np.shape(a))
    if not shape or shape[0] == 0:
        h.update(np.ascontiguousarray(np.asarray(a)).tobytes())
        return h.hexdigest()
    row = max(1, int(np.prod(shape[1:], dtype=np.int64)) * np.dtype(a.dtype).itemsize)
    step = max(1, CHUNK // row)
    for i in range(0, shape[0], step):
        h.update(np.ascontiguousarray(np.asarray(a[i:i + step])))
    return h.hexdigest()


def describe_input(source, sidecar_folder, *, frame: int | None = None, bounds=None,
                   shape=None, **reader_options) -> dict:
    """The recipe's ``input`` for ``source``.

    - A file: its path relative to ``sidecar_folder`` where they share a folder (else
      absolute), also its absolute path, size and SHA-256 (streamed in 1 MiB chunks), the
      reader options and ``frame``.
    - A folder (a DICOM series, TIFF slices, a .zarr store): every file under it, sorted
      by relative name; the SHA-256 covers each file's name and content; ``files`` counts
      them and ``size`` is their total. A glob pattern: the files it matches, the same way.
    - An expression string: the text, ``bounds`` and ``shape`` (both required) and options.
      For a file, ``shape`` and ``bounds`` are reader options like the others (raw files
      take ``shape=``).
    - An array (or Volume, memmap, zarr or dask array): SHA-256, shape and dtype only; such
      a recipe is not remakeable (the data is not on disk), nor is one from a function.

    >>> describe_input("x + y", ".", bounds=((0, 1),) * 3, shape=(4, 4, 4))["shape"]
    [4, 4, 4]
    >>> d = describe_input(np.zeros((2, 2, 2), np.float32), ".")
    >>> d["array"]["shape"], d["array"]["dtype"]
    ([2, 2, 2], 'float32')
    """
    from ..volume import Volume

    folder = Path(os.path.abspath(sidecar_folder))
    if isinstance(source, os.PathLike) or (isinstance(source, str) and _is_path(source)):
        extra = {k: v for k, v in (("bounds", bounds), ("shape", shape)) if v is not None}
        return _describe_existing(source, folder, frame, {**extra, **reader_options})
    if isinstance(source, str):
        return _describe_expression(source, bounds, shape, reader_options)
    if isinstance(source, Volume):
        return {"array": _array_info(source.data), "volume": plain(source.provenance),
                "note": NOT_REMAKEABLE}
    if callable(source):
        return {"function": {"name": getattr(source, "__qualname__", repr(source)),
                             "module": getattr(source, "__module__", None)},
                "bounds": plain(bounds), "shape": plain(shape), "note": NOT_REMAKEABLE}
    if not hasattr(source, "shape") or not hasattr(source, "dtype"):
        source = np.asarray(source)
    return {"array": _array_info(source), "options": plain(reader_options),
            "note": NOT_REMAKEABLE}


def _array_info(a) -> dict:
    return {"sha256": _array_digest(a), "shape": [int(n) for n in np.shape(a)],
            "dtype": str(np.dtype(a.dtype))}


def _is_path(text: str) -> bool:
    from ..readers import SUFFIXES

    return (os.path.exists(text) or text.lower().endswith(SUFFIXES)
            or (any(c in text for c in _GLOB) and bool(glob.glob(text))))


def _describe_existing(source, folder: Path, frame, options) -> dict:
    text = os.fspath(source)
    if os.path.isdir(text):
        return _describe_path(Path(text), "folder", folder, frame, options)
    if os.path.isfile(text):
        return _describe_path(Path(text), "file", folder, frame, options)
    if any(c in text for c in _GLOB):
        if not _pattern_files(text):
            raise ProvenanceError(f"no files match {text}")
        return _describe_path(Path(text), "pattern", folder, frame, options)
    raise ProvenanceError(f"the input {text} does not exist")


def _describe_expression(text: str, bounds, shape, options) -> dict:
    from ..expression import compile_expression

    try:
        compile_expression(text)
    except ExpressionError as exc:
        raise ProvenanceError(f"{text!r} is neither an existing file or folder nor a valid "
                              f"expression ({exc})") from None
    if bounds is None or shape is None:
        raise ProvenanceError(f"the expression {text!r} needs bounds=((x0, x1), (y0, y1), "
                              "(z0, z1)) and shape=(nx, ny, nz) to be recorded")
    return {"expression": text, "bounds": plain(bounds), "shape": plain(shape),
            "options": plain(options)}


def resolve_input(recipe: Recipe, sidecar_folder, allow_changed: bool = False) -> Path:
    """The recipe's input file, folder or pattern as an absolute path: first relative to
    ``sidecar_folder``, then the recorded absolute path.

    Its size and SHA-256 (for folders and patterns also the file count) must match the
    recipe, else :class:`ProvenanceError` says it was modified; ``allow_changed=True``
    warns and returns it anyway. A missing input, an expression or an in-memory array
    (nothing on disk) raise :class:`ProvenanceError`.
    """
    inp, where = recipe.input, recipe._where()
    if "expression" in inp:
        raise ProvenanceError(f"the input of {where} is the expression "
                              f"{inp['expression']!r}, not a file; remake it from the "
                              "expression with the recorded bounds and shape")
    if "path" not in inp:
        raise ProvenanceError(f"the input of {where} was {NOT_REMAKEABLE}")
    folder = Path(os.path.abspath(sidecar_folder))
    recorded = Path(inp["path"])
    candidates = [recorded] if recorded.is_absolute() else [folder / recorded]
    if isinstance(inp.get("absolute"), str) and Path(inp["absolute"]) not in candidates:
        candidates.append(Path(inp["absolute"]))
    kind = inp.get("kind", "file")
    found = next((c for c in candidates if _exists(c, kind)), None)
    if found is None:
        looked = " or ".join(str(c) for c in candidates)
        raise ProvenanceError(f"the input {inp['path']} of {where} is missing (looked for "
                              f"{looked}); put it back or pass its new location")
    found = Path(os.path.normpath(found))
    if kind == "file" and found.stat().st_size != inp["size"]:  # no need to hash
        now = {"size": found.stat().st_size, "sha256": None}
    else:
        now = _fingerprint(found, kind)
    changed = [k for k in ("files", "size", "sha256") if k in inp and now[k] != inp[k]]
    if changed:
        what = ", ".join(f"{k} {inp[k]} then, {now[k]} now" for k in changed
                         if k != "sha256" and now[k] is not None)
        message = (f"{found} was modified since the figure was made (sha256 "
                   f"{inp['sha256'][:16]}… recorded{'; ' + what if what else ''}); pass "
                   "--allow-changed-input (allow_changed=True) to remake anyway")
        if not allow_changed:
            raise ProvenanceError(message)
        warnings.warn(message, stacklevel=2)
    return found


def _exists(path: Path, kind: str) -> bool:
    if kind == "folder":
        return path.is_dir()
    if kind == "pattern":
        return bool(_pattern_files(str(path)))
    return path.is_file()
