"""The caster's trilinear sampling: the padded grid laid out so that one gather fetches
several corners, and linear lookup tables."""

from __future__ import annotations

import numpy as np

_QUAD_BYTES = 2**30  # largest grid stored as corner quads (16 bytes per padded voxel)
_PAIR_BYTES = 2**32  # largest stored as corner pairs (8 bytes); above, plain float32 (4)


def padded_values(shape, slabs, background=0.0) -> np.ndarray:
    """The values padded with the background (1 layer low, 2 high), float32, filled from
    x-slabs ``(i0, block)`` (a lazy source is never read whole); its interior
    ``[1:n + 1]`` per axis is the data."""
    n = np.array(shape)
    padded = np.full(tuple(n + 3), background, np.float32)
    for i0, block in slabs:
        padded[1 + i0:1 + i0 + len(block), 1:n[1] + 1, 1:n[2] + 1] = block
    return padded


def corner_grid(data, background=0.0):
    """:func:`corner_layout` of ``data`` padded with ``background``."""
    return corner_layout(padded_values(data.shape, [(0, data)], background))


def corner_layout(padded):
    """A :func:`padded_values` grid flattened so that one gather fetches several trilinear
    corners: complex128 quads (v[j, k], v[j, k + 1], v[j + 1, k], v[j + 1, k + 1]) of
    float32, two gathers per sample, up to ``_QUAD_BYTES``; then half the memory as
    complex64 pairs (v[k], v[k + 1]), four gathers, up to ``_PAIR_BYTES``; above that
    (1024³ and up) the padded values themselves, eight gathers, in the same memory."""
    flat = padded.ravel()
    sy = int(padded.shape[2])
    strides = (int(padded.shape[1] * sy), sy)
    # np.empty, not np.zeros: on Linux numpy asks for huge pages (madvise) for a large empty
    # array, not a zeroed one, and the fewer page faults make the copies below 2.5× faster
    # (256³); only the corners past the end need zeros
    if 16 * flat.size <= _QUAD_BYTES:
        quads = np.empty((flat.size, 4), np.float32)
        quads[flat.size - sy - 1:] = 0.0
        for c, off in enumerate((0, 1, sy, sy + 1)):
            quads[:flat.size - off, c] = flat[off:]
        return quads.view(np.complex128).ravel(), strides
    if 8 * flat.size > _PAIR_BYTES:
        return flat, strides
    pairs = np.empty(flat.size, np.complex64)
    pairs.real = flat
    pairs.imag[:-1] = flat[1:]
    pairs.imag[-1] = 0.0
    return pairs, strides


def trilinear(grid, strides, i, frac):
    """Trilinear values of a :func:`corner_grid` at cells i (3, N) and fractions frac."""
    sx, sy = strides
    fx, fy, fz = frac
    base = i[0] * sx
    base += i[1] * sy
    base += i[2]
    if grid.dtype == np.complex128:  # quads: one gather per x plane
        planes = [grid.take(b, mode="clip").view(np.float32).reshape(-1, 4).T
                  for b in (base, base + sx)]
    elif grid.dtype == np.float32:  # plain values: four gathers per x plane
        planes = [[grid.take(b + o, mode="clip") for o in (0, 1, sy, sy + 1)]
                  for b in (base, base + sx)]
    else:  # pairs: two gathers per x plane
        planes = []
        for b in (base, base + sx):
            lo, hi = grid.take(b, mode="clip"), grid.take(b + sy, mode="clip")
            planes.append((lo.real, lo.imag, hi.real, hi.imag))
    out = []
    for a, b, c, d in planes:  # z, then y, within each x plane
        b = b - a
        b *= fz
        b += a
        d = d - c
        d *= fz
        d += c
        d -= b
        d *= fy
        d += b
        out.append(d)
    c0, c1 = out
    c1 -= c0
    c1 *= fx
    c1 += c0
    return c1


def rows(*quantities):
    """A lookup table (C, n) float32 with one row per quantity."""
    return np.ascontiguousarray(np.stack(quantities), np.float32)


def lerp_rows(table, j, f):
    """Each row of ``table`` linear between entries j and j + 1 (the last entry repeats):
    (C, N)."""
    lo = table.take(j, axis=1)
    out = table.take(j + 1, axis=1, mode="clip")
    out -= lo
    out *= f
    out += lo
    return out


def sample_range(data, background=0.0):
    """Values a trilinear sample can take: the data range and the background. A range
    too narrow for float32 table indices (a width near the smallest floats, whose
    reciprocal overflows) counts as a single value."""
    lo = min(float(np.min(data)), background)
    hi = max(float(np.max(data)), background)
    if hi > lo and (hi - lo) * float(np.finfo(np.float32).max) < 2.0**16:
        hi = lo
    return lo, hi

