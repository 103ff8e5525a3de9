"""Pre-integration (Engel et al. 2001): per (front, back) value of a segment of one step,
its opacity and premultiplied colour, integrated with fine sub-steps."""

from __future__ import annotations

import numpy as np

TABLE = 256  # table size per axis
_SUB = 64  # sub-steps per segment when building the table


def preintegrate(sigma, rgb, step):
    """Tables (P, P) of segment opacity and premultiplied colour for a segment of ``step``."""
    p, m = TABLE, _SUB
    n = len(sigma)
    nodes = np.linspace(0.0, n - 1.0, p)  # LUT index of each table node
    u = (np.arange(m) + 0.5) / m
    tab_a = np.empty((p, p))
    tab_c = np.empty((3, p, p))
    dt = step / m
    for row in range(p):
        x = nodes[row] + (nodes[None, :] - nodes[row]) * u[:, None]  # (m, p) LUT positions
        sig = np.interp(x, np.arange(n), sigma)
        a = -np.expm1(-sig * dt)
        trans = np.cumprod(np.vstack([np.ones((1, p)), 1.0 - a[:-1]]), axis=0)
        w = a * trans
        for ch in range(3):
            tab_c[ch, row] = (w * np.interp(x, np.arange(n), rgb[:, ch])).sum(0)
        tab_a[row] = -np.expm1(-sig.sum(0) * dt)
    return tab_a.astype(np.float32).ravel(), [t.astype(np.float32).ravel() for t in tab_c]



def bilinear(table, cell, p, fx, fy):
    a = table.take(cell)
    b = table.take(cell + 1)
    c = table.take(cell + p)
    d = table.take(cell + p + 1)
    lo = a + fy * (b - a)
    return lo + fx * (c + fy * (d - c) - lo)

