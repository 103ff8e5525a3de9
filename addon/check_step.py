"""The step of a check render, from an error budget measured on the scene itself.

Cycles' ray marching takes one jittered sample per step; its error against the integral
falls as a power p of the step: p = 2 on smooth data (measured on the fidelity scenes,
tests/bpy/test_fidelity.py: ×4 per halving at step rates 2 → 1 → ½, ×3 at ½ → ¼), nearer 1
where the transfer function makes a surface opaque within a voxel. Sharp scenes need ¼ voxel
or finer (a slab's one-voxel fall-off: RMSE 5e-3 at step rate 1), smooth ones do not (a
Gaussian: 1.3e-5). So a check first renders the scene small (``PILOT_SIDE`` pixels) at step
rates 1 and ½. Two images a halving apart differ by (1 − 2^−p) of the coarser one's error,
so with p = 2 these pilots predict the error at every rate. When that prediction asks for a
step finer than the pilots, a third pilot at ¼ measures p (from the ratio of the two
differences, held to [1, 2]) before the step is chosen: the coarsest of ``RATES`` whose
predicted error is within the budget, or the finest when none is.

The reference caster, the judge, gets the same treatment with pilots at 1 and ½ (and ¼)
voxel for its midpoint-rule error, marching the coarsest of ``REFERENCE_STEPS`` within its
budget: one voxel on smooth scenes (the fidelity scenes' Gaussian: 1.5e-5 from the caster at
1/32 voxel, against a budget of 2.5e-4), down to 1/16 on hard-edged ones.

The budgets are shares of the tolerance the check is judged by (:func:`budgets`): each
side's steps may add a quarter of it. A real difference between Cycles and the integral and
the check's own step errors add in quadrature, so the check's own error, √(¼² + ¼²) = 0.35
of the tolerance, lets every real difference above 0.94 of the tolerance fail it. (A tenth
for the reference doubled the panel's check of a clipped brain, ⅛ → 1/16 voxel, for an RMSE
of 1.19e-4 instead of 1.46e-4 against a tolerance of 1e-3.)
"""

from __future__ import annotations

import numpy as np

from .errors import RenderError

#: The largest RMSE (linear units) that passes a check: `volplot check --tolerance`'s
#: default and the verdict of the panel's Check.
TOLERANCE = 1e-3
#: Step rates a check may use (voxels per step), coarsest first; the finest are for surfaces
#: the transfer function makes opaque, where the error falls only about as the step.
RATES = (2.0, 1.0, 0.5, 0.25, 0.125, 0.0625)
#: The share of the tolerance that the steps of Cycles, and those of the reference caster,
#: may each add.
SHARE = 0.25
#: Reference caster steps a check may use (voxels), coarsest first.
REFERENCE_STEPS = (1.0, 0.5, 0.25, 0.125, 0.0625)
#: Longest side of the pilot renders, in pixels.
PILOT_SIDE = 64


def budgets(tolerance: float = TOLERANCE) -> tuple[float, float]:
    """The RMSE budgets (Cycles', the reference caster's) of a check judged by ``tolerance``.

    >>> budgets()
    (0.00025, 0.00025)
    """
    if isinstance(tolerance, bool) or not isinstance(tolerance, (int, float)) \
            or not 0 < tolerance < np.inf:
        raise RenderError(f"tolerance={tolerance!r}: give the largest RMSE that passes, a "
                          f"number above 0 (the default is {TOLERANCE:g})")
    return SHARE * tolerance, SHARE * tolerance


def predicted_errors(pilots, pilot: float = 1.0, steps=RATES) -> dict[float, float]:
    """Predicted RMSE at each of ``steps`` from two or three pilot images at steps ``pilot``,
    ``pilot``/2 (and ``pilot``/4): with the error ∝ step^p, neighbouring pilots differ by
    (1 − 2^−p) of the coarser one's error; p is 2 unless a third pilot measures it."""
    diffs = [float(np.sqrt(np.mean((a[..., :3] - b[..., :3]) ** 2)))
             for a, b in zip(pilots, pilots[1:])]
    order = 2.0
    if len(diffs) > 1 and diffs[-1] > 0:
        order = float(np.clip(np.log2(max(diffs[-2] / diffs[-1], 1.0)), 1.0, 2.0))
    last = pilot / 2 ** (len(diffs) - 1)  # the coarser step of the last pair
    error = diffs[-1] / (1 - 2.0 ** -order)
    return {s: error * (s / last) ** order for s in steps}


def step_for(render, budget: float, pilot: float = 1.0, steps=RATES) -> float:
    """The coarsest of ``steps`` whose error, predicted from ``render(step)``'s pilot images
    at ``pilot`` and ``pilot``/2, is within ``budget``; when that is finer than both pilots,
    a third at ``pilot``/4 measures how fast the error falls first (module docstring)."""
    images = [render(pilot), render(pilot / 2)]
    if choose(predicted_errors(images, pilot, steps), budget) < pilot / 2:
        images.append(render(pilot / 4))
    return choose(predicted_errors(images, pilot, steps), budget)


def choose(errors: dict[float, float], budget: float) -> float:
    """The coarsest step whose predicted error is within ``budget`` (the finest if none)."""
    steps = sorted(errors, reverse=True)
    return next((s for s in steps if errors[s] <= budget), steps[-1])


def pilot_resolution(resolution) -> tuple[int, int]:
    """The check's resolution scaled to PILOT_SIDE on its longest side (never larger)."""
    w, h = (int(v) for v in resolution)
    s = min(1.0, PILOT_SIDE / max(w, h))
    return max(1, round(w * s)), max(1, round(h * s))
