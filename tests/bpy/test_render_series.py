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
