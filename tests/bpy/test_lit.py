"""Lit mode: a shaded figure where the volume scatters a key light (not an integral plot)."""

import numpy as np
import pytest

import volplot
from volplot.node_tree import read_material
from volplot.scene_camera import add_key_light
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
    add_key_light((-1.0, 0.0, 0.0))
    img = p.render("check").rgba[..., :3].mean(axis=2)
    np.testing.assert_allclose(img[18:30, 28:40].mean(), img[18:30, 8:20].mean(), rtol=1e-3)


def _lit_blob(resolution=48):
    tf = TransferFunction.from_colormap("bone", vmin=0, vmax=1, opacity=("linear",
                                        {"high": 0.9}), unit_distance=0.05)
    return volplot.plot("exp(-(x*x + y*y + z*z) * 6)", bounds=((-1, 1),) * 3,
                        shape=(32, 32, 32), cmap=tf, view="+z", projection="ORTHO",
                        resolution=(resolution, resolution), mode="lit",
                        light=(-1.0, 0.0, 0.0))


def _grain(img):
    """Pixel-to-pixel noise inside the blob: the spread of each pixel's difference from
    its neighbours' mean (the blob's shading varies slowly)."""
    core = img[14:34, 14:34]
    around = (img[13:33, 14:34] + img[15:35, 14:34] + img[14:34, 13:33] + img[14:34, 15:35]) / 4
    return float(np.std(core - around))


def test_lit_renders_are_denoised_where_the_build_can(empty_scene, artifacts):
    """Denoised on a build with OpenImageDenoise (the bpy wheel): much smoother at the same
    samples and brightness, the user's denoising settings kept. On one without (Debian's
    4.3, the real-Blender tier) a lit render is plain and asking to denoise is refused."""
    from volplot import compat
    from volplot.errors import RenderError

    p = _lit_blob()
    c = p.scene.cycles
    # the user's choices (OpenImageDenoise is the wheel's only denoiser on a CPU)
    c.use_denoising, c.denoising_input_passes, c.denoising_prefilter = True, "RGB", "NONE"
    default = p.render("preview", resolution=(48, 48), samples=4,
                       path=artifacts / "default.png")
    if not compat.has_denoiser():
        assert not default.settings.denoise
        with pytest.raises(RenderError, match="without OpenImageDenoise"):
            p.render("preview", resolution=(48, 48), samples=4, denoise=True)
        return
    plain = p.render("preview", resolution=(48, 48), samples=4, denoise=False,
                     path=artifacts / "plain.png")
    assert default.settings.denoise and not plain.settings.denoise
    a, b = (r.rgba[..., :3].mean(axis=2) for r in (plain, default))
    assert _grain(b) < 0.5 * _grain(a), (_grain(a), _grain(b))
    np.testing.assert_allclose(b[14:34, 14:34].mean(), a[14:34, 14:34].mean(), rtol=0.1)
    assert (c.use_denoising, c.denoising_input_passes, c.denoising_prefilter) == \
        (True, "RGB", "NONE")


def test_without_a_denoiser_lit_renders_take_more_samples(empty_scene, monkeypatch):
    from volplot import compat, plotting
    from volplot.errors import RenderError

    monkeypatch.setattr(compat, "has_denoiser", lambda: False)
    p = _lit_blob(8)
    result = p.render("preview", resolution=(8, 8))
    assert not result.settings.denoise
    assert result.settings.samples == plotting.LIT_SAMPLES[False] > plotting.LIT_SAMPLES[True]
    with pytest.raises(RenderError, match="without OpenImageDenoise.*denoise=False"):
        p.render("preview", resolution=(8, 8), denoise=True)
