"""The caster's forked workers inside Blender: after a Cycles render (Blender's threads
running), a reference image from two worker processes equals the one from this process,
and the workers are reaped when the caster closes."""

import os

import numpy as np
import pytest

import volplot
from volplot.camera import Camera
from volplot.caster import Raycaster
from volplot.plotting import plot


def test_forked_workers_render_the_same_reference_inside_blender(empty_scene):
    vol = volplot.Volume.from_expression("exp(-3*(x*x + y*y + z*z))", ((-1, 1),) * 3,
                                         (32, 32, 32))
    p = plot(vol, view="iso", resolution=(96, 96))
    assert p.render("preview", samples=1).rgba[..., 3].max() > 0  # Cycles has run
    one = p.reference(workers=1)
    assert one[..., 3].max() > 0.1
    assert np.array_equal(one, p.reference(workers=2, tile=16))


def test_workers_are_reaped_when_the_caster_closes(empty_scene):
    vol = volplot.Volume.from_array(np.ones((8, 8, 8)))
    tf = volplot.TransferFunction.from_colormap("gray", vmin=0, vmax=1, opacity=0.5)
    with Raycaster(vol, tf) as rc:
        rc.render(Camera.frame(vol.bounds, resolution=(64, 64)), workers=2, tile=16)
        pids = list(rc._pool._pids)
        assert len(pids) == 1 and os.getpid() not in pids
    for pid in pids:
        with pytest.raises(ChildProcessError):
            os.waitpid(pid, os.WNOHANG)
