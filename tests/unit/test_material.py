"""The material recipe as data (no bpy): nodes, links, modes, clipping, refusals."""

import pytest

from volplot.errors import SceneError
from volplot.material import material_spec
from volplot.transfer import ALPHA_MAX, TransferFunction

TF = TransferFunction.from_colormap("viridis", vmin=-1, vmax=3)


def by_name(nodes):
    return {n["name"]: n for n in nodes}


def test_emission_recipe():
    nodes, links = material_spec(TF, "density", 0.25)
    n = by_name(nodes)
    assert n["absorption"]["inputs"]["Color"][:3] == (0.0, 0.0, 0.0)
    assert n["normalize"]["inputs"][1] == -1 and n["normalize"]["inputs"][2] == 3
    assert n["sigma"]["inputs"]["1"] == pytest.approx(-4.0)
    assert n["alpha_max"]["inputs"]["1"] == ALPHA_MAX
    assert ("sigma", 0, "absorption", "Density") in links
    assert ("sigma", 0, "emission", "Strength") in links
    assert ("color_ramp", "Color", "emission", "Color") in links
    names = set(n)
    assert all(a in names and b in names for a, _, b, _ in links)
    assert all(node.get("label") for node in nodes)


def test_lit_recipe_scatters_with_albedo_c():
    nodes, links = material_spec(TF, "density", 0.25, mode="lit")
    n = by_name(nodes)
    assert "emission" not in n and n["scatter"]["type"] == "ShaderNodeVolumeScatter"
    assert ("sigma", 0, "scatter", "Density") in links
    assert ("color_ramp", "Color", "absorption", "Color") in links


def test_clip_planes_and_boxes_multiply_sigma():
    nodes, links = material_spec(TF, "density", 0.25, clip_planes=[((0, 0, 0), (2, 0, 0))],
                                 clip_box=((-1, -1, -1), (1, 1, 1)))
    n = by_name(nodes)
    assert n["plane0.dot"]["inputs"][1] == (1.0, 0.0, 0.0)  # normalised
    assert len([k for k in n if k.endswith(".test")]) == 7
    assert ("clipped", 0, "absorption", "Density") in links


@pytest.mark.parametrize("kw, match", [({"mode": "shiny"}, "mode"),
                                       ({"unit_distance": 0.0}, "unit distance")])
def test_refusals(kw, match):
    args = {"unit_distance": 0.25, **kw}
    with pytest.raises(SceneError, match=match):
        material_spec(TF, "density", **args)
