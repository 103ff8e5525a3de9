"""Plot parameters that would give an empty or silently changed plot are refused, and the
scene stays as it was (issue: bad input and faults)."""

import bpy
import pytest

import volplot
from volplot.errors import SceneError

E = "exp(-4*(x*x + y*y + z*z))"


@pytest.mark.parametrize("box, message", [
    (((1, 1, 1), (-1, -1, -1)), "inverted or empty along x"),
    (((0, -1, 0), (0.5, -1, 1)), "inverted or empty along y"),
    (((5, 5, 5), (6, 6, 6)), "keeps nothing of the data"),
    (((0, 0), (1, 1)), "clip_box must be"),
])
def test_a_clip_box_that_keeps_nothing_is_refused(empty_scene, box, message):
    before = sorted(o.name for o in bpy.data.objects)
    with pytest.raises(SceneError, match=message):
        volplot.plot(E, shape=(8, 8, 8), resolution=(16, 16), clip_box=box)
    assert sorted(o.name for o in bpy.data.objects) == before


def test_samples_zero_is_refused_before_rendering(empty_scene):
    p = volplot.plot(E, shape=(8, 8, 8), resolution=(16, 16))
    with pytest.raises(volplot.VolplotError, match="samples must be a whole number ≥ 1"):
        p.render("preview", samples=0)


def test_a_percentile_threshold_counts_the_data_not_the_empty_box(empty_scene):
    """opacity_from="60%" on a brain-like volume (mostly background zeros) is the 60th
    percentile of the brain's voxels, not the background value (which did nothing)."""
    import numpy as np

    a = np.zeros((32, 32, 32), np.float32)
    a[12:20, 12:20, 12:20] = np.linspace(1, 100, 512).reshape(8, 8, 8)
    p = volplot.plot(a, opacity="linear", opacity_from="60%", resolution=(16, 16))
    want = float(np.percentile(a[a != 0], 60))
    assert float(p.tf.evaluate(want - 1)[1]) == 0.0 and float(p.tf.evaluate(want + 5)[1]) > 0


def test_a_misspelt_plot_argument_is_named_with_the_one_meant(empty_scene):
    """It reached Volume.from_array as a TypeError naming a function the user never called."""
    import numpy as np

    before = sorted(o.name for o in bpy.data.objects)
    with pytest.raises(volplot.VolplotError, match=r"no argument 'colormap'; did you mean cmap="):
        volplot.plot(np.ones((8, 8, 8)), colormap="viridis", resolution=(16, 16))
    assert sorted(o.name for o in bpy.data.objects) == before


@pytest.mark.parametrize("option, hint", [
    ("scale", r"scale= belongs to the transfer function: cmap=TransferFunction\.from_colormap"),
    ("vmax", r"colour range as clim=\(vmin, vmax\)")])
def test_a_transfer_function_option_given_to_plot_says_where_it_goes(empty_scene, option,
                                                                     hint):
    import numpy as np

    with pytest.raises(volplot.VolplotError, match=hint):
        volplot.plot(np.ones((8, 8, 8)), resolution=(16, 16), **{option: "log"})


def test_a_constant_volume_warns_that_the_default_look_shows_nothing(empty_scene):
    import numpy as np

    with pytest.warns(UserWarning, match="every voxel of 'density' is 1: .* opacity="):
        p = volplot.plot(np.ones((8, 8, 8)), resolution=(16, 16))
    assert p.render("preview", samples=1).rgba[..., :3].max() == 0  # it would be black


def test_a_bad_figure_width_is_refused_before_rendering(empty_scene, tmp_path, monkeypatch):
    from volplot import render_job
    from volplot.figure.layout import FigureError

    p = volplot.plot(E, shape=(8, 8, 8), resolution=(16, 16))
    monkeypatch.setattr(render_job, "_render_panels", lambda *a, **k: pytest.fail("rendered"))
    with pytest.raises(FigureError, match="figure width 'triple'"):
        p.figure(tmp_path / "f.png", width="triple")
    assert not list(tmp_path.iterdir())
