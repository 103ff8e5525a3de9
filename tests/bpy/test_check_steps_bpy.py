"""A check picks its steps from its own pilot renders (volplot.check_step): coarse for a
smooth scene, the finest (⅛ voxel) for a sharp one, and agrees with the integral either
way."""

import numpy as np

import volplot
from volplot.transfer import TransferFunction


def test_smooth_scene_is_checked_at_a_coarse_step_and_a_sharp_one_at_a_fine_one(empty_scene):
    smooth = volplot.Volume.from_expression("exp(-(x*x + y*y + z*z) / (2 * 0.3**2))",
                                            ((-1, 1),) * 3, (40, 40, 40))
    p = volplot.plot(smooth, cmap=TransferFunction.from_colormap(
        "inferno", vmin=0, vmax=1, opacity=("linear", {"high": 0.6}), unit_distance=0.3),
        view="iso", resolution=(64, 64), fit="grid", empty=True)
    # measured: 1.3e-5 at step rate 1, so 5e-5 predicted at 2, within 2.5e-4 (¼ of 1e-3)
    assert p.check_step_rate() == 2.0
    assert p.check().rmse < 1e-4
    # judged by a tolerance ten times tighter, the same check marches finer
    assert p.check_step_rate(tolerance=1e-4) == 1.0
    a = np.zeros((32, 32, 32), np.float32)
    a[:, :, 10:22] = 1.0  # a slab: a one-voxel fall-off on its faces
    q = volplot.plot(volplot.Volume.from_array(a, spacing=(0.05,) * 3, origin=(-0.775,) * 3),
                     cmap=TransferFunction.from_colormap("gray", vmin=0, vmax=1, unit_distance=0.1,
                                                         opacity=("linear", {"high": 0.3})),
                     view="iso", resolution=(64, 64), fit="grid", empty=True)
    # measured: 5e-3 at step rate 1, 3.7e-4 at ¼: none within the 2.5e-4 budget, so the finest
    assert q.check_step_rate() == 0.125
    assert q.check().rmse < 1e-3


def test_an_opaque_surface_passes_its_check(empty_scene):
    """The README's x*x - y*y + z in the default look: its faces are opaque within a voxel,
    so the error falls about as the step, not its square. Two pilots (p = 2) chose ⅛ voxel
    for Cycles and the reference, and the check failed at 1.07e-3; the third pilot measures
    the order and both march 1/16 (4.96e-4 measured)."""
    p = volplot.plot("x*x - y*y + z", shape=(48, 48, 48), resolution=(64, 64), empty=True)
    assert p.check_step_rate() == 0.0625
    assert p.check().rmse < 1e-3


def test_the_reference_marches_the_coarsest_step_within_its_budget(empty_scene):
    """The judge's own step (check_step.REFERENCE_STEPS, from its pilots): one voxel for a
    smooth scene, ¼ or finer for a slab's one-voxel faces; at either, its image is within
    its budget of the integral (the caster at 1/32 voxel)."""
    from volplot.caster import Raycaster
    from volplot.check_step import budgets
    from volplot.plotting import _reference_step, cycles_transfer, read_camera

    smooth = volplot.Volume.from_expression("exp(-(x*x + y*y + z*z) / (2 * 0.3**2))",
                                            ((-1, 1),) * 3, (40, 40, 40))
    a = np.zeros((32, 32, 32), np.float32)
    a[:, :, 10:22] = 1.0
    slab = volplot.Volume.from_array(a, spacing=(0.05,) * 3, origin=(-0.775,) * 3)
    budget, options = budgets()[1], {"early_termination": 1.0}
    for volume, coarsest, cmap, high in ((smooth, 1.0, "inferno", 0.6),
                                         (slab, 0.25, "gray", 0.3)):
        p = volplot.plot(volume, cmap=TransferFunction.from_colormap(
            cmap, vmin=0, vmax=1, opacity=("linear", {"high": high}), unit_distance=0.2),
            view="iso", resolution=(64, 64), fit="grid", empty=True)
        camera, voxel = read_camera(p.scene), min(volume.spacing)
        with Raycaster(volume, cycles_transfer(p.object.data.materials[0])) as caster:
            step = _reference_step(caster, camera, (0, 0, 0), budget, options)
            image, truth = (caster.with_step(s).render(camera, early_termination=1.0)
                            for s in (step, voxel / 32))
        rmse = float(np.sqrt(np.mean((image[..., :3] - truth[..., :3]) ** 2)))
        assert (step / voxel == 1.0) if coarsest == 1.0 else (step / voxel <= coarsest)
        assert rmse <= budget, (step / voxel, rmse)
