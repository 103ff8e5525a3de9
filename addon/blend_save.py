"""Save a .blend that keeps working when its folder moves or volplot's cache is cleared.

The grids of every volplot volume are copied into ``<name>_grids/`` beside the .blend and
the saved file refers to them relative to itself (``//<name>_grids/…``). The running
session keeps its own paths: what is saved is a copy, and the user's open file is not
redirected. The .blend is written to a temporary name, checked to be whole, then renamed
(an existing file is never half-overwritten).
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import bpy

from .atomic import incomplete, replacing
from .errors import SceneError, WriteError
from .file_checks import check_vdb
from .node_tree import PROP_KEY
from .scene import grid_path

_ZSTD = b"\x28\xb5\x2f\xfd"


def save(path, scene=None) -> Path:
    """Save the current file to ``path`` (.blend) with the grids of its volplot volumes in
    ``<stem>_grids/`` beside it, referred to relatively; returns the path."""
    path = Path(path).absolute()
    if path.suffix.lower() != ".blend":
        raise SceneError(f"{path}: a Blender file must end in .blend")
    path.parent.mkdir(parents=True, exist_ok=True)
    folder = path.parent / f"{path.stem}_grids"
    volumes = [o for o in bpy.data.objects if o.type == "VOLUME" and PROP_KEY in o]
    saved = []
    try:
        for obj in volumes:
            meta = json.loads(obj[PROP_KEY])
            full = _copy(grid_path(obj), folder)
            shown = _copy(Path(bpy.path.abspath(obj.data.filepath)), folder)
            saved.append((obj, obj[PROP_KEY], obj.data.filepath))
            meta["file"] = _relative(full, path.parent)
            obj[PROP_KEY] = json.dumps(meta)
            obj.data.filepath = _relative(shown, path.parent)
        with replacing(path, check=check_blend) as tmp:
            _save_copy(tmp)
    finally:  # the session keeps reading the grids where it did
        for obj, info, filepath in saved:
            obj[PROP_KEY] = info
            obj.data.filepath = filepath
    return path


def _save_copy(path: Path) -> None:
    """Blender's own writer: a copy of the open file (its path and dirty state unchanged)."""
    try:
        bpy.ops.wm.save_as_mainfile(filepath=str(path), copy=True, relative_remap=False,
                                    compress=False)
    except RuntimeError as exc:  # Blender's report of a failed save
        raise WriteError(f"Blender could not save {path.name}: {exc}") from None


def _copy(source: Path, folder: Path) -> Path:
    target = folder / source.name
    if target.exists() and target.stat().st_size == source.stat().st_size:
        return target
    folder.mkdir(exist_ok=True)
    with replacing(target, check=check_vdb) as tmp:
        shutil.copyfile(source, tmp)
    return target


def _relative(target: Path, base: Path) -> str:
    return "//" + os.path.relpath(target, base).replace(os.sep, "/")


def check_blend(path) -> None:
    """A .blend is whole: Blender's header, and (uncompressed) the closing ENDB block."""
    with open(path, "rb") as f:
        head = f.read(7)
        f.seek(max(0, os.path.getsize(path) - 64))
        tail = f.read()
    if head == b"BLENDER" and b"ENDB" in tail:
        return
    if head[:4] == _ZSTD:
        return  # compressed: the zstd frame was closed by Blender's writer
    raise incomplete(path)
