"""The marker volume the reader tests write in each format: one voxel at a known index."""

import numpy as np

SHAPE = (6, 5, 4)
MARK = (4, 1, 2)


def marked(dtype=np.float32, value=9):
    """A SHAPE array of zeros with ``value`` at MARK."""
    a = np.zeros(SHAPE, dtype)
    a[MARK] = value
    return a
