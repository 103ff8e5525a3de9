"""A series of renders (a check's pilots and render, a figure's views) loads the grid once
and gives the pixels each render gives alone (volplot.cycles.render_series)."""

import bpy
import numpy as np
import pytest

import volplot
from volplot.cycles import render_series


@pytest.fixture
def grid_loads():
    """The number of times Cycles loaded the 'density' grid since the last call."""
    messages = []

    def stats(text):
        messages.append(text)

    bpy.app.handlers.render_stats.append(stats)

    def count():
        n = sum("Loading density" in m for m in messages)
        messages.clear()
        return n

    yield count
    bpy.app.handlers.render_stats.remove(stats)


@pytest.mark.parametrize("background", [(0.1, 0.1, 0.1), "transparent"])
def test_a_series_gives_the_pixels_of_renders_made_alone(empty_scene, background):
    p = volplot.plot("exp(-4*(x*x + y*y + z*z))", shape=(24, 24, 24), resolution=(32, 32),
                     projection="ORTHO")
    alone = [p.render("check", background=background, step_rate=r).rgba for r in (1.0, 0.5)]
    before = (set(bpy.data.images), set(bpy.data.worlds), p.scene.world,
              p.scene.render.use_persistent_data, p.scene.render.film_transparent)
    with render_series(p.scene, background):
        together = [p.render("check", background=background, step_rate=r).rgba
                    for r in (1.0, 0.5)]
    for a, b in zip(alone, together):
        np.testing.assert_array_equal(a, b)
    after = (set(bpy.data.images), set(bpy.data.worlds), p.scene.world,
             p.scene.render.use_persistent_data, p.scene.render.film_transparent)
    assert after == before  # no data-block left behind, the scene's settings as they were


def test_a_series_loads_the_grid_once(empty_scene, grid_loads):
    p = volplot.plot("exp(-4*(x*x + y*y + z*z))", shape=(24, 24, 24), resolution=(16, 16))
    p.render("check")  # the build probe's first render, then this plot's
    grid_loads()
    for r in (1.0, 0.5, 0.25):
        p.render("check", step_rate=r)
    assert grid_loads() == 3  # each render alone loads it again
    with render_series(p.scene):
        for r in (1.0, 0.5, 0.25):
            p.render("check", step_rate=r)
    assert grid_loads() == 1
    p.check()  # its pilots and render in one series, the reference after it
    assert grid_loads() == 1


def test_supersampled_renders_into_files_load_the_grid_once(empty_scene, grid_loads,
                                                           tmp_path):
    from PIL import Image

    p = volplot.plot("exp(-4*(x*x + y*y + z*z))", shape=(24, 24, 24), resolution=(16, 16))
    alone = p.render("publication", samples=2, path=tmp_path / "alone.png")  # no series
    assert alone.settings.supersample > 1  # saved from the downsampled float image
    images = set(bpy.data.images)
    grid_loads()
    with render_series(p.scene):
        for k in range(3):
            p.render("publication", samples=2, path=tmp_path / f"{k}.png")
    assert grid_loads() == 1  # each save went through the series' one canvas image
    assert set(bpy.data.images) == images
    for k in range(3):
        np.testing.assert_array_equal(np.asarray(Image.open(tmp_path / f"{k}.png")),
                                      np.asarray(Image.open(tmp_path / "alone.png")))


def test_views_of_a_series_load_the_grid_once(empty_scene, grid_loads):
    from volplot.camera import turntable
    from volplot.scene_camera import set_camera

    p = volplot.plot("exp(-4*(x*x + y*y + z*z))", shape=(24, 24, 24), resolution=(16, 16))
    p.render("check")
    grid_loads()
    with render_series(p.scene):
        for camera in turntable(p.camera, 3):  # a figure's panels, a turntable's frames
            set_camera(camera, p.scene)
            p.render("check")
    assert grid_loads() == 1  # the scene's camera is set only when it changes
