"""The reference caster's state and its march: the padded grid, the tables and the skipping
grid built once per volume and transfer function, rendered for any number of cameras by
worker processes (volplot.workers)."""

from __future__ import annotations

import copy
import os
import weakref
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from ..errors import VolplotError
from ..transfer import ALPHA_MAX
from ..workers import Workers
from . import preintegration
from .geometry import CLIP_RAMP_VOXELS, clip_halfspaces, pixel_batches, slab
from .sampling import (
    corner_grid,
    corner_layout,
    lerp_rows,
    padded_values,
    rows,
    sample_range,
    trilinear,
)
from .skipping import SHIFT, SkipGrid
from .tables import field, label_fields, tables

MODES = ("emission_absorption", "lit", "mip", "average")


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
        if getattr(volume, "is_labels", False):  # σ and emission fields, 0 outside
            self.background = 0.0
            data, self.emission, tf = label_fields(volume, tf, self.unit_distance)
            padded = padded_values(data.shape, [(0, data)])
        else:  # the padded grid read a slab at a time; the data is its interior (a view)
            self.background = float(getattr(volume, "background", 0.0))
            padded = padded_values(volume.shape, volume.slabs(), self.background)
            data = padded[tuple(slice(1, n + 1) for n in volume.shape)]
        self.mode = mode
        self.n = np.array(data.shape)
        self.spacing = np.asarray(volume.spacing, float)
        self.origin = np.asarray(volume.origin, float)
        self.step = float(step) if step is not None else 0.5 * float(self.spacing.min())
        if not self.step > 0:
            raise VolplotError(f"step must be positive, got {step!r}")
        self.tf = tf
        self.lighting = tuple(float(x) for x in lighting)
        self.lo, self.hi = sample_range(data, self.background)
        self.lut_size = max(int(lut_size), 2)
        sigma, rgb, alpha = tables(tf, self.lo, self.hi, self.lut_size, self.unit_distance)
        self.preintegrated = bool(preintegrated)
        skip = (empty_space_skipping and mode in ("emission_absorption", "lit")
                and not self.preintegrated)
        with ThreadPoolExecutor(1) as pool:  # numpy frees the GIL in both builds' loops
            blocks = pool.submit(SkipGrid, data, sigma, self.lo, self.hi, self.background,
                                 self.origin, self.spacing) if skip else None
            self.grid, self.strides = corner_layout(padded)
            self.blocks = blocks.result() if skip else None
        self.lut = rows(sigma, *rgb.T)  # (4, n − 1): σ, r, g, b
        self.ramp = None
        ramp = getattr(tf, "gradient_ramp", None)
        if ramp is not None:
            gm = corner_grid(field(volume, "gradient_magnitude"))[0]
            self.ramp = (gm, np.asarray(ramp[0], float), np.asarray(ramp[1], float),
                         rows(alpha))
        self.colour = None
        cf = getattr(tf, "color_field", None)
        if cf:
            cdata = field(volume, cf)
            clo, chi = sample_range(cdata)
            crgb = tables(tf, clo, chi, self.lut_size, self.unit_distance)[1]
            self.colour = (corner_grid(cdata)[0], clo, chi, rows(*crgb.T))
        self.clips = clip_halfspaces(clip_planes, clip_box, self.origin, self.spacing)
        if self.preintegrated:
            if (mode != "emission_absorption" or self.ramp is not None
                    or self.colour is not None or self.emission is not None):
                raise VolplotError("preintegrated=True supports mode='emission_absorption' "
                                   "with a 1-D transfer function only; turn it off for 'lit', "
                                   "'mip', 'average', gradient ramps and colour fields")
            self.preint = preintegration.preintegrate(sigma, rgb, self.step)
        self._pool = self._finalizer = None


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
        batches = pixel_batches(h, w, tile, int(workers or os.cpu_count() or 1))
        seen = self.blocks.coverage(camera) if self.blocks is not None else None
        if seen is not None:  # rays that meet no block the TF can show keep the background
            batches = [px[seen[px]] for px in batches]
        rows = self._workers(len(batches)).map(self._batch, [(px, camera, bg, thr, light)
                                                             for px in batches])
        image = np.tile(np.append(bg, 0.0).astype(np.float32), (h * w, 1))  # background
        for px, rgba in zip(batches, rows):
            image[px] = rgba
        return image.reshape(h, w, 4)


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
        t0, t1 = slab(oq, dq, self.n + 1.0)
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
        return trilinear(grid, self.strides, i, frac), i, frac

    def _inside(self, q):
        """The clips' inside weight at q: 0 outside, 1 inside, linear across each surface's
        ramp (CLIP_RAMP_VOXELS wide)."""
        inside = None
        scale = np.float32(1.0 / (CLIP_RAMP_VOXELS * float(self.spacing.min())))
        for a, b in self.clips:
            t = a[0] * q[0] + a[1] * q[1] + a[2] * q[2] + b
            t *= scale
            t += np.float32(0.5)
            np.clip(t, 0.0, 1.0, out=t)
            inside = t if inside is None else inside * t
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
        rows = lerp_rows(self.lut, j, f)
        sigma, c = rows[0], rows[1:]
        if self.ramp is not None:
            gm, pos, val, alpha_lut = self.ramp
            g = np.interp(trilinear(gm, self.strides, i, fr), pos, val).astype(np.float32)
            a = np.clip(lerp_rows(alpha_lut, j, f)[0] * g, 0.0, ALPHA_MAX)
            sigma = (-np.log1p(-a.astype(float)) / self.unit_distance).astype(np.float32)
        if self.emission is not None:  # label maps: colour = Σ c_k σ_k [k] / Σ σ_k [k]
            raw = rows[0]
            inv = np.divide(1.0, raw, out=np.zeros_like(raw), where=raw > 0)
            c = np.array([trilinear(e, self.strides, i, fr) * inv for e in self.emission])
        elif self.colour is not None:
            grid, clo, chi, lut = self.colour
            j, f = self._lut(trilinear(grid, self.strides, i, fr), clo, chi)
            c = lerp_rows(lut, j, f)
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
            k = self.blocks.enter(p0, dp, inv, steps)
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
                    b = i.take(e, axis=1) >> SHIFT
                    r = self.blocks.reach_at(b)
                    go = np.flatnonzero(r)
                    if go.size:
                        e = e[go]
                        k[e] += self.blocks.exit_steps(q.take(e, axis=1), b.take(go, axis=1), r[go],
                                                 inv.take(e, axis=1)) - 1
            else:
                ok = live if not self.clips else live & (self._inside(q) >= 0.5)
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
        p = preintegration.TABLE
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
            a = preintegration.bilinear(tab_a, cell, p, fx, fy)
            c = np.stack([preintegration.bilinear(t, cell, p, fx, fy) for t in tab_c])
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

