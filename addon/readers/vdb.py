"""OpenVDB files (``.vdb``): a pass-through to :func:`volplot.read_vdb`.

Axes: grid index ``(i, j, k)`` is ``[x, y, z]`` and the grid transform gives spacing and
origin. ``grid=`` chooses the grid (default: the first); the other scalar grids with the
same shape and origin become ``fields``. Grids that volplot did not write give their active
voxel bounding box.
"""

from __future__ import annotations

import struct

from ..errors import ReaderError
from ._common import build, describe, reading

_MAGIC = (0x56444220).to_bytes(8, "little")
#: Bytes of OpenVDB's fixed-size metadata types (it reads these, whatever size the file gives).
_SIZES = {"bool": 1, "int32": 4, "int64": 8, "float": 4, "double": 8, "vec2i": 8, "vec2s": 8,
          "vec2d": 16, "vec3i": 12, "vec3s": 12, "vec3d": 24, "vec4i": 16, "vec4s": 16,
          "vec4d": 32, "mat4s": 64, "mat4d": 128}


def load(path, grid: str | None = None, **options) -> list:
    """The chosen grid as a Volume, other grids as its fields."""
    from ..vdb import read_vdb

    _check_whole(path)
    with reading(path, "OpenVDB"):
        vol = read_vdb(path, name=grid)
    if not options:
        return [vol]
    return [build(vol.data, path, "vdb", spacing=vol.spacing, origin=vol.origin,
                  units=vol.units, name=vol.name, provenance=vol.provenance, fields=vol.fields,
                  options=options)]


def info(path, grid: str | None = None, **_) -> dict:
    """Grid names, shape and geometry from the grid metadata (no voxel data read)."""
    from ..vdb import SCALAR_TYPES, saved_metadata, vdb_info

    _check_whole(path)
    with reading(path, "OpenVDB"):
        grids = [g for g in vdb_info(path) if g["value_type"] in SCALAR_TYPES]
        names = [g["name"] for g in grids]
        if not grids:
            raise ReaderError(f"{path} holds no scalar grids")
        if grid not in (None, *names):
            raise ReaderError(f"{path} has no grid {grid!r}; it holds {sorted(names)}")
        meta = grids[0 if grid is None else names.index(grid)]
        saved = saved_metadata(meta, path, meta["name"])
    lo, hi = meta.get("file_bbox_min", (0, 0, 0)), meta.get("file_bbox_max", (-1, -1, -1))
    if not all(isinstance(b, tuple) and len(b) == 3 for b in (lo, hi)):
        raise ReaderError(f"{path} is damaged: grid {meta['name']!r} has the bounding box "
                          f"{lo!r} … {hi!r} in its metadata, not two points; write the file "
                          "again")
    shape = saved.get("shape", [h - a + 1 for a, h in zip(lo, hi)])
    if min(shape) < 1:
        raise ReaderError(f"{path}: grid {meta['name']!r} has no active voxels")
    vrange = tuple(meta.get(k) for k in ("value_min", "value_max"))
    vrange = vrange if all(isinstance(v, (int, float)) for v in vrange) else None  # else damaged
    return describe(path, "vdb", shape, "float32", saved.get("spacing"), saved.get("origin"),
                    meta.get("units", ""), grid=meta["name"], value_range=vrange,
                    grids=names)


def _check_whole(path) -> None:
    """Refuse a foreign, truncated or damaged file before OpenVDB reads it: OpenVDB takes
    garbage lengths in a damaged header at their word and allocates them."""
    from ..errors import WriteError
    from ..file_checks import check_vdb

    with open(path, "rb") as f:
        if f.read(8) != _MAGIC:
            raise ReaderError(f"{path} is not an OpenVDB file (it does not begin with the "
                              "OpenVDB magic number)")
    try:
        check_vdb(path)
    except WriteError:
        raise ReaderError(f"{path} is truncated or damaged: its header, grid index and grid "
                          f"metadata do not fit its {path.stat().st_size} bytes") from None
    _check_text(path)


def _check_text(path) -> None:
    """Refuse what OpenVDB's Python module cannot survive in a damaged file: text that is not
    UTF-8 in the file's or a grid's metadata (converting it aborts the process) and a length
    running past the end of its grid (OpenVDB allocates what it claims)."""
    size = path.stat().st_size
    with open(path, "rb") as f:
        def take(n: int, end: int = size) -> bytes:
            if n > end - f.tell():
                raise ReaderError(f"{path} is damaged: {n} bytes claimed at byte {f.tell()} "
                                  "run past the end of their grid or file; write the file again")
            return f.read(n)

        def text(what: str, end: int = size) -> str:
            raw = take(struct.unpack("<I", take(4, end))[0], end)
            try:
                return raw.decode("utf-8")
            except UnicodeDecodeError:
                raise ReaderError(f"{path} is damaged: {what} ({raw[:40]!r}) is not UTF-8 text "
                                  "(OpenVDB's Python module would abort on it); write the file "
                                  "again") from None

        def metadata(where: str, end: int = size) -> None:
            for _ in range(struct.unpack("<I", take(4, end))[0]):
                name = text(f"a name in {where}", end)
                kind = text(f"the type of {name!r} in {where}", end)
                if kind == "string":
                    text(f"{name!r} in {where}", end)
                    continue
                n = struct.unpack("<I", take(4, end))[0]
                if _SIZES.get(kind, n) != n:  # OpenVDB would read the type's size: misaligned
                    raise ReaderError(f"{path} is damaged: {name!r} in {where} is a {kind} of {n} "
                                      f"bytes, not {_SIZES[kind]}; write the file again")
                take(n, end)

        version = struct.unpack("<8xI", take(12))[0]
        take(8 + 1 + 36)  # library version, has-grid-offsets flag, UUID
        metadata("the file metadata")
        grids = []
        for _ in range(struct.unpack("<I", take(4))[0]):
            name = text("a grid name")
            text(f"the type of grid {name!r}"), text(f"the parent of grid {name!r}")
            start, blocks, end = struct.unpack("<qqq", take(24))
            grids.append((name, start, blocks))
            f.seek(end)  # the next grid's descriptor
        for name, start, blocks in grids if version >= 222 else ():
            f.seek(start + 4)  # after the grid's compression flags
            metadata(f"the metadata of grid {name!r}", blocks)
            text(f"the transform type of grid {name!r}", blocks)
