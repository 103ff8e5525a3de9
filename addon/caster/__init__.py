"""The numpy reference renderer: the emission–absorption integral that Cycles computes.

Optical model (design.md): extinction ``σ(s) = −ln(1 − α(s)) / unit_distance`` per world
unit, emission ``c(s)·σ(s)``, ``L = ∫ c σ T ds + T_total · background``, ``T = exp(−∫σ)``.

Sampling. The field is the trilinear interpolation of the voxel-centre samples with the
volume's ``background`` (the grid background, usually 0) outside the array, so it reaches
the background one voxel beyond the last centre;
each ray is clipped (slab test) to that dilated box and to the camera's clip range. The
interval ``[t0, t1]`` is split into ``K = ceil((t1 − t0)/step)`` EQUAL steps of length
``h = (t1 − t0)/K ≤ step`` and each step is sampled at its centre (midpoint rule: error
O(h²), exact for a constant field), with ``α_step = 1 − exp(−σ(s)·h)``. Classification
comes after interpolation (post-classification) from a lookup table of σ and linear colour
with linear interpolation between ``lut_size`` entries spanning every value a sample can take
(the data range and the background), built with ``tf.evaluate`` so the TF's own handling
of values outside ``[vmin, vmax]`` is kept. Compositing is front to back (Eq. 6–7), all
active rays of a batch advancing one step together (slice-based order); rays that leave
the box or pass ``early_termination`` opacity are dropped from the working set.

Empty-space skipping uses 2³ blocks of the padded grid, each with the value range of its
cells' corners (so trilinear support is covered): a block is empty where its largest σ over
that range is exactly 0, and each block keeps a lower bound on its Chebyshev distance to the
nearest non-empty one (its reach). Each ray jumps over cubes of empty blocks to its first
non-empty block (rays that meet none are culled) and again wherever a sample with σ = 0 lies
in an empty block; the samples jumped over lie inside empty blocks by a margin far above the
rounding of their positions, so the image is bit-identical to marching every step.

Pre-integration (Engel et al. 2001) uses fixed steps of length ``step`` (the last one
shorter), the value linear between the samples at both ends, and a table over (front, back)
value of the segment's opacity and premultiplied colour integrated with fine sub-steps.

>>> import numpy as np, volplot
>>> from volplot.camera import Camera
>>> v = volplot.Volume.from_array(np.ones((8, 8, 8)))
>>> class TF:  # any object with evaluate(s) -> (rgb, alpha) and unit_distance
...     unit_distance = 1.0
...     def evaluate(self, s):
...         s = np.asarray(s, float)
...         return np.ones(s.shape + (3,)), np.clip(s, 0, 1) * 0.5
>>> cam = Camera.frame(v.bounds, view="+x", resolution=(16, 16))
>>> img = raycast(v, TF(), cam)
>>> img.shape
(16, 16, 4)
"""

from __future__ import annotations

import numpy as np

from .raycaster import MODES, Raycaster


def raycast(volume, tf, camera, step=None, background=(0.0, 0.0, 0.0), early_termination=0.99,
            preintegrated=False, clip_planes=(), clip_box=None, mode="emission_absorption",
            light_direction=None, workers=None, tile=64, lut_size=4096,
            empty_space_skipping=True, lighting=(0.3, 0.7, 0.0, 32.0)) -> np.ndarray:
    """Render ``volume`` through ``tf`` seen by ``camera``: float32 (H, W, 4) linear RGBA.

    Row 0 is the top of the image; alpha is 1 − transmittance; RGB is composited over
    ``background`` (linear RGB; ``'transparent'`` means black, i.e. premultiplied RGB).
    ``step`` defaults to half the smallest spacing. ``clip_planes`` is a sequence of
    ``(point, normal)`` pairs in world coordinates keeping the side the normal points to
    (``(x − point)·normal ≥ 0``); ``clip_box`` ``(min, max)`` keeps the inside; both multiply
    σ at each sample point, as the Cycles material does. ``mode``: 'emission_absorption',
    'lit' (colour × (ambient + diffuse·|n·l|) + specular·|n·h|^shininess with
    ``lighting = (ambient, diffuse, specular, shininess)``, n the normalised central-difference
    gradient of the interpolated field, l ``light_direction`` pointing towards the light,
    default a headlight), 'mip' (TF colour of the largest value on the ray, alpha 1 where
    the ray meets the box) or 'average' (TF colour of the length-weighted mean value).
    ``workers`` (default: all cores) each render one batch, every n-th diagonal of the grid of
    ``tile`` × ``tile`` pixel tiles; the image depends on neither. See the module docstring
    for the integration rule and why the workers are processes.

    >>> import numpy as np, volplot
    >>> from volplot.camera import Camera
    >>> tf = volplot.TransferFunction.from_colormap("gray", vmin=0, vmax=1, opacity=0.5,
    ...                                           unit_distance=1.0)
    >>> v = volplot.Volume.from_array(np.ones((4, 4, 4)))
    >>> img = raycast(v, tf, Camera.frame(v.bounds, "+z", resolution=(8, 8)))
    >>> float(img[4, 4, 3]) > 0.9
    True
    """
    with Raycaster(volume, tf, step=step, preintegrated=preintegrated,
                   clip_planes=clip_planes, clip_box=clip_box, mode=mode, lut_size=lut_size,
                   empty_space_skipping=empty_space_skipping, lighting=lighting) as caster:
        return caster.render(camera, background=background,
                             early_termination=early_termination,
                             light_direction=light_direction, workers=workers, tile=tile)


__all__ = ["MODES", "Raycaster", "raycast"]
