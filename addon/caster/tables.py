"""What the caster classifies with: the transfer function's σ and colour tables over every
value a sample can take, label maps as extinction and emission fields, extra fields."""

from __future__ import annotations

import numpy as np

from ..errors import VolplotError
from ..transfer import ALPHA_MAX
from .sampling import corner_grid


def tables(tf, lo, hi, n, unit_distance):
    values = np.linspace(lo, hi, n - 1) if hi > lo else np.full(n - 1, lo)
    rgb, alpha = tf.evaluate(values)
    rgb = np.broadcast_to(np.asarray(rgb, float), (n - 1, 3))
    alpha = np.clip(np.broadcast_to(np.asarray(alpha, float), (n - 1,)), 0.0, ALPHA_MAX)
    sigma = -np.log1p(-alpha) / unit_distance
    return sigma, np.ascontiguousarray(rgb), alpha


class Extinction:
    """A stand-in transfer function whose extinction is the sample value itself."""

    def __init__(self, unit_distance):
        self.unit_distance = unit_distance

    def evaluate(self, s):
        s = np.asarray(s, float)
        return np.zeros(s.shape + (3,)), -np.expm1(-s * self.unit_distance)


def label_fields(volume, tf, unit_distance):
    """Label maps as Cycles renders them (volplot.material.labels_spec): extinction
    S = Σ σ_k·[label = k] and emission E = Σ c_k σ_k·[label = k] over the classes with
    σ_k > 0, both trilinear in the class indicators (made here from the labels, not read
    from the grids Cycles reads). Returns (S, the three E channels as pair grids, a TF with
    σ(s) = s)."""
    data = np.asarray(volume.array())
    total = np.zeros(data.shape, np.float32)
    emission = np.zeros((3,) + data.shape, np.float32)
    for k in np.unique(data):
        sigma = float(tf.extinction(np.float64(k), unit_distance))
        if sigma <= 0:
            continue
        rgb = np.asarray(tf.evaluate(np.float64(k))[0], np.float32)
        ind = (data == k).astype(np.float32) * np.float32(sigma)
        total += ind
        emission += rgb[:, None, None, None] * ind
    return total, [corner_grid(e)[0] for e in emission], Extinction(unit_distance)


def field(volume, name):
    fields = getattr(volume, "fields", {}) or {}
    if name not in fields:
        raise VolplotError(f"the transfer function needs the field {name!r} but the volume has "
                           f"{sorted(fields) or 'no extra fields'}; add it (for example "
                           "volume.with_gradient_magnitude() or volume.with_field(name, values))")
    return np.asarray(fields[name], np.float32)

