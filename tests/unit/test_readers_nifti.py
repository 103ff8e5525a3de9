"""volplot.readers.nifti: affines (flips, swaps, oblique), units, 4-D series, lazy .nii."""

import warnings

import nibabel as nib
import numpy as np
import pytest
from marked import MARK, SHAPE, marked

from volplot.errors import ReaderError
from volplot.readers import info, load

pytestmark = pytest.mark.unit


def save(path, data, affine, units="mm"):
    img = nib.Nifti1Image(data, affine)
    img.header.set_xyzt_units(units)
    nib.save(img, str(path))


def world(affine, ijk):
    return (np.asarray(affine) @ [*ijk, 1])[:3]


@pytest.mark.parametrize("suffix", [".nii", ".nii.gz"])
def test_diagonal_affine_with_flip_places_marker(tmp_path, suffix):
    affine = np.diag([-0.5, 0.7, 1.1, 1.0])
    affine[:3, 3] = (10, 2, 3)
    save(tmp_path / f"a{suffix}", marked(np.int16), affine)
    v = load(tmp_path / f"a{suffix}")
    assert v.spacing == pytest.approx((0.5, 0.7, 1.1)) and v.units == "mm"
    assert v.origin == pytest.approx((10 - 0.5 * 5, 2, 3))
    ijk = np.argwhere(v.array() == 9)[0]
    np.testing.assert_allclose(v.index_to_world(ijk), world(affine, MARK), rtol=1e-6)
    assert v.provenance["reoriented"]["flipped"] == ["x"]
    if suffix == ".nii":
        # lazy: a reoriented view of the file, converted to float32 a slab at a time
        assert isinstance(v.data.source, np.memmap)


def test_axis_swap_and_micron_units(tmp_path):
    affine = np.array([[0, 0, 1.1, 5], [0.7, 0, 0, 6], [0, -0.5, 0, 7], [0, 0, 0, 1]])
    save(tmp_path / "s.nii", marked(np.int16), affine, units="micron")
    v = load(tmp_path / "s.nii")
    assert v.shape == (4, 6, 5) and v.units == "µm"
    assert v.spacing == pytest.approx((1.1, 0.7, 0.5))
    np.testing.assert_allclose(v.index_to_world(np.argwhere(v.array() == 9)[0]),
                               world(affine, MARK), rtol=1e-6)


def test_oblique_refused_unless_index(tmp_path):
    c, s = np.cos(0.3), np.sin(0.3)
    affine = np.array([[c, -s, 0, 1], [s, c, 0, 2], [0, 0, 2, 3], [0, 0, 0, 1]])
    save(tmp_path / "o.nii", marked(np.int16), affine)
    with pytest.raises(ReaderError, match=r"o\.nii.*rotated.*oblique='index'"):
        load(tmp_path / "o.nii")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        v = load(tmp_path / "o.nii", oblique="index")
    assert any("not applied" in str(w.message) for w in caught)
    assert v.spacing == pytest.approx((1, 1, 2)) and v.origin == (1, 2, 3)
    np.testing.assert_allclose(v.provenance["affine"], affine, rtol=1e-6)


def test_4d_nifti_is_a_list_and_scaling_applies(tmp_path):
    data = np.stack([marked(np.int16) * (t + 1) for t in range(3)], axis=-1)
    img = nib.Nifti1Image(data, np.diag([0.5, 0.7, 1.1, 1]))
    img.header.set_slope_inter(2.0, 1.0)
    nib.save(img, str(tmp_path / "t.nii"))
    frames = load(tmp_path / "t.nii")
    assert len(frames) == 3
    assert [float(f.data[MARK]) for f in frames] == [19, 37, 55]
    assert float(frames[0].data[0, 0, 0]) == 1.0
    meta = info(tmp_path / "t.nii")
    assert meta["frames"] == 3 and meta["shape"] == SHAPE


def test_corrupt_and_2d_nifti_refused(tmp_path):
    save(tmp_path / "a.nii", marked(np.int16), np.eye(4))
    (tmp_path / "t.nii").write_bytes((tmp_path / "a.nii").read_bytes()[:400])
    with pytest.raises(ReaderError, match=r"t\.nii"):
        load(tmp_path / "t.nii")
    (tmp_path / "w.nii").write_bytes(b"\x00" * 400)
    with pytest.raises(ReaderError, match=r"w\.nii: not a readable NIfTI"):
        load(tmp_path / "w.nii")
    save(tmp_path / "f.nii", np.zeros((4, 5), np.int16), np.eye(4))
    with pytest.raises(ReaderError, match=r"f\.nii.*3-D data.*\(4, 5\)"):
        load(tmp_path / "f.nii")
