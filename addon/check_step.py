"""The step of a check render, from an error budget measured on the scene itself.

Cycles' ray marching takes one jittered sample per step; its error against the integral
grows as the square of the step (measured on the fidelity scenes, tests/bpy/test_fidelity.py:
×4 per halving at step rates 2 → 1 → ½, ×3 at ½ → ¼). Sharp scenes need ¼ voxel (a slab's
one-voxel fall-off: RMSE 5e-3 at step rate 1), smooth ones do not (a Gaussian: 1.3e-5).
So a check first renders the scene small (``PILOT_SIDE`` pixels) at step rates 1 and ½; the
two differ by about ¾ of the error at rate 1, which then scales as rate². The check uses
the coarsest of ``RATES`` whose predicted error is within its budget; ⅛ when none is (an
opaque surface: there the error falls only in proportion to the step).

The reference caster, the judge, gets the same treatment with a tighter budget: pilots at
½ and ¼ voxel predict its midpoint-rule error (also ∝ step²), and it marches the coarsest
of ``REFERENCE_STEPS`` within its budget.

The budgets are shares of the tolerance the check is judged by (:func:`budgets`). A real
difference between Cycles and the integral and the check's own step errors add in
quadrature, so with shares ¼ and ⅒ the check's own error, √(¼² + ⅒²) = 0.27 of the
tolerance, lets every real difference above 0.96 of the tolerance fail it.
"""

from __future__ import annotations

import numpy as np

from .errors import RenderError

#: The largest RMSE (linear units) that passes a check: `volplot check --tolerance`'s
#: default and the verdict of the panel's Check.
TOLERANCE = 1e-3
#: Step rates a check may use (voxels per step), coarsest first; the finest is for surfaces
#: the transfer function makes opaque, where the error falls only as the step.
RATES = (2.0, 1.0, 0.5, 0.25, 0.125)
#: Shares of the tolerance that the steps of Cycles and of the reference caster may add.
CYCLES_SHARE, REFERENCE_SHARE = 0.25, 0.1
#: Reference caster steps a check may use (voxels), coarsest first.
REFERENCE_STEPS = (0.5, 0.25, 0.125)
#: Longest side of the pilot renders, in pixels.
PILOT_SIDE = 64


def budgets(tolerance: float = TOLERANCE) -> tuple[float, float]:
    """The RMSE budgets (Cycles', the reference caster's) of a check judged by ``tolerance``.

    >>> budgets()
    (0.00025, 0.0001)
    """
    if isinstance(tolerance, bool) or not isinstance(tolerance, (int, float)) \
            or not 0 < tolerance < np.inf:
        raise RenderError(f"tolerance={tolerance!r}: give the largest RMSE that passes, a "
                          f"number above 0 (the default is {TOLERANCE:g})")
    return CYCLES_SHARE * tolerance, REFERENCE_SHARE * tolerance


def predicted_errors(coarse: np.ndarray, fine: np.ndarray, pilot: float = 1.0,
                     steps=RATES) -> dict[float, float]:
    """Predicted RMSE at each of ``steps`` from pilot images at step ``pilot`` and half of
    it: the error at ``pilot`` is 4/3 of their difference (halving the step quarters it),
    and E(s) = E(pilot)·(s/pilot)²."""
    d = float(np.sqrt(np.mean((coarse[..., :3] - fine[..., :3]) ** 2)))
    e0 = d * 4.0 / 3.0
    return {s: e0 * (s / pilot) ** 2 for s in steps}


def choose(errors: dict[float, float], budget: float) -> float:
    """The coarsest step whose predicted error is within ``budget`` (the finest if none)."""
    steps = sorted(errors, reverse=True)
    return next((s for s in steps if errors[s] <= budget), steps[-1])


def pilot_resolution(resolution) -> tuple[int, int]:
    """The check's resolution scaled to PILOT_SIDE on its longest side (never larger)."""
    w, h = (int(v) for v in resolution)
    s = min(1.0, PILOT_SIDE / max(w, h))
    return max(1, round(w * s)), max(1, round(h * s))
