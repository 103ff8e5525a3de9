"""Corpus: VTK files (``.vti``, ``.vtr``, ``.vtu``, legacy ``.vtk``) — truncated, foreign and
huge files (refused before VTK allocates: its readers abort the process), surfaces, vector
and missing arrays, resampling resolutions that are not sizes, and ImageData, cell data and
uniform rectilinear grids read exactly."""

import re

import numpy as np
import pyvista as pv

from corpus import case
from corpus._readers import call, described, exact
from volplot.errors import ReaderError

A = np.arange(24, dtype=np.float32).reshape(2, 3, 4)  # [x, y, z]
BUDGET = r"more than the budget of"


def _image(tmp, name="v.vti", a=A, binary=True, **kw):
    grid = pv.ImageData(dimensions=a.shape, **({"spacing": (0.5, 2, 3), "origin": (1, 2, 3)}
                                                | kw))
    grid.point_data["v"] = a.ravel(order="F")
    grid.save(tmp / name, binary=binary)
    return tmp / name


def _mesh(tmp, name="v.vtu"):
    mesh = pv.ImageData(dimensions=(3, 3, 3)).cast_to_unstructured_grid()
    mesh.point_data["v"] = np.arange(27.0)
    mesh.save(tmp / name)
    return tmp / name


def _edited(path, pattern: bytes, new: bytes):
    path.write_bytes(re.sub(pattern, new, path.read_bytes()))
    return path


for entry in ("load", "info"):
    @case(f"vtk: a .vti cut in half ({entry})", "corrupt", raises=ReaderError,
          match=r"v\.vti: not a readable VTK (ImageData )?file")
    def _(tmp, entry=entry):
        path = _image(tmp)
        path.write_bytes(path.read_bytes()[:300])
        return call(entry, path)

    @case(f"vtk: an HTML page named .vti ({entry})", "corrupt", raises=ReaderError,
          match=r"page\.vti: not a readable VTK (ImageData )?file")
    def _(tmp, entry=entry):
        (tmp / "page.vti").write_bytes(b"<html><body>not a volume</body></html>")
        return call(entry, tmp / "page.vti")

    @case(f"vtk: a .vtu claiming 10^12 points ({entry})", "huge", peak_mib=32,
          raises=ReaderError, match=r"v\.vtu: its header has 1000000000000 = 1e\+12 voxels .*"
                                    + BUDGET)
    def _(tmp, entry=entry):
        return call(entry, _edited(_mesh(tmp), rb'NumberOfPoints="\d+"',
                                   b'NumberOfPoints="1000000000000"'))


@case("vtk: a .vti whose extent claims 10^15 points", "huge", peak_mib=32, raises=ReaderError,
      match=r"v\.vti: its header has 100000×100000×100000 = 1e\+15 voxels .*" + BUDGET)
def _(tmp):
    return call("load", _edited(_image(tmp), rb'Extent="0 1 0 2 0 3"',
                                b'Extent="0 99999 0 99999 0 99999"'))


@case("vtk: a .vti whose extent claims 10^15 points (info describes it)", "huge",
      peak_mib=32, check=described((10**5,) * 3, dataset="ImageData", point_arrays=["v"]))
def _(tmp):
    return call("info", _edited(_image(tmp), rb'Extent="0 1 0 2 0 3"',
                                b'Extent="0 99999 0 99999 0 99999"'))


@case("vtk: a legacy file claiming 10^11 points", "huge", peak_mib=32, raises=ReaderError,
      match=r"big\.vtk: its header has 100000000000 = 1e\+11 voxels .*" + BUDGET)
def _(tmp):
    (tmp / "big.vtk").write_bytes(b"# vtk DataFile Version 3.0\nx\nASCII\nDATASET "
                                  b"UNSTRUCTURED_GRID\nPOINTS 100000000000 float\n0 0 0\n")
    return call("load", tmp / "big.vtk")


@case("vtk: a legacy binary file cut inside its data", "corrupt", raises=ReaderError,
      match=r"v\.vtk is truncated: \d+ bytes, but its header and arrays need at least \d+")
def _(tmp):
    path = _image(tmp, "v.vtk")
    path.write_bytes(path.read_bytes()[:-60])
    return call("load", path)


@case("vtk: a legacy file named .vti", "wrong-data", raises=ReaderError,
      match=r"old\.vti: not a readable VTK file.* \(its content looks like a legacy VTK file: "
            r"rename it to end in \.vtk\)")
def _(tmp):
    return call("load", _image(tmp, "old.vtk").rename(tmp / "old.vti"))


@case("vtk: a surface (PolyData)", "wrong-data", raises=ReaderError,
      match=r"s\.vtk holds a surface \(PolyData\), not a volume")
def _(tmp):
    pv.Sphere(theta_resolution=6, phi_resolution=6).save(tmp / "s.vtk")
    return call("load", tmp / "s.vtk")


@case("vtk: a vector array as the active scalars", "message", raises=ReaderError,
      match=r"v\.vti: array 'flow' has 3 components; choose a scalar array")
def _(tmp):
    grid = pv.ImageData(dimensions=(2, 3, 4))
    grid.point_data["flow"] = np.ones((24, 3))
    grid.point_data.active_scalars_name = "flow"
    grid.save(tmp / "v.vti")
    return call("load", tmp / "v.vti")


@case("vtk: array= naming a missing array", "message", raises=ReaderError,
      match=r"v\.vti has no array 'rho'; point arrays \['v'\], cell arrays \[\]")
def _(tmp):
    return call("load", _image(tmp), array="rho")


@case("vtk: a grid without data arrays", "message", raises=ReaderError,
      match=r"v\.vti holds no data arrays")
def _(tmp):
    pv.ImageData(dimensions=(2, 3, 4)).save(tmp / "v.vti")
    return call("load", tmp / "v.vti")


@case("vtk: a NaN-filled grid", "wrong-data", raises=ReaderError,
      match=r"v\.vti: 24 of 24 values are NaN or Inf")
def _(tmp):
    return call("load", _image(tmp, a=np.full((2, 3, 4), np.nan, np.float32)))


for label, resolution, match in [
    ("0", 0, r"resolution=0 must be a whole number ≥ 2"),
    ("-5 (was clamped to 2)", -5, r"resolution=-5 must be a whole number ≥ 2"),
    ("text", "fine", r"resolution='fine' must be a whole number ≥ 2"),
    ("two sizes", (8, 8), r"resolution=\(8, 8\) must be .* or three of them \(nx, ny, nz\)"),
    ("10^15 samples", (10**5,) * 3, r"the resampling grid has 100000×100000×100000 = 1e\+15 "
                                    r"voxels .*" + BUDGET),
]:
    @case(f"vtk: resolution= of {label}", "parameters" if "sample" not in label else "huge",
          raises=ReaderError, match=r"v\.vtu: " + match, peak_mib=32)
    def _(tmp, resolution=resolution):
        return call("load", _mesh(tmp), resolution=resolution)


@case("vtk: ImageData spacing and origin", "accepted",
      check=exact(A, spacing=(0.5, 2, 3), origin=(1, 2, 3)))
def _(tmp):
    return call("load", _image(tmp))


@case("vtk: an ASCII legacy file", "accepted",
      check=exact(A, spacing=(0.5, 2, 3), origin=(1, 2, 3)))
def _(tmp):
    return call("load", _image(tmp, "v.vtk", binary=False))


@case("vtk: a single cell of cell data", "accepted",
      check=exact(np.full((1, 1, 1), 5, np.float32), spacing=(2, 2, 2), origin=(1, 1, 1)))
def _(tmp):
    grid = pv.ImageData(dimensions=(2, 2, 2), spacing=(2, 2, 2))
    grid.cell_data["c"] = np.array([5.0])
    grid.save(tmp / "v.vti")
    return call("load", tmp / "v.vti")


@case("vtk: a uniform rectilinear grid", "accepted",
      check=exact(A, spacing=(0.5, 0.5, 0.5), origin=(-1, 0, 2)))
def _(tmp):
    grid = pv.RectilinearGrid(np.arange(2) * 0.5 - 1, np.arange(3) * 0.5, np.arange(4) * 0.5 + 2)
    grid.point_data["v"] = A.ravel(order="F")
    grid.save(tmp / "v.vtr")
    return call("load", tmp / "v.vtr")


def _rectilinear(tmp, x=(0.0, 1.0, 3.0, 4.0)):
    """An ASCII .vtr of 4×3×2 points (x non-uniform unless given), array ``density``."""
    grid = pv.RectilinearGrid(np.asarray(x), np.arange(3.0), np.arange(2.0))
    grid.point_data["density"] = np.arange(24, dtype=np.float32)
    grid.save(tmp / "v.vtr", binary=False)
    return tmp / "v.vtr"


for entry in ("load", "info"):
    @case(f"vtk: a .vtr piece outside its whole extent, a coordinate missing ({entry})", "native",
          raises=ReaderError, match=r"v\.vtr: its vtk library crashed on it \(signal 11\)")
    def _(tmp, entry=entry):  # and its z coordinates missing: VTK 9.7.2 dies of SIGSEGV
        path = _edited(_rectilinear(tmp), rb'Piece Extent="0 3', b'Piece Extent="8 3')
        return call(entry, _edited(path, rb'(?s)<DataArray type="Float64"[^>]*RangeMax="1">'
                                         rb'.*?</DataArray>', b""))

    @case(f"vtk: .vtr coordinates that decrease ({entry})", "corrupt", raises=ReaderError,
          match=r"v\.vtr: the RectilinearGrid's coordinates do not increase")
    def _(tmp, entry=entry):
        return call(entry, _rectilinear(tmp, x=(0.0, 1.0, 3.0, 4.0)[::-1]))
