"""The reference caster agrees with VTK's fixed-point ray caster on the paper's function."""

import numpy as np
import pytest

import volplot
from volplot.camera import Camera
from volplot.caster import raycast
from volplot.transfer import TransferFunction
from volplot.vtk_peer import VTKPeer


@pytest.mark.parametrize("projection", ["PERSP", "ORTHO"])
def test_caster_matches_vtk_within_one_level(projection):
    v = volplot.Volume.from_expression("x**2 + y**2 + z**2 - x**4 - y**4 - z**4",
                                       ((-1, 1),) * 3, (64, 64, 64))
    tf = TransferFunction.from_colormap(
        "viridis", vmin=0, vmax=v.value_range[1], unit_distance=0.1,
        opacity=("threshold", {"at": 180 / 255, "ramp": True}))
    cam = Camera.frame(v.bounds, view="iso", projection=projection, resolution=(128, 128))
    step = 0.25 * v.spacing[0]
    peer = VTKPeer(v, tf, cam, step=step)
    try:
        _, vtk_rgb = peer.render()
    finally:
        peer.close()
    ours = raycast(v, tf, cam, step=step, early_termination=1.0)[..., :3]
    diff = np.abs(np.clip(ours, 0, 1) * 255 - vtk_rgb.astype(float))
    assert ours.max() > 0.2  # the lobes are visible
    assert diff.mean() <= 1.0, diff.mean()
