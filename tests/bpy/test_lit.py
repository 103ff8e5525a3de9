"""Lit mode: a shaded figure where the volume scatters a key light (not an integral plot)."""

import numpy as np

import volplot
from volplot.scene import read_material
from volplot.transfer import TransferFunction


def test_lit_blob_is_brighter_on_the_lit_side(empty_scene, artifacts):
    tf = TransferFunction.from_colormap("bone", vmin=0, vmax=1, opacity=("linear",
                                        {"high": 0.9}), unit_distance=0.05)
    p = volplot.plot("exp(-(x*x + y*y + z*z) * 6)", bounds=((-1, 1),) * 3,
                     shape=(32, 32, 32), cmap=tf, view="+z", projection="ORTHO",
                     resolution=(48, 48), mode="lit", light=(-1.0, 0.0, 0.0))
    nodes = p.object.data.materials[0].node_tree.nodes
    assert "volplot.scatter" in nodes and "volplot.emission" not in nodes
    back, _, _ = read_material(p.object.data.materials[0])
    assert back.isclose(TransferFunction.from_ramps(tf.to_ramps(), 0, 1, unit_distance=0.05),
                        atol=1e-5)
    bounces = p.scene.cycles.volume_bounces
    result = p.render("preview", resolution=(48, 48), samples=8, path=artifacts / "lit.png")
    img = result.rgba[..., :3].mean(axis=2)
    assert result.settings.volume_bounces > 0 and p.scene.cycles.volume_bounces == bounces
    lit, shadowed = img[18:30, 28:40].mean(), img[18:30, 8:20].mean()
    assert lit > 2 * shadowed > 0, (lit, shadowed)


def test_emission_plot_is_symmetric_under_the_same_light(empty_scene):
    """Without lit mode the light changes nothing: the plot is the integral only."""
    tf = TransferFunction.from_colormap("bone", vmin=0, vmax=1, opacity=("linear",
                                        {"high": 0.9}), unit_distance=0.05)
    p = volplot.plot("exp(-(x*x + y*y + z*z) * 6)", bounds=((-1, 1),) * 3,
                     shape=(32, 32, 32), cmap=tf, view="+z", projection="ORTHO",
                     resolution=(48, 48))
    volplot.scene.add_key_light((-1.0, 0.0, 0.0))
    img = p.render("check").rgba[..., :3].mean(axis=2)
    np.testing.assert_allclose(img[18:30, 28:40].mean(), img[18:30, 8:20].mean(), rtol=1e-3)
