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

import copy
import functools
import os
import weakref

import numpy as np

from .errors import VolplotError
from .transfer import ALPHA_MAX
from .workers import Workers

MODES = ("emission_absorption", "lit", "mip", "average")
_SHIFT = 1  # log2 of the edge of an empty-space-skipping block, in cells
_BLOCK = 1 << _SHIFT
_MARGIN = 1e-3  # cells: skipped samples keep at least this far inside empty blocks
_PREINT_TABLE = 256  # pre-integration table size per axis
_PREINT_SUB = 64  # sub-steps per segment when building the table
_QUAD_BYTES = 2**30  # largest grid stored as corner quads (16 bytes per padded voxel)
_PAIR_BYTES = 2**32  # largest stored as corner pairs (8 bytes); above, plain float32 (4)
_BLOCK_CHUNK_BYTES = 32 * 2**20  # padded data per chunk of the skipping grid's set-up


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


class Raycaster:
    """The precomputed state of :func:`raycast` (padded grid, tables, block grid).

    Build it once to render many cameras of one volume and transfer function.

    >>> import numpy as np, volplot
    >>> from volplot.camera import turntable
    >>> tf = volplot.TransferFunction.from_colormap("gray", vmin=0, vmax=1, opacity=0.5)
    >>> v = volplot.Volume.from_array(np.ones((4, 4, 4)))
    >>> rc = Raycaster(v, tf)
    >>> frames = [rc.render(c) for c in turntable(v.bounds, 3, resolution=(8, 8))]
    """

    def __init__(self, volume, tf, step=None, preintegrated=False, clip_planes=(),
                 clip_box=None, mode="emission_absorption", lut_size=4096,
                 empty_space_skipping=True, lighting=(0.3, 0.7, 0.0, 32.0)):
        if mode not in MODES:
            raise VolplotError(f"mode {mode!r} is not one of {MODES}")
        ud = getattr(tf, "unit_distance", None)
        self.unit_distance = float(ud) if ud is not None else float(volume.default_unit_distance)
        self.emission = None
        if getattr(volume, "is_labels", False):
            data, self.emission, tf = _label_fields(volume, tf, self.unit_distance)
        else:
            data = np.asarray(volume.array(), dtype=np.float32)
        self.mode = mode
        self.n = np.array(data.shape)
        self.spacing = np.asarray(volume.spacing, float)
        self.origin = np.asarray(volume.origin, float)
        self.step = float(step) if step is not None else 0.5 * float(self.spacing.min())
        if not self.step > 0:
            raise VolplotError(f"step must be positive, got {step!r}")
        self.tf = tf
        self.lighting = tuple(float(x) for x in lighting)
        self.background = 0.0 if self.emission else float(getattr(volume, "background", 0.0))
        self.grid, self.strides = _corner_grid(data, self.background)
        self.lo, self.hi = _sample_range(data, self.background)
        self.lut_size = max(int(lut_size), 2)
        sigma, rgb, alpha = _tables(tf, self.lo, self.hi, self.lut_size, self.unit_distance)
        self.lut = _rows(sigma, *rgb.T)  # (4, n − 1): σ, r, g, b
        self.ramp = None
        ramp = getattr(tf, "gradient_ramp", None)
        if ramp is not None:
            gm = _corner_grid(_field(volume, "gradient_magnitude"))[0]
            self.ramp = (gm, np.asarray(ramp[0], float), np.asarray(ramp[1], float),
                         _rows(alpha))
        self.colour = None
        cf = getattr(tf, "color_field", None)
        if cf:
            cdata = _field(volume, cf)
            clo, chi = _sample_range(cdata)
            crgb = _tables(tf, clo, chi, self.lut_size, self.unit_distance)[1]
            self.colour = (_corner_grid(cdata)[0], clo, chi, _rows(*crgb.T))
        self.clips = _clip_halfspaces(clip_planes, clip_box, self.origin, self.spacing)
        self.preintegrated = bool(preintegrated)
        if self.preintegrated:
            if (mode != "emission_absorption" or self.ramp is not None
                    or self.colour is not None or self.emission is not None):
                raise VolplotError("preintegrated=True supports mode='emission_absorption' "
                                   "with a 1-D transfer function only; turn it off for 'lit', "
                                   "'mip', 'average', gradient ramps and colour fields")
            self.preint = _preintegrate(sigma, rgb, self.step)
        skip = (empty_space_skipping and mode in ("emission_absorption", "lit")
                and not self.preintegrated)
        self.blocks = self._block_grid(data, sigma) if skip else None
        # skipped samples keep this far inside empty blocks: far above the float32 rounding
        # of sample positions (a few ulps of the largest index)
        self.margin = np.float32(max(_MARGIN, 16 * np.spacing(np.float32(self.n.max() + 3))))
        self._pool = self._finalizer = None

    # ------------------------------------------------------------------ set-up
    @property
    def _block_counts(self):
        """Skipping blocks per axis: the padded cells, B at a time."""
        return -(-(self.n + 2) // _BLOCK)

    def _block_grid(self, data, sigma):
        """Per block of padded cells: a lower bound on its Chebyshev distance in blocks to
        the nearest block where σ can be non-zero (0 for those), and the block strides."""
        nb = self._block_counts
        n = len(sigma)
        scale = (n - 1) / (self.hi - self.lo) if self.hi > self.lo else 0.0
        nonzero = np.concatenate([[0], np.cumsum(sigma > 0)])
        near = np.empty(tuple(nb), bool)  # σ can be non-zero in the block
        ny, nz = int(self.n[1]), int(self.n[2])
        rows = max(1, _BLOCK_CHUNK_BYTES // (4 * _BLOCK * int(nb[1] * _BLOCK + 1)
                                             * int(nb[2] * _BLOCK + 1)))
        for b0 in range(0, int(nb[0]), rows):  # x-chunks of blocks: small temporaries
            b1 = min(b0 + rows, int(nb[0]))
            # padded corner rows [b0 B, b1 B] are the data's rows from b0 B − 1
            full = np.full(((b1 - b0) * _BLOCK + 1, *(nb[1:] * _BLOCK + 1)), self.background,
                           np.float32)
            d0, d1 = max(b0 * _BLOCK - 1, 0), min(b1 * _BLOCK, int(self.n[0]))
            if d1 > d0:
                k0 = d0 - (b0 * _BLOCK - 1)
                full[k0:k0 + d1 - d0, 1:ny + 1, 1:nz + 1] = data[d0:d1]
            # block b owns cells [bB, bB + B) whose trilinear corners are [bB, bB + B]
            bmin = bmax = full
            for axis, count in enumerate((b1 - b0, nb[1], nb[2])):
                cut = [np.s_[:]] * 3
                parts = []
                for o in range(_BLOCK + 1):
                    cut[axis] = np.s_[o:o + count * _BLOCK:_BLOCK]
                    parts.append(tuple(cut))
                bmin = functools.reduce(np.minimum, [bmin[c] for c in parts])
                bmax = functools.reduce(np.maximum, [bmax[c] for c in parts])
            j0 = np.clip(np.floor((bmin - self.lo) * scale).astype(np.int64) - 1, 0, n - 1)
            j1 = np.clip(np.floor((bmax - self.lo) * scale).astype(np.int64) + 2, 0, n - 1)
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

    # ------------------------------------------------------------------ render
    def render(self, camera, background=(0.0, 0.0, 0.0), early_termination=0.99,
               light_direction=None, workers=None, tile=64) -> np.ndarray:
        """Render one camera; the arguments are those of :func:`raycast`."""
        if isinstance(background, str):
            if background != "transparent":
                raise VolplotError(f"background {background!r}: give linear RGB or "
                                   "'transparent'")
            bg = np.zeros(3)
        else:
            bg = np.asarray(background, float)
            if bg.shape not in ((), (3,)) or not np.all(np.isfinite(bg)):
                raise VolplotError(f"background {background!r} must be an RGB triple (or one "
                                   "grey level), or 'transparent'")
            bg = np.broadcast_to(bg, (3,))
        if workers is not None and not (isinstance(workers, int) and workers >= 1):
            raise VolplotError(f"workers={workers!r} must be a whole number ≥ 1, or None for "
                               "all cores")
        thr = 1.0 if early_termination is None else float(early_termination)
        if not 0 < thr <= 1:
            raise VolplotError(f"early_termination {early_termination!r} must be in (0, 1]")
        light = None
        if light_direction is not None:
            light = np.asarray(light_direction, float)
            light = light / np.linalg.norm(light)
        w, h = camera.resolution
        tile = max(int(tile), 1)
        batches = _batches(h, w, tile, int(workers or os.cpu_count() or 1))
        seen = self._coverage(camera)
        if seen is not None:  # rays that meet no block the TF can show keep the background
            batches = [px[seen[px]] for px in batches]
        rows = self._workers(len(batches)).map(self._batch, [(px, camera, bg, thr, light)
                                                             for px in batches])
        image = np.tile(np.append(bg, 0.0).astype(np.float32), (h * w, 1))  # background
        for px, rgba in zip(batches, rows):
            image[px] = rgba
        return image.reshape(h, w, 4)

    def _coverage(self, camera):
        """Pixels whose ray may meet a block where σ can be non-zero: a conservative mask
        (h·w,) from the pixel boxes of the projected super-blocks (2³ blocks grouped until
        about 33³ are left) that hold such blocks. None without skipping, or where a
        super-block reaches behind the near clip plane (a projection would not bound it)."""
        if self.blocks is None:
            return None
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
        reach, _ = self.blocks
        nb = self._block_counts
        near = reach.reshape(tuple(nb)) == 0
        g = 1
        while -(-int(nb.max()) // g) > 33:
            g *= 2
        m = -(-nb // g)
        padded = np.zeros(tuple(m * g), bool)
        padded[:nb[0], :nb[1], :nb[2]] = near
        occupied = padded.reshape(m[0], g, m[1], g, m[2], g).any(axis=(1, 3, 5))
        # super-block s spans padded cells [s·g·B, (s + 1)·g·B]; world = origin + (q − 1)·spacing
        edges = [self.origin[a] + (np.arange(m[a] + 1) * g * _BLOCK - 1.0) * self.spacing[a]
                 for a in range(3)]
        return occupied, edges

    def close(self) -> None:
        """Stop this caster's worker processes (also done when it is garbage-collected)."""
        if self._finalizer is not None:
            self._finalizer()

    def with_step(self, step: float) -> Raycaster:
        """This caster marching ``step`` (world units) instead, sharing its tables (no
        set-up cost); it gets workers of its own at its first render."""
        if self.preintegrated:
            raise VolplotError("with_step needs a caster without pre-integration (its table "
                               "depends on the step); make a new Raycaster")
        if not float(step) > 0:
            raise VolplotError(f"step must be positive, got {step!r}")
        other = copy.copy(self)
        other.step, other._pool, other._finalizer = float(step), None, None
        return other

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def _workers(self, n):
        """The worker processes for ``n`` batches, forked at the first render that needs
        them and kept (they see this caster's state, which does not change)."""
        pool = self._pool
        if pool is None or pool.size != n or not pool.alive:
            self.close()
            self._pool = pool = Workers(self._batch, n)
            self._finalizer = weakref.finalize(self, pool.close)
        return pool

    def _batch(self, task):
        """RGBA (N, 4) of the pixels ``px`` (flat indices) of one render."""
        px, camera, bg, thr, light = task
        # rays as (3, N) rows: long inner loops for every per-axis operation
        o, d = camera.ray_rows(px)
        f = camera.forward
        tmax = (camera.clip_end - camera.clip_start) / np.maximum(
            f[0] * d[0] + f[1] * d[1] + f[2] * d[2], 1e-12)
        rgb, a = self._tile(o, d, tmax, thr, light)
        out = np.empty((len(px), 4), np.float32)
        out[:, :3] = (rgb + (1.0 - a) * bg[:, None]).T
        out[:, 3] = a
        return out

    def _tile(self, o, d, tmax, thr, light):
        """Composite the rays ``o + t·d`` (world, unit d, both (3, N)): returns rgb (3, N),
        alpha (N,)."""
        rgb = np.zeros((3, o.shape[1]), np.float32)
        alpha = np.zeros(o.shape[1], np.float32)
        oq = (o - self.origin[:, None]) / self.spacing[:, None] + 1.0  # padded index space
        dq = d / self.spacing[:, None]
        t0, t1 = _slab(oq, dq, self.n + 1.0)
        t0 = np.maximum(t0, 0.0)
        t1 = np.minimum(t1, tmax)
        hit = np.flatnonzero(t1 > t0)
        if hit.size == 0:
            return rgb, alpha
        oq, dq, d = (x.take(hit, axis=1) for x in (oq, dq, d))
        t0, t1 = t0[hit], t1[hit]
        lights = -d if light is None else np.broadcast_to(light[:, None], d.shape)
        if self.preintegrated:
            c, a = self._march_preint(oq, dq, t0, t1, thr)
        else:
            c, a = self._march(oq, dq, t0, t1, thr, -d, lights)
        rgb[:, hit] = c
        alpha[hit] = a
        return rgb, alpha

    # ------------------------------------------------------------------ sampling
    def _sample(self, grid, q):
        """Trilinear value at padded index positions q (3, N), float32."""
        i = q.astype(np.int32)  # truncation = floor for q ≥ 0; q − i is exact in float32
        frac = q - i.astype(np.float32)  # (float32 − int32 would promote to float64)
        return _trilinear(grid, self.strides, i, frac), i, frac

    def _inside(self, q):
        inside = None
        for a, b in self.clips:
            t = a[0] * q[0] + a[1] * q[1] + a[2] * q[2] + b >= 0
            inside = t if inside is None else inside & t
        return inside

    def _lut(self, s, lo, hi):
        n = self.lut_size
        t = (s - np.float32(lo)) * np.float32((n - 2) / (hi - lo) if hi > lo else 0.0)
        np.minimum(np.maximum(t, 0.0, out=t), n - 2.0, out=t)
        j = t.astype(np.int32)
        t -= j.astype(np.float32)
        return j, t

    def _classify(self, q, i, fr, s, view, lights):
        """σ (after gradient ramp and clipping) and linear colour rows (shaded in 'lit'
        mode) at the samples."""
        j, f = self._lut(s, self.lo, self.hi)
        rows = _lerp_rows(self.lut, j, f)
        sigma, c = rows[0], rows[1:]
        if self.ramp is not None:
            gm, pos, val, alpha_lut = self.ramp
            g = np.interp(_trilinear(gm, self.strides, i, fr), pos, val).astype(np.float32)
            a = np.clip(_lerp_rows(alpha_lut, j, f)[0] * g, 0.0, ALPHA_MAX)
            sigma = (-np.log1p(-a.astype(float)) / self.unit_distance).astype(np.float32)
        if self.emission is not None:  # label maps: colour = Σ c_k σ_k [k] / Σ σ_k [k]
            raw = rows[0]
            inv = np.divide(1.0, raw, out=np.zeros_like(raw), where=raw > 0)
            c = np.array([_trilinear(e, self.strides, i, fr) * inv for e in self.emission])
        elif self.colour is not None:
            grid, clo, chi, lut = self.colour
            j, f = self._lut(_trilinear(grid, self.strides, i, fr), clo, chi)
            c = _lerp_rows(lut, j, f)
        if self.clips:
            sigma = sigma * self._inside(q)
        if self.mode == "lit":
            c = self._shade(q, c, view, lights)
        return sigma, c

    def _shade(self, q, c, view, lights):
        ka, kd, ks, shininess = self.lighting
        top = self.n[:, None] + 1.0
        grad = np.empty_like(q)
        for axis in range(3):
            e = np.zeros((3, 1), np.float32)
            e[axis] = 1.0
            plus = self._sample(self.grid, np.clip(q + e, 0.0, top))[0]
            minus = self._sample(self.grid, np.clip(q - e, 0.0, top))[0]
            grad[axis] = (plus - minus) / np.float32(2.0 * self.spacing[axis])
        norm = np.sqrt((grad * grad).sum(0))
        flat = norm <= 1e-30
        nrm = grad / np.where(flat, 1.0, norm)
        ndl = np.abs((nrm * lights).sum(0))
        ndl[flat] = 1.0
        shade = ka + kd * ndl
        out = c * shade.astype(np.float32)
        if ks:
            half = lights + view
            half /= np.linalg.norm(half, axis=0, keepdims=True)
            ndh = np.abs((nrm * half).sum(0))
            ndh[flat] = 1.0
            out += np.float32(ks) * (ndh ** shininess).astype(np.float32)
        return out

    # ------------------------------------------------------------------ marching
    def _march(self, oq, dq, t0, t1, thr, view, lights):
        """Midpoint rule with K equal steps per ray, slice-based, with compaction."""
        n_rays = len(t0)
        steps = np.ceil((t1 - t0) / self.step - 1e-9).astype(np.int32)
        np.maximum(steps, 1, out=steps)
        h = (t1 - t0) / steps
        # float32 start and step per ray; sample k is p0 + k·dp in float32 (k is exact)
        p0 = (oq + (t0 + 0.5 * h) * dq).astype(np.float32)
        dp = (h * dq).astype(np.float32)
        hq = h.astype(np.float32)
        ids = np.arange(n_rays)
        k = np.zeros(n_rays, np.int32)
        # for skipping: 1/dp cut to ±1e30 (that of a subnormal dp overflows to inf)
        with np.errstate(divide="ignore", over="ignore"):
            inv = np.clip(np.where(dp != 0, 1.0 / dp, np.float32(1e30)), -1e30, 1e30)
        skip = self.blocks is not None
        if skip:  # start in the first non-empty block; cull the rays that meet none
            k = self._enter(p0, dp, inv, steps)
            ids = np.flatnonzero(k < steps)
            k, steps, hq = k[ids], steps[ids], hq[ids]
            p0, dp, inv = (x.take(ids, axis=1) for x in (p0, dp, inv))
        k, last = k.astype(np.float32), (steps - 1).astype(np.float32)  # exact below 2**24
        mode = self.mode
        composite = mode not in ("mip", "average")
        color = np.zeros((3, len(ids)), np.float32)
        acc = np.full(len(ids), -np.inf if mode == "mip" else 0.0, np.float32)
        weight = np.zeros(len(ids), np.float32)  # 'average': sampled length
        out_c = np.zeros((3, n_rays), np.float32)
        out_a = np.zeros(n_rays, np.float32)
        live = np.ones(len(ids), bool)  # a ray stays stopped until the next compaction
        since = 0
        while len(ids):
            q = np.minimum(k, last) * dp  # finished rays sample their last point, masked
            q += p0
            s, i, fr = self._sample(self.grid, q)
            if composite:
                vl = (view[:, ids], lights[:, ids]) if mode == "lit" else (None, None)
                sigma, emitted = self._classify(q, i, fr, s, *vl)
                a = np.multiply(sigma, -hq)
                np.expm1(a, out=a)  # −α
                wgt = acc - np.float32(1.0)
                wgt *= a
                wgt *= live
                color += wgt * emitted
                acc += wgt
                live &= acc < thr
                k += 1
                if skip:  # σ = 0 here: maybe the start of empty space
                    e = np.flatnonzero(a == 0)
                    b = i.take(e, axis=1) >> _SHIFT
                    r = self._reach(b)
                    go = np.flatnonzero(r)
                    if go.size:
                        e = e[go]
                        k[e] += self._exit_steps(q.take(e, axis=1), b.take(go, axis=1), r[go],
                                                 inv.take(e, axis=1)) - 1
            else:
                ok = live if not self.clips else live & self._inside(q)
                if mode == "mip":
                    np.maximum(acc, np.where(ok, s, -np.inf), out=acc)
                else:
                    acc += np.where(ok, s * hq, 0.0)
                    weight += np.where(ok, hq, 0.0)
                k += 1
            live &= k <= last
            since += 1
            n_live = int(np.count_nonzero(live))
            if n_live < len(ids) and (8 * n_live <= 7 * len(ids) or since >= 8 or not n_live):
                gone = np.flatnonzero(~live)
                out_c[:, ids[gone]] = color.take(gone, axis=1)
                out_a[ids[gone]] = acc[gone]
                if mode == "average":
                    w = weight[gone]
                    out_a[ids[gone]] = np.where(w > 0, acc[gone] / np.maximum(w, 1e-30), -np.inf)
                keep = np.flatnonzero(live)
                ids, k, last, hq, acc, weight = (x[keep] for x in (ids, k, last, hq, acc, weight))
                p0, dp, inv, color = (x.take(keep, axis=1) for x in (p0, dp, inv, color))
                live = np.ones(len(ids), bool)
                since = 0
        if not composite:
            return self._project_value(out_a)
        return out_c, out_a

    def _reach(self, b):
        """Reach of the blocks at block coordinates b (3, N)."""
        reach, (bx, by) = self.blocks
        idx = b[0] * bx
        idx += b[1] * by
        idx += b[2]
        return reach.take(idx)

    def _exit_steps(self, q, b, r, inv):
        """Steps from the samples q (3, N) in block b to the first sample past the cube of
        blocks within reach r > 0 of b, shrunk by a margin far above the rounding of q:
        every sample skipped has σ = 0. inv: 1/step per axis, cut to ±1e30 (1e30 where the step
        is 0): a smaller |inv| only skips less."""
        side = np.where(inv > 0, b + r, b - r + 1)  # the block face the ray leaves through
        t = np.multiply(side, np.float32(_BLOCK), dtype=np.float32)
        t -= q
        t *= inv
        t -= np.abs(inv) * self.margin  # the face, moved the margin back inside
        out = np.minimum(t[0], t[1], out=t[0])
        np.minimum(out, t[2], out=out)
        np.ceil(out, out=out)
        return np.clip(out, 1, 2**30, out=out).astype(np.int32)

    def _enter(self, p0, dp, inv, steps):
        """First sample of each ray in a block where σ can be non-zero (≥ steps: none)."""
        k = np.zeros(len(steps), np.int32)
        ids, kk, st, q = np.arange(len(steps)), k, steps, p0
        while ids.size:  # the rays not yet known to be in a non-empty block or past the end
            b = q.astype(np.int32) >> _SHIFT
            r = self._reach(b)
            go = np.flatnonzero((r > 0) & (kk < st))
            ids, kk, st, r = ids[go], kk[go], st[go], r[go]
            p0, dp, inv, q, b = (x.take(go, axis=1) for x in (p0, dp, inv, q, b))
            kk += self._exit_steps(q, b, r, inv)
            k[ids] = kk
            q = np.minimum(kk, st - 1).astype(np.float32) * dp  # as _march computes it
            q += p0
        return k

    def _project_value(self, values):
        hit = np.isfinite(values)
        rgb = np.zeros((3, len(values)), np.float32)
        if hit.any():
            c = np.asarray(self.tf.evaluate(values[hit].astype(float))[0], float)
            rgb[:, hit] = np.broadcast_to(c, (int(hit.sum()), 3)).T
        return rgb, hit.astype(np.float32)

    def _march_preint(self, oq, dq, t0, t1, thr):
        """Fixed steps of length ``step`` (the last shorter), table lookup per segment."""
        (tab_a, tab_c), lo, hi = self.preint, self.lo, self.hi
        n_rays = len(t0)
        length = t1 - t0
        steps = np.maximum(np.ceil(length / self.step - 1e-9).astype(np.int32), 1)
        last = (length - (steps - 1) * self.step).astype(np.float32)
        base = (oq + t0 * dq).astype(np.float32)
        dp = (self.step * dq).astype(np.float32)
        end = (oq + t1 * dq).astype(np.float32)
        ids = np.arange(n_rays)
        k = np.zeros(n_rays, np.int32)
        color = np.zeros((3, n_rays), np.float32)
        acc = np.zeros(n_rays, np.float32)
        out_c = np.zeros((3, n_rays), np.float32)
        out_a = np.zeros(n_rays, np.float32)
        p = _PREINT_TABLE
        scale = np.float32((p - 1) / (hi - lo) if hi > lo else 0.0)
        front = self._sample(self.grid, base)[0]
        while len(ids):
            is_last = k >= steps - 1
            qb = np.where(is_last, end, base + (k + 1) * dp)
            back = self._sample(self.grid, qb)[0]
            x = np.clip((front - np.float32(lo)) * scale, 0, p - 1.0001)
            y = np.clip((back - np.float32(lo)) * scale, 0, p - 1.0001)
            ix, iy = x.astype(np.int32), y.astype(np.int32)
            fx, fy = x - ix.astype(np.float32), y - iy.astype(np.float32)
            cell = ix * p + iy
            a = _bilinear(tab_a, cell, p, fx, fy)
            c = np.stack([_bilinear(t, cell, p, fx, fy) for t in tab_c])
            if is_last.any():  # a shorter last segment: the same profile, scaled length
                r = last / np.float32(self.step)
                short = np.where(is_last, 1.0 - (1.0 - a) ** r, a)
                c *= np.where(a > 0, short / np.maximum(a, 1e-30), r)
                a = short
            if self.clips:
                inside = self._inside(0.5 * (qb + base + k * dp))
                a = a * inside
                c *= inside
            wgt = 1.0 - acc
            color += wgt * c
            acc += wgt * a
            k += 1
            live = (k < steps) & (acc < thr)
            front = back
            if not live.all():
                gone = ~live
                out_c[:, ids[gone]] = color[:, gone]
                out_a[ids[gone]] = acc[gone]
                keep = np.flatnonzero(live)
                ids, k, steps, last, front = ids[keep], k[keep], steps[keep], last[keep], \
                    front[keep]
                base, dp, end = base[:, keep], dp[:, keep], end[:, keep]
                color, acc = color[:, keep], acc[keep]
        return out_c, out_a


# ---------------------------------------------------------------------- helpers
@functools.lru_cache(maxsize=8)
def _batches(h, w, tile, workers):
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


def _corner_grid(data, background=0.0):
    """Grid padded with the background (1 layer low, 2 high) and flattened so that one gather
    fetches several trilinear corners: complex128 quads (v[j, k], v[j, k + 1], v[j + 1, k],
    v[j + 1, k + 1]) of float32, two gathers per sample, up to ``_QUAD_BYTES``; then half
    the memory as complex64 pairs (v[k], v[k + 1]), four gathers, up to ``_PAIR_BYTES``;
    above that (1024³ and up) the padded float32 values themselves, eight gathers."""
    n = np.array(data.shape)
    padded = np.full(tuple(n + 3), background, np.float32)
    padded[1:n[0] + 1, 1:n[1] + 1, 1:n[2] + 1] = data
    flat = padded.ravel()
    sy = int(n[2] + 3)
    strides = (int((n[1] + 3) * sy), sy)
    if 16 * flat.size <= _QUAD_BYTES:
        quads = np.zeros((flat.size, 4), np.float32)
        for c, off in enumerate((0, 1, sy, sy + 1)):
            quads[:flat.size - off, c] = flat[off:]
        return quads.view(np.complex128).ravel(), strides
    if 8 * flat.size > _PAIR_BYTES:
        return flat, strides
    pairs = np.zeros(flat.size, np.complex64)
    pairs.real = flat
    pairs.imag[:-1] = flat[1:]
    return pairs, strides


def _trilinear(grid, strides, i, frac):
    """Trilinear values of a :func:`_corner_grid` at cells i (3, N) and fractions frac."""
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


def _rows(*quantities):
    """A lookup table (C, n) float32 with one row per quantity."""
    return np.ascontiguousarray(np.stack(quantities), np.float32)


def _lerp_rows(table, j, f):
    """Each row of ``table`` linear between entries j and j + 1 (the last entry repeats):
    (C, N)."""
    lo = table.take(j, axis=1)
    out = table.take(j + 1, axis=1, mode="clip")
    out -= lo
    out *= f
    out += lo
    return out


def _bilinear(table, cell, p, fx, fy):
    a = table.take(cell)
    b = table.take(cell + 1)
    c = table.take(cell + p)
    d = table.take(cell + p + 1)
    lo = a + fy * (b - a)
    return lo + fx * (c + fy * (d - c) - lo)


def _sample_range(data, background=0.0):
    """Values a trilinear sample can take: the data range and the background."""
    lo = min(float(np.min(data)), background)
    hi = max(float(np.max(data)), background)
    return lo, hi


def _tables(tf, lo, hi, n, unit_distance):
    values = np.linspace(lo, hi, n - 1) if hi > lo else np.full(n - 1, lo)
    rgb, alpha = tf.evaluate(values)
    rgb = np.broadcast_to(np.asarray(rgb, float), (n - 1, 3))
    alpha = np.clip(np.broadcast_to(np.asarray(alpha, float), (n - 1,)), 0.0, ALPHA_MAX)
    sigma = -np.log1p(-alpha) / unit_distance
    return sigma, np.ascontiguousarray(rgb), alpha


class _Extinction:
    """A stand-in transfer function whose extinction is the sample value itself."""

    def __init__(self, unit_distance):
        self.unit_distance = unit_distance

    def evaluate(self, s):
        s = np.asarray(s, float)
        return np.zeros(s.shape + (3,)), -np.expm1(-s * self.unit_distance)


def _label_fields(volume, tf, unit_distance):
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
    return total, [_corner_grid(e)[0] for e in emission], _Extinction(unit_distance)


def _field(volume, name):
    fields = getattr(volume, "fields", {}) or {}
    if name not in fields:
        raise VolplotError(f"the transfer function needs the field {name!r} but the volume has "
                           f"{sorted(fields) or 'no extra fields'}; add it (for example "
                           "volume.with_gradient_magnitude() or volume.with_field(name, values))")
    return np.asarray(fields[name], np.float32)


def _slab(oq, dq, top):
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


def _clip_halfspaces(planes, box, origin, spacing):
    """Half-spaces ``a·q + b ≥ 0`` in padded index coordinates q."""
    out = []

    def add(point, normal):
        point = np.asarray(point, float)
        normal = np.asarray(normal, float)
        if point.shape != (3,) or normal.shape != (3,) or not np.any(normal):
            raise VolplotError(f"clip plane ({point!r}, {normal!r}) must be a point and a "
                               "non-zero normal, each three numbers")
        # world x = origin + (q − 1)·spacing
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


def _preintegrate(sigma, rgb, step):
    """Tables (P, P) of segment opacity and premultiplied colour for a segment of ``step``."""
    p, m = _PREINT_TABLE, _PREINT_SUB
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


__all__ = ["MODES", "Raycaster", "raycast"]
