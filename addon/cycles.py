"""Cycles renders to float32 arrays and files.

>>> import volplot
>>> p = volplot.plot("exp(-4*(x*x + y*y + z*z))", shape=(16, 16, 16), empty=True)
>>> result = render("check", resolution=(32, 24))
>>> result.rgba.shape, result.rgba.dtype.name, result.seconds > 0
((24, 32, 4), 'float32', True)
"""

from __future__ import annotations

import shutil
import tempfile
import time
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import bpy
import numpy as np

from .atomic import replacing
from .build_probe import require_grid_volumes
from .errors import RenderError, WriteError
from .file_checks import check_image
from .node_tree import PROP_KEY
from .pixel_filter import downsample
from .progress import render_samples
from .quiet import quiet
from .render_settings import PIXEL_CENTRE_WIDTH, RenderSettings
from .scene import check_grid_binding, refresh_culling, warn_visible_background
from .scene_settings import apply_settings, use_background
from .scene_state import borrowed

_FORMATS = {".png": "PNG", ".exr": "OPEN_EXR", ".tif": "TIFF", ".tiff": "TIFF"}


@dataclass
class RenderResult:
    """A render: linear RGBA (H, W, 4) with row 0 at the top, its wall time and settings."""

    rgba: np.ndarray
    seconds: float
    settings: RenderSettings
    files: list[Path]


def render(settings: RenderSettings | str = "check", scene=None, resolution=None, samples=None,
           paths=(), **changes) -> RenderResult:
    """Render the scene with a preset and return the float image (plus optional files).

    ``paths`` may name .png (8- or 16-bit per the preset's colour depth), .exr and .tif
    files; each is written atomically from the same render and checked before it replaces
    an existing file. The scene's own settings (resolution, output, colour management,
    device, world) are as they were afterwards, also after a failed render.
    """
    scene = scene or bpy.context.scene
    paths = [Path(p) for p in paths]
    for path in paths:
        _format(path)
        _make_folder(path)
    settings = _resolve(settings, resolution, samples, changes)
    if scene.camera is None:
        raise RenderError("the scene has no camera; call volplot.scene_camera.set_camera first")
    for obj in scene.objects:
        if obj.type == "VOLUME":
            if PROP_KEY in obj:
                require_grid_volumes()
                refresh_culling(obj)
                warn_visible_background(obj)
            check_grid_binding(obj)
    series = _SERIES.get(scene.as_pointer())
    tmpdir = series.folder if series else Path(tempfile.mkdtemp(prefix="volplot-render-"))
    try:
        with borrowed(scene):
            apply_settings(settings, scene)
            use_background(scene, settings.background)
            k = _supersample(scene, settings)
            exr = tmpdir / "render.exr"
            _set_output(scene, "OPEN_EXR", "32")
            scene.render.filepath = str(exr)
            start = time.perf_counter()
            with render_samples(settings.samples), quiet():  # Blender's "Fra:…" lines
                bpy.ops.render.render(write_still=True, scene=scene.name)
            seconds = time.perf_counter() - start
            _check_render_file(exr, scene.render)
            rgba = series.read() if series else read_exr(exr)
            if k > 1:
                rgba = downsample(rgba, k, settings.pixel_filter, settings.filter_width)
            files = [_save(scene, settings, p, rgba, from_array=k > 1, series=series)
                     for p in paths]
    finally:
        if series is None:
            shutil.rmtree(tmpdir, ignore_errors=True)
    return RenderResult(rgba=rgba, seconds=seconds, settings=settings, files=files)


@dataclass
class _Series:
    """An open :func:`render_series`: its folder, and the image data-block that reads each
    render back from the folder's EXR (reloaded, not made anew: every data-block added or
    removed makes Cycles load the grids again)."""

    folder: Path
    image: object
    #: The float image a supersampled render is saved through (scaled and refilled).
    canvas: object

    def read(self) -> np.ndarray:
        self.image.reload()
        return _pixels(self.image)

    def holding(self, rgba):
        """The canvas holding ``rgba``."""
        h, w = rgba.shape[:2]
        if tuple(self.canvas.size) != (w, h):
            self.canvas.scale(w, h)
        return _fill(self.canvas, rgba)


#: The open render series, by scene (its pointer).
_SERIES: dict[int, _Series] = {}


@contextmanager
def render_series(scene, background=(0.0, 0.0, 0.0)):
    """A block of renders of ``scene`` that differ only in camera, resolution, samples and
    step (a check's pilots and its render, a figure's views): Cycles keeps its scene between
    them (persistent data) instead of loading every grid again for each (512³: 0.8 s a
    render), and frees it when the block ends, which leaves the scene's settings as they
    were. A supersampled render saved to a file goes through one canvas image of the
    series, not a new one each time."""
    key = scene.as_pointer()
    if key in _SERIES:  # inside another series of the same scene: that one serves
        yield scene
        return
    folder = Path(tempfile.mkdtemp(prefix="volplot-render-"))
    made = []
    try:
        image = bpy.data.images.new("volplot render series", 4, 4, alpha=True,
                                    float_buffer=True)
        made.append(image)
        image.source, image.filepath = "FILE", str(folder / "render.exr")  # before renders
        image.alpha_mode = "PREMUL"  # as Blender loads an EXR (read_exr): Cycles' pixels
        canvas = _new_canvas(4, 4)
        made.append(canvas)
        with borrowed(scene):
            scene.render.use_persistent_data = True
            use_background(scene, background)
            _SERIES[key] = _Series(folder, image, canvas)
            yield scene
    finally:
        _SERIES.pop(key, None)
        for block in made:
            bpy.data.images.remove(block)
        shutil.rmtree(folder, ignore_errors=True)


def _check_render_file(exr: Path, r) -> None:
    """Cycles' image must be whole before Blender reads it (a truncated EXR can crash
    Blender's reader): a full temporary folder is an error that says so."""
    if not exr.exists():
        raise RenderError(f"Cycles wrote no image to {exr}")
    try:
        check_image(exr, r.resolution_x, r.resolution_y)
    except WriteError as exc:
        raise RenderError(f"Cycles could not write its image to {exr.parent}: {exc}; free "
                          "space there or point TMPDIR at a folder with room") from None


def _resolve(settings, resolution, samples, changes) -> RenderSettings:
    from .render_settings import preset

    return preset(settings, resolution=tuple(resolution) if resolution else None,
                  samples=samples, **changes)


def _set_output(scene, file_format: str, depth: str) -> None:
    im = scene.render.image_settings
    if hasattr(im, "color_management"):  # the file follows the scene's Standard view
        im.color_management = "FOLLOW_SCENE"
    im.file_format = file_format
    im.color_mode = "RGBA"
    im.color_depth = depth
    if file_format == "OPEN_EXR":
        im.exr_codec = "ZIP"


def _supersample(scene, settings: RenderSettings) -> int:
    """For ``settings.supersample`` k > 1: render pixel centres at k× the resolution, the
    pixel's ``samples`` shared among its k² centres (at least one each); the pixel filter is
    then applied in numpy (volplot.pixel_filter.downsample). Returns k."""
    k = int(settings.supersample or 1)
    if k < 1 or k > 8:
        raise RenderError(f"supersample={settings.supersample!r}: use 1 (off) to 8")
    if k > 1:
        r, c = scene.render, scene.cycles
        r.resolution_x, r.resolution_y = r.resolution_x * k, r.resolution_y * k
        c.pixel_filter_type, c.filter_width = "GAUSSIAN", PIXEL_CENTRE_WIDTH
        c.samples = max(1, settings.samples // k**2)  # the pixel's samples over its centres
    return k


def _save(scene, settings: RenderSettings, path: Path, rgba, from_array: bool,
          series: _Series | None = None) -> Path:
    """Write the render to ``path`` (format from the suffix) via a temporary file that must
    hold a whole image of the render's size before it replaces ``path``: Blender's Render
    Result, or (``from_array``) the float image ``rgba`` through the same colour management
    (in a ``series``, its canvas)."""
    fmt = _format(path)
    depth = "32" if fmt == "OPEN_EXR" else ("16" if settings.color_depth == "16" else "8")
    _set_output(scene, fmt, depth)
    h, w = rgba.shape[:2]
    if not from_array:
        image = bpy.data.images["Render Result"]
    else:
        image = series.holding(rgba) if series else _fill(_new_canvas(w, h), rgba)
    try:
        with replacing(path, check=lambda tmp: check_image(tmp, w, h)) as tmp:
            try:
                image.save_render(str(tmp), scene=scene)
            except RuntimeError as exc:  # Blender's own report of a failed save
                raise WriteError(f"could not write {path}: {exc}") from None
    finally:
        if from_array and series is None:
            bpy.data.images.remove(image)
    return path


def _make_folder(path: Path) -> None:
    """Make the folder of an output path before the render (a file in the way, or a folder
    that cannot be made, is an error now rather than after minutes of rendering)."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise WriteError(f"cannot write {path}: its folder {path.parent} cannot be made "
                         f"({exc.strerror or exc}); choose another path") from None


def _new_canvas(w: int, h: int):
    """A float image data-block of w × h pixels, scene-linear."""
    return bpy.data.images.new("volplot supersampled", w, h, alpha=True, float_buffer=True)


def _fill(image, rgba):
    """``image`` (of rgba's size) holding ``rgba`` (row 0 at the top)."""
    image.pixels.foreach_set(np.ascontiguousarray(rgba[::-1], np.float32).ravel())
    return image


def _format(path: Path) -> str:
    """Blender's file format for a path's suffix (unknown suffixes raise)."""
    fmt = _FORMATS.get(path.suffix.lower())
    if fmt is None:
        raise RenderError(f"{path}: unknown image type; use one of {sorted(_FORMATS)}")
    return fmt


def read_exr(path) -> np.ndarray:
    """A float EXR as (H, W, 4) float32, row 0 at the top."""
    img = bpy.data.images.load(str(path), check_existing=False)
    try:
        return _pixels(img)
    finally:
        bpy.data.images.remove(img)


def _pixels(image) -> np.ndarray:
    """An image data-block's pixels as (H, W, 4) float32, row 0 at the top."""
    w, h = image.size
    px = np.empty(w * h * 4, np.float32)
    image.pixels.foreach_get(px)
    return np.ascontiguousarray(px.reshape(h, w, 4)[::-1])
