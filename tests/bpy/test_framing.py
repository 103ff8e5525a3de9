"""Views frame what the transfer function shows, not the whole array box (issue: figures,
framing and the default look)."""

import numpy as np
import pytest

import volplot
from volplot.framing import visible_bounds


def corner_blob(n=96) -> volplot.Volume:
    """A ball off in one corner of a mostly empty box, its edge a one-voxel ramp (like a
    skull-stripped brain in its padded MNI box)."""
    x, y, z = np.meshgrid(*[np.linspace(0, 1, n)] * 3, indexing="ij")
    r = np.sqrt((x - 0.3) ** 2 + (y - 0.35) ** 2 + ((z - 0.25) / 0.8) ** 2)
    a = np.clip((0.2 - r) * (n - 1) + 0.5, 0, 1).astype(np.float32)
    return volplot.Volume.from_array(a, spacing=(1.0,) * 3, units="mm")


def filled(image, level=1 / 255):
    seen = image[..., 3] > level
    rows, cols = np.flatnonzero(seen.any(axis=1)), np.flatnonzero(seen.any(axis=0))
    return (cols[-1] - cols[0] + 1) / image.shape[1], (rows[-1] - rows[0] + 1) / image.shape[0]


@pytest.mark.parametrize("view", ["+z", "iso", "figure"])
@pytest.mark.parametrize("projection", ["ORTHO", "PERSP"])
def test_the_visible_part_fills_the_frame(empty_scene, view, projection):
    p = volplot.plot(corner_blob(), cmap="magma", opacity="linear", opacity_from=0.05,
                     view=view, projection=projection, resolution=(96, 96))
    image = p.render("check", background="transparent").rgba
    assert max(filled(image)) >= 0.85, filled(image)
    edge = 1 / 255  # nothing visible is cut off
    assert image[0, :, 3].max() < edge and image[:, 0, 3].max() < edge
    assert image[-1, :, 3].max() < edge and image[:, -1, 3].max() < edge


def test_a_tf_that_shows_everything_frames_the_whole_box():
    vol = corner_blob()
    tf = volplot.TransferFunction.from_colormap("magma", vmin=0, vmax=1, opacity="flat")
    (lo, hi), points = visible_bounds(vol, tf)
    assert points is None
    np.testing.assert_allclose(lo, -1.0)
    np.testing.assert_allclose(hi, 96.0)


def test_the_framed_points_hold_every_shown_voxel():
    vol = corner_blob()
    tf = volplot.TransferFunction.from_colormap("magma", vmin=0, vmax=1, opacity="linear",
                                                opacity_from=0.05)
    (lo, hi), points = visible_bounds(vol, tf)
    shown = np.argwhere(np.asarray(tf.evaluate(vol.array())[1]) >= 1 / 255 / 96)
    world = np.asarray(vol.origin) + shown * np.asarray(vol.spacing)
    assert (world >= lo - 1e-9).all() and (world <= hi + 1e-9).all()
    assert (hi - lo < 0.6 * 96).all()  # much tighter than the 96-voxel box


def test_a_single_shown_voxel_is_framed_with_its_fall_off(empty_scene):
    """One non-zero voxel gave a box of no size ("bounds … enclose no volume"): it is
    framed with the voxel of trilinear fall-off on each side, and rendered."""
    a = np.zeros((15, 15, 15), np.float32)
    a[7, 7, 7] = 1.0
    vol = volplot.Volume.from_array(a)
    tf = volplot.TransferFunction.from_colormap("gray", vmin=0, vmax=1, opacity="linear")
    (lo, hi), points = visible_bounds(vol, tf)
    np.testing.assert_allclose(lo, 6.0)
    np.testing.assert_allclose(hi, 8.0)
    p = volplot.plot(a, resolution=(24, 24), empty=True)
    assert p.render("preview", samples=1).rgba[..., 3].max() > 0


def test_a_figure_with_axes_frames_the_whole_box_they_are_drawn_on():
    """Axes are drawn on the box of what is shown; fitted to the shown blocks only, a
    perspective view put corners of that box (and their tick labels) outside the image."""
    from volplot.framing import frame_views

    vol = corner_blob()
    tf = volplot.TransferFunction.from_colormap("magma", vmin=0, vmax=1, opacity="linear",
                                                opacity_from=0.05)
    (lo, hi), _ = visible_bounds(vol, tf)
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                        for z in (lo[2], hi[2])])

    def inside(cam, margin):
        px, py, _ = cam.project(corners)
        w, h = cam.resolution
        return bool(np.all((px >= margin * w) & (px <= (1 - margin) * w)
                           & (py >= margin * h) & (py <= (1 - margin) * h)))

    tight = frame_views(vol, tf, ["figure"], "PERSP", 0.14, (400, 360))[0]
    boxed = frame_views(vol, tf, ["figure"], "PERSP", 0.14, (400, 360), whole_box=True)[0]
    assert not inside(tight, 0.14 - 1e-6) and inside(boxed, 0.14 - 1e-6)
