"""plot() of a lazily read source (HDF5) reads it slab by slab: the default look, framing,
hashing, culling and the grid writer never hold it whole (a 1024³ file then plots in the
memory of its OpenVDB tree, docs/benchmarks.md)."""

import h5py
import numpy as np

import volplot
import volplot.volume
from volplot import culling, vdb
from volplot.readers import _common
from volplot.scene import grid_path

SHAPE = (48, 40, 36)


def test_plot_reads_a_lazy_source_a_few_planes_at_a_time(empty_scene, tmp_path, monkeypatch):
    x, y, z = np.meshgrid(*(np.linspace(-1, 1, n) for n in SHAPE), indexing="ij")
    values = (x**2 + y**2 + z**2 - x**4 - y**4 - z**4).astype(np.float32)
    with h5py.File(tmp_path / "f.h5", "w") as f:
        f.create_dataset("density", data=values.transpose(2, 1, 0), chunks=(8, 8, 8))
    plane = 4 * SHAPE[1] * SHAPE[2]
    monkeypatch.setattr(volplot.volume, "SLAB_BYTES", 3 * plane)
    monkeypatch.setattr(vdb, "_SHELL_SLAB_BYTES", 8 * plane)
    monkeypatch.setattr(culling, "STEP_BYTES", 3 * plane)
    planes = []
    read = _common.LazyArray.__getitem__

    def counted(self, key):
        out = read(self, key)
        planes.append(out.shape[0] if out.ndim == 3 else 1)
        return out

    monkeypatch.setattr(_common.LazyArray, "__getitem__", counted)
    volume = volplot.load(tmp_path / "f.h5")
    p = volplot.plot(volume, resolution=(32, 32), opacity_from=0.5)  # hides most: culled
    assert planes and max(planes) <= 8 + 2, max(planes)  # a shell slab and its neighbours
    assert "culled" in p.object.data.filepath  # the culled grid was written from the source
    np.testing.assert_array_equal(volplot.read_vdb(grid_path(p.object)).data, values)
