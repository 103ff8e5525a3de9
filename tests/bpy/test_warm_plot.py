"""The frames of a turntable share one plot (render_job.WarmPlot): it is made once, gives
each frame the pixels the frame gets alone, and is removed with everything it made, after
the run and after a frame that fails."""

import dataclasses

import bpy
import numpy as np
import pytest
from PIL import Image

import volplot
import volplot.plotting
from volplot import animation, render_job
from volplot.frames import jobs_from_recipes, render_frames
from volplot.render_settings import preset
from volplot.transfer import TransferFunction

KINDS = ("scenes", "objects", "volumes", "materials", "worlds", "images", "cameras",
         "lights", "node_groups")


def _blocks():
    return {kind: set(getattr(bpy.data, kind)) for kind in KINDS}


@pytest.fixture
def plots_made(monkeypatch):
    """How many plots volplot.plot made since the test began (``.names``: their objects'
    names)."""
    made = []
    plot = volplot.plotting.plot

    def counted(*args, **kwargs):
        p = plot(*args, **kwargs)
        made.append(p.object.name)
        return p

    monkeypatch.setattr(volplot.plotting, "plot", counted)

    def count():
        return len(made)

    count.names = made
    return count


def _turntable(blob, folder, cmap="viridis", frames=3):
    volume = volplot.load(blob)
    tf = TransferFunction.from_colormap(cmap, data=volume.array(), opacity="linear",
                                        opacity_from="20%")
    camera = volplot.Camera.frame(volume.bounds, view="iso", resolution=(40, 40))
    recipe = render_job.recipe_for(str(blob), volume, tf, [camera],
                                   preset("publication", samples=2), {}, folder)
    return animation.turntable(recipe, volume, frames)


def _pixels(path):
    return np.asarray(Image.open(path))


def test_a_turntable_is_one_plot_whose_frames_are_those_made_alone(blob, tmp_path,
                                                                   plots_made):
    out = tmp_path / "spin" / "f.png"
    recipes = _turntable(blob, out.parent) + _turntable(blob, out.parent, "magma", 2)
    jobs = jobs_from_recipes(recipes, out)
    before = _blocks()
    report = render_frames(jobs, workers=0, progress=False)
    assert report.ok and report.rendered == list(range(5))
    assert plots_made() == 2  # one per transfer function
    assert _blocks() == before  # the plots went with their scenes, grids and materials
    volume = volplot.load(blob)
    for k in (0, 2, 3, 4):
        alone = render_job.run(recipes[k], tmp_path / f"alone{k}.png", volume=volume)
        np.testing.assert_array_equal(_pixels(jobs[k].output), _pixels(alone.output))
    assert np.abs(_pixels(jobs[0].output).astype(int) - _pixels(jobs[1].output)).max() > 20


def test_a_frame_that_fails_takes_the_plot_with_it(blob, tmp_path, plots_made):
    out = tmp_path / "spin" / "f.png"
    recipes = _turntable(blob, out.parent)
    jobs = jobs_from_recipes(recipes, out)
    jobs[1] = dataclasses.replace(jobs[1], output=str(tmp_path / "a file" / "f.png"))
    (tmp_path / "a file").write_text("in the way")
    before = _blocks()
    report = render_frames(jobs, workers=0, retries=0, progress=False)
    assert sorted(report.rendered) == [0, 2] and list(report.failed) == [1]
    assert "cannot be made" in report.failed[1]
    assert plots_made() == 2  # frame 0's plot served frame 1, went with its failure
    assert _blocks() == before
    alone = render_job.run(recipes[2], tmp_path / "alone.png", volume=volplot.load(blob))
    np.testing.assert_array_equal(_pixels(jobs[2].output), _pixels(alone.output))


def test_a_checked_job_after_frames_plots_as_if_alone(blob, tmp_path, plots_made):
    """A job that cannot use the kept plot (a check) removes it first: its scratch volume
    has the name it has alone (Cycles' sampling depends on it), not a suffixed one."""
    recipes = _turntable(blob, tmp_path, frames=2)
    volume = volplot.load(blob)
    before = _blocks()
    with render_job.WarmPlot() as warm:
        render_job.run(recipes[0], tmp_path / "a.png", volume=volume, warm=warm)
        checked = render_job.run(recipes[1], tmp_path / "b.png", volume=volume, check=True,
                                 warm=warm)
    assert plots_made.names == [render_job.SCRATCH_NAME] * 2
    assert checked.check.rmse < 1e-3 and _blocks() == before


def test_dask_workers_remove_their_plots_when_the_run_ends(blob, tmp_path, monkeypatch):
    """On a cluster that outlives the run, each worker's kept plot (its scene, grid,
    Cycles' data and render folder) is gone when render_frames returns."""
    from volplot.frames.runner import local_cluster

    temp = tmp_path / "tmp"
    temp.mkdir()
    monkeypatch.setenv("TMPDIR", str(temp))  # the workers' temporary folders
    jobs = jobs_from_recipes(_turntable(blob, tmp_path, frames=2), tmp_path / "o" / "f.png")
    cluster, client = local_cluster(1)
    try:
        report = render_frames(jobs, scheduler=client, progress=False)
        assert report.ok and report.workers == 1
        assert not list(temp.glob("volplot-render-*"))  # the worker still runs
    finally:
        client.close()
        cluster.close()
