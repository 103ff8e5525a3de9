"""The reference caster against closed-form integrals, and its invariances.

Fidelity tests use a transfer function whose extinction is exactly linear in the value,
σ(s) = k·s (α(s) = 1 − exp(−k·s·ud)), so the LUT's linear interpolation is exact and the
optical depth along a ray is k times the line integral of the trilinear field.
"""

import numpy as np
import pytest

import volplot
from volplot.camera import Camera
from volplot.caster import Raycaster, raycast

pytestmark = pytest.mark.unit

RGB = np.array([0.9, 0.5, 0.2])
BG = np.array([0.1, 0.2, 0.3])


class FakeTF:
    """Constant colour; σ = k·s (``linear``) or a piecewise-linear opacity."""

    def __init__(self, k=1.0, rgb=RGB, unit_distance=0.5, alpha=None, gradient_ramp=None,
                 color_field=None, rgb_of=None):
        self.k, self.rgb, self.unit_distance = k, np.asarray(rgb, float), unit_distance
        self.alpha, self.rgb_of = alpha, rgb_of
        self.gradient_ramp, self.color_field = gradient_ramp, color_field

    def evaluate(self, s):
        s = np.asarray(s, float)
        rgb = self.rgb_of(s) if self.rgb_of else np.broadcast_to(self.rgb, s.shape + (3,))
        if self.alpha is not None:
            return rgb, np.interp(s, *self.alpha)
        return rgb, 1.0 - np.exp(-self.k * np.maximum(s, 0) * self.unit_distance)


def expected(tau):
    t = np.exp(-tau)[..., None]
    return RGB * (1 - t) + BG * t, 1 - t[..., 0]


def ortho_down_z(vol, n_px, extent):
    c = vol.bounds.mean(0)
    return Camera(position=(c[0], c[1], c[2] + 50), target=tuple(c), up=(0, 1, 0),
                  projection="ORTHO", ortho_scale=extent, resolution=(n_px, n_px))


def gaussian_volume(n=64, half=5.0, w=1.0, amp=1.0):
    x = np.linspace(-half * w, half * w, n)
    gx, gy, gz = np.meshgrid(x, x, x, indexing="ij")
    data = amp * np.exp(-(gx**2 + gy**2 + gz**2) / (2 * w * w))
    return volplot.Volume.from_array(data.astype(np.float32), spacing=x[1] - x[0],
                                     origin=(x[0],) * 3)


def test_uniform_slab_with_its_trilinear_fall_off():
    # ones for z-index 3..12 (10 voxels), zeros around: along z the trilinear field is 0 up to
    # index 2, rises linearly to 1 at 3, stays 1 to 12, falls to 0 at 13. ∫ s dz = 10·dz
    # exactly (hat functions), so the slab renders as c(1 − e^{−σD}) + b e^{−σD}, D = 10 dz.
    data = np.zeros((12, 12, 16), np.float32)
    data[:, :, 3:13] = 1.0
    dz = 0.1
    vol = volplot.Volume.from_array(data, spacing=dz)
    k = 1.7
    cam = ortho_down_z(vol, 8, 0.5)  # rays within the x-y interior where the field is 1
    img = raycast(vol, FakeTF(k=k), cam, background=BG, early_termination=None)
    rgb, a = expected(np.full((8, 8), k * 10 * dz))
    np.testing.assert_allclose(img[..., :3], rgb, rtol=2e-6)
    np.testing.assert_allclose(img[..., 3], a, rtol=2e-6)


@pytest.mark.parametrize("step_voxels", [0.5, 0.37])
def test_gaussian_blob_orthographic_matches_the_analytic_integral(step_voxels):
    # Rays through voxel centres in x-y see the exact samples; along z the trilinear field is
    # piecewise linear, so ∫ = dz·Σ samples: the trapezoid rule, whose error for a Gaussian at
    # h = w/6.3 is ~exp(−2π²w²/h²) ≈ 1e-340, and the tails beyond ±5w are 6e-7 of the total.
    # The midpoint rule is exact on a piecewise-linear integrand when steps end on the knots
    # (step 0.5 voxel); with 0.37 voxel steps the kinks cost ≤ h²/8·Σ|slope jumps| ≈ 3e-5.
    n, w, k = 64, 1.0, 0.8
    vol = gaussian_volume(n, 5.0, w)
    h = vol.spacing[0]
    npx = 16
    cam = ortho_down_z(vol, npx, npx * h)  # pixel pitch = one voxel: centres on voxel centres
    img = raycast(vol, FakeTF(k=k), cam, step=step_voxels * h, background=BG,
                  early_termination=None)
    o, _ = cam.rays()
    d2 = o[..., 0] ** 2 + o[..., 1] ** 2
    tau = k * np.sqrt(2 * np.pi) * w * np.exp(-d2 / (2 * w * w))
    rgb, a = expected(tau)
    ij = vol.world_to_index(o)[..., :2]
    np.testing.assert_allclose(ij, np.round(ij), atol=1e-9)
    np.testing.assert_allclose(img[..., 3], a, rtol=1e-4)
    np.testing.assert_allclose(img[..., :3], rgb, rtol=1e-4)


def _trilinear64(data, ijk):
    """Independent float64 trilinear interpolation with zero outside (for references)."""
    p = np.pad(data.astype(float), 1)
    q = ijk + 1.0
    inside = np.all((q >= 0) & (q <= np.array(p.shape) - 1), axis=-1)
    q = np.clip(q, 0, np.array(p.shape) - 1 - 1e-12)
    i = np.floor(q).astype(int)
    f = q - i
    out = 0.0
    for dx in (0, 1):
        for dy in (0, 1):
            for dz in (0, 1):
                wgt = ((f[..., 0] if dx else 1 - f[..., 0]) * (f[..., 1] if dy else 1 - f[..., 1])
                       * (f[..., 2] if dz else 1 - f[..., 2]))
                idx = np.minimum(i + [dx, dy, dz], np.array(p.shape) - 1)
                out = out + wgt * p[idx[..., 0], idx[..., 1], idx[..., 2]]
    return np.where(inside, out, 0.0)


def test_gaussian_blob_perspective_matches_a_fine_trilinear_integral():
    # Oblique rays see the trilinear interpolant, not the Gaussian (difference up to
    # h²/8·|∇²g| ≈ 0.3 %), so the reference is an independent float64 integral of that
    # interpolant with 10⁴ midpoint samples per ray (error ≪ 1e-6); the analytic Gaussian is
    # checked within the a-priori interpolation bound 3h²/(8w²)·peak.
    n, w, k = 48, 1.0, 0.8
    vol = gaussian_volume(n, 5.0, w)
    cam = Camera(position=(9.0, -7.0, 5.0), target=(0.1, 0.2, -0.1), projection="PERSP",
                 lens=50, resolution=(12, 10))
    step = 0.125 * vol.spacing[0]  # midpoint error ≈ h²/(24w²) ≈ 3e-5 (w ≈ 4.7 voxels)
    img = raycast(vol, FakeTF(k=k), cam, step=step, background=BG, early_termination=None)
    o, d = cam.rays()
    o, d = o.reshape(-1, 3), d.reshape(-1, 3)
    lo, hi = vol.bounds[0] - vol.spacing, vol.bounds[1] + vol.spacing
    with np.errstate(divide="ignore"):
        ta, tb = (lo - o) / d, (hi - o) / d
    t0 = np.maximum(np.minimum(ta, tb).max(1), 0)
    t1 = np.maximum(ta, tb).min(1)
    m = 10000
    u = (np.arange(m) + 0.5) / m
    tau = np.zeros(len(o))
    for r in range(len(o)):
        if t1[r] <= t0[r]:
            continue
        t = t0[r] + (t1[r] - t0[r]) * u
        pts = o[r] + t[:, None] * d[r]
        s = _trilinear64(vol.array(), vol.world_to_index(pts))
        tau[r] = k * s.sum() * (t1[r] - t0[r]) / m
    rgb, a = expected(tau.reshape(10, 12))
    np.testing.assert_allclose(img[..., 3], a, rtol=1e-4, atol=1e-7)
    np.testing.assert_allclose(img[..., :3], rgb, rtol=1e-4)
    # the analytic Gaussian line integral, within the interpolation error bound
    closest = o + np.einsum("ij,ij->i", -o, d)[:, None] * d
    tau_g = k * np.sqrt(2 * np.pi) * w * np.exp(-(closest**2).sum(1) / (2 * w * w))
    h = vol.spacing[0]
    bound = k * 3 * h * h / (8 * w * w) * np.sqrt(2 * np.pi) * w * 2  # |Δτ| over the path
    assert np.max(np.abs(tau - tau_g)) < bound


def paper_volume(n=32):
    x = np.linspace(-1, 1, n, dtype=np.float32)
    gx, gy, gz = np.meshgrid(x, x, x, indexing="ij")
    f = gx**2 + gy**2 + gz**2 - gx**4 - gy**4 - gz**4
    return volplot.Volume.from_array(f.astype(np.float32), spacing=2 / (n - 1),
                                     origin=(-1, -1, -1))


PAPER_TF = FakeTF(alpha=([0.0, 0.3, 0.45, 0.6, 0.75], [0.0, 0.0, 0.4, 0.1, 0.8]),
                  unit_distance=0.1,
                  rgb_of=lambda s: np.stack([s / 0.75, 0.5 + 0 * s, 1 - s / 0.75], -1))


def paper_camera(res=32, projection="PERSP"):
    return Camera.frame(((-1, -1, -1), (1, 1, 1)), view="iso", projection=projection,
                        resolution=(res, res))


SHARP_TF = FakeTF(alpha=([0.0, 0.4, 0.5, 0.6, 1.0], [0.0, 0.0, 0.6, 0.0, 0.0]),
                  unit_distance=0.2, rgb_of=lambda s: np.stack([s, 0.5 + 0 * s, 1 - s], -1))
# Convergence bound (linear units): halving the step from ½ to ¼ voxel changes the image by
# less than MAX_BOUND at any pixel and MEAN_BOUND on average (measured 1.2e-2 and 5.6e-5 for
# this blob and narrow opacity peak; the next halving changes it 3–4× less: second order).
MAX_BOUND, MEAN_BOUND = 2e-2, 1e-4


def _sharp_scene():
    vol = gaussian_volume(40, 4.0)
    cam = Camera.frame(vol.bounds, view="iso", projection="PERSP", resolution=(24, 24))
    return vol, cam, vol.spacing[0] / 2


def test_halving_the_step_converges():
    vol, cam, h = _sharp_scene()
    a, b, c = (raycast(vol, SHARP_TF, cam, step=x, early_termination=None)
               for x in (h, h / 2, h / 4))
    assert np.abs(a - b).max() < MAX_BOUND and np.abs(a - b).mean() < MEAN_BOUND
    assert np.abs(b - c).mean() < 0.4 * np.abs(a - b).mean()  # second order: ideally ¼


def test_preintegration_at_four_times_the_step_matches_the_fine_image():
    vol, cam, h = _sharp_scene()
    fine = raycast(vol, SHARP_TF, cam, step=h / 2, early_termination=None)
    pre = raycast(vol, SHARP_TF, cam, step=2 * h, preintegrated=True, early_termination=None)
    coarse = raycast(vol, SHARP_TF, cam, step=2 * h, early_termination=None)
    assert np.abs(pre - fine).max() < MAX_BOUND and np.abs(pre - fine).mean() < MEAN_BOUND
    for stat in (np.max, np.mean):  # post-classification alone at that step is ≥ 2× worse
        assert stat(np.abs(pre - fine)) < 0.5 * stat(np.abs(coarse - fine))


def test_early_termination_changes_the_image_by_less_than_one_minus_threshold():
    vol, cam = paper_volume(), paper_camera()
    full = raycast(vol, PAPER_TF, cam, early_termination=None, background=(1, 1, 1))
    for thr in (0.9, 0.99):
        cut = raycast(vol, PAPER_TF, cam, early_termination=thr, background=(1, 1, 1))
        assert np.abs(full - cut).max() <= 1 - thr
    assert not np.array_equal(full, raycast(vol, PAPER_TF, cam, early_termination=0.5))


def test_empty_space_skipping_workers_and_tiles_give_identical_images():
    vol, cam = paper_volume(), paper_camera(40)
    ref = raycast(vol, PAPER_TF, cam, empty_space_skipping=False, workers=1)
    assert np.array_equal(ref, raycast(vol, PAPER_TF, cam, empty_space_skipping=True, workers=1))
    for workers in (2, 3):
        assert np.array_equal(ref, raycast(vol, PAPER_TF, cam, workers=workers, tile=16))
    rc = Raycaster(vol, PAPER_TF)
    reach = rc.blocks.reach
    assert 0 < np.count_nonzero(reach) < reach.size  # the test exercises skipping


def test_block_reach_is_a_lower_bound_on_the_distance_to_non_empty_blocks():
    rc = Raycaster(paper_volume(), PAPER_TF)
    reach, (bx, by) = rc.blocks.reach, rc.blocks.strides
    grid = reach.reshape(-1, bx // by, by).astype(int)
    near = np.argwhere(grid == 0)
    cells = np.argwhere(grid >= 0)
    dist = np.abs(cells[:, None, :] - near[None, :, :]).max(-1).min(1)  # Chebyshev
    assert np.all(grid.ravel() <= dist) and grid.max() > 1


def test_empty_space_skipping_is_exact_for_axis_parallel_rays_and_a_camera_inside():
    vol = paper_volume()
    inside = Camera(position=(0.1, -0.2, 0.05), target=(1, 1, 1), projection="PERSP",
                    resolution=(24, 20))
    for cam in (ortho_down_z(vol, 24, 2.2), paper_camera(24, "ORTHO"), inside):
        for step in (None, 0.0123):
            ref = raycast(vol, PAPER_TF, cam, step=step, empty_space_skipping=False)
            assert np.array_equal(ref, raycast(vol, PAPER_TF, cam, step=step))


def test_clip_plane_removes_exactly_half_of_a_symmetric_blob():
    vol = gaussian_volume(24, 4.0)
    cam = ortho_down_z(vol, 16, 8.0)
    tf = FakeTF(k=0.5)
    full = raycast(vol, tf, cam, early_termination=None)
    right = raycast(vol, tf, cam, early_termination=None, clip_planes=[((0, 0, 0), (1, 0, 0))])
    np.testing.assert_array_equal(right[:, 8:], full[:, 8:])  # x > 0 kept
    assert np.all(right[:, :8] == 0)  # x < 0 removed
    # a plane across the view keeps half of every ray's samples: τ halves
    half = raycast(vol, tf, cam, early_termination=None, clip_planes=[((0, 0, 0), (0, 0, 1))])
    np.testing.assert_allclose(1 - half[..., 3], np.sqrt(1 - full[..., 3]), rtol=1e-5)
    boxed = raycast(vol, tf, cam, early_termination=None,
                    clip_box=((0, -10, -10), (10, 10, 10)))
    np.testing.assert_array_equal(boxed, right)


def test_modes_and_two_dimensional_transfer_functions():
    vol = gaussian_volume(24, 4.0, amp=0.8).with_gradient_magnitude()
    cam = ortho_down_z(vol, 8, 8.0)
    tf = FakeTF(k=0.5)
    plain = raycast(vol, tf, cam)
    unlit = raycast(vol, tf, cam, mode="lit", lighting=(1.0, 0.0, 0.0, 1.0))
    np.testing.assert_allclose(unlit, plain, atol=1e-6)
    lit = raycast(vol, tf, cam, mode="lit")
    assert lit[..., :3].sum() < plain[..., :3].sum()
    ramp = FakeTF(k=0.5, gradient_ramp=([0.0, 10.0], [1.0, 1.0]))
    np.testing.assert_allclose(raycast(vol, ramp, cam), plain, atol=2e-6)
    none = FakeTF(k=0.5, gradient_ramp=([0.0, 10.0], [0.0, 0.0]))
    assert raycast(vol, none, cam).max() == 0
    two = vol.with_field("temperature", np.full(vol.shape, 0.25, np.float32))
    cf = FakeTF(k=0.5, color_field="temperature",
                rgb_of=lambda s: np.stack([s, 1 - s, 0 * s], -1))
    img = raycast(two, cf, cam, early_termination=None)
    a = img[..., 3:]
    np.testing.assert_allclose(img[..., :3], a * [0.25, 0.75, 0.0], atol=1e-5)
    mip = raycast(vol, cf.__class__(rgb_of=lambda s: np.stack([s, s, s], -1)), cam, mode="mip")
    assert mip[4, 4, 0] == pytest.approx(mip[..., 0].max()) and np.all(mip[..., 3] == 1)
    const = volplot.Volume.from_array(np.full((6, 6, 6), 0.5, np.float32))
    avg = raycast(const, FakeTF(rgb_of=lambda s: np.stack([s, s, s], -1)),
                  ortho_down_z(const, 4, 2.0), mode="average")
    # mean over the dilated path: 0.5 over 5 voxels plus two linear fall-offs (0.25 each)
    assert avg[2, 2, 0] == pytest.approx(0.5 * (5 + 1) / 7, rel=1e-5)


@pytest.mark.parametrize("fork", [True, False])
def test_a_failing_batch_raises_its_own_error_in_the_caller(monkeypatch, fork):
    from volplot import workers

    monkeypatch.setattr(workers, "FORK", fork)
    vol, cam = paper_volume(), paper_camera(40)
    calls = []

    def broken(self, o, *args):
        calls.append(o.shape[1])
        raise ValueError("broken batch")

    monkeypatch.setattr(Raycaster, "_tile", broken)
    with Raycaster(vol, PAPER_TF) as rc, pytest.raises(ValueError, match="broken batch"):
        rc.render(cam, workers=2, tile=16)
    assert calls  # raised in this process, not swallowed by a worker


def test_workers_are_kept_between_renders_and_a_dead_one_is_replaced():
    import os
    import signal

    vol, cam = paper_volume(), paper_camera(40)
    with Raycaster(vol, PAPER_TF) as rc:
        ref = rc.render(cam, workers=1)
        assert np.array_equal(ref, rc.render(cam, workers=2, tile=16))
        pool = rc._pool
        assert np.array_equal(ref, rc.render(cam, workers=2, tile=16))
        assert rc._pool is pool and pool.alive  # the same forked workers
        os.kill(pool._pids[0], signal.SIGKILL)
        os.waitpid(pool._pids[0], 0)  # dead before the render sends it a batch
        assert np.array_equal(ref, rc.render(cam, workers=2, tile=16))  # redone here
        assert not pool.alive
        assert np.array_equal(ref, rc.render(cam, workers=2, tile=16))
        assert rc._pool is not pool and rc._pool.alive
    assert not rc._pool.alive  # closed with the caster


@pytest.mark.parametrize("mode", ["emission_absorption", "lit", "mip"])
def test_quad_pair_and_plain_grids_give_identical_images(monkeypatch, mode):
    """Grids up to _QUAD_BYTES gather corner quads, up to _PAIR_BYTES pairs, larger ones
    plain values: same numbers."""
    from volplot.caster import sampling

    vol, cam = paper_volume(), paper_camera(40)
    quads = raycast(vol, PAPER_TF, cam, mode=mode)
    monkeypatch.setattr(sampling, "_QUAD_BYTES", 0)
    rc = Raycaster(vol, PAPER_TF, mode=mode)
    assert rc.grid.dtype == np.complex64  # the pair layout
    assert np.array_equal(quads, rc.render(cam))
    monkeypatch.setattr(sampling, "_PAIR_BYTES", 0)
    rc = Raycaster(vol, PAPER_TF, mode=mode)
    assert rc.grid.dtype == np.float32 and rc.grid.size == np.prod(np.add(vol.shape, 3))
    assert np.array_equal(quads, rc.render(cam))


@pytest.mark.parametrize("shape", [(33, 20, 17), (7, 9, 8)])
def test_skipping_grid_built_in_chunks_is_the_one_built_whole(monkeypatch, shape):
    """The skipping grid's set-up, x-chunks of one block or of many (ragged ends, blocks
    past the data), gives the same reach as one chunk."""
    from volplot.caster import skipping

    a = np.zeros(shape, np.float32)
    a[shape[0] // 3, shape[1] // 2, shape[2] // 4] = 1.0
    a[-1, 0, -1] = 0.8
    vol = volplot.Volume.from_array(a)
    whole = Raycaster(vol, PAPER_TF).blocks.reach
    assert 0 < np.count_nonzero(whole) < whole.size
    for chunk in (1, 3 * 4 * skipping.BLOCK * 64):
        monkeypatch.setattr(skipping, "_BLOCK_CHUNK_BYTES", chunk)
        assert np.array_equal(Raycaster(vol, PAPER_TF).blocks.reach, whole)


@pytest.mark.parametrize("projection", ["PERSP", "ORTHO"])
def test_pixel_coverage_is_conservative_and_culls_rays(projection):
    """Rays outside the projected boxes of the visible super-blocks keep the background:
    every pixel the full march colours is covered, and some box-hitting pixels are not."""
    vol, cam = paper_volume(48), paper_camera(64, projection)
    rc = Raycaster(vol, PAPER_TF)
    seen = rc.blocks.coverage(cam)
    full = raycast(vol, PAPER_TF, cam, empty_space_skipping=False, background=(0.2, 0.3, 0.4))
    assert np.all(seen[full[..., 3].ravel() > 0])
    hits = raycast(vol, FakeTF(k=1.0), cam, empty_space_skipping=False)[..., 3].ravel() > 0
    assert np.count_nonzero(hits & ~seen) > 0  # box-hitting rays that skip the march
    assert np.array_equal(full, rc.render(cam, background=(0.2, 0.3, 0.4)))


def test_a_camera_inside_the_volume_renders_without_coverage():
    vol = paper_volume(48)
    cam = Camera(position=(0.3, -0.2, 0.1), target=(1.0, 1.0, 1.0), resolution=(24, 24))
    rc = Raycaster(vol, PAPER_TF)
    assert rc.blocks.coverage(cam) is None  # boxes reach behind the near plane
    assert np.array_equal(raycast(vol, PAPER_TF, cam, empty_space_skipping=False),
                          rc.render(cam))


@pytest.mark.parametrize("preintegrated", [False, True])
def test_a_range_of_subnormal_width_renders_as_one_value(preintegrated):
    """A volume whose values differ by less than float32 can index (0 and 1e-45, found by
    the property tests): the table scale overflowed to inf, 0 · inf gave NaN and the
    caster indexed entry −2³¹. It now renders as the constant volume it practically is."""
    from volplot.transfer import TransferFunction

    tiny = np.zeros((2, 2, 2), np.float32)
    tiny[0, 0, 0] = 1e-45
    tf = TransferFunction.from_colormap("viridis", vmin=0, vmax=1, opacity="linear")
    cam = Camera(position=(0, 0, 0), target=(0, 0, 2), up=(0, 1, 0), projection="PERSP",
                 lens=10, resolution=(3, 3))
    images = [raycast(volplot.Volume.from_array(a), tf, cam, workers=1,
                      preintegrated=preintegrated) for a in (tiny, np.zeros_like(tiny))]
    assert np.isfinite(images[0]).all()
    np.testing.assert_array_equal(images[0], images[1])


class _Planes:
    """A lazy float64 source that records how many x-planes each read takes."""

    def __init__(self, a):
        self.a, self.shape, self.dtype, self.reads = a, a.shape, a.dtype, []

    def __getitem__(self, key):
        block = self.a[key]
        self.reads.append(block.shape[0] if block.ndim == 3 else 1)
        return block


def test_the_caster_reads_a_lazy_source_a_slab_at_a_time(monkeypatch):
    """The caster's padded grid is filled from the volume's slabs (a lazy or float64 source
    is not first copied whole to float32): the same image as from the array in memory."""
    import volplot.volume

    vol, cam = paper_volume(), paper_camera(40)
    source = _Planes(vol.array().astype(np.float64))
    lazy = volplot.Volume.from_array(source, spacing=vol.spacing, origin=vol.origin)
    monkeypatch.setattr(volplot.volume, "SLAB_BYTES", 4 * 8 * vol.shape[1] * vol.shape[2])
    source.reads.clear()
    image = Raycaster(lazy, PAPER_TF).render(cam)
    assert source.reads and max(source.reads) <= 8, source.reads
    assert np.array_equal(image, raycast(vol, PAPER_TF, cam))
