"""Voxel (i, j, k) sits at origin + (i, j, k) * spacing in Blender world space, and the
Camera value projects world points to the same pixels as Blender's own camera."""

import bpy
import numpy as np
import pytest
from bpy_extras.object_utils import world_to_camera_view
from mathutils import Vector

import volplot
from volplot import compat
from volplot.camera import Camera, turntable
from volplot.scene import add_to_scene
from volplot.scene_camera import read_camera, set_camera
from volplot.transfer import TransferFunction

SPACING, ORIGIN, SHAPE, VOXEL = (0.7, 0.7, 1.1), (1.0, 2.0, 3.0), (12, 14, 10), (5, 9, 3)


def one_hot():
    a = np.zeros(SHAPE, np.float32)
    a[VOXEL] = 1.0
    return volplot.Volume.from_array(a, spacing=SPACING, origin=ORIGIN)


def test_grid_matrix_is_origin_plus_index_times_spacing(empty_scene):
    obj = add_to_scene(one_hot(), TransferFunction.from_colormap("gray", vmin=0, vmax=1))
    obj.data.grids.load()
    m = np.array(obj.data.grids[0].matrix_object)
    for ijk in [(0, 0, 0), VOXEL, (11, 13, 9)]:  # where Cycles samples voxel ijk
        sampled = np.add(ijk, compat.VOXEL_SAMPLE_OFFSET)
        world = np.array(obj.matrix_world) @ m @ np.array([*sampled, 1.0])
        np.testing.assert_allclose(world[:3], np.add(ORIGIN, np.multiply(ijk, SPACING)),
                                   atol=1e-5)


@pytest.mark.parametrize("projection", ["ORTHO", "PERSP"])
def test_one_hot_voxel_renders_where_it_projects(empty_scene, projection):
    vol = one_hot()
    tf = TransferFunction.from_colormap("gray", vmin=0, vmax=1, opacity=("linear",
                                        {"high": 0.9}), unit_distance=0.5)
    add_to_scene(vol, tf)
    centre = vol.index_to_world(VOXEL)
    cam = Camera(position=centre + (2.0, -3.0, 9.0), target=centre + (0.3, 0.2, 0),
                 projection=projection, ortho_scale=4.0, lens=60, resolution=(64, 48))
    set_camera(cam)
    empty = bpy.data.objects.new("marker", None)
    empty.location = Vector(centre)
    bpy.context.scene.collection.objects.link(empty)
    img = volplot.render("check").rgba[..., 0]
    row, col = np.unravel_index(np.argmax(img), img.shape)
    px, py, _ = cam.project(centre[None])
    assert abs(px[0] - col) <= 1 and abs(py[0] - row) <= 1
    # Blender's own projection of the empty (at the scene's output size, set to the
    # camera's here) agrees with Camera.project to 1e-4 px
    r = bpy.context.scene.render
    r.resolution_x, r.resolution_y, r.resolution_percentage = (*cam.resolution, 100)
    ndc = world_to_camera_view(bpy.context.scene, bpy.context.scene.camera, empty.location)
    w, h = cam.resolution
    np.testing.assert_allclose([ndc.x * w - 0.5, (1 - ndc.y) * h - 0.5], [px[0], py[0]],
                               atol=1e-4)


@pytest.mark.parametrize("fit", ["AUTO", "HORIZONTAL", "VERTICAL"])
@pytest.mark.parametrize("projection", ["ORTHO", "PERSP"])
def test_blender_camera_reads_back_equal_and_projects_alike(empty_scene, fit, projection):
    cam = Camera(position=(4, -5, 3), target=(0.5, 0.2, -0.1), up=(0, 0, 1),
                 projection=projection, lens=42, sensor_fit=fit, ortho_scale=3.5,
                 resolution=(80, 50), shift_x=0.05, shift_y=-0.1)
    set_camera(cam)
    back = read_camera()
    distance = float(np.linalg.norm(np.subtract(cam.target, cam.position)))
    back = Camera.from_matrix_world(back.matrix_world(), distance=distance, **{
        k: getattr(back, k) for k in ("projection", "lens", "sensor_width", "sensor_height",
                                      "sensor_fit", "ortho_scale", "resolution", "shift_x",
                                      "shift_y", "clip_start", "clip_end")})
    assert back.isclose(cam, atol=1e-5)
    rng = np.random.default_rng(0)
    points = rng.uniform(-1, 1, (20, 3))
    px, py, _ = cam.project(points)
    scene = bpy.context.scene  # Blender projects at the scene's output size: the camera's
    scene.render.resolution_x, scene.render.resolution_y = cam.resolution
    scene.render.resolution_percentage = 100
    for p, x, y in zip(points, px, py):
        ndc = world_to_camera_view(scene, scene.camera, Vector(p))
        np.testing.assert_allclose([ndc.x * 80 - 0.5, (1 - ndc.y) * 50 - 0.5], [x, y],
                                   atol=1e-3)


def test_turntable_cameras_build_in_blender(empty_scene):
    bounds = one_hot().bounds
    cams = turntable(bounds, 4, projection="PERSP", resolution=(32, 32))
    centre = bounds.mean(axis=0)
    for cam in cams:
        set_camera(cam)
        back = read_camera()
        np.testing.assert_allclose(back.position, cam.position, atol=1e-5)
        assert np.linalg.norm(np.subtract(cam.position, centre)) == pytest.approx(
            np.linalg.norm(np.subtract(cams[0].position, centre)))
