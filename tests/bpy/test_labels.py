"""Label maps: one colour per class, hidden classes, no intermediate-class skins, and
agreement with the reference caster."""

import numpy as np
import pytest

import volplot
from volplot.metrics import compare
from volplot.node_tree import read_material
from volplot.transfer import TransferFunction


def segmentation():
    a = np.zeros((32, 32, 32), np.int32)
    a[6:14, 8:24, 8:24] = 3  # class 3 touches the background: its fall-off crosses 1 and 2
    a[14:24, 8:24, 8:24] = 1
    a[24:28, 8:24, 8:24] = 2  # hidden
    return volplot.Volume.from_array(a, labels=True, name="labels", spacing=(0.05,) * 3)


TF = TransferFunction.labels(4, hidden=(0, 2), alpha=0.5, unit_distance=0.1)


@pytest.mark.parametrize("projection", ["ORTHO", "PERSP"])
def test_label_map_matches_reference(empty_scene, projection):
    p = volplot.plot(segmentation(), cmap=TF, view="iso", projection=projection,
                     resolution=(48, 48))
    cycles = p.render("check").rgba
    c = compare(cycles, p.reference(step=0.125 * 0.05, early_termination=1.0),
                ignore_alpha=True)
    assert c.rmse <= 1e-3, str(c)
    assert cycles[..., :3].max() > 0.1


def test_classes_keep_their_own_colour_and_hidden_ones_vanish(empty_scene):
    p = volplot.plot(segmentation(), cmap=TF, view="+z", projection="ORTHO",
                     resolution=(64, 64))
    nodes = p.object.data.materials[0].node_tree.nodes
    grids = {n.attribute_name for n in nodes if n.name.endswith(".attribute")}
    assert grids == {"classes_1_3"}  # one vector grid for both visible classes, none for 2
    assert "volplot.class.3.indicator" in nodes and "volplot.class.2.indicator" not in nodes
    img = p.render("check").rgba[..., :3]
    three, one = TF.evaluate(np.float64(3))[0], TF.evaluate(np.float64(1))[0]
    # every lit pixel's colour is a mix of classes 3 and 1 only (never class 2's): the
    # residual after projecting on span{c3, c1} is zero
    basis = np.stack([three, one], axis=1)
    lit = img.reshape(-1, 3)[img.reshape(-1, 3).sum(1) > 1e-3]
    coef, *_ = np.linalg.lstsq(basis, lit.T, rcond=None)
    assert np.abs(basis @ coef - lit.T).max() < 1e-4
    back, ud, _ = read_material(p.object.data.materials[0])
    np.testing.assert_allclose(back.evaluate(np.array([1.0, 2.0, 3.0]))[1], [0.5, 0, 0.5],
                               atol=1e-6)
    assert ud == pytest.approx(0.1)
