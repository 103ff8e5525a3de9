"""Ray geometry for the caster: the slab test, clip half-spaces in index space, and each
worker's batch of pixels."""

from __future__ import annotations

import functools

import numpy as np

from ..errors import VolplotError


@functools.lru_cache(maxsize=8)
def pixel_batches(h, w, tile, workers):
    """Flat pixel indices of each worker's batch: the tiles on every n-th diagonal of the
    grid of ``tile`` × ``tile`` tiles (n workers, at most one per diagonal), in Morton
    order, so that rays next to each other in a batch sample nearby voxels."""
    diagonal = (np.arange(h)[:, None] // tile + np.arange(w)[None, :] // tile).ravel()
    n = max(min(workers, int(diagonal.max()) + 1), 1)
    rows, cols = np.divmod(np.arange(h * w), w)
    z = np.zeros(h * w, np.int64)  # interleaved bits of row and column
    for bit in range(16):
        z |= ((cols >> bit) & 1) << (2 * bit)
        z |= ((rows >> bit) & 1) << (2 * bit + 1)
    order = np.argsort(z, kind="stable")
    out = tuple(order[diagonal[order] % n == g] for g in range(n))
    for px in out:
        px.flags.writeable = False  # cached: shared by every render of this size
    return out


def slab(oq, dq, top):
    """Entry and exit distances of rays (3, N) through the box [0, top] (padded index space)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / dq
        ta = -oq * inv
        tb = (np.asarray(top, float)[:, None] - oq) * inv
    lo, hi = np.minimum(ta, tb), np.maximum(ta, tb)
    axis, ray = np.nonzero(dq == 0)
    if ray.size:  # parallel to a slab: all or nothing
        o = oq[axis, ray]
        inside = (o >= 0) & (o <= np.asarray(top, float)[axis])
        lo[axis, ray] = np.where(inside, -np.inf, np.inf)
        hi[axis, ray] = np.where(inside, np.inf, -np.inf)
    return lo.max(0), hi.min(0)


#: Width of a clip surface, in voxels (the smallest spacing): the inside weight rises
#: linearly from 0 to 1 across it, centred on the surface. A hard cut through a dense
#: medium makes a ray-marched integral converge only as the step (a check of the MRI
#: clipped in half stayed at RMSE 2.6e-3 at ⅛-voxel steps); a ramp as wide as the data's
#: own trilinear cells is continuous, so Cycles and the reference converge together.
CLIP_RAMP_VOXELS = 1.0


def clip_halfspaces(planes, box, origin, spacing):
    """Half-spaces ``a·q + b ≥ 0`` in padded index coordinates q, with a·q + b the signed
    world distance to the surface (unit normals)."""
    out = []

    def add(point, normal):
        point = np.asarray(point, float)
        normal = np.asarray(normal, float)
        if point.shape != (3,) or normal.shape != (3,) or not np.any(normal):
            raise VolplotError(f"clip plane ({point!r}, {normal!r}) must be a point and a "
                               "non-zero normal, each three numbers")
        # world x = origin + (q − 1)·spacing
        normal = normal / np.linalg.norm(normal)
        a = normal * spacing
        b = float(np.dot(origin - spacing - point, normal))
        out.append((a.astype(np.float32), np.float32(b)))

    for plane in planes:
        point, normal = plane
        add(point, normal)
    if box is not None:
        lo, hi = (np.asarray(v, float) for v in box)
        for axis in range(3):
            e = np.zeros(3)
            e[axis] = 1.0
            add(lo, e)
            add(hi, -e)
    return out
