"""volplot.readers.vtk: ImageData point/cell data, rectilinear, legacy, unstructured."""

import warnings

import numpy as np
import pytest
import pyvista as pv
from marked import MARK, SHAPE, marked

from volplot.errors import ReaderError
from volplot.readers import info, load

pytestmark = pytest.mark.unit


def image():
    im = pv.ImageData(dimensions=SHAPE, spacing=(0.5, 0.7, 1.1), origin=(1, 2, 3))
    im.point_data["rho"] = marked().ravel(order="F")
    im.point_data["T"] = 2 * marked().ravel(order="F")
    return im


@pytest.mark.parametrize("suffix", [".vti", ".vtk"])
def test_image_data_point_arrays(tmp_path, suffix):
    image().save(tmp_path / f"a{suffix}")
    v = load(tmp_path / f"a{suffix}", array="rho")
    np.testing.assert_array_equal(v.array(), marked())
    assert v.spacing == (0.5, 0.7, 1.1) and v.origin == (1, 2, 3) and v.name == "rho"
    np.testing.assert_allclose(v.index_to_world(np.argwhere(v.array() == 9)[0]),
                               (3.0, 2.7, 5.2))
    np.testing.assert_array_equal(v.fields["T"], 2 * marked())
    meta = info(tmp_path / f"a{suffix}")
    assert meta["shape"] == SHAPE and "rho" in meta["point_arrays"]


def test_cell_data_sits_at_cell_centres(tmp_path):
    im = pv.ImageData(dimensions=np.array(SHAPE) + 1, spacing=(0.5, 0.7, 1.1), origin=(1, 2, 3))
    im.cell_data["c"] = marked().ravel(order="F")
    im.save(tmp_path / "c.vti")
    v = load(tmp_path / "c.vti")
    assert v.shape == SHAPE and v.provenance["association"] == "cell"
    assert v.origin == pytest.approx((1.25, 2.35, 3.55))
    centre = im.cell_centers().points[np.argmax(im.cell_data["c"])]
    np.testing.assert_allclose(v.index_to_world(np.argwhere(v.array() == 9)[0]), centre)


def test_rectilinear_uniform_and_resampled(tmp_path):
    axes = [1 + 0.5 * np.arange(6), 2 + 0.7 * np.arange(5), 3 + 1.1 * np.arange(4)]
    rg = pv.RectilinearGrid(*axes)
    rg.point_data["v"] = marked().ravel(order="F")
    rg.save(tmp_path / "r.vtr")
    v = load(tmp_path / "r.vtr")
    assert v.spacing == pytest.approx((0.5, 0.7, 1.1)) and v.data[MARK] == 9
    axes[0] = np.array([0.0, 1, 2, 3, 4, 6])  # non-uniform x
    rg = pv.RectilinearGrid(*axes)
    rg.point_data["v"] = np.tile(axes[0], 20)  # v = x
    rg.save(tmp_path / "n.vtr")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        v = load(tmp_path / "n.vtr", resolution=(7, 5, 4))
    assert v.provenance["resampled"] and any("resampled" in str(w.message) for w in caught)
    np.testing.assert_allclose(v.array()[:, 0, 0], np.arange(7), atol=1e-5)


def test_unstructured_grid_sampled_at_resolution(tmp_path):
    ug = image().cast_to_unstructured_grid()
    ug.point_data["lin"] = ug.points[:, 0] + 10 * ug.points[:, 2]
    ug.save(tmp_path / "u.vtu")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        v = load(tmp_path / "u.vtu", array="lin", resolution=(11, 9, 7))
    assert v.shape == (11, 9, 7)
    assert v.origin == pytest.approx((1, 2, 3)) and v.spacing == pytest.approx((0.25, 0.35, 0.55))
    x, _, z = np.meshgrid(*[v.origin[a] + v.spacing[a] * np.arange(v.shape[a])
                            for a in range(3)], indexing="ij")
    np.testing.assert_allclose(v.array(), x + 10 * z, rtol=1e-5)


def test_corrupt_and_flat_vtk_refused(tmp_path):
    image().save(tmp_path / "a.vtk")
    (tmp_path / "t.vtk").write_bytes((tmp_path / "a.vtk").read_bytes()[:300])
    with pytest.raises(ReaderError, match=r"t\.vtk is truncated"):
        load(tmp_path / "t.vtk")
    image().save(tmp_path / "a.vti")
    (tmp_path / "t.vti").write_bytes((tmp_path / "a.vti").read_bytes()[:300])
    with pytest.raises(ReaderError, match=r"t\.vti"):
        load(tmp_path / "t.vti")
    (tmp_path / "m.vtk").write_text("not a vtk file\n")
    with pytest.raises(ReaderError, match=r"m\.vtk: not a readable VTK"):
        load(tmp_path / "m.vtk")
    pv.Sphere().save(tmp_path / "s.vtk")
    with pytest.raises(ReaderError, match=r"s\.vtk holds a surface"):
        load(tmp_path / "s.vtk")
    with pytest.raises(ReaderError, match=r"no array 'p'.*\['rho', 'T'\]"):
        load(tmp_path / "a.vti", array="p")
