"""Render presets as plain data: the one place Cycles settings for plots are decided.

``check`` is the reference caster's exact counterpart (Biased ray marching, a pixel-centre
filter, nothing stochastic or clamped); ``publication`` anti-aliases; ``preview`` is fast;
``unbiased`` (null scattering) is an explicit opt-in for comparison.

>>> PRESETS["check"].pixel_filter
'GAUSSIAN'
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from numbers import Integral, Real

from .errors import RenderError


def _rgb(value) -> bool:
    """Three finite, non-negative numbers."""
    try:
        return len(value) == 3 and all(isinstance(c, Real) and 0 <= c < float("inf")
                                       for c in value)
    except TypeError:
        return False


#: Blender's largest image side, and the values Cycles accepts for the named settings.
MAX_SIDE = 65536
_FILTERS = ("GAUSSIAN", "BLACKMAN_HARRIS", "BOX")
_FORMATS = ("OPEN_EXR", "PNG", "TIFF")
_DEPTHS = ("8", "16", "32")
_DEVICES = (None, "CPU", "GPU")


@dataclass(frozen=True)
class RenderSettings:
    """Scene and Cycles settings for one kind of render."""

    name: str
    samples: int
    pixel_filter: str  # GAUSSIAN | BLACKMAN_HARRIS | BOX
    filter_width: float
    biased: bool = True
    step_rate: float = 1.0
    volume_bounces: int = 0  # scattering events (lit figures); plots need none
    resolution: tuple[int, int] | None = None  # None: the camera's (see scene_camera.camera_frame)
    max_side: int | None = None  # scale the camera's resolution down to this longest side
    threads: int | None = None  # None: all cores
    device: str | None = None  # CPU | GPU; None: the scene's (the user's choice)
    sampling_pattern: str = "TABULATED_SOBOL"
    # Cycles' adaptive sampling (noise threshold; None: off, every pixel gets ``samples``)
    adaptive_threshold: float | None = None
    # k > 1: render pixel centres at k× the resolution (``samples`` per pixel are shared
    # among its k² centres) and apply the pixel filter in numpy: anti-aliasing without
    # filter-sampling noise (volplot.pixel_filter)
    supersample: int = 1
    seed: int = 0
    # OpenImageDenoise on the finished image (lit figures: path-traced scattering is
    # noisy); a denoised image is no longer the integral, so no checked preset denoises
    denoise: bool = False
    background: tuple[float, float, float] | str = (0.0, 0.0, 0.0)  # or "transparent"
    file_format: str = "OPEN_EXR"  # OPEN_EXR | PNG | TIFF
    color_depth: str = "32"

    def __post_init__(self):
        for name, least in (("samples", 1), ("supersample", 1), ("volume_bounces", 0)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, Integral) or value < least:
                raise RenderError(f"{name} must be a whole number ≥ {least}, got {value!r}")
        if not isinstance(self.denoise, bool):
            raise RenderError(f"denoise must be True or False, got {self.denoise!r}")
        for name in ("step_rate", "filter_width"):
            value = getattr(self, name)
            if not (isinstance(value, Real) and value > 0):
                raise RenderError(f"{name} must be a positive number, got {value!r}")
        if self.max_side is not None and not (isinstance(self.max_side, Integral)
                                              and self.max_side >= 1):
            raise RenderError(f"max_side must be a whole number ≥ 1 or None, got "
                              f"{self.max_side!r}")
        if self.resolution is not None and not (
                len(self.resolution) == 2 and all(isinstance(v, Integral) and 1 <= v <= MAX_SIDE
                                                  for v in self.resolution)):
            raise RenderError(f"resolution must be two whole numbers from 1 to {MAX_SIDE} "
                              f"(width, height; Blender's limit), got {self.resolution!r}")
        for name, allowed in (("pixel_filter", _FILTERS), ("file_format", _FORMATS),
                              ("color_depth", _DEPTHS), ("device", _DEVICES)):
            if getattr(self, name) not in allowed:
                raise RenderError(f"{name}={getattr(self, name)!r} is not one of "
                                  f"{[a for a in allowed if a is not None]}")
        bg = self.background
        if bg != "transparent" if isinstance(bg, str) else not _rgb(bg):
            raise RenderError(f"background={bg!r} must be three non-negative linear RGB values "
                              "or 'transparent'")

    def with_(self, **changes) -> RenderSettings:
        """A copy with some settings changed (unknown names raise)."""
        unknown = set(changes) - set(self.__dataclass_fields__)
        if unknown:
            raise RenderError(f"unknown render settings {sorted(unknown)}; known: "
                              f"{sorted(self.__dataclass_fields__)}")
        return replace(self, **{k: v for k, v in changes.items() if v is not None})


#: Backgrounds by name (linear RGB), as the CLI's --background and figures take them.
NAMED_BACKGROUNDS = {"black": (0.0, 0.0, 0.0), "white": (1.0, 1.0, 1.0),
                     "transparent": "transparent"}


def background_value(value, what: str = "background"):
    """A background as linear RGB or "transparent", from a name of
    :data:`NAMED_BACKGROUNDS`, "R,G,B" text or three numbers."""
    if isinstance(value, str):
        if value in NAMED_BACKGROUNDS:
            return NAMED_BACKGROUNDS[value]
        try:
            value = tuple(float(v) for v in value.split(","))
        except ValueError:
            value = ()
    if not _rgb(value):
        raise RenderError(f"{what}={value!r}: use black, white, transparent or three "
                          "non-negative linear R, G, B values such as 0.02,0.02,0.03")
    return tuple(float(v) for v in value)


#: Width of the Gaussian filter that samples pixel centres (the checker's rays).
PIXEL_CENTRE_WIDTH = 0.01

PRESETS = {
    # Cycles jitters each ray's first step: on sharp edges the per-pixel error falls as
    # step² (step rate 1 → 0.25: std 8e-4 → 5e-5 on a one-voxel fall-off), so check marches
    # a quarter voxel per step.
    "check": RenderSettings("check", samples=1, pixel_filter="GAUSSIAN",
                            filter_width=PIXEL_CENTRE_WIDTH, step_rate=0.25),
    "preview": RenderSettings("preview", samples=4, pixel_filter="GAUSSIAN", filter_width=1.5,
                              step_rate=2.0, max_side=256, file_format="PNG",
                              color_depth="8"),
    # Measured (bench/bench_publication.py, docs/benchmarks.md): the pixel filter's sampling
    # noise, not the step, limits a figure's error. 2×2 pixel centres per pixel filtered in
    # numpy (one sample each, step rate 2) are within one 8-bit level of a converged render
    # of the paper's function (256³ → 512²) in 13× VTK's time; 64 filtered samples leave 4
    # levels in 205×.
    "publication": RenderSettings("publication", samples=4, pixel_filter="BLACKMAN_HARRIS",
                                  filter_width=1.5, step_rate=2.0, supersample=2,
                                  file_format="PNG", color_depth="16"),
    "unbiased": RenderSettings("unbiased", samples=1024, pixel_filter="GAUSSIAN",
                               filter_width=PIXEL_CENTRE_WIDTH, biased=False),
}


def preset(name_or_settings, **changes) -> RenderSettings:
    """Look up a preset by name (or pass a RenderSettings through) and apply changes."""
    if isinstance(name_or_settings, RenderSettings):
        base = name_or_settings
    else:
        try:
            base = PRESETS[name_or_settings]
        except KeyError:
            raise RenderError(f"unknown render preset {name_or_settings!r}; choose one of "
                              f"{sorted(PRESETS)}") from None
    return base.with_(**changes) if changes else base
