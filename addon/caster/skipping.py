"""Empty-space skipping for the caster: 2³ blocks of the padded grid, each with the value
range of its cells' corners and a lower bound on its Chebyshev distance to the nearest
block where σ can be non-zero (its reach); rays jump over cubes of empty blocks, and pixels
whose rays meet none keep the background."""

from __future__ import annotations

import functools

import numpy as np

SHIFT = 1  # log2 of the edge of a block, in cells
BLOCK = 1 << SHIFT
_MARGIN = 1e-3  # cells: skipped samples keep at least this far inside empty blocks
_BLOCK_CHUNK_BYTES = 32 * 2**20  # padded data per chunk of the set-up


class SkipGrid:
    """The reach of every block (flat, uint8) of a padded grid of ``n`` cells per axis placed
    at ``origin`` with ``spacing``, built from the data and the σ table over [lo, hi]."""

    def __init__(self, data, sigma, lo, hi, background, origin, spacing):
        self.n = np.array(data.shape)
        self.origin, self.spacing = origin, spacing
        self.counts = -(-(self.n + 2) // BLOCK)  # blocks per axis: the padded cells, B at a time
        self.reach, self.strides = _reach_grid(data, sigma, lo, hi, background, self.counts)
        # skipped samples keep this far inside empty blocks: far above the float32 rounding
        # of sample positions (a few ulps of the largest index)
        self.margin = np.float32(max(_MARGIN, 16 * np.spacing(np.float32(self.n.max() + 3))))

    def reach_at(self, b):
        """Reach of the blocks at block coordinates b (3, N)."""
        bx, by = self.strides
        idx = b[0] * bx
        idx += b[1] * by
        idx += b[2]
        return self.reach.take(idx)

    def exit_steps(self, q, b, r, inv):
        """Steps from the samples q (3, N) in block b to the first sample past the cube of
        blocks within reach r > 0 of b, shrunk by a margin far above the rounding of q:
        every sample skipped has σ = 0. inv: 1/step per axis, cut to ±1e30 (1e30 where the step
        is 0): a smaller |inv| only skips less."""
        side = np.where(inv > 0, b + r, b - r + 1)  # the block face the ray leaves through
        t = np.multiply(side, np.float32(BLOCK), dtype=np.float32)
        t -= q
        t *= inv
        t -= np.abs(inv) * self.margin  # the face, moved the margin back inside
        out = np.minimum(t[0], t[1], out=t[0])
        np.minimum(out, t[2], out=out)
        np.ceil(out, out=out)
        return np.clip(out, 1, 2**30, out=out).astype(np.int32)

    def enter(self, p0, dp, inv, steps):
        """First sample of each ray in a block where σ can be non-zero (≥ steps: none)."""
        k = np.zeros(len(steps), np.int32)
        ids, kk, st, q = np.arange(len(steps)), k, steps, p0
        while ids.size:  # the rays not yet known to be in a non-empty block or past the end
            b = q.astype(np.int32) >> SHIFT
            r = self.reach_at(b)
            go = np.flatnonzero((r > 0) & (kk < st))
            ids, kk, st, r = ids[go], kk[go], st[go], r[go]
            p0, dp, inv, q, b = (x.take(go, axis=1) for x in (p0, dp, inv, q, b))
            kk += self.exit_steps(q, b, r, inv)
            k[ids] = kk
            q = np.minimum(kk, st - 1).astype(np.float32) * dp  # as _march computes it
            q += p0
        return k

    def coverage(self, camera):
        """Pixels whose ray may meet a block where σ can be non-zero: a conservative mask
        (h·w,) from the pixel boxes of the projected super-blocks (2³ blocks grouped until
        about 33³ are left) that hold such blocks; None where a super-block reaches
        behind the near clip plane (a projection would not bound it)."""
        occupied, edges = self._super_blocks
        if not occupied.any():
            return np.zeros(camera.resolution[0] * camera.resolution[1], bool)
        x, y, depth = camera.project_grid(*edges)
        box = []
        for v, pick in ((x, np.minimum), (x, np.maximum), (y, np.minimum), (y, np.maximum),
                        (depth, np.minimum)):  # over each super-block's 8 corners, per axis
            v = pick(v[:-1], v[1:])
            v = pick(v[:, :-1], v[:, 1:])
            box.append(pick(v[:, :, :-1], v[:, :, 1:])[occupied])
        x0, x1, y0, y1, near = box
        if not np.all(near > camera.clip_start):
            return None
        w, h = camera.resolution
        eps = 1e-3  # pixels: far above the rounding of the projection
        c0 = np.clip(np.ceil(x0 - eps), 0, w).astype(np.intp)
        c1 = np.clip(np.floor(x1 + eps) + 1, 0, w).astype(np.intp)
        r0 = np.clip(np.ceil(y0 - eps), 0, h).astype(np.intp)
        r1 = np.clip(np.floor(y1 + eps) + 1, 0, h).astype(np.intp)
        keep = (c1 > c0) & (r1 > r0)
        c0, c1, r0, r1 = c0[keep], c1[keep], r0[keep], r1[keep]
        # each rectangle as +1/−1 at its corners; two running sums count the rectangles
        corners = np.concatenate([r0 * (w + 1) + c0, r0 * (w + 1) + c1,
                                  r1 * (w + 1) + c0, r1 * (w + 1) + c1])
        signs = np.repeat([1.0, -1.0, -1.0, 1.0], len(c0))
        count = np.bincount(corners, signs, minlength=(h + 1) * (w + 1)).astype(np.int32)
        count = count.reshape(h + 1, w + 1)
        np.cumsum(count, axis=0, out=count)
        np.cumsum(count, axis=1, out=count)
        return (count[:h, :w] > 0).ravel()

    @functools.cached_property
    def _super_blocks(self):
        """(occupied (m, m, m), world edges per axis) of super-blocks of G³ skipping blocks,
        G the smallest power of two leaving at most 33 per axis."""
        nb = self.counts
        near = self.reach.reshape(tuple(nb)) == 0
        g = 1
        while -(-int(nb.max()) // g) > 33:
            g *= 2
        m = -(-nb // g)
        padded = np.zeros(tuple(m * g), bool)
        padded[:nb[0], :nb[1], :nb[2]] = near
        occupied = padded.reshape(m[0], g, m[1], g, m[2], g).any(axis=(1, 3, 5))
        # super-block s spans padded cells [s·g·B, (s + 1)·g·B]; world = origin + (q − 1)·spacing
        edges = [self.origin[a] + (np.arange(m[a] + 1) * g * BLOCK - 1.0) * self.spacing[a]
                 for a in range(3)]
        return occupied, edges


def _reach_grid(data, sigma, lo, hi, background, nb):
    """Per block of padded cells: a lower bound on its Chebyshev distance in blocks to
    the nearest block where σ can be non-zero (0 for those), and the block strides."""
    n = len(sigma)
    scale = (n - 1) / (hi - lo) if hi > lo else 0.0
    nonzero = np.concatenate([[0], np.cumsum(sigma > 0)])
    near = np.empty(tuple(nb), bool)  # σ can be non-zero in the block
    ny, nz = data.shape[1:]
    rows = max(1, _BLOCK_CHUNK_BYTES // (4 * BLOCK * int(nb[1] * BLOCK + 1)
                                         * int(nb[2] * BLOCK + 1)))
    for b0 in range(0, int(nb[0]), rows):  # x-chunks of blocks: small temporaries
        b1 = min(b0 + rows, int(nb[0]))
        # padded corner rows [b0 B, b1 B] are the data's rows from b0 B − 1
        full = np.full(((b1 - b0) * BLOCK + 1, *(nb[1:] * BLOCK + 1)), background,
                       np.float32)
        d0, d1 = max(b0 * BLOCK - 1, 0), min(b1 * BLOCK, data.shape[0])
        if d1 > d0:
            k0 = d0 - (b0 * BLOCK - 1)
            full[k0:k0 + d1 - d0, 1:ny + 1, 1:nz + 1] = data[d0:d1]
        # block b owns cells [bB, bB + B) whose trilinear corners are [bB, bB + B]
        bmin = bmax = full
        for axis, count in enumerate((b1 - b0, nb[1], nb[2])):
            cut = [np.s_[:]] * 3
            parts = []
            for o in range(BLOCK + 1):
                cut[axis] = np.s_[o:o + count * BLOCK:BLOCK]
                parts.append(tuple(cut))
            bmin = functools.reduce(np.minimum, [bmin[c] for c in parts])
            bmax = functools.reduce(np.maximum, [bmax[c] for c in parts])
        j0 = np.clip(np.floor((bmin - lo) * scale).astype(np.int64) - 1, 0, n - 1)
        j1 = np.clip(np.floor((bmax - lo) * scale).astype(np.int64) + 2, 0, n - 1)
        near[b0:b1] = (nonzero[j1 + 1] - nonzero[j0]) > 0
    # then: within `radius` of such a block
    reach = np.full(near.shape, 0 if near.any() else 255, np.uint8)
    radius = 0
    while near.any() and not near.all() and radius < 254:
        reach[~near] = radius + 1
        shift = min(1 if radius < 16 else radius // 2, 254 - radius)  # exact up to 16
        for axis in range(3):  # grow the cubes around the blocks by `shift`
            grown = near.copy()
            a, b = [np.s_[:]] * 3, [np.s_[:]] * 3
            a[axis], b[axis] = np.s_[shift:], np.s_[:-shift]
            grown[tuple(a)] |= near[tuple(b)]
            grown[tuple(b)] |= near[tuple(a)]
            near = grown
        radius += shift
    return reach.ravel(), (int(nb[1]) * int(nb[2]), int(nb[2]))
