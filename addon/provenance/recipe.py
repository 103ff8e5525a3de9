"""The Recipe: everything needed to remake an output, and when two recipes are the same job."""

from __future__ import annotations

import dataclasses
import platform
import sys
from datetime import UTC, datetime

import numpy as np

from ..errors import CameraError, ProvenanceError, TransferFunctionError
from ..version import __version__
from .jsonable import plain
from .schema import FIELDS, RENDER_ADDED, SCHEMA, validate

#: Render settings that change how fast an image is made, not the image (ignored by matches).
_SPEED_ONLY = ("threads",)


def versions() -> dict:
    """volplot's, Python's and numpy's versions, and Blender's and Cycles' where ``bpy`` is
    already imported (else None; this never imports bpy).

    Cycles is built into Blender and has no version of its own: where its module is loaded
    it is recorded as ``"built into Blender <version>"``.

    >>> v = versions()
    >>> v["volplot"] == __version__ and v["python"] == platform.python_version()
    True
    """
    out = {"volplot": __version__, "blender": None, "cycles": None,
           "python": platform.python_version(), "numpy": np.__version__}
    bpy = sys.modules.get("bpy")
    app = getattr(bpy, "app", None)
    if app is not None:
        blender = getattr(app, "version_string", None)
        out["blender"] = str(blender) if blender else None
        build = getattr(app, "build_hash", None)
        if build:
            out["blender_build"] = build.decode() if isinstance(build, bytes) else str(build)
        cycles = sys.modules.get("_cycles")
        if cycles is not None:
            version = getattr(cycles, "version", None)
            out["cycles"] = str(version) if version else f"built into Blender {out['blender']}"
    return out


def _now() -> str:
    return datetime.now(UTC).strftime("%Y-%m-%dT%H:%M:%SZ")


@dataclasses.dataclass
class Recipe:
    """Everything needed to remake an output: input, classification, view, render, layout.

    ``input`` comes from :func:`describe_input`. ``transfer_function``, ``camera`` and
    ``render`` are JSON-ready dicts; a TransferFunction, Camera or RenderSettings passed in
    is converted (``to_dict()``, every Camera field, every RenderSettings field).
    ``figure`` holds a figure's layout options (any JSON-able dict), ``versions`` what
    :func:`versions` says, ``created`` an ISO 8601 UTC time.
    """

    input: dict
    transfer_function: dict
    camera: dict
    render: dict
    figure: dict | None = None
    versions: dict = dataclasses.field(default_factory=lambda: versions())
    created: str = dataclasses.field(default_factory=_now)

    def __post_init__(self):
        from ..camera import Camera
        from ..render_settings import RenderSettings
        from ..transfer import TransferFunction

        if isinstance(self.transfer_function, TransferFunction):
            self.transfer_function = self.transfer_function.to_dict()
        if isinstance(self.camera, Camera):
            self.camera = {f.name: getattr(self.camera, f.name)
                           for f in dataclasses.fields(Camera)}
        if isinstance(self.render, RenderSettings):
            self.render = dataclasses.asdict(self.render)
        for name in FIELDS[1:]:
            setattr(self, name, plain(getattr(self, name)))

    @property
    def remakeable(self) -> bool:
        """Whether the input can be found again: a file, a folder or an expression (an
        in-memory array or a Python function cannot)."""
        return isinstance(self.input, dict) and ("path" in self.input
                                                 or "expression" in self.input)

    def to_dict(self) -> dict:
        """The sidecar's JSON object (``"schema": 1`` first).

        >>> from volplot.camera import Camera
        >>> from volplot.render_settings import preset
        >>> from volplot.transfer import TransferFunction
        >>> r = Recipe({"expression": "x", "bounds": [[0, 1]] * 3, "shape": [2, 2, 2]},
        ...            TransferFunction.from_colormap("gray", vmin=0, vmax=1), Camera(),
        ...            preset("check"))
        >>> list(r.to_dict())[:3]
        ['schema', 'created', 'versions']
        """
        return {"schema": SCHEMA, **{name: getattr(self, name) for name in FIELDS[1:]}}

    @classmethod
    def from_dict(cls, d, source: str = "<dict>") -> Recipe:
        validate(d, source)
        recipe = cls(d["input"], d["transfer_function"], d["camera"], d["render"],
                     figure=d.get("figure"), versions=d.get("versions", {}),
                     created=d.get("created", ""))
        recipe._source = source
        recipe.transfer()  # the objects must build: errors name the file now, not later
        recipe.to_camera()
        recipe.settings()
        return recipe

    def _where(self) -> str:
        return getattr(self, "_source", "the recipe")

    def transfer(self):
        """The :class:`~volplot.transfer.TransferFunction`."""
        from ..transfer import TransferFunction

        try:
            return TransferFunction.from_dict(self.transfer_function, f"{self._where()} "
                                              "(key 'transfer_function')")
        except TransferFunctionError as exc:
            raise ProvenanceError(str(exc)) from None

    def to_camera(self):
        """The :class:`~volplot.camera.Camera`."""
        from ..camera import Camera

        try:
            return Camera(**self.camera)
        except (CameraError, TypeError, ValueError) as exc:
            raise ProvenanceError(f"{self._where()}: key 'camera': {exc}") from None

    def settings(self):
        """The :class:`~volplot.render_settings.RenderSettings` (every field as recorded)."""
        from ..render_settings import RenderSettings

        fields = {k: tuple(v) if isinstance(v, list) else v for k, v in self.render.items()}
        try:
            return RenderSettings(**fields)
        except TypeError as exc:
            raise ProvenanceError(f"{self._where()}: key 'render': {exc}") from None

def matches(recipe_a: Recipe, recipe_b: Recipe) -> bool:
    """Whether two recipes describe the same job: the same input content (hash, options,
    frame; not where it lies), transfer function and camera (to 1e-9), render settings
    (except ``threads``, which changes only the speed) and figure layout. ``created`` and
    ``versions`` are ignored.
    """
    def job_input(d):
        return {k: v for k, v in d.items() if k not in ("path", "absolute", "note")}

    from ..render_settings import RenderSettings

    added = {k: RenderSettings.__dataclass_fields__[k].default for k in RENDER_ADDED}

    def job_render(d):  # a sidecar older than a setting rendered with its default
        return {k: v for k, v in {**added, **d}.items() if k not in _SPEED_ONLY}

    return (job_input(recipe_a.input) == job_input(recipe_b.input)
            and job_render(recipe_a.render) == job_render(recipe_b.render)
            and recipe_a.figure == recipe_b.figure
            and recipe_a.transfer().isclose(recipe_b.transfer())
            and recipe_a.to_camera().isclose(recipe_b.to_camera()))

