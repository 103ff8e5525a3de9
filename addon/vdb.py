"""Volume ⇄ OpenVDB grids and files: transforms, sparse pruning, metadata, atomic writes.

The grid transform maps index ``(i, j, k)`` to ``origin + (i, j, k) * spacing``, so Blender
places voxel centres in world space where the Volume says they are.

>>> import numpy as np, volplot
>>> v = volplot.Volume.from_array(np.eye(4)[None].repeat(3, 0), spacing=(0.7, 0.7, 1.1))
>>> report = v.write_vdb("/tmp/doctest.vdb")  # doctest: +SKIP
>>> volplot.read_vdb("/tmp/doctest.vdb").spacing  # doctest: +SKIP
(0.7, 0.7, 1.1)
"""

from __future__ import annotations

import functools
import glob
import importlib
import importlib.util
import json
import os
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .atomic import replacing
from .budget import check_voxels
from .errors import VDBError
from .file_checks import check_vdb
from .version import __version__
from .volume import Volume

_MODULE = None
METADATA_KEY = "volplot"
#: The grid value types read as Volumes (vector grids are skipped).
SCALAR_TYPES = ("float", "double", "int32", "int64", "bool")


def openvdb_module():
    """The OpenVDB Python module: bpy's bundled one, ``pyopenvdb`` (Blender < 4.4) or Debian's.

    Found without starting Blender: when bpy is installed but not imported, its bundled
    site-packages folder is added to ``sys.path``.
    """
    global _MODULE
    if _MODULE is not None:
        return _MODULE
    for name in ("openvdb", "pyopenvdb"):
        try:
            _MODULE = importlib.import_module(name)
            return _MODULE
        except ImportError:
            pass
    bpy = sys.modules.get("bpy")
    if bpy is not None and hasattr(bpy.utils, "expose_bundled_modules"):
        bpy.utils.expose_bundled_modules()
    else:
        for folder in _bpy_bundled_site_packages():
            if folder not in sys.path:
                sys.path.append(folder)
    for name in ("openvdb", "pyopenvdb"):
        try:
            _MODULE = importlib.import_module(name)
            return _MODULE
        except ImportError:
            pass
    raise VDBError(
        "no OpenVDB Python module found; install the bpy wheel (pip install bpy==5.0.1, which "
        "bundles openvdb), run inside Blender, or on Debian install python3-openvdb"
    )


def _bpy_bundled_site_packages() -> list[str]:
    spec = importlib.util.find_spec("bpy")
    if spec is None or not spec.submodule_search_locations:
        return []
    root = spec.submodule_search_locations[0]
    return sorted(glob.glob(os.path.join(root, "*", "python", "lib", "python3*", "site-packages")))


@dataclass(frozen=True)
class WriteReport:
    """What a write stored: path, active voxels per grid, file and dense sizes in bytes."""

    path: Path
    file_bytes: int
    dense_bytes: int

    @functools.cached_property
    def active_voxels(self) -> dict[str, int]:
        """Active voxels per grid, from the statistics OpenVDB wrote into the file."""
        return {g.name: int(g.metadata["file_voxel_count"])
                for g in openvdb_module().readAllGridMetadata(str(self.path))}

    @property
    def ratio(self) -> float:
        """File size as a fraction of the dense float32 size."""
        return self.file_bytes / max(self.dense_bytes, 1)

    def __str__(self) -> str:
        counts = ", ".join(f"{k}: {v} active" for k, v in self.active_voxels.items())
        return (f"{self.path} ({counts}; {self.file_bytes / 2**20:.2f} MiB, "
                f"{100 * self.ratio:.1f}% of dense)")


def to_grids(volume: Volume, tolerance: float = 0.0, shell: bool = False) -> list:
    """OpenVDB grids for the volume's primary field and each extra field.

    The grid background is ``volume.background`` (0 for the extra fields); voxels within
    ``tolerance`` of it are inactive and pruned. Data are copied
    slab by slab, so a memmap or zarr source never needs to fit in memory. ``shell=True``
    also activates (at the background value) every voxel next to an active one, including
    one voxel outside the array: Cycles bounds its ray marching by active leaves, and
    without that shell it drops the trilinear fall-off of data that touches a leaf or the
    array border (design.md, "the border trap").
    """
    vdb = openvdb_module()
    if tolerance < 0 or not np.isfinite(tolerance):
        raise VDBError(f"tolerance must be a finite number ≥ 0, got {tolerance}")
    transform = _transform(vdb, volume.spacing, volume.origin)
    grids = []
    sources = [(volume.name, volume)] + [
        (name, Volume(arr, volume.spacing, volume.origin, name)) for name, arr in
        volume.fields.items()
    ]
    for name, vol in sources:
        background = vol.background
        if shell:
            grid = _shell_grid(vdb, vol, background, tolerance)
        else:
            grid = _new_grid(vdb, vol, background)
            for i0, block in _blocks(vol):
                grid.copyFromArray(block, (i0, 0, 0), _typed(grid, tolerance))
        grid.prune(_typed(grid, tolerance))
        grid.name = name
        grid.transform = transform
        _write_metadata(grid, volume, name)
        grids.append(grid)
    return grids


def write_vdb(path, volume: Volume, tolerance: float = 0.0, overwrite: bool = True,
              shell: bool = False) -> WriteReport:
    """Write a Volume (and its fields, as named grids) to ``path`` atomically.

    The file is written to a temporary name in the same folder, checked to be whole (OpenVDB
    does not report a full disk: volplot.file_checks) and renamed over the target, so a
    failed or interrupted write never leaves a half file where a good one was.
    """
    path = Path(path)
    if path.suffix.lower() != ".vdb":
        raise VDBError(f"{path}: OpenVDB files must end in .vdb")
    if os.path.exists(path) and not overwrite:
        raise VDBError(f"{path} exists; pass overwrite=True to replace it")
    grids = to_grids(volume, tolerance, shell)
    with replacing(path, check=lambda tmp: check_vdb(tmp, [g.name for g in grids])) as tmp:
        openvdb_module().write(str(tmp), grids=grids,
                               metadata={"creator": f"volplot {__version__}"})
    n = int(np.prod(volume.shape))
    return WriteReport(path=path, file_bytes=path.stat().st_size, dense_bytes=4 * n * len(grids))


def read_vdb(path, name: str | None = None) -> Volume:
    """Read one grid (``name``, or the first) of a .vdb file as a Volume with its fields.

    Grids written by volplot come back with their exact shape and metadata; other files
    give the active voxel bounding box, with spacing and origin from the grid transform.
    """
    volumes = read_vdb_all(path)
    if name is None:
        name = next(iter(volumes))
    if name not in volumes:
        raise VDBError(f"{path} has no grid {name!r}; it holds {sorted(volumes)}")
    primary = volumes.pop(name)
    for other, vol in volumes.items():
        if vol.shape == primary.shape and np.allclose(vol.origin, primary.origin):
            primary.fields[other] = vol.array()
    return primary


def read_vdb_all(path) -> dict[str, Volume]:
    """Every scalar grid of a .vdb file, by name, as Volumes."""
    path = Path(path)
    vdb = openvdb_module()
    if not path.is_file():
        raise VDBError(f"{path} does not exist")
    try:
        grids, _ = vdb.readAll(str(path))
    except Exception as exc:  # openvdb raises bare RuntimeError/ValueError
        raise VDBError(f"{path} is not a readable OpenVDB file ({exc})") from None
    out = {}
    for grid in grids:
        if grid.valueTypeName not in SCALAR_TYPES:
            continue
        out[grid.name] = _grid_to_volume(grid, path)
    if not out:
        raise VDBError(f"{path} holds no scalar grids")
    return out


def vdb_info(path) -> list[dict]:
    """Per-grid metadata of a .vdb file without loading voxel data."""
    vdb = openvdb_module()
    try:
        return [dict(g.metadata, name=g.name, value_type=g.valueTypeName)
                for g in vdb.readAllGridMetadata(str(path))]
    except Exception as exc:
        raise VDBError(f"{path} is not a readable OpenVDB file ({exc})") from None


# ---------------------------------------------------------------------- helpers
#: Slab size of the shell writer (float32 bytes, rounded to whole leaves along x): each
#: OpenVDB leaf (8³ voxels) is filled by one copy, and a slab's few temporaries stay small.
_SHELL_SLAB_BYTES = 32 * 2**20
_LEAF = 8


def _shell_grid(vdb, vol: Volume, background: float, tolerance: float):
    """A grid of ``vol`` whose active set is dilated by one voxel (values unchanged).

    While copying, the grid background is a sentinel that no value equals, so
    copyFromArray activates the background-valued shell voxels too; switching the
    background back turns the inactive sentinels into the true background. A slab with no
    background-valued voxel is copied as it is and its shell filled as boxes (every voxel
    next to it is then in the shell); only slabs that hold background are dilated. Slabs
    are read one ahead, so a lazy source is never held whole.
    """
    sentinel = _sentinel(vol, background)
    grid = _new_grid(vdb, vol, sentinel)
    nx = vol.shape[0]
    per_x = 4 * int(np.prod(vol.shape[1:]))
    planes = max(_LEAF, _SHELL_SLAB_BYTES // per_x // _LEAF * _LEAF)
    slabs = vol.slabs(planes * per_x)
    current = next(slabs)
    previous_plane = None
    while current is not None:
        nxt = next(slabs, None)
        i0, block = current
        i1 = i0 + block.shape[0]
        fill = block.dtype.type(background)
        if _differs(block, fill, tolerance).all():
            grid.copyFromArray(block, (i0, 0, 0), _typed(grid, 0))
            _fill_ring(grid, i0, i1, vol.shape[:3], fill)
        else:
            ext = np.pad(block, [(1, 1)] * 3 + [(0, 0)] * (block.ndim - 3),
                         constant_values=fill)
            if previous_plane is not None:
                ext[0, 1:-1, 1:-1] = previous_plane
            if nxt is not None:
                ext[-1, 1:-1, 1:-1] = nxt[1][0]
            keep = _dilate(_differs(ext, fill, tolerance))
            out = np.where(keep.reshape(keep.shape + (1,) * (ext.ndim - 3)), ext,
                           ext.dtype.type(sentinel))
            first = 0 if i0 == 0 else 1
            last = out.shape[0] if i1 == nx else out.shape[0] - 1
            grid.copyFromArray(np.ascontiguousarray(out[first:last]),
                               (i0 - 1 + first, -1, -1), _typed(grid, 0))
        previous_plane = block[-1]
        current = nxt
    grid.background = _typed(grid, background)
    return grid


def _differs(block: np.ndarray, fill, tolerance: float) -> np.ndarray:
    """Per voxel, whether ``block`` differs from the background ``fill`` by more than
    ``tolerance`` (in any component, for a vector grid's block)."""
    out = (block != fill) if tolerance == 0 else np.abs(block - fill) > tolerance
    return out.any(axis=3) if out.ndim == 4 else out


def _fill_ring(grid, i0: int, i1: int, shape, value) -> None:
    """Activate, at ``value``, the shell of the array's x-slab [i0, i1): the voxels one
    outside its y and z faces, and the x = −1 or x = nx plane where the slab reaches it."""
    nx, ny, nz = shape
    value = _typed(grid, value)
    x0, x1 = i0 - (i0 == 0), i1 - 1 + (i1 == nx)
    boxes = [((x0, -1, -1), (x1, -1, nz)), ((x0, ny, -1), (x1, ny, nz)),
             ((x0, 0, -1), (x1, ny - 1, -1)), ((x0, 0, nz), (x1, ny - 1, nz))]
    boxes += [((x, 0, 0), (x, ny - 1, nz - 1)) for x in (-1, nx) if x in (x0, x1)]
    for lo, hi in boxes:
        grid.fill(lo, hi, value, True)


def _blocks(vol: Volume):
    """The array in one piece when it is already in memory as the grid's dtype (one
    parallel copy), else slab by slab (lazy sources, conversions)."""
    a = vol.data
    dtype = np.int32 if vol.is_labels else np.float32
    if (type(a) is np.ndarray and a.dtype == dtype and a.flags.c_contiguous
            and a.flags.writeable):
        return [(0, a)]
    return vol.slabs()


def _sentinel(vol: Volume, background: float) -> float:
    """A value below every voxel and the background, in the grid's type (labels lie within
    ±2**29, so one less fits int32 and no difference overflows it; a float32 grid takes the
    next float32 down, or up when the data reach float32's lowest value)."""
    lo, hi = vol.value_range
    if vol.is_labels:
        return float(min(lo, background) - 1)
    below = np.nextafter(np.float32(min(lo, background)), np.float32(-np.inf))
    if np.isfinite(below):
        return float(below)
    return float(np.nextafter(np.float32(max(hi, background)), np.float32(np.inf)))


def _new_grid(vdb, vol: Volume, background: float):
    """An empty Int32Grid (labels), Vec3SGrid (an array with a last axis of 3) or FloatGrid
    with the given background. Older OpenVDB bindings (Debian's python3-openvdb 10) have no
    Int32Grid: labels then go into a float grid, exact for classes up to 2**24, and
    read_vdb turns them back into integers."""
    if len(vol.shape) == 4:
        return vdb.Vec3SGrid((float(background),) * 3)
    if not vol.is_labels:
        return vdb.FloatGrid(float(background))
    if hasattr(vdb, "Int32Grid"):
        return vdb.Int32Grid(int(background))
    lo, hi = vol.value_range
    if max(abs(lo), abs(hi), abs(background)) > 2**24:
        raise VDBError("this OpenVDB module has no Int32Grid and the label values exceed "
                       "2**24, which float grids cannot hold exactly; renumber the classes")
    return vdb.FloatGrid(float(background))


def _typed(grid, value: float):
    """A value in the grid's own type (int for Int32 grids, a triple for vector grids)."""
    kind = grid.valueTypeName
    if kind.startswith("vec3"):
        return (float(value),) * 3
    return int(value) if kind.startswith("int") else float(value)


def _dilate(mask: np.ndarray) -> np.ndarray:
    """Boolean 3×3×3 dilation (26-neighbourhood), same shape."""
    out = mask.copy()
    for axis in range(3):
        shifted = out.copy()
        sl_lo = [slice(None)] * 3
        sl_hi = [slice(None)] * 3
        sl_lo[axis], sl_hi[axis] = slice(1, None), slice(None, -1)
        shifted[tuple(sl_lo)] |= out[tuple(sl_hi)]
        shifted[tuple(sl_hi)] |= out[tuple(sl_lo)]
        out = shifted
    return out


def _transform(vdb, spacing, origin):
    sx, sy, sz = spacing
    ox, oy, oz = origin
    # OpenVDB matrices act on row vectors: translation sits in the last row.
    try:
        return vdb.createLinearTransform([[sx, 0, 0, 0], [0, sy, 0, 0], [0, 0, sz, 0],
                                          [ox, oy, oz, 1]])
    except ArithmeticError as exc:  # OpenVDB refuses near-singular or non-finite matrices
        raise VDBError(f"OpenVDB cannot hold spacing {tuple(spacing)} with origin "
                       f"{tuple(origin)} ({exc}): its voxel volume must exceed about 1e-14 "
                       "world units³; give the spacing in smaller units (µm rather than m)"
                       ) from None


def _write_metadata(grid, volume: Volume, name: str) -> None:
    info = {
        "labels": bool(volume.is_labels and name == volume.name),
        "version": __version__,
        "name": name,
        "primary": volume.name,
        "units": volume.units,
        "shape": list(volume.shape),
        "spacing": list(volume.spacing),
        "origin": list(volume.origin),
        "background": volume.background if name == volume.name else 0.0,
        "provenance": volume.provenance,
    }
    if name == volume.name:
        info["value_range"] = list(volume.value_range)
    grid[METADATA_KEY] = json.dumps(info, sort_keys=True)
    grid["units"] = volume.units
    if name == volume.name:
        grid["value_min"], grid["value_max"] = (float(v) for v in volume.value_range)


def saved_metadata(meta: dict, path, name: str) -> dict:
    """volplot's own metadata of a grid (``{}`` for other writers' grids); a VDBError when
    it is corrupt: not a JSON object, or a shape that is not three sizes ≥ 1."""
    if METADATA_KEY not in meta:
        return {}
    try:
        info = json.loads(meta[METADATA_KEY])
        shape = [int(n) for n in info.get("shape", (1, 1, 1))]
    except (ValueError, TypeError, AttributeError):
        shape = []
    if len(shape) != 3 or min(shape) < 1:
        raise VDBError(f"{path}: grid {name!r} has corrupt volplot metadata")
    return info


def _grid_to_volume(grid, path: Path) -> Volume:
    meta = grid.metadata
    info = saved_metadata(meta, path, grid.name)
    if "shape" in info:
        lo = (0, 0, 0)
        shape = tuple(info["shape"])
    else:
        lo, hi = grid.evalActiveVoxelBoundingBox()
        shape = tuple(int(h - a + 1) for a, h in zip(lo, hi))
        if min(shape) < 1:
            raise VDBError(f"{path}: grid {grid.name!r} has no active voxels")
    zero = np.asarray(grid.transform.indexToWorld((0.0, 0.0, 0.0)))
    # row a: the world step of index axis a; volplot's own grids record their geometry
    steps = np.array([grid.transform.indexToWorld(tuple(e)) for e in np.eye(3)]) - zero
    unit = np.diag(steps).copy()
    if "spacing" not in info and (np.any(unit <= 0) or np.abs(steps - np.diag(unit)).max()
                                  > 1e-6 * np.abs(steps).max()):
        raise VDBError(f"{path}: the transform of grid {grid.name!r} rotates, swaps or flips "
                       f"its index axes (steps {steps.round(6).tolist()}); volplot reads "
                       "axis-aligned grids with positive voxel sizes: resample it first")
    dtype = np.int32 if grid.valueTypeName.startswith("int") else np.float32
    check_voxels(shape, f"{path}: grid {grid.name!r}")
    arr = np.full(shape, grid.background, dtype)
    grid.copyToArray(arr, tuple(int(v) for v in lo))
    if info.get("labels") and dtype != np.int32:  # labels stored in a float grid
        arr = arr.astype(np.int32)
    origin = np.asarray(grid.transform.indexToWorld(tuple(float(v) for v in lo)))
    vrange = info.get("value_range")
    if vrange is None:
        vrange = (float(arr.min()), float(arr.max()))
    prov = dict(info.get("provenance", {}))
    prov.setdefault("file", str(path))
    return Volume(
        data=arr,
        spacing=tuple(float(v) for v in info.get("spacing", unit)),
        origin=tuple(float(v) for v in info.get("origin", origin)),
        name=grid.name,
        units=str(info.get("units", meta.get("units", ""))),
        value_range=(float(vrange[0]), float(vrange[1])),
        provenance=prov,
        background=float(info.get("background", grid.background)),  # exact, not float32
    )
