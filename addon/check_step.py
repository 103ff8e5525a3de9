"""The step of a check render, from an error budget measured on the scene itself.

Cycles' ray marching takes one jittered sample per step; its error against the integral
grows as the square of the step (measured on the fidelity scenes, tests/bpy/test_fidelity.py:
×4 per halving at step rates 2 → 1 → ½, ×3 at ½ → ¼). Sharp scenes need ¼ voxel (a slab's
one-voxel fall-off: RMSE 5e-3 at step rate 1), smooth ones do not (a Gaussian: 1.3e-5).
So a check first renders the scene small (``PILOT_SIDE`` pixels) at step rates 1 and ½; the
two differ by about ¾ of the error at rate 1, which then scales as rate². The check uses
the coarsest of ``RATES`` whose predicted error is within ``BUDGET``; ⅛ when none is (an
opaque surface: there the error falls only in proportion to the step).

The reference caster, the judge, gets the same treatment with a tighter budget: pilots at
½ and ¼ voxel predict its midpoint-rule error (also ∝ step²), and it marches the coarsest
of ``REFERENCE_STEPS`` within ``REFERENCE_BUDGET``.
"""

from __future__ import annotations

import numpy as np

#: Step rates a check may use, coarsest first (in voxels per step); the finest is for
#: surfaces the transfer function makes opaque, where the error falls only as the step.
RATES = (1.0, 0.5, 0.25, 0.125)
#: The largest RMSE (linear units) a check's own step may add: a third of the smooth-scene
#: agreement the fidelity tests hold Cycles to (1e-4).
BUDGET = 3e-5
#: Reference caster steps a check may use (voxels), coarsest first, and their budget.
REFERENCE_STEPS = (0.5, 0.25, 0.125)
REFERENCE_BUDGET = 1e-5
#: Longest side of the pilot renders, in pixels.
PILOT_SIDE = 64


def predicted_errors(coarse: np.ndarray, fine: np.ndarray, steps=RATES) -> dict[float, float]:
    """Predicted RMSE at each of ``steps`` from pilot images at ``steps[0]`` and half of it:
    the error at ``steps[0]`` is 4/3 of their difference (halving the step quarters it),
    and E(s) = E(steps[0])·(s/steps[0])²."""
    d = float(np.sqrt(np.mean((coarse[..., :3] - fine[..., :3]) ** 2)))
    e0 = d * 4.0 / 3.0
    return {s: e0 * (s / steps[0]) ** 2 for s in steps}


def choose(errors: dict[float, float], budget: float = BUDGET) -> float:
    """The coarsest step whose predicted error is within ``budget`` (the finest if none)."""
    steps = sorted(errors, reverse=True)
    return next((s for s in steps if errors[s] <= budget), steps[-1])


def pilot_resolution(resolution) -> tuple[int, int]:
    """The check's resolution scaled to PILOT_SIDE on its longest side (never larger)."""
    w, h = (int(v) for v in resolution)
    s = min(1.0, PILOT_SIDE / max(w, h))
    return max(1, round(w * s)), max(1, round(h * s))
