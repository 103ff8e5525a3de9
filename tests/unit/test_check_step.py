"""The check's steps from an error budget (volplot.check_step) and the caster's with_step."""

import numpy as np
import pytest

import volplot
from volplot import check_step
from volplot.camera import Camera
from volplot.caster import Raycaster
from volplot.errors import VolplotError
from volplot.transfer import TransferFunction

pytestmark = pytest.mark.unit


def test_errors_scale_as_the_square_of_the_step():
    coarse = np.zeros((4, 4, 4))
    fine = coarse + 3e-5  # the pilots differ by 3e-5: E(1) = 4e-5, E(½) = 1e-5, E(¼) = 2.5e-6
    errors = check_step.predicted_errors([coarse, fine])
    assert errors == pytest.approx({2.0: 1.6e-4, 1.0: 4e-5, 0.5: 1e-5, 0.25: 2.5e-6,
                                    0.125: 6.25e-7, 0.0625: 1.5625e-7})
    assert check_step.choose(errors, 3e-5) == 0.5
    assert check_step.choose(errors, 2e-4) == 2.0
    assert check_step.choose({1.0: 1.0, 0.5: 0.5, 0.25: 0.1}, 1e-3) == 0.25  # the finest if none
    ref = check_step.predicted_errors([coarse, coarse + 6e-5], 0.5,
                                     check_step.REFERENCE_STEPS)
    assert ref[0.25] == pytest.approx(2e-5)  # E(½) = 8e-5, over a 1e-5 budget at ¼ too
    assert check_step.choose(ref, 1e-5) == 0.125
    assert check_step.choose(ref, 1e-6) == 0.0625  # the finest when none is within
    assert check_step.pilot_resolution((512, 256)) == (64, 32)
    assert check_step.pilot_resolution((40, 30)) == (40, 30)


def pilot_renders(order: float, error_at_1: float):
    """A stand-in for a pilot render whose image is off the integral (zeros) by
    error_at_1 · step^order, and the steps it was asked for."""
    asked = []

    def render(step):
        asked.append(step)
        return np.full((4, 4, 3), error_at_1 * step**order)
    return render, asked


@pytest.mark.parametrize("order, error_at_1, expected, pilots", [
    (2.0, 2e-5, 2.0, [1.0, 0.5]),  # smooth: E(2) = 8e-5, within 2.5e-4; two pilots
    (2.0, 4e-3, 0.25, [1.0, 0.5, 0.25]),  # sharp: E(¼) = 2.5e-4; the third pilot agrees on p
    (1.0, 4e-3, 0.0625, [1.0, 0.5, 0.25]),  # a surface: E(s) = 4e-3·s, the finest it may use
    (1.0, 2e-3, 0.125, [1.0, 0.5, 0.25]),  # E(⅛) = 2.5e-4; at p = 2 it would take ¼ (5e-4)
])
def test_a_third_pilot_measures_how_fast_the_error_falls(order, error_at_1, expected, pilots):
    render, asked = pilot_renders(order, error_at_1)
    assert check_step.step_for(render, 2.5e-4) == expected
    assert asked == pilots
    images = [render(s) for s in pilots]
    truth = {s: error_at_1 * s**order for s in check_step.RATES}
    if len(pilots) == 3:  # the measured order predicts every step's error
        assert check_step.predicted_errors(images) == pytest.approx(truth)


def test_the_budgets_are_shares_of_the_tolerance():
    cycles, reference = check_step.budgets(4e-4)
    assert (cycles, reference) == pytest.approx((1e-4, 1e-4))
    # the check's own error moves the line a real difference fails at by under 7 %
    assert np.sqrt(1 - (cycles**2 + reference**2) / 4e-4**2) > 0.93


@pytest.mark.parametrize("bad", [0, -1e-3, float("nan"), float("inf"), "1e-3", True])
def test_a_tolerance_that_is_not_a_positive_number_is_refused(bad):
    with pytest.raises(VolplotError, match=r"tolerance=.*give the largest RMSE that passes"):
        check_step.budgets(bad)


def test_a_caster_with_another_step_renders_as_a_new_one():
    volume = volplot.Volume.from_expression("exp(-4*(x*x + y*y + z*z))", ((-1, 1),) * 3,
                                            (24, 24, 24))
    tf = TransferFunction.from_colormap("viridis", vmin=0, vmax=1, opacity="linear",
                                        unit_distance=0.3)
    camera = Camera.frame(volume.bounds, view="iso", resolution=(24, 24))
    step = 0.25 * volume.spacing[0]
    with Raycaster(volume, tf) as base, base.with_step(step) as other, \
            Raycaster(volume, tf, step=step) as new:
        a, b = other.render(camera, workers=1), new.render(camera, workers=1)
        assert base.step != step and np.array_equal(a, b)
    with Raycaster(volume, tf, preintegrated=True) as pre, pytest.raises(VolplotError):
        pre.with_step(step)
