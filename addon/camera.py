"""`Camera`: a Blender-compatible pinhole or orthographic camera and the rays it shoots.

The camera looks along its local −Z with +Y up, as Blender's does. Rays go through pixel
centres exactly as Cycles shoots them (see design.md, "Camera rays that matched Cycles"):
pixel ``(i, j)`` with ``j`` counted from the bottom has centre ``u = (i + ½)/W − ½``,
``v = (j + ½)/H − ½``; the sensor fit decides which image dimension the sensor (or the
orthographic scale) spans; shifts are in units of that dimension; rays start on the near clip
plane. Images here are stored with row 0 at the TOP (as PNG and OpenImageIO).

>>> cam = Camera.frame(((-1, -1, -1), (1, 1, 1)), view="+x", resolution=(64, 48))
>>> origins, directions = cam.rays()
>>> origins.shape, directions.shape
((48, 64, 3), (48, 64, 3))
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from .errors import CameraError

_PROJECTIONS = ("PERSP", "ORTHO")
_FITS = ("AUTO", "HORIZONTAL", "VERTICAL")
_VIEWS = {
    "+x": ((1, 0, 0), (0, 0, 1)),
    "-x": ((-1, 0, 0), (0, 0, 1)),
    "+y": ((0, 1, 0), (0, 0, 1)),
    "-y": ((0, -1, 0), (0, 0, 1)),
    "+z": ((0, 0, 1), (0, 1, 0)),
    "-z": ((0, 0, -1), (0, 1, 0)),
    "iso": ((1, 1, 1), (0, 0, 1)),
    "figure": ((1.0, 0.55, 0.45), (0, 0, 1)),  # azimuth ≈ 29°, elevation ≈ 20°: no overlaps
}


def _view(view):
    """(direction the camera looks from, up) for a view name or a direction 3-vector."""
    if isinstance(view, str):
        if view not in _VIEWS:
            raise CameraError(f"view {view!r} is not one of {sorted(_VIEWS)} or a direction")
        return _VIEWS[view]
    d = _unit(view, "view")
    up = (0, 1, 0) if abs(d[2]) > 0.99 else (0, 0, 1)
    return tuple(d), up


def _vec3(v, what: str) -> tuple[float, float, float]:
    a = np.asarray(v, float).reshape(-1)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise CameraError(f"{what} must be three finite numbers, got {v!r}")
    return tuple(float(x) for x in a)


def _unit(v, what: str) -> np.ndarray:
    """``v`` scaled to length 1, first by its largest component (so that the squares of very
    small or very large components neither underflow nor overflow)."""
    a = np.asarray(v, float)
    big = float(np.abs(a).max())
    if not big > 1e-300:
        raise CameraError(f"{what} has zero length; give two distinct points / a direction")
    a = a / big
    return a / np.linalg.norm(a)


@dataclass
class Camera:
    """Position, orientation and Blender intrinsics of one camera.

    ``pixel_aspect`` is Blender's ``pixel_aspect_x / pixel_aspect_y``. ``sensor_height`` is
    used only with ``sensor_fit='VERTICAL'`` (Blender's AUTO fit always uses the width).

    >>> cam = Camera(position=(0, -5, 0), target=(0, 0, 0), resolution=(32, 32))
    >>> [round(x, 6) for x in cam.forward]
    [0.0, 1.0, 0.0]
    """

    position: tuple[float, float, float] = (0.0, -10.0, 0.0)
    target: tuple[float, float, float] = (0.0, 0.0, 0.0)
    up: tuple[float, float, float] = (0.0, 0.0, 1.0)
    projection: str = "PERSP"
    lens: float = 50.0
    sensor_width: float = 36.0
    sensor_height: float = 24.0
    sensor_fit: str = "AUTO"
    ortho_scale: float = 6.0
    resolution: tuple[int, int] = (512, 512)
    pixel_aspect: float = 1.0
    shift_x: float = 0.0
    shift_y: float = 0.0
    clip_start: float = 0.01
    clip_end: float = 1000.0

    def __post_init__(self):
        self.position = _vec3(self.position, "position")
        self.target = _vec3(self.target, "target")
        self.up = _vec3(self.up, "up")
        self.projection = str(self.projection).upper()
        self.sensor_fit = str(self.sensor_fit).upper()
        if self.projection not in _PROJECTIONS:
            raise CameraError(f"projection {self.projection!r} is not one of {_PROJECTIONS}")
        if self.sensor_fit not in _FITS:
            raise CameraError(f"sensor_fit {self.sensor_fit!r} is not one of {_FITS}")
        w, h = (int(x) for x in self.resolution)
        if w < 1 or h < 1:
            raise CameraError(f"resolution {self.resolution!r} must be two positive integers")
        self.resolution = (w, h)
        for name in ("lens", "sensor_width", "sensor_height", "ortho_scale", "pixel_aspect",
                     "clip_start"):
            if not float(getattr(self, name)) > 0:
                raise CameraError(f"{name} must be positive, got {getattr(self, name)!r}")
        if not self.clip_end > self.clip_start:
            raise CameraError(f"clip_end {self.clip_end} must exceed clip_start {self.clip_start}")
        self.rotation()  # a camera at its target, or with up along the view, is refused now

    # ------------------------------------------------------------------ orientation
    @property
    def forward(self) -> np.ndarray:
        """Unit view direction (the camera's local −Z) in world coordinates."""
        return _unit(np.subtract(self.target, self.position), "target − position")

    def rotation(self) -> np.ndarray:
        """3×3 camera→world rotation: columns right (+X), up (+Y), back (+Z)."""
        f = self.forward
        right = np.cross(f, _unit(self.up, "up"))
        if np.linalg.norm(right) < 1e-12:
            raise CameraError(f"up {self.up} is parallel to the view direction {tuple(f)}; "
                              "choose another up vector")
        right = _unit(right, "right")
        true_up = np.cross(right, f)
        return np.stack([right, true_up, -f], axis=1)

    def matrix_world(self) -> np.ndarray:
        """4×4 camera→world matrix as Blender's ``Object.matrix_world`` (looks along −Z).

        >>> Camera(position=(0, 0, 5), up=(0, 1, 0)).matrix_world()[:3, 3].tolist()
        [0.0, 0.0, 5.0]
        """
        m = np.eye(4)
        m[:3, :3] = self.rotation()
        m[:3, 3] = self.position
        return m

    @classmethod
    def from_matrix_world(cls, matrix, distance: float = 1.0, **intrinsics) -> Camera:
        """Build a camera from a 4×4 camera→world matrix (scale is ignored).

        The target is put ``distance`` along the view direction (only the direction matters
        for rendering).

        >>> cam = Camera(position=(1, 2, 3), target=(0, 0, 0), up=(0, 0, 1))
        >>> Camera.from_matrix_world(cam.matrix_world()).isclose(cam)
        True
        """
        m = np.asarray(matrix, float)
        if m.shape != (4, 4):
            raise CameraError(f"matrix_world must be 4×4, got shape {m.shape}")
        pos = m[:3, 3]
        fwd = -_unit(m[:3, 2], "matrix z column")
        up = _unit(m[:3, 1], "matrix y column")
        return cls(position=pos, target=pos + float(distance) * fwd, up=up, **intrinsics)

    # ------------------------------------------------------------------- intrinsics
    def _plane(self) -> tuple[float, float, float]:
        """(half-width, half-height, scale) of the view plane in units of the fitted side."""
        w, h = self.resolution
        x, y = float(w), float(h) / float(self.pixel_aspect)
        fit = self.sensor_fit
        if fit == "AUTO":
            fit = "HORIZONTAL" if x >= y else "VERTICAL"
        view = x if fit == "HORIZONTAL" else y
        if self.projection == "ORTHO":
            scale = float(self.ortho_scale)
        else:
            sensor = self.sensor_height if self.sensor_fit == "VERTICAL" else self.sensor_width
            scale = float(sensor) / float(self.lens)
        return x / view, y / view, scale

    def subpixel(self, dx: float, dy: float) -> Camera:
        """The same camera with every ray moved by (dx, dy) pixels (x right, y up): a lens
        shift, so filtered images can be built from pixel-centre renders.

        >>> cam = Camera(position=(0, 0, 5), up=(0, 1, 0), resolution=(4, 4))
        >>> o, d = cam.subpixel(1.0, 0.0).rays()
        >>> bool(np.allclose(d[:, :-1], cam.rays()[1][:, 1:]))
        True
        """
        fx, fy, _ = self._plane()
        w, h = self.resolution
        return self.replace(shift_x=self.shift_x + dx * fx / w,
                            shift_y=self.shift_y + dy * fy / h)

    @property
    def fov_y(self) -> float:
        """Vertical field of view in radians (perspective, without shift)."""
        _, fy, scale = self._plane()
        return 2.0 * math.atan(0.5 * fy * scale)

    @property
    def fov(self) -> float:
        """Field of view of the fitted side in radians, as Blender's ``camera.angle``."""
        return 2.0 * math.atan(0.5 * self._plane()[2])

    # ------------------------------------------------------------------------ rays
    def ray_rows(self, pixels=None) -> tuple[np.ndarray, np.ndarray]:
        """World ray origins (on the near clip plane) and unit directions as rows (3, N), for
        the flat pixel indices ``pixels`` (``row * W + column``; default every pixel)."""
        w, h = self.resolution
        fx, fy, scale = self._plane()
        if pixels is None:
            pixels = np.arange(w * h)
        else:
            pixels = np.atleast_1d(np.asarray(pixels))
            if pixels.dtype.kind not in "iu" or (pixels.size and not (
                    pixels.min() >= 0 and pixels.max() < w * h)):
                raise CameraError(f"pixels must be integer indices row·W + column in "
                                  f"0…{w * h - 1}, got {pixels.dtype} values")
        row, col = np.divmod(pixels, w)
        # image-plane coordinates per column and per row (row 0 is the top), then per pixel
        px = ((((np.arange(w) + 0.5) / w - 0.5) * fx + self.shift_x) * scale).take(col)
        py = ((((h - 0.5 - np.arange(h)) / h - 0.5) * fy + self.shift_y) * scale).take(row)
        rot = self.rotation()  # columns right, up, back; by rows, not BLAS (whose idle
        right, up, back = rot[:, :1], rot[:, 1:2], rot[:, 2:]  # threads spin on a worker's CPU)
        plane = right * px
        plane += up * py
        position = np.asarray(self.position, float)[:, None]
        if self.projection == "ORTHO":  # the view looks along −back
            plane -= back * self.clip_start
            return plane + position, np.repeat(-back, len(px), axis=1)
        plane -= back  # the direction (px, py, −1) in camera coordinates
        origins = plane * self.clip_start
        origins += position
        plane /= np.sqrt(px * px + py * py + 1.0)
        return origins, plane

    def rays(self, pixels=None) -> tuple[np.ndarray, np.ndarray]:
        """World ray origins (on the near clip plane) and unit directions, each (H, W, 3);
        or (N, 3) for the flat pixel indices ``pixels``.

        Row 0 is the top of the image.

        >>> o, d = Camera(position=(0, 0, 5), up=(0, 1, 0), resolution=(3, 3)).rays()
        >>> np.round(d[1, 1], 6).tolist()
        [0.0, 0.0, -1.0]
        """
        w, h = self.resolution
        shape = (h, w, 3) if pixels is None else (-1, 3)
        return tuple(v.T.reshape(shape) for v in self.ray_rows(pixels))

    def project(self, points) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Project world points ``(..., 3)`` to ``(pixel_x, pixel_y_from_top, depth)``.

        Pixel coordinates are continuous with pixel centres on integers: the centre of the
        top-left pixel is (0, 0) and the image spans −½ … W − ½ (so the ray of pixel
        ``[row, col]`` projects to ``(col, row)``). ``depth`` is the distance in front of the
        camera along its view axis.

        >>> cam = Camera(position=(0, 0, 5), up=(0, 1, 0), resolution=(5, 5))
        >>> [float(a) for a in cam.project((0, 0, 0))]
        [2.0, 2.0, 5.0]
        """
        p = np.einsum("...i,ij->...j", np.asarray(points, float) - np.asarray(self.position),
                      self.rotation())  # not BLAS: see ray_rows
        return self._to_pixels(p[..., 0], p[..., 1], p[..., 2])

    def project_grid(self, xs, ys, zs) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`project` of every point of the grid ``xs × ys × zs`` (1-D world
        coordinates per axis), each result (len(xs), len(ys), len(zs)), computed axis by
        axis (a rotation is linear, so each camera coordinate is a sum of three 1-D parts)."""
        rot = self.rotation()
        parts = [np.asarray(c, float) - p for c, p in zip((xs, ys, zs), self.position)]
        cam = [parts[0][:, None, None] * rot[0, c] + parts[1][None, :, None] * rot[1, c]
               + parts[2][None, None, :] * rot[2, c] for c in range(3)]
        return self._to_pixels(*cam)

    def _to_pixels(self, cx, cy, cz):
        """(pixel_x, pixel_y_from_top, depth) of camera-space coordinates."""
        depth = -cz
        fx, fy, scale = self._plane()
        if self.projection == "ORTHO":
            x, y = cx, cy
        else:
            with np.errstate(divide="ignore", invalid="ignore"):
                x, y = cx / depth, cy / depth
        u = (x / scale - self.shift_x) / fx
        v = (y / scale - self.shift_y) / fy
        w, h = self.resolution
        return (u + 0.5) * w - 0.5, (0.5 - v) * h - 0.5, depth

    # --------------------------------------------------------------------- helpers
    def isclose(self, other: Camera, rtol: float = 1e-9, atol: float = 1e-9) -> bool:
        """True when both cameras render the same image (pose and intrinsics agree).

        >>> Camera().isclose(Camera(target=(0, 5, 0)))
        True
        """
        if self.projection != other.projection or self.sensor_fit != other.sensor_fit:
            return False
        if tuple(self.resolution) != tuple(other.resolution):
            return False
        names = ("lens", "sensor_width", "sensor_height", "ortho_scale", "pixel_aspect",
                 "shift_x", "shift_y", "clip_start", "clip_end")
        a = [getattr(self, n) for n in names]
        b = [getattr(other, n) for n in names]
        return bool(np.allclose(a, b, rtol=rtol, atol=atol)
                    and np.allclose(self.matrix_world(), other.matrix_world(), rtol=rtol,
                                    atol=atol))

    def replace(self, **changes) -> Camera:
        """A copy with some fields changed."""
        return dataclasses.replace(self, **changes)

    @classmethod
    def frame(cls, bounds, view: str = "iso", projection: str = "ORTHO", margin: float = 0.05,
              resolution=(512, 512), lens: float = 50.0, points=None, **intrinsics) -> Camera:
        """A camera that shows the whole box ``bounds`` (2, 3) with ``margin`` to spare.

        With ``points`` (N, 3), the camera still looks at the box centre but fits those
        points instead of the box corners (a tighter frame: volplot.plot passes the corners
        of the blocks the transfer function shows).

        ``view`` names where the camera looks FROM towards the box centre: '+x', '-x', '+y',
        '-y', '+z', '-z', 'iso' (from the (1, 1, 1) direction), 'figure' (a three-quarter
        view from slightly above, where the corners of a box do not line up) or any
        direction 3-vector. Up is +Z (+Y when looking along ±z). All 8 corners
        project inside the image shrunk by ``margin`` × its width and height on every side
        (tight on at least one side).

        >>> cam = Camera.frame(((0, 0, 0), (2, 1, 1)), view="-y", projection="PERSP")
        >>> px, py, _ = cam.project([[0, 0, 0], [2, 1, 1]])
        >>> bool(((px > 0) & (px < 511) & (py > 0) & (py < 511)).all())
        True
        """
        return cls.frame_views(bounds, [view], projection, margin, resolution, lens, points,
                               **intrinsics)[0]

    @classmethod
    def frame_views(cls, bounds, views, projection: str = "ORTHO", margin: float = 0.05,
                    resolution=(512, 512), lens: float = 50.0, points=None,
                    **intrinsics) -> list[Camera]:
        """:meth:`frame` from each of ``views``, all at one scale (the largest any view
        needs): a length is as long in every panel of a figure, so one scale bar holds for
        all of them.

        >>> a, b = Camera.frame_views(((0, 0, 0), (4, 1, 1)), ["+x", "+y"])
        >>> a.ortho_scale == b.ortho_scale
        True
        """
        looks = [_view(v) for v in views]
        return _fit(bounds, [_unit(d, "view") for d, _ in looks], [up for _, up in looks],
                    projection, margin, resolution, lens, intrinsics, points)


def turntable(camera_or_bounds, n_frames: int, axis: str = "z", **frame_kwargs) -> list[Camera]:
    """``n_frames`` cameras orbiting the target about a world axis through it, equally spaced.

    Given a Camera, each frame rotates its position and up vector by ``360°·k/n`` (counter-
    clockwise seen from +axis). Given bounds (2, 3), the start view comes from
    :meth:`Camera.frame` (``frame_kwargs``, ``points`` included), and one distance (or
    orthographic scale) that fits the box (or the points) in every frame is used for all.

    >>> cams = turntable(((-1, -1, -1), (1, 1, 1)), 8)
    >>> len(cams)
    8
    """
    n = int(n_frames)
    if n < 1:
        raise CameraError(f"n_frames must be at least 1, got {n_frames!r}")
    if axis not in ("x", "y", "z"):
        raise CameraError(f"axis {axis!r} must be 'x', 'y' or 'z'")
    a = np.zeros(3)
    a["xyz".index(axis)] = 1.0
    angles = 2.0 * np.pi * np.arange(n) / n
    rots = [_axis_rotation(a, t) for t in angles]
    if isinstance(camera_or_bounds, Camera):
        cam = camera_or_bounds
        c = np.asarray(cam.target)
        rel = np.asarray(cam.position) - c
        return [cam.replace(position=tuple(c + r @ rel), up=tuple(r @ np.asarray(cam.up)))
                for r in rots]
    d, up = _view(frame_kwargs.pop("view", "iso"))
    d = _unit(d, "view")
    dirs = [r @ d for r in rots]
    ups = [r @ np.asarray(up, float) for r in rots]
    projection = frame_kwargs.pop("projection", "ORTHO")
    margin = frame_kwargs.pop("margin", 0.05)
    resolution = frame_kwargs.pop("resolution", (512, 512))
    lens = frame_kwargs.pop("lens", 50.0)
    points = frame_kwargs.pop("points", None)
    return _fit(camera_or_bounds, dirs, ups, projection, margin, resolution, lens, frame_kwargs,
                points)


def _axis_rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * (k @ k)


def _fit(bounds, directions, ups, projection, margin, resolution, lens, intrinsics,
         points=None):
    """Cameras looking at the box centre from ``directions``, all at one common fit of the
    box corners (or of ``points``)."""
    b = np.asarray(bounds, float)
    if b.shape != (2, 3) or not np.all(np.isfinite(b)):
        raise CameraError(f"bounds must be ((xmin, ymin, zmin), (xmax, ymax, zmax)), "
                          f"got {bounds!r}")
    lo, hi = b.min(0), b.max(0)
    centre = 0.5 * (lo + hi)
    radius = 0.5 * float(np.linalg.norm(hi - lo))
    if not radius > 0:
        raise CameraError(f"bounds {bounds!r} enclose no volume; give two distinct corners")
    if not 0 <= margin < 0.5:
        raise CameraError(f"margin {margin!r} must be in [0, 0.5)")
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                        for z in (lo[2], hi[2])]) - centre
    if points is not None:
        corners = np.asarray(points, float).reshape(-1, 3) - centre
    ups = [ups] * len(directions) if np.ndim(ups) == 1 else ups
    probe = [Camera(position=tuple(centre + d), target=tuple(centre), up=tuple(u),
                    projection=projection, lens=lens, resolution=resolution, **intrinsics)
             for d, u in zip(directions, ups)]
    need = []
    for cam in probe:
        p = corners @ cam.rotation()  # camera frame, relative to the centre
        fx, fy, scale = cam._plane()
        tx, ty = (1 - 2 * margin) * 0.5 * fx, (1 - 2 * margin) * 0.5 * fy
        if projection.upper() == "ORTHO":
            need.append(max(np.abs(p[:, 0]).max() / tx, np.abs(p[:, 1]).max() / ty))
        else:  # distance t such that |x| / (t − z) ≤ tx·scale for every corner
            need.append(float(np.max(np.maximum(p[:, 2] + np.abs(p[:, 0]) / (tx * scale),
                                                p[:, 2] + np.abs(p[:, 1]) / (ty * scale)))))
    fit = max(need)
    out = []
    for cam in probe:
        d = -cam.rotation()[:, 2]
        if projection.upper() == "ORTHO":
            dist, extra = 2.0 * radius, {"ortho_scale": fit}
        else:
            dist, extra = fit, {}
        depth = dist - corners @ -d  # distance of each corner in front of the camera
        near, far = float(depth.min()), float(depth.max())
        clip = {"clip_start": min(cam.clip_start, 0.5 * near) if near > 0 else cam.clip_start,
                "clip_end": max(cam.clip_end, 2.0 * far)}
        clip.update(extra)
        out.append(cam.replace(position=tuple(centre - d * dist), **clip))
    return out


__all__ = ["Camera", "CameraError", "turntable"]
