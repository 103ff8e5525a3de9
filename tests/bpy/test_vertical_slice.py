"""The first honest vertical slice: numpy array → OpenVDB file → Blender Volume object with
the emission–absorption material → Cycles render, checked against the closed-form integral."""

import numpy as np

import volplot
from volplot.camera import Camera
from volplot.cycles import render
from volplot.scene import add_to_scene
from volplot.scene_camera import set_camera
from volplot.transfer import TransferFunction

COLOUR = np.array([0.8, 0.4, 0.1])  # linear RGB
BACKGROUND = (0.05, 0.1, 0.2)
ALPHA = 0.5
UNIT = 0.25


def constant_colour_tf():
    """Colour COLOUR everywhere; opacity rising linearly from 0 at s=0 to ALPHA at s=1."""
    from volplot.colorspace import linear_to_srgb

    srgb = linear_to_srgb(COLOUR)
    return TransferFunction(color_positions=[0.0, 1.0], colors=[srgb, srgb],
                            opacity_positions=[0.0, 1.0], opacity_values=[0.0, ALPHA],
                            vmin=0.0, vmax=1.0, unit_distance=UNIT)


def expected_centre(h: float, n_inside: int) -> np.ndarray:
    """Closed form along z through the cube's centre: the trilinear field is 1 over
    (n_inside − 1) voxels and falls linearly to 0 over one voxel at each end; opacity is
    linear in s, so σ(s) = −ln(1 − ALPHA·s)/UNIT and ∫ over a fall-off is h·I/UNIT with
    I = ∫₀¹ −ln(1 − a u) du = ((1 − a) ln(1 − a))/a + 1."""
    a = ALPHA
    falloff = ((1 - a) * np.log(1 - a) / a + 1) * h / UNIT
    tau = -np.log(1 - a) / UNIT * (n_inside - 1) * h + 2 * falloff
    t = np.exp(-tau)
    return COLOUR * (1 - t) + np.asarray(BACKGROUND) * t


def test_array_to_cycles_render_matches_integral(empty_scene, artifacts):
    h = 1.0 / 31
    a = np.zeros((32, 32, 32), np.float32)
    a[8:24, 8:24, 8:24] = 1.0
    vol = volplot.Volume.from_array(a, spacing=(h,) * 3, origin=(-0.5,) * 3)
    add_to_scene(vol, constant_colour_tf())
    set_camera(Camera(position=(0, 0, 3), target=(0, 0, 0), up=(0, 1, 0), projection="ORTHO",
                      ortho_scale=1.2, resolution=(64, 64)))
    result = render("check", background=BACKGROUND, paths=[artifacts / "slice.png"])
    img = result.rgba
    assert img.shape == (64, 64, 4) and img.dtype == np.float32
    np.testing.assert_allclose(img[32, 32, :3], expected_centre(h, 16), atol=2e-4)
    # the cube covers world |x|,|y| < 0.25 (+ one voxel of fall-off); pixels far outside it
    # see the background exactly
    px = (np.arange(64) + 0.5) / 64 * 1.2 - 0.6
    far = np.abs(px) > 0.25 + 1.5 * h
    outside = far[:, None] | far[None, :]
    np.testing.assert_array_equal(img[outside][:, :3],
                                  np.broadcast_to(np.float32(BACKGROUND), (outside.sum(), 3)))
    inside = np.abs(px) < 0.25 - 1.5 * h
    block = img[np.ix_(inside, inside)][..., :3]
    np.testing.assert_allclose(block, np.broadcast_to(expected_centre(h, 16), block.shape),
                               atol=2e-4)
    assert (artifacts / "slice.png").stat().st_size > 0


def test_empty_grid_renders_background(empty_scene):
    vol = volplot.Volume.from_array(np.zeros((8, 8, 8), np.float32))
    add_to_scene(vol, constant_colour_tf())
    set_camera(Camera(position=(3.5, 3.5, 20), target=(3.5, 3.5, 3.5), up=(0, 1, 0),
                      projection="ORTHO", ortho_scale=10, resolution=(16, 16)))
    img = render("check", background=BACKGROUND).rgba
    np.testing.assert_array_equal(img[..., :3], np.broadcast_to(np.float32(BACKGROUND),
                                                                (16, 16, 3)))


def cube_scene(**add_kw):
    h = 1.0 / 31
    a = np.zeros((32, 32, 32), np.float32)
    a[8:24, 8:24, 8:24] = 1.0
    vol = volplot.Volume.from_array(a, spacing=(h,) * 3, origin=(-0.5,) * 3)
    obj = add_to_scene(vol, constant_colour_tf(), **add_kw)
    set_camera(Camera(position=(0, 0, 3), target=(0, 0, 0), up=(0, 1, 0), projection="ORTHO",
                      ortho_scale=1.2, resolution=(64, 64)))
    return obj, h


def test_transparent_background_alpha_is_one_minus_transmittance(empty_scene):
    _, h = cube_scene()
    img = render("check", background="transparent").rgba
    t = 1 - (expected_centre(h, 16)[0] - BACKGROUND[0]) / (COLOUR[0] - BACKGROUND[0])
    np.testing.assert_allclose(img[32, 32, 3], 1 - t, atol=2e-4)
    np.testing.assert_allclose(img[32, 32, :3], COLOUR * (1 - t), atol=2e-4)
    assert img[0, 0, 3] == 0.0 and np.all(img[0, 0, :3] == 0)


def test_emission_must_be_multiplied_by_sigma(empty_scene):
    """Cycles emits Color × Strength wherever the volume's bounds are, whatever the density:
    with a constant strength the empty voxels of the grid glow too."""
    obj, h = cube_scene()
    nodes = obj.data.materials[0].node_tree
    honest = render("check", background=BACKGROUND).rgba
    emission = nodes.nodes["volplot.emission"]
    nodes.links.remove(emission.inputs["Strength"].links[0])
    emission.inputs["Strength"].default_value = 1.0
    naive = render("check", background=BACKGROUND).rgba
    # the first column beyond the cube's fall-off (index 24) sees only zero-valued voxels,
    # which are inside the grid's active shell
    px = (np.arange(64) + 0.5) / 64 * 1.2 - 0.6
    j = int(np.argmax(px > 24 * h - 0.5))
    np.testing.assert_array_equal(honest[32, j, :3], np.float32(BACKGROUND))
    assert naive[32, j, 0] > BACKGROUND[0] + 1e-3


def test_clip_plane_removes_exactly_one_half(empty_scene):
    """Beyond the clip surface's ramp (a voxel wide, CLIP_RAMP_VOXELS) the kept half is
    untouched and the other half gone; inside the ramp the medium fades across."""
    from volplot.caster.geometry import CLIP_RAMP_VOXELS

    _, h = cube_scene()
    full = render("check", background=BACKGROUND).rgba
    cube_scene(clip_planes=[((0, 0, 0), (1, 0, 0))])
    clipped = render("check", background=BACKGROUND).rgba
    px = (np.arange(64) + 0.5) / 64 * 1.2 - 0.6
    half = 0.5 * CLIP_RAMP_VOXELS * h
    keep, gone = px > half, px < -half
    ramp = ~keep & ~gone & (np.abs(px) < 0.25)  # the fade, inside the cube
    assert ramp.any()
    fade = clipped[32, ramp, 0]
    assert np.all((fade >= BACKGROUND[0] - 1e-6) & (fade <= full[32, ramp, 0] + 1e-6))
    np.testing.assert_array_equal(clipped[:, keep], full[:, keep])
    np.testing.assert_array_equal(clipped[:, gone, :3],
                                  np.broadcast_to(np.float32(BACKGROUND), (64, gone.sum(), 3)))
    assert np.abs(full[:, gone, 0] - BACKGROUND[0]).max() > 0.1
