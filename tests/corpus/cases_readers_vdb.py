"""Corpus: OpenVDB files (``.vdb``) — foreign, truncated and damaged files (checked before
OpenVDB reads them: it allocates garbage lengths), corrupt volplot metadata, grids that are
empty, vectors, huge or rotated, missing grid names, and volplot's and other writers' grids
read exactly."""

import json

import numpy as np

import volplot
from corpus import case, holds
from corpus._readers import call, described, exact, patched
from volplot.errors import ReaderError
from volplot.vdb import openvdb_module

A = np.arange(24, dtype=np.float32).reshape(2, 3, 4) + 1  # [x, y, z], no background voxels


def _vdb(tmp, name="v.vdb"):
    path = tmp / name
    volplot.Volume.from_array(A, spacing=(0.5, 2, 3), origin=(1, 2, 3), units="mm") \
        .write_vdb(path)
    return path


def _grids(tmp, *grids, name="v.vdb"):
    openvdb_module().write(str(tmp / name), grids=list(grids))
    return tmp / name


def _grid(name="density", a=A, metadata=None, transform=None, kind="FloatGrid"):
    """A grid holding ``a`` from index (0, 0, 0), with volplot metadata ``metadata`` (a str
    is written as is) and a linear transform (a 4×4 matrix acting on row vectors)."""
    vdb = openvdb_module()
    grid = getattr(vdb, kind)()
    grid.name = name
    if a is not None:
        grid.copyFromArray(a)
    if metadata is not None:
        grid["volplot"] = metadata if isinstance(metadata, str) else json.dumps(metadata)
    if transform is not None:
        grid.transform = vdb.createLinearTransform(transform)
    return grid


for entry in ("load", "info"):
    @case(f"vdb: a file cut in half ({entry})", "corrupt", raises=ReaderError,
          match=r"v\.vdb is truncated or damaged: its header, grid index and grid metadata")
    def _(tmp, entry=entry):
        path = _vdb(tmp)
        data = path.read_bytes()
        path.write_bytes(data[:len(data) // 2])
        return call(entry, path)

    @case(f"vdb: a file missing its last 8 bytes ({entry})", "wrong-data", raises=ReaderError,
          match=r"v\.vdb is truncated or damaged")
    def _(tmp, entry=entry):
        path = _vdb(tmp)
        path.write_bytes(path.read_bytes()[:-8])
        return call(entry, path)

    @case(f"vdb: the magic number followed by noise ({entry})", "huge", peak_mib=32,
          raises=ReaderError, match=r"v\.vdb is truncated or damaged")
    def _(tmp, entry=entry):
        magic = (0x56444220).to_bytes(8, "little")
        (tmp / "v.vdb").write_bytes(magic + np.random.default_rng(8).bytes(400))
        return call(entry, tmp / "v.vdb")

    @case(f"vdb: corrupt volplot metadata ({entry})", "corrupt", raises=ReaderError,
          match=r"v\.vdb: grid 'density' has corrupt volplot metadata")
    def _(tmp, entry=entry):
        return call(entry, _grids(tmp, _grid(metadata="{not json")))

    @case(f"vdb: a metadata shape with a negative size ({entry})", "corrupt",
          raises=ReaderError, match=r"v\.vdb: grid 'density' has corrupt volplot metadata")
    def _(tmp, entry=entry):
        return call(entry, _grids(tmp, _grid(metadata={"shape": [-2, 3, 4]})))

    @case(f"vdb: metadata that is a list ({entry})", "raw-exception", raises=ReaderError,
          match=r"v\.vdb: grid 'density' has corrupt volplot metadata")
    def _(tmp, entry=entry):
        return call(entry, _grids(tmp, _grid(metadata=[1, 2])))

    @case(f"vdb: a grid without active voxels ({entry})", "corrupt", raises=ReaderError,
          match=r"v\.vdb: grid 'density' has no active voxels")
    def _(tmp, entry=entry):
        return call(entry, _grids(tmp, _grid(a=None)))

    @case(f"vdb: only a vector grid ({entry})", "message", raises=ReaderError,
          match=r"v\.vdb holds no scalar grids")
    def _(tmp, entry=entry):
        return call(entry, _grids(tmp, _grid("vel", np.ones((2, 2, 2, 3), np.float32),
                                             kind="Vec3SGrid")))

    @case(f"vdb: grid= naming a missing grid ({entry})", "parameters", raises=ReaderError,
          match=r"v\.vdb has no grid 'temperature'; it holds \['density'\]")
    def _(tmp, entry=entry):
        return call(entry, _vdb(tmp), grid="temperature")


@case("vdb: a grid metadata entry with a 2 GiB name length", "huge", peak_mib=32,
      raises=ReaderError, match=r"v\.vdb is truncated or damaged: its header, grid index and "
                                r"grid metadata do not fit")
def _(tmp):
    path = _vdb(tmp)
    data = path.read_bytes()
    at = data.index(b"file_bbox_max") - 4  # the length of the grid's first metadata name
    path.write_bytes(patched(data, at, (2**31 - 1).to_bytes(4, "little")))
    return call("load", path)


@case("vdb: random bytes named .vdb", "corrupt", raises=ReaderError,
      match=r"noise\.vdb is not an OpenVDB file \(it does not begin with the OpenVDB magic")
def _(tmp):
    (tmp / "noise.vdb").write_bytes(np.random.default_rng(9).bytes(500))
    return call("load", tmp / "noise.vdb")


@case("vdb: metadata claiming 10^15 voxels", "huge", peak_mib=32, raises=ReaderError,
      match=r"v\.vdb: grid 'density' has 100000×100000×100000 = 1e\+15 voxels .*budget")
def _(tmp):
    return call("load", _grids(tmp, _grid(metadata={"shape": [10**5] * 3})))


@case("vdb: two voxels 10^5 apart (a 10^15-voxel box)", "huge", peak_mib=32,
      raises=ReaderError, match=r"v\.vdb: grid 'sparse' has 100001×100001×100001 = 1e\+15 "
                                r"voxels .*budget")
def _(tmp):
    grid = _grid("sparse", None)
    grid.getAccessor().setValueOn((0, 0, 0), 1.0)
    grid.getAccessor().setValueOn((10**5,) * 3, 1.0)
    return call("load", _grids(tmp, grid))


@case("vdb: a transform that swaps x and y", "wrong-data", raises=ReaderError,
      match=r"v\.vdb: the transform of grid 'density' rotates, swaps or flips its index axes")
def _(tmp):
    swap = [[0, 1, 0, 0], [1, 0, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]
    return call("load", _grids(tmp, _grid(transform=swap)))


@case("vdb: an OpenVDB file named .h5", "wrong-data", raises=ReaderError,
      match=r"v\.h5: not a readable HDF5 file .*\(its content looks like an OpenVDB file: "
            r"rename it to end in \.vdb\)")
def _(tmp):
    return call("load", _vdb(tmp).rename(tmp / "v.h5"))


@case("vdb: a volplot grid", "accepted",
      check=exact(A, spacing=(0.5, 2, 3), origin=(1, 2, 3), units="mm"))
def _(tmp):
    return call("load", _vdb(tmp))


@case("vdb: another writer's grid with an anisotropic transform", "accepted",
      check=exact(A, spacing=(0.5, 2, 3), origin=(1, 2, 3)))
def _(tmp):
    affine = [[0.5, 0, 0, 0], [0, 2, 0, 0], [0, 0, 3, 0], [1, 2, 3, 1]]
    return call("load", _grids(tmp, _grid("smoke", transform=affine)))


@case("vdb: info of a volplot grid", "accepted",
      check=described((2, 3, 4), spacing=(0.5, 2.0, 3.0), origin=(1.0, 2.0, 3.0),
                      grids=["density"], value_range=(1.0, 24.0)))
def _(tmp):
    return call("info", _vdb(tmp))


@case("vdb: value_min without value_max in a grid's metadata (info)", "accepted",
      check=lambda d, tmp: holds(d.get("value_range") is None and d["shape"] == (2, 2, 2), d))
def _(tmp):
    path = tmp / "v.vdb"
    volplot.write_vdb(path, volplot.Volume.from_array(np.ones((2, 2, 2), np.float32)))
    data = path.read_bytes()
    path.write_bytes(data.replace(b"value_max", b"value_mox"))  # a fuzzer's one-byte change
    return call("info", path)
