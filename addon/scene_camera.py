"""volplot's camera and key light in a Blender scene: a volplot.camera.Camera set on the
scene camera (with the frame it was made for) and read back, and a sun lamp for lit plots."""

from __future__ import annotations

import bpy
import numpy as np

from .errors import SceneError

#: Custom property that tags the camera and light volplot made (one each per scene).
ROLE_KEY = "volplot_role"
#: Custom property of volplot's camera: the [width, height, pixel aspect] it was framed for.
FRAME_KEY = "volplot_frame"


def scene_role(scene, role: str):
    """volplot's camera or key light in ``scene`` (tagged by role), or None."""
    return next((o for o in scene.objects if o.get(ROLE_KEY) == role), None)


def add_key_light(direction=(-1.0, -0.5, -1.0), strength: float = 3.0, scene=None,
                  name: str = "volplot key light"):
    """A sun lamp shining along ``direction`` (world), created or updated, for lit plots."""
    from mathutils import Vector

    direction = np.asarray(direction, float)
    if direction.shape != (3,) or not np.all(np.isfinite(direction)) or not direction.any():
        raise SceneError(f"light={direction.tolist()} must be a non-zero direction (x, y, z): "
                         "where the sunlight shines to")
    scene = scene or bpy.context.scene
    obj = scene_role(scene, "key light")
    if obj is None:
        obj = bpy.data.objects.new(name, bpy.data.lights.new(name, "SUN"))
        obj[ROLE_KEY] = "key light"
        scene.collection.objects.link(obj)
    obj.data.energy = float(strength)
    obj.rotation_mode = "QUATERNION"
    obj.rotation_quaternion = Vector(direction).normalized().to_track_quat("-Z", "Y")
    return obj


def set_camera(camera, scene=None, name: str = "volplot camera"):
    """Create or update the scene camera from a :class:`volplot.camera.Camera`."""
    scene = scene or bpy.context.scene
    obj = scene_role(scene, "camera")
    if obj is None:
        obj = bpy.data.objects.new(name, bpy.data.cameras.new(name))
        obj[ROLE_KEY] = "camera"
        scene.collection.objects.link(obj)
    cam = obj.data
    cam.type = camera.projection
    cam.lens = camera.lens
    cam.sensor_width = camera.sensor_width
    cam.sensor_fit = camera.sensor_fit
    cam.ortho_scale = camera.ortho_scale
    cam.shift_x, cam.shift_y = camera.shift_x, camera.shift_y
    cam.clip_start, cam.clip_end = camera.clip_start, camera.clip_end
    obj.matrix_world = blender_matrix(camera.matrix_world())
    w, h = (int(v) for v in camera.resolution)
    obj[FRAME_KEY] = [w, h, float(camera.pixel_aspect)]
    if scene.camera != obj:  # setting it, even to itself, makes Cycles load every grid again
        scene.camera = obj
    return obj


def camera_frame(scene=None) -> tuple[int, int, float]:
    """(width, height, pixel aspect) of the image the scene camera was framed for: the
    record volplot keeps on its camera (so the scene's own output settings need not
    change), else the scene's output resolution."""
    scene = scene or bpy.context.scene
    cam = scene.camera
    if cam is not None and FRAME_KEY in cam:
        w, h, aspect = cam[FRAME_KEY]
        return int(w), int(h), float(aspect)
    r = scene.render
    scale = r.resolution_percentage / 100.0
    return (int(r.resolution_x * scale), int(r.resolution_y * scale),
            r.pixel_aspect_x / r.pixel_aspect_y)


def translation(offset) -> np.ndarray:
    """A 4×4 translation matrix (column vectors)."""
    m = np.eye(4)
    m[:3, 3] = offset
    return m


def blender_matrix(m):
    from mathutils import Matrix

    return Matrix([list(map(float, row)) for row in np.asarray(m)])


def read_camera(scene=None):
    """The scene camera as a :class:`volplot.camera.Camera`, at the resolution it was
    framed for (:func:`camera_frame`)."""
    from .camera import Camera

    scene = scene or bpy.context.scene
    if scene.camera is None:
        raise SceneError("the scene has no camera; add one or pass camera=")
    cam = scene.camera.data
    w, h, aspect = camera_frame(scene)
    return Camera.from_matrix_world(
        np.array(scene.camera.matrix_world),
        projection=cam.type, lens=cam.lens, sensor_width=cam.sensor_width,
        sensor_fit=cam.sensor_fit, ortho_scale=cam.ortho_scale, shift_x=cam.shift_x,
        shift_y=cam.shift_y, clip_start=cam.clip_start, clip_end=cam.clip_end,
        resolution=(w, h), pixel_aspect=aspect,
    )
