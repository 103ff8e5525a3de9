"""Animations: the recipes of a turntable, a camera path or a time series, one per frame
(rendered as frame jobs, volplot.frames), then a GIF or MP4 of the frames.

A time series keeps one colour and opacity range across its frames (taken from all of
them), so the colorbar means the same in every frame.
"""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path

import numpy as np

from . import provenance
from .errors import VolplotError


class AnimationError(VolplotError, ValueError):
    """An animation that cannot be made as asked."""


def turntable(recipe: provenance.Recipe, volume, n_frames: int, axis: str = "z",
              view: str = "figure") -> list[provenance.Recipe]:
    """One recipe per frame of a turntable about ``axis`` through the visible part's
    centre, every frame at one distance that keeps the visible part inside the frame."""
    from .camera import turntable as orbit
    from .framing import visible_bounds
    from .render_job import clip_planes

    cam = recipe.to_camera()
    figure = recipe.figure or {}
    box, points = visible_bounds(volume, recipe.transfer(), clip_planes(figure.get("clip_planes")),
                                 figure.get("clip_box"))
    cameras = orbit(box, n_frames, axis=axis, view=view, projection=cam.projection,
                    resolution=cam.resolution, lens=cam.lens, points=points)
    return [dataclasses.replace(recipe, camera=dataclasses.asdict(c)) for c in cameras]


def camera_path(recipe: provenance.Recipe, volume, views, n_frames: int
                ) -> list[provenance.Recipe]:
    """One recipe per frame of a camera path through ``views`` (names such as "+x", "iso",
    or direction 3-vectors), each framed like a still of that view: directions and up
    vectors turn along great circles, distances (or orthographic scales) change linearly,
    and the frames are spread evenly along the path's angle."""
    from .framing import frame
    from .render_job import clip_planes

    if len(views) < 2 or n_frames < 2:
        raise AnimationError("a camera path needs at least two views and two frames")
    cam = recipe.to_camera()
    figure = recipe.figure or {}
    keys = [frame(volume, recipe.transfer(), view=v, projection=cam.projection,
                  resolution=cam.resolution, clip_planes=clip_planes(figure.get("clip_planes")),
                  clip_box=figure.get("clip_box")) for v in views]
    target = np.asarray(keys[0].target, float)
    offsets = [np.asarray(k.position, float) - target for k in keys]
    angles = [_angle(a, b) for a, b in zip(offsets, offsets[1:])]
    total = sum(angles) or 1.0
    out = []
    for t in np.linspace(0.0, total, n_frames):
        leg = min(int(np.searchsorted(np.cumsum(angles), t, side="right")), len(angles) - 1)
        u = (t - sum(angles[:leg])) / (angles[leg] or 1.0)
        a, b = keys[leg], keys[leg + 1]
        offset = _slerp(offsets[leg], offsets[leg + 1], u)
        distance = (1 - u) * np.linalg.norm(offsets[leg]) + u * np.linalg.norm(
            offsets[leg + 1])
        camera = a.replace(
            position=tuple(target + offset / np.linalg.norm(offset) * distance),
            up=tuple(_slerp(np.asarray(a.up, float), np.asarray(b.up, float), u)),
            ortho_scale=(1 - u) * a.ortho_scale + u * b.ortho_scale,
            clip_end=max(a.clip_end, b.clip_end), clip_start=min(a.clip_start, b.clip_start))
        out.append(dataclasses.replace(recipe, camera=dataclasses.asdict(camera)))
    return out


def _angle(a, b) -> float:
    c = np.dot(a, b) / (np.linalg.norm(a) * np.linalg.norm(b))
    return float(np.arccos(np.clip(c, -1.0, 1.0)))


def _slerp(a, b, u: float):
    """The unit vector a fraction ``u`` of the way from ``a`` to ``b`` on a great circle."""
    a, b = a / np.linalg.norm(a), b / np.linalg.norm(b)
    angle = _angle(a, b)
    if angle < 1e-9:
        return a
    return (np.sin((1 - u) * angle) * a + np.sin(u * angle) * b) / np.sin(angle)


def series_range(frames) -> tuple[float, float]:
    """One value range for a whole time series: the lowest and the highest of the frames'
    robust ranges (1st and 99th percentiles of the non-background values, as a still takes
    them), each frame read once, slab by slab (volplot.data_summary)."""
    from .data_summary import robust_range, summarize

    lows, highs = zip(*(robust_range(summarize(f)) for f in frames))
    return min(lows), max(highs)


def series(recipe: provenance.Recipe, frames: list, folder) -> list[provenance.Recipe]:
    """One recipe per frame of a time series (``frames``: the Volumes of a 4-D file or a
    glob), each with its own input and the recipe's transfer function (build it over
    :func:`series_range` so that every frame shares the colour range)."""
    if len(frames) < 2:
        raise AnimationError("a time series needs at least two frames")
    out = []
    for volume in frames:
        source = volume.provenance.get("file")
        described = (provenance.describe_input(source, folder, frame=volume.provenance.get(
            "frame")) if source else provenance.describe_input(volume, folder))
        out.append(dataclasses.replace(recipe, input=described))
    return out


def write_movie(frames, output, fps: float = 12.0) -> Path:
    """A GIF (Pillow) or MP4 (imageio-ffmpeg, H.264) of the PNG ``frames``, atomically."""
    from .atomic import replacing

    output = Path(output)
    suffix = output.suffix.lower()
    if suffix not in (".gif", ".mp4"):
        raise AnimationError(f"{output}: write the animation as .gif or .mp4")
    from PIL import Image

    images = [Image.open(f).convert("RGB") for f in frames]
    with replacing(output) as tmp:
        if suffix == ".gif":
            images[0].save(tmp, format="GIF", save_all=True, append_images=images[1:],
                           duration=round(1000 / fps), loop=0, optimize=False)
        else:
            _mp4(tmp, images, fps)
    return output


def _ffmpeg():
    """imageio-ffmpeg with a runnable FFmpeg. Blender installs an extension's wheels without
    their file modes, so the bundled binary (the extension's own file) gets its execute bit
    back here."""
    try:
        import imageio_ffmpeg
    except ImportError:
        raise AnimationError("MP4 needs the imageio-ffmpeg package (bundled in the "
                             "extension; pip install imageio-ffmpeg elsewhere); write a .gif "
                             "instead") from None
    for exe in (Path(imageio_ffmpeg.__file__).parent / "binaries").glob("ffmpeg-*"):
        if not os.access(exe, os.X_OK):  # before imageio-ffmpeg looks (it caches the answer)
            exe.chmod(exe.stat().st_mode | 0o111)
    try:
        imageio_ffmpeg.get_ffmpeg_exe()
    except RuntimeError as exc:
        raise AnimationError(f"MP4: {exc}; write a .gif instead") from None
    return imageio_ffmpeg


def _mp4(path: Path, images, fps: float) -> None:
    imageio_ffmpeg = _ffmpeg()
    w, h = images[0].size
    writer = imageio_ffmpeg.write_frames(str(path), (w - w % 2, h - h % 2), fps=fps,
                                         codec="libx264", pix_fmt_out="yuv420p",
                                         macro_block_size=1, output_params=["-f", "mp4"])
    writer.send(None)
    for im in images:
        writer.send(np.ascontiguousarray(np.asarray(im)[: h - h % 2, : w - w % 2]))
    writer.close()
