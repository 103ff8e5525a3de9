"""HDF5 files (``.h5``, ``.hdf5``) through h5py, read lazily slab by slab.

``dataset=`` is the path of the dataset inside the file (default: the only dataset with 3
or more axes). Axes: ``order="zyx"`` (default, how most HDF5 volumes are stored, C-order
with x fastest) or any other naming of the stored axes (``"xyz"``, ``"tzyx"``): the
dataset is wrapped in a lazy ``[x, y, z]`` view that reads only the requested x-slab (for
``[z, y, x]`` storage that is a column through every chunk). A ``t`` axis gives a time
series. Spacing from the dataset attribute ``element_size_um`` (ilastik, Fiji; units µm) or
``spacing``, origin from ``origin``, units from ``units``, all in stored axis order; else
from the options. The file stays open while the Volume uses the dataset.
"""

from __future__ import annotations

from ..errors import ReaderError
from ._common import (
    attr_geometry,
    build,
    describe,
    frame_keys,
    need,
    need_3d,
    parse_order,
    reading,
    reorient,
)


def load(path, dataset: str | None = None, order: str = "zyx", **options) -> list:
    """Volumes of one dataset (one per frame), lazily read."""
    ds, letters, time, axes = _open(path, dataset, order)
    with reading(path, "HDF5"):
        spacing, origin, units = attr_geometry(ds.attrs, letters, path)
    prov = {"dataset": ds.name, "order": letters}
    return [build(reorient(ds, axes, fixed=f), path, "hdf5", spacing=spacing, origin=origin,
                  units=units, name=ds.name.rsplit("/", 1)[-1],
                  provenance={**prov, **({"frame": f[time]} if f else {})}, options=options)
            for f in frame_keys(ds.shape, time)]


def info(path, dataset: str | None = None, order: str = "zyx", **_) -> dict:
    """Shape, dtype, attributes' geometry and the datasets in the file."""
    ds, letters, time, axes = _open(path, dataset, order)
    with reading(path, "HDF5"):
        spacing, origin, units = attr_geometry(ds.attrs, letters, path)
        found = _datasets(ds.file)
    return describe(path, "hdf5", [ds.shape[a] for a in axes], ds.dtype, spacing, origin, units,
                    dataset=ds.name, datasets=found,
                    frames=None if time is None else ds.shape[time])


def _open(path, dataset, order):
    h5py = need("h5py")
    with reading(path, "HDF5"):
        f = h5py.File(path, "r")
        found = _datasets(f)
    volumes = [name for name, (shape, _) in found.items() if len(shape) >= 3]
    if dataset is None and not volumes:
        raise ReaderError(f"{path} holds no dataset with 3 or more axes (a volume); it holds "
                          f"{_listing(found)}")
    if dataset is None and len(volumes) > 1:
        raise ReaderError(f"{path}: choose a dataset with dataset=; it holds "
                          f"{_listing(found)}")
    name = dataset if dataset is not None else volumes[0]
    if isinstance(name, bytes):  # h5py gives a name that is not UTF-8 as bytes
        raise ReaderError(f"{path}: the dataset name {name!r} is not UTF-8 text (a damaged file, "
                          "or one written in another encoding); rename it in a copy of the file "
                          "(h5py: f.move(old, new))")
    if name.lstrip("/") not in found:
        raise ReaderError(f"{path} has no dataset {name!r}; it holds {_listing(found)}")
    ds = f[name]
    need_3d(ds.shape or (), path, f" in dataset {ds.name}")
    letters, time, axes = parse_order(order, len(ds.shape), path)
    return ds, letters, time, axes


def _datasets(f) -> dict:
    """Every dataset in the file: path → (shape, dtype)."""
    h5py = need("h5py")
    out = {}

    def visit(name, obj):  # returning anything but None would stop the walk
        if isinstance(obj, h5py.Dataset):  # an empty (null) dataspace has shape None
            out[name] = (obj.shape or (), str(obj.dtype))

    f.visititems(visit)
    return out


def _listing(found: dict) -> str:
    return ", ".join(f"{n} {s} {d}" for n, (s, d) in found.items()) or "no datasets"
