"""VTK files through pyvista: ``.vti`` (ImageData), ``.vtr`` (RectilinearGrid), ``.vts``
(StructuredGrid), ``.vtu`` (UnstructuredGrid) and legacy ``.vtk`` holding any of these.

Axes: VTK stores point data x-fastest, so an array is reshaped to ``dimensions`` with
``order="F"`` to give ``[x, y, z]``. ``array=`` chooses the array (default: the active
scalars, else the first point array, else the first cell array); other one-component arrays
of the same kind become ``fields``; vector arrays are refused.

- ImageData: spacing and origin from the file; a non-identity direction matrix is applied
  like a NIfTI affine (axis swaps/flips exactly, rotations refused unless
  ``oblique="index"``). Cell data are samples at the cell centres: one fewer sample per
  axis, origin shifted by half a spacing.
- RectilinearGrid with uniform coordinates: as ImageData. Non-uniform coordinates are
  resampled (with a warning) onto a uniform grid over the same bounds with the same number of
  points per axis, or ``resolution=``.
- StructuredGrid, UnstructuredGrid: resampled (``pyvista.DataSet.sample``, i.e.
  vtkProbeFilter) onto an ImageData over the mesh bounds: ``resolution=n`` puts n samples on
  the longest side with cubic voxels (default 64), ``resolution=(nx, ny, nz)`` sets each
  axis. Cell data take the value of the containing cell. Samples outside the mesh are NaN,
  so a non-convex mesh needs ``nan="background"`` (or a value) to be accepted.

Units are not stored by VTK: pass ``units=``. Everything is read into memory.
"""

from __future__ import annotations

import re
import warnings

import numpy as np

from ..budget import check_voxels
from ..errors import ReaderError
from ._common import axis_aligned, build, describe, need, reading, reorient

_INTERNAL = ("vtkValidPointMask", "vtkGhostType", "vtkOriginalPointIds", "vtkOriginalCellIds")
DEFAULT_RESOLUTION = 64


def load(path, array: str | None = None, resolution=None, oblique: str = "refuse",
         **options) -> list:
    """The Volume of one array of a VTK dataset (resampled where the grid is not regular)."""
    mesh = _read(path)
    grid, resample = _regular(mesh, path, resolution)
    grid, how = _sample(grid, mesh, path) if resample else (grid, {"resampled": False})
    name, where = _choose(grid if resample else mesh, path, array)
    data = grid.point_data if how["resampled"] else getattr(mesh, f"{where}_data")
    dims = np.array(grid.dimensions) - (1 if where == "cell" and not how["resampled"] else 0)
    shift = 0.5 if where == "cell" and not how["resampled"] else 0.0
    matrix = np.asarray(grid.direction_matrix, float) @ np.diag(grid.spacing)
    origin = np.asarray(grid.origin, float) + matrix @ np.full(3, shift)
    axes, flips, spacing, origin, notes = axis_aligned(matrix, origin, dims, path, oblique)

    def as_xyz(key):
        values = np.asarray(data[key])
        if values.size != np.prod(dims):
            raise ReaderError(f"{path}: the {where} array {key!r} holds {values.size} values, but "
                              f"its grid of {'×'.join(map(str, dims))} {where}s needs "
                              f"{int(np.prod(dims))}; the file is damaged (header and data "
                              "disagree)")
        return reorient(values.reshape(dims, order="F"), axes, flips)

    others = [k for k in _scalars(data) if k != name]
    prov = {**notes, **how, "array": name, "association": where}
    return [build(as_xyz(name), path, "vtk", spacing=spacing, origin=origin, name=name,
                  provenance=prov, fields={k: as_xyz(k) for k in others}, options=options)]


def info(path, array: str | None = None, resolution=None, **_) -> dict:
    """Dataset type, dimensions (or the resampling grid) and arrays. ``.vti`` headers are
    read without the data; other VTK files are read whole to describe them."""
    if str(path).lower().endswith(".vti"):
        return _vti_info(path)
    mesh = _read(path)
    grid, resample = _regular(mesh, path, resolution)
    return describe(path, "vtk", grid.dimensions, "float32", grid.spacing, grid.origin, "",
                    dataset=type(mesh).__name__, point_arrays=_scalars(mesh.point_data),
                    cell_arrays=_scalars(mesh.cell_data), resampled=resample)


def _read(path):
    pv = need("pyvista")
    _check_claims(path)
    with reading(path, "VTK"), warnings.catch_warnings(record=True) as caught, \
            pv.vtk_verbosity("off"):
        warnings.simplefilter("always")
        mesh = pv.read(str(path))
    problems = [str(w.message) for w in caught if "error" in str(w.message).lower()]
    if problems or mesh is None or mesh.n_points == 0:
        detail = problems[0].splitlines()[-1].strip() if problems else "no points"
        raise ReaderError(f"{path}: not a readable VTK file, or truncated ({detail})")
    if isinstance(mesh, pv.MultiBlock):
        raise ReaderError(f"{path} is a multi-block dataset; save one block as its own file")
    if isinstance(mesh, pv.PolyData):
        raise ReaderError(f"{path} holds a surface (PolyData), not a volume")
    if isinstance(mesh, (pv.ImageData, pv.RectilinearGrid, pv.StructuredGrid)):
        _check_extent(path, mesh.GetExtent())
    _check_names(path, mesh)
    _check_legacy_size(path, mesh)
    return mesh


def _check_extent(path, extent) -> None:
    """Refuse an inverted extent (an axis whose first index is past its last), which VTK
    reads as a negative number of points."""
    dims = tuple(extent[2 * a + 1] - extent[2 * a] + 1 for a in range(3))
    if min(dims) < 1:
        raise ReaderError(f"{path}: its extent {tuple(extent)} gives {dims} points per axis; "
                          "the file is damaged (each axis needs its first index ≤ its last)")


def _check_names(path, mesh) -> None:
    """Refuse array names that are not UTF-8: VTK returns them as bytes, which pyvista cannot
    look up."""
    names = [data.GetArrayName(i) for data in (mesh.GetPointData(), mesh.GetCellData(),
                                                mesh.GetFieldData())
             for i in range(data.GetNumberOfArrays())]
    bad = [n for n in names if isinstance(n, bytes)]
    if bad:
        raise ReaderError(f"{path}: the array name {bad[0]!r} is not UTF-8 text (a damaged "
                          "file, or one written in another encoding); rename the array in a "
                          "copy of the file")


_CLAIMS = (rb'Extent="\s*(-?\d+)\s+(-?\d+)\s+(-?\d+)\s+(-?\d+)\s+(-?\d+)\s+(-?\d+)',
           rb'NumberOf(?:Points|Cells)="\s*(\d+)', rb"(?m)^DIMENSIONS\s+(\d+)\s+(\d+)\s+(\d+)",
           rb"(?m)^(?:POINTS|CELLS|POINT_DATA|CELL_DATA)\s+(\d+)")


def _check_claims(path) -> None:
    """Refuse a header (XML extents and counts, legacy DIMENSIONS and counts) that claims
    more points than the voxel budget before VTK allocates them: its readers abort the
    whole process when an allocation fails."""
    with open(path, "rb") as f:
        head = f.read(1 << 16)
    with reading(path, "VTK"):
        for pattern in _CLAIMS:
            for match in re.finditer(pattern, head):
                n = [int(v) for v in match.groups()]
                if len(n) == 6:  # an extent: first and last index per axis
                    n = [max(n[2 * a + 1] - n[2 * a] + 1, 0) for a in range(3)]
                check_voxels(n, f"{path}: its header")


def _check_legacy_size(path, mesh) -> None:
    """Legacy readers fill a truncated file with garbage (binary) or leftovers (ASCII)
    silently: refuse a binary file shorter than its header plus the arrays it claims, and
    an ASCII file with fewer numbers than its arrays hold."""
    with open(path, "rb") as f:
        block = f.read(4096)
    head = block.split(b"\n")
    if not head[0].startswith(b"# vtk DataFile") or len(head) < 3:
        return
    arrays = [np.asarray(mesh[k]) for k in mesh.array_names]
    size = path.stat().st_size
    if head[2].strip().upper() == b"BINARY":
        first = block.find(b"LOOKUP_TABLE")
        start = block.find(b"\n", first) + 1 if first >= 0 else 0  # the first array's bytes
        claimed = start + sum(a.nbytes for a in arrays)
        if claimed > size:
            raise ReaderError(f"{path} is truncated: {size} bytes, but its header and arrays "
                              f"need at least {claimed}")
        return
    needed = sum(a.size for a in arrays)
    text = path.read_bytes()
    first = text.find(b"LOOKUP_TABLE")
    if first < 0:
        return
    numbers = sum(1 for tok in text[text.find(b"\n", first) + 1:].split()
                  if tok[:1].isdigit() or tok[:1] in b"-+.")
    if numbers < needed:
        raise ReaderError(f"{path} is truncated: it holds {numbers} numbers after its header, "
                          f"but its arrays need {needed}")


def _regular(mesh, path, resolution):
    """(ImageData, resample): the mesh itself or its uniform equivalent (False), or the empty
    grid it must be sampled onto (True)."""
    pv = need("pyvista")
    if resolution is not None:
        _check_resolution(resolution, path)
    if isinstance(mesh, pv.ImageData):
        return mesh, False
    if isinstance(mesh, pv.RectilinearGrid):
        coords = [np.asarray(c, float) for c in (mesh.x, mesh.y, mesh.z)]
        steps = [np.diff(c) if len(c) > 1 else np.ones(1) for c in coords]
        if not all(np.all(s > 0) for s in steps):
            raise ReaderError(f"{path}: the RectilinearGrid's coordinates do not increase "
                              "along every axis; the file is damaged (each axis needs "
                              "increasing, distinct coordinates)")
        if all(np.allclose(s, s[0], rtol=1e-6) for s in steps) and resolution is None:
            grid = pv.ImageData(dimensions=mesh.dimensions, origin=[c[0] for c in coords],
                                spacing=[float(s[0]) for s in steps])
            return grid, False
        resolution = resolution if resolution is not None else tuple(mesh.dimensions)
    lo, hi = np.array(mesh.bounds[::2]), np.array(mesh.bounds[1::2])
    size = hi - lo
    if np.any(size <= 0):
        raise ReaderError(f"{path}: the mesh is flat (bounds {np.round(size, 6).tolist()}); a "
                          "volume needs extent along x, y and z")
    if np.ndim(resolution) == 0:
        step = float(size.max()) / (int(resolution or DEFAULT_RESOLUTION) - 1)
        dims = np.maximum(np.round(size / step).astype(int) + 1, 2)
    else:
        dims = np.asarray(resolution, int)
    with reading(path, "VTK"):
        check_voxels(dims, f"{path}: the resampling grid")
    return pv.ImageData(dimensions=dims, origin=lo, spacing=size / (dims - 1)), True


def _check_resolution(resolution, path) -> None:
    """Refuse a resolution that is not n ≥ 2 or (nx, ny, nz), each ≥ 2 (it was clamped to
    2 without a word)."""
    try:
        n = np.asarray(resolution, float)
        ok = n.shape in ((), (3,)) and all(v >= 2 and float(v).is_integer() for v in n.flat)
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise ReaderError(f"{path}: resolution={resolution!r} must be a whole number ≥ 2 (the "
                          "samples on the longest side) or three of them (nx, ny, nz)")


def _sample(target, mesh, path):
    """The mesh's arrays probed at the target's points; NaN outside the mesh."""
    with reading(path, "VTK"):
        grid = target.sample(mesh)
    outside = np.asarray(grid["vtkValidPointMask"]) == 0
    for key in _scalars(grid.point_data):
        values = np.asarray(grid.point_data[key], dtype=np.float32)
        values[outside] = np.nan
        grid.point_data[key] = values
    msg = (f"{path}: {type(mesh).__name__} resampled onto a {tuple(target.dimensions)} "
           f"grid; {int(outside.sum())} samples outside the mesh are NaN")
    warnings.warn(msg, stacklevel=3)
    return grid, {"resampled": True, "warnings": [msg]}


def _choose(mesh, path, array):
    """(array name, 'point' or 'cell')."""
    point, cell = _scalars(mesh.point_data, True), _scalars(mesh.cell_data, True)
    if array is None:
        active = mesh.active_scalars_name
        array = active if active in point + cell else (point + cell or [None])[0]
        if array is None:
            raise ReaderError(f"{path} holds no data arrays")
    if array not in point + cell:
        raise ReaderError(f"{path} has no array {array!r}; point arrays {point}, cell "
                          f"arrays {cell}")
    data = mesh.point_data if array in point else mesh.cell_data
    if np.asarray(data[array]).ndim > 1:
        raise ReaderError(f"{path}: array {array!r} has {np.asarray(data[array]).shape[1]} "
                          "components; choose a scalar array (or save its magnitude)")
    return array, "point" if array in point else "cell"


def _scalars(data, vectors: bool = False) -> list[str]:
    return [k for k in data
            if k not in _INTERNAL and (vectors or np.asarray(data[k]).ndim == 1)]


def _vti_info(path) -> dict:
    vtk = need("vtk")
    reader = vtk.vtkXMLImageDataReader()
    reader.SetFileName(str(path))
    with reading(path, "VTK ImageData"):
        if not reader.CanReadFile(str(path)):
            raise ValueError("wrong header")
        reader.UpdateInformation()
        out = reader.GetOutputInformation(0)
        extent = out.Get(vtk.vtkStreamingDemandDrivenPipeline.WHOLE_EXTENT())
        if extent is None:
            raise ValueError("no extent in its header (truncated?)")
        spacing, origin = out.Get(vtk.vtkDataObject.SPACING()), out.Get(vtk.vtkDataObject.ORIGIN())
    _check_extent(path, extent)
    dims = [extent[2 * a + 1] - extent[2 * a] + 1 for a in range(3)]
    return describe(path, "vtk", dims, "float32", spacing, origin, "", dataset="ImageData",
                    point_arrays=[reader.GetPointArrayName(i)
                                  for i in range(reader.GetNumberOfPointArrays())],
                    cell_arrays=[reader.GetCellArrayName(i)
                                 for i in range(reader.GetNumberOfCellArrays())])
