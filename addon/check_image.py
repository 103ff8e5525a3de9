"""The picture of a check: the Cycles render, the reference caster's image and their
difference (amplified), side by side, for a person to look at.

>>> import numpy as np
>>> a = np.zeros((4, 6, 4), np.float32); b = a.copy(); b[0, 0, 0] = 0.01
>>> side_by_side(a, b, gain=10).shape
(4, 22, 4)
"""

from __future__ import annotations

import numpy as np

#: Pixels between the three panels.
GAP = 2
#: Default amplification of |Cycles − reference|.
GAIN = 10.0


def side_by_side(cycles: np.ndarray, reference: np.ndarray, gain: float = GAIN) -> np.ndarray:
    """Linear RGBA (H, 3W + 2·GAP, 4), row 0 at the top: Cycles, reference and
    ``gain`` × |Cycles − reference| (RGB), each opaque, on a mid-grey gutter."""
    if cycles.shape != reference.shape:
        raise ValueError(f"images differ in shape: {cycles.shape} and {reference.shape}")
    h, w = cycles.shape[:2]
    out = np.full((h, 3 * w + 2 * GAP, 4), 0.2, np.float32)
    out[..., 3] = 1.0
    diff = np.clip(np.abs(cycles[..., :3] - reference[..., :3]) * gain, 0.0, 1.0)
    for i, panel in enumerate((cycles[..., :3], reference[..., :3], diff)):
        x = i * (w + GAP)
        out[:, x:x + w, :3] = panel
    return out
