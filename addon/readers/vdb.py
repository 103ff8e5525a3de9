"""OpenVDB files (``.vdb``): a pass-through to :func:`volplot.read_vdb`.

Axes: grid index ``(i, j, k)`` is ``[x, y, z]`` and the grid transform gives spacing and
origin. ``grid=`` chooses the grid (default: the first); the other scalar grids with the
same shape and origin become ``fields``. Grids that volplot did not write give their active
voxel bounding box.
"""

from __future__ import annotations

import json

from ._common import build, describe, reading


def load(path, grid: str | None = None, **options) -> list:
    """The chosen grid as a Volume, other grids as its fields."""
    from ..vdb import read_vdb

    with reading(path, "OpenVDB"):
        vol = read_vdb(path, name=grid)
    if not options:
        return [vol]
    return [build(vol.data, path, "vdb", spacing=vol.spacing, origin=vol.origin,
                  units=vol.units, name=vol.name, provenance=vol.provenance, fields=vol.fields,
                  options=options)]


def info(path, grid: str | None = None, **_) -> dict:
    """Grid names, shape and geometry from the grid metadata (no voxel data read)."""
    from ..vdb import METADATA_KEY, vdb_info

    with reading(path, "OpenVDB"):
        grids = vdb_info(path)
        meta = next((g for g in grids if grid in (None, g["name"])), grids[0])
        saved = json.loads(meta.get(METADATA_KEY, "{}"))
    lo, hi = meta.get("file_bbox_min", (0, 0, 0)), meta.get("file_bbox_max", (-1, -1, -1))
    shape = saved.get("shape", [h - a + 1 for a, h in zip(lo, hi)])
    vrange = (meta["value_min"], meta["value_max"]) if "value_min" in meta else None
    return describe(path, "vdb", shape, "float32", saved.get("spacing"), saved.get("origin"),
                    meta.get("units", ""), grid=meta["name"], value_range=vrange,
                    grids=[g["name"] for g in grids])
