"""Camera: Blender's ray formulas, projection round trips, framing and turntables."""

import numpy as np
import pytest

from volplot.camera import Camera, turntable
from volplot.errors import CameraError

pytestmark = pytest.mark.unit

BOX = np.array([[-1.0, -0.5, -0.25], [2.0, 0.5, 1.0]])
CORNERS = np.array([[x, y, z] for x in BOX[:, 0] for y in BOX[:, 1] for z in BOX[:, 2]])


def test_matrix_world_looks_along_minus_z_with_y_up():
    cam = Camera(position=(1, 2, 3), target=(1, 2 + 5, 3), up=(0, 0, 1))
    m = cam.matrix_world()
    np.testing.assert_allclose(m[:3, :3].T @ m[:3, :3], np.eye(3), atol=1e-12)
    np.testing.assert_allclose(-m[:3, 2], [0, 1, 0], atol=1e-12)  # view direction
    np.testing.assert_allclose(m[:3, 1], [0, 0, 1], atol=1e-12)  # up
    np.testing.assert_allclose(m[:3, 3], [1, 2, 3])
    assert Camera.from_matrix_world(m, distance=5).isclose(cam)


def test_perspective_rays_follow_the_design_formula():
    w, h = 8, 6
    cam = Camera(position=(0, 0, 0), target=(0, 0, -1), up=(0, 1, 0), resolution=(w, h),
                 lens=35, shift_x=0.1, shift_y=-0.05)
    o, d = cam.rays()
    f = 36 / 35  # the width is fitted (AUTO, W > H)
    for row, col in [(0, 0), (5, 7), (2, 3)]:
        j = h - 1 - row
        u, v = (col + 0.5) / w - 0.5, (j + 0.5) / h - 0.5
        ref = np.array([u * f + 0.1 * f, v * f * h / w - 0.05 * f, -1.0])
        np.testing.assert_allclose(d[row, col], ref / np.linalg.norm(ref), atol=1e-12)
        np.testing.assert_allclose(o[row, col][2], -cam.clip_start, atol=1e-15)  # near plane


def test_orthographic_rays_and_vertical_fit():
    cam = Camera(position=(0, 0, 0), target=(0, 0, -1), up=(0, 1, 0), projection="ORTHO",
                 ortho_scale=2.0, resolution=(4, 8))  # AUTO fits the height here
    o, d = cam.rays()
    np.testing.assert_allclose(d, np.broadcast_to([0, 0, -1.0], d.shape), atol=1e-15)
    assert o[0, 0, 1] == pytest.approx(2.0 * (7.5 / 8 - 0.5))  # top row, scale spans H
    assert o[0, 0, 0] == pytest.approx(2.0 * (0.5 / 4 - 0.5) * 4 / 8)


@pytest.mark.parametrize("projection", ["PERSP", "ORTHO"])
@pytest.mark.parametrize("fit,res,aspect", [("AUTO", (40, 30), 1.0), ("VERTICAL", (30, 40), 1.0),
                                            ("HORIZONTAL", (31, 17), 1.5),
                                            ("AUTO", (20, 25), 0.8)])
def test_project_inverts_rays(projection, fit, res, aspect):
    cam = Camera(position=(3, -4, 2), target=(0.2, 0.1, -0.3), projection=projection,
                 sensor_fit=fit, resolution=res, pixel_aspect=aspect, shift_x=0.07,
                 shift_y=-0.11, ortho_scale=3.0, lens=42)
    o, d = cam.rays()
    depth_along = np.linspace(0.5, 9.0, res[0])[None, :, None]
    px, py, depth = cam.project(o + depth_along * d)
    w, h = res
    np.testing.assert_allclose(px, np.broadcast_to(np.arange(w), (h, w)), atol=1e-9)
    np.testing.assert_allclose(py, np.broadcast_to(np.arange(h)[:, None], (h, w)), atol=1e-9)
    assert np.all(depth > 0)


def test_project_known_points():
    cam = Camera(position=(0, -10, 0), target=(0, 0, 0), resolution=(101, 51), lens=50)
    px, py, depth = cam.project([[0, 0, 0], [0, 0, 1.0]])
    assert (px[0], py[0], depth[0]) == pytest.approx((50, 25, 10))
    # a point 1 above the target at distance 10: tan = 0.1 → 0.1 / (36/50) of the width
    assert py[1] == pytest.approx(25 - 0.1 / (36 / 50) * 101)
    assert cam.fov == pytest.approx(2 * np.arctan(18 / 50))


@pytest.mark.parametrize("view", ["+x", "-x", "+y", "-y", "+z", "-z", "iso"])
@pytest.mark.parametrize("projection", ["ORTHO", "PERSP"])
def test_frame_contains_every_corner_with_the_margin(view, projection):
    w, h, m = 64, 40, 0.1
    cam = Camera.frame(BOX, view=view, projection=projection, margin=m, resolution=(w, h))
    px, py, depth = cam.project(CORNERS)
    assert np.all(depth > cam.clip_start) and np.all(depth < cam.clip_end)
    lo_x, hi_x = -0.5 + m * w, w - 0.5 - m * w
    lo_y, hi_y = -0.5 + m * h, h - 0.5 - m * h
    tol = 1e-9
    assert px.min() >= lo_x - tol and px.max() <= hi_x + tol
    assert py.min() >= lo_y - tol and py.max() <= hi_y + tol
    slack = min(px.min() - lo_x, hi_x - px.max(), py.min() - lo_y, hi_y - py.max())
    assert slack < 1e-6  # tight on at least one side
    if view != "iso":
        sign = 1 if view[0] == "+" else -1
        axis = "xyz".index(view[1])
        np.testing.assert_allclose(-cam.forward[axis], sign, atol=1e-12)


def test_turntable_from_camera_and_from_bounds():
    cam = Camera(position=(4, 0, 1), target=(0, 0, 0.5), up=(0, 0, 1))
    cams = turntable(cam, 6)
    assert len(cams) == 6 and cams[0].isclose(cam)
    radii = [np.linalg.norm(np.subtract(c.position, c.target)) for c in cams]
    np.testing.assert_allclose(radii, radii[0])
    heights = [c.position[2] for c in cams]
    np.testing.assert_allclose(heights, 1.0)
    np.testing.assert_allclose(cams[1].position, (4 * np.cos(np.pi / 3), 4 * np.sin(np.pi / 3),
                                                  1.0), atol=1e-12)
    framed = turntable(BOX, 5, projection="PERSP", resolution=(32, 32))
    radii = [np.linalg.norm(np.subtract(c.position, c.target)) for c in framed]
    np.testing.assert_allclose(radii, radii[0])
    for c in framed:
        px, py, _ = c.project(CORNERS)
        assert px.min() >= -0.5 and px.max() <= 31.5 and py.min() >= -0.5 and py.max() <= 31.5


def test_bad_cameras_are_refused():
    with pytest.raises(CameraError, match="parallel"):
        Camera(position=(0, 0, 5), up=(0, 0, 1)).rays()
    with pytest.raises(CameraError, match="projection"):
        Camera(projection="FISHEYE")
    with pytest.raises(CameraError, match="view"):
        Camera.frame(BOX, view="top")


def test_frame_accepts_a_direction_and_the_figure_view():
    bounds = np.array([[-1.0, -1, -1], [1, 1, 1]])
    cam = Camera.frame(bounds, view=(2.0, 0.0, 0.0), projection="ORTHO")
    np.testing.assert_allclose(cam.forward, (-1, 0, 0), atol=1e-12)
    fig = Camera.frame(bounds, view="figure", projection="PERSP")
    corners = np.array(np.meshgrid(*bounds.T, indexing="ij")).reshape(3, -1).T
    px, py, _ = fig.project(corners)
    assert len({(round(x, 3), round(y, 3)) for x, y in zip(px, py)}) == 8  # no corner hidden
    with pytest.raises(CameraError, match="view"):
        Camera.frame(bounds, view="sideways")


@pytest.mark.parametrize("projection", ["PERSP", "ORTHO"])
def test_project_grid_equals_project_of_every_grid_point(projection):
    cam = Camera(position=(4.0, -3.0, 2.5), target=(0.1, 0.2, -0.3), projection=projection,
                 resolution=(40, 30), shift_x=0.05, shift_y=-0.1)
    xs, ys, zs = np.linspace(-1, 1, 5), np.linspace(-0.5, 1.5, 4), np.linspace(0, 2, 3)
    grid = np.stack(np.meshgrid(xs, ys, zs, indexing="ij"), axis=-1)
    for a, b in zip(cam.project_grid(xs, ys, zs), cam.project(grid)):
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-9)


def test_ray_rows_refuse_bad_pixel_indices():
    cam = Camera(position=(0, 0, 5), up=(0, 1, 0), resolution=(4, 3), projection="ORTHO")
    o, d = cam.ray_rows(5)
    assert o.shape == d.shape == (3, 1)
    np.testing.assert_allclose(o[:, 0], cam.rays()[0][1, 1])
    for bad in ([12], [-1], [0.5]):
        with pytest.raises(CameraError, match="pixels"):
            cam.ray_rows(bad)


@pytest.mark.parametrize("projection", ["ORTHO", "PERSP"])
def test_views_of_one_figure_share_one_scale_that_fits_each(projection):
    """A long box seen end-on needs less room than side-on: framed together, both views get
    the side-on fit, so a length is as long in both panels; every corner stays inside."""
    box = ((0, 0, 0), (4, 1, 1))
    alone = [Camera.frame(box, view=v, projection=projection) for v in ("+x", "+y")]
    a, b = Camera.frame_views(box, ["+x", "+y"], projection=projection)
    size = (lambda c: c.ortho_scale) if projection == "ORTHO" else (
        lambda c: float(np.linalg.norm(np.subtract(c.position, c.target))))
    assert size(alone[0]) < size(alone[1])  # end-on needs less on its own
    assert size(a) == pytest.approx(size(b)) == pytest.approx(size(alone[1]))
    corners = np.array([[x, y, z] for x in (0, 4) for y in (0, 1) for z in (0, 1)], float)
    for cam in (a, b):
        px, py, _ = cam.project(corners)
        assert np.all((px > 0) & (px < 511) & (py > 0) & (py < 511))
