"""``volplot.plot``: one call from data to a framed, renderable Cycles volume plot.

>>> p = plot("x**2 + y**2 + z**2 - x**4 - y**4 - z**4", shape=(32, 32, 32), cmap="viridis",
...          resolution=(48, 48), empty=True)
>>> p.render("publication", path="figure.png")  # doctest: +SKIP
>>> p.check().rmse < 1e-3  # Cycles against the reference caster
True
"""

from __future__ import annotations

import json
import warnings
from contextlib import contextmanager, nullcontext
from dataclasses import dataclass, replace
from pathlib import Path

import bpy
import numpy as np
from mathutils import Vector

from . import check_step, compat, label_maps
from .camera import Camera
from .check_step import TOLERANCE, budgets
from .cycles import RenderResult, render, render_series
from .errors import SceneError, VolumeError
from .framing import frame as frame_view
from .framing import frame_views
from .look import default_transfer_function
from .node_tree import PROP_KEY, cycles_transfer, read_clips, read_material, read_mode
from .render_settings import preset as preset_settings
from .scene import (
    SKIN_WARNING,
    add_to_scene,
    check_clip_box,
    check_clip_planes,
    grid_path,
    new_scene,
    with_required_fields,
)
from .scene_camera import add_key_light, camera_frame, read_camera, set_camera
from .scene_state import shown_alone
from .transfer import TransferFunction
from .volume import Volume, as_volume

#: Reference caster step, in voxels, for checks: its own error stays far below 1e-4.
CHECK_STEP = 0.125
#: Scattering events Cycles follows in lit figures, and the samples they need at least,
#: denoised (OpenImageDenoise: 8 samples denoised are smoother than 128 plain ones,
#: docs/rendering.md) or, where the build has no denoiser, plain.
LIT_BOUNCES = 4
LIT_SAMPLES = {True: 16, False: 64}
#: Data-block collections a plot adds to; a failed plot removes what it added (objects first).
_CREATED = ("scenes", "objects", "volumes", "materials", "cameras", "lights", "worlds")
#: Options of the reference caster's set-up (the rest are per-render options).
_CASTER_SETUP = ("step", "preintegrated", "mode", "lut_size", "empty_space_skipping",
                 "lighting")


@dataclass
class Plot:
    """A volume in a scene: the values, transfer function and camera it was built from."""

    volume: Volume
    tf: TransferFunction
    camera: Camera
    object: object
    unit_distance: float
    clip_planes: tuple = ()
    clip_box: tuple | None = None
    mode: str = "emission"

    @classmethod
    def from_object(cls, obj, scene=None) -> Plot:
        """The Plot of a volplot volume already in a scene (built by a script, the UI or a
        saved .blend): grid from its file, transfer function and clipping from its material,
        camera from the scene."""
        info = obj.get(PROP_KEY) if obj.type == "VOLUME" else None
        if info is None:
            raise SceneError(f"{obj.name!r} is not a volplot volume; add one with volplot.plot")
        from .vdb import read_vdb

        try:
            meta = json.loads(info)
            grid, _ = meta["grid"], meta["file"]
        except (ValueError, KeyError, TypeError) as exc:
            raise SceneError(f"{obj.name!r}: its volplot property is damaged ({exc!r}); "
                             "plot the data again with volplot.plot") from None
        volume = read_vdb(grid_path(obj), grid)
        material = obj.data.materials[0]
        tf, ud, _ = read_material(material)
        planes, box = read_clips(material)
        return cls(volume, tf, read_camera(scene or obj.users_scene[0]), obj, ud, planes, box,
                   read_mode(material))

    @property
    def scene(self):
        """The scene holding the plot."""
        return self.object.users_scene[0]

    def render(self, preset: str = "publication", path=None, resolution=None, samples=None,
               **changes) -> RenderResult:
        """Render with Cycles; ``path`` (PNG, EXR or TIFF) is written atomically. Lit plots
        are denoised where the build can (``denoise=False`` turns it off)."""
        paths = [path] if path else []
        if self.mode == "lit":  # scattering is stochastic: Cycles' own sampling, no grid
            changes.setdefault("volume_bounces", LIT_BOUNCES)
            changes.setdefault("supersample", 1)
            denoise = changes.setdefault("denoise", compat.has_denoiser())
            samples = samples or max(preset_settings(preset).samples,
                                     LIT_SAMPLES[bool(denoise)])
        return render(preset, scene=self.scene, resolution=resolution, samples=samples,
                      paths=paths, **changes)

    def remove(self) -> None:
        """Delete the plot from Blender: its object, and the volume data and materials no
        one else uses (what File ▸ Clean Up would purge later). Blender itself keeps each
        grid file it rendered loaded until it quits (docs/robustness.md)."""
        obj, self.object = self.object, None
        if obj is None:
            return
        data = obj.data
        materials = [m for m in data.materials if m is not None]
        bpy.data.objects.remove(obj)
        if data.users == 0:
            bpy.data.volumes.remove(data)
        for mat in materials:
            if mat.users == 0:
                bpy.data.materials.remove(mat)

    def save(self, path) -> Path:
        """Save the Blender file to ``path`` (.blend) so that it keeps working when its
        folder moves or the cache is cleared: grids in ``<stem>_grids/`` beside it,
        referred to relatively (volplot.blend_save). The open session is not redirected."""
        from .blend_save import save

        return save(path, self.scene)

    def figure(self, path, views=None, projection: str = "ORTHO", preset: str = "publication",
               samples=None, background=(0.0, 0.0, 0.0), check: bool = False,
               figure_background="white", **layout):
        """A journal figure of this plot at ``path`` (.pdf, .svg, .png or .tif), one panel
        per view (default: the scene camera), with its provenance sidecar ``path.json``.

        ``background``: the renders' (linear RGB, "black", "white" or "transparent");
        ``figure_background``: the figure's around them (the same forms). ``layout``:
        colorbar, scalebar (True, or "first" panel only), axes, title, titles, label, names
        (class value → name for a label map's legend), width ("single", "double", mm), dpi
        and space ("RAS"/"LPS" letters). With ``axes`` and no ``views`` the
        scene camera's direction is refitted so that the box the axes are drawn on fits.
        Rendered in a scratch scene that is removed afterwards: this plot's scene is not
        touched.

        >>> p = plot("exp(-4*(x*x + y*y + z*z))", shape=(16, 16, 16), empty=True,
        ...          resolution=(48, 40))
        >>> out = p.figure("out/doctest-views.pdf", views=["+x", "+z"], samples=1,
        ...                colorbar=True, scalebar=True, axes=True)  # doctest: +SKIP
        """
        from . import render_job
        from .figure.layout import axes_margin
        from .render_settings import background_value
        from .render_settings import preset as make_preset

        known = set(render_job.FIGURE_DEFAULTS) - {"background"} | {"titles"}
        unknown = set(layout) - known
        if unknown:
            raise SceneError(f"unknown figure options {sorted(unknown)}; known: "
                             f"{sorted(known)}")
        layout["background"] = background_value(figure_background, "figure_background")
        tf = read_material(self.object.data.materials[0])[0]
        axes = bool(layout.get("axes"))
        cameras = [read_camera(self.scene)]
        if axes and not views:  # the scene camera's direction, refitted to the axes' box
            views, projection = [np.subtract(cameras[0].position, cameras[0].target)], \
                cameras[0].projection
        if views:
            margin = axes_margin(layout.get("width", "single"), len(views),
                                 layout.get("columns")) if axes else 0.05
            cameras = frame_views(self.volume, tf, views, projection, margin,
                                  self.camera.resolution, self.clip_planes, self.clip_box,
                                  whole_box=axes)
        if len(cameras) > 1 and layout.get("scalebar") is True:
            layout["scalebar"] = "first"
        layout.update(clip_planes=[[list(a), list(b)] for a, b in self.clip_planes],
                      clip_box=None if self.clip_box is None else
                      [list(c) for c in self.clip_box])
        settings = make_preset(preset, samples=samples,
                               background=background_value(background))
        recipe = render_job.recipe_for(None, self.volume, tf, cameras, settings, layout,
                                       Path(path).parent)
        with warnings.catch_warnings():  # this plot's material gave it when it was made
            warnings.filterwarnings("ignore", message=SKIN_WARNING)
            return render_job.run(recipe, path, volume=self.volume, check=check)

    def reference(self, background=(0.0, 0.0, 0.0), filtered: bool = False, filter_samples=5,
                  camera=None, **options) -> np.ndarray:
        """The numpy reference caster's image of the scene as Blender holds it: transfer
        function read back from the material (as Cycles tabulates it) and camera read back
        from the scene (or ``camera``). ``filtered=True`` applies the scene's pixel filter
        (as the ``publication`` preset sets it) from ``filter_samples``² sub-pixel renders."""
        return self.reference_job(background, filtered, filter_samples, camera, **options)()

    def reference_job(self, background=(0.0, 0.0, 0.0), filtered: bool = False,
                      filter_samples=5, camera=None, auto_step: bool = False,
                      tolerance: float = TOLERANCE, **options):
        """:meth:`reference` as a function of no arguments that uses no Blender data, so
        it may run in a thread (the UI's Check does so to keep Blender responsive).
        ``auto_step`` marches the coarsest of check_step.REFERENCE_STEPS whose error, from
        small pilot renders, is within its budget for a check judged by ``tolerance``
        (``step`` is then ignored)."""
        from .caster import Raycaster
        from .pixel_filter import filter_offsets

        material = self.object.data.materials[0]
        tf = cycles_transfer(material)
        camera = camera or read_camera(self.scene)
        setup = {k: options.pop(k) for k in _CASTER_SETUP if k in options}
        offsets = [(0.0, 0.0, 1.0)]
        if filtered:
            c = self.scene.cycles
            offsets = filter_offsets(c.pixel_filter_type, c.filter_width, filter_samples)
        volume, planes, box = self.volume, self.clip_planes, self.clip_box
        budget = budgets(tolerance)[1]

        def job() -> np.ndarray:
            image = None
            with Raycaster(volume, tf, clip_planes=planes, clip_box=box, **setup) as base, \
                    (base.with_step(_reference_step(base, camera, background, budget, options))
                     if auto_step else nullcontext(base)) as caster:
                for dx, dy, weight in offsets:
                    part = caster.render(camera.subpixel(dx, dy), background=background,
                                         **options)
                    image = part * weight if image is None else image + part * weight
            return image

        return job

    def check(self, background=(0.0, 0.0, 0.0), step_voxels: float | None = None,
              tolerance: float = TOLERANCE, **options):
        """Render the ``check`` preset and the reference caster (``step_voxels`` steps, by
        default chosen by pilot renders within error budgets that are shares of
        ``tolerance``, volplot.check_step; no early termination unless given); return their
        comparison (RGB, plus alpha when the background is transparent)."""
        return self.check_images(background, step_voxels, tolerance=tolerance, **options)[0]

    def check_images(self, background=(0.0, 0.0, 0.0), step_voxels: float | None = None,
                     max_side: int | None = None, tolerance: float = TOLERANCE, **options):
        """(comparison, Cycles image, reference image) of :meth:`check`; ``max_side``
        scales both images down to that longest side."""
        cycles, camera = self.check_render(background, max_side, tolerance=tolerance)
        auto = step_voxels is None and "step" not in options
        reference = self.reference_job(background, camera=camera, auto_step=auto,
                                       tolerance=tolerance, **self.check_options(
                                           CHECK_STEP if step_voxels is None else step_voxels,
                                           options))()
        return compare_check(cycles, reference, background), cycles, reference

    def check_render(self, background=(0.0, 0.0, 0.0), max_side: int | None = None,
                     step_rate: float | None = None, tolerance: float = TOLERANCE):
        """The Cycles half of a check: (image, the camera the reference must use), of this
        plot alone (the scene's other objects are hidden for it). Its step rate is the
        coarsest whose error, measured on small pilot renders, stays within Cycles'
        budget for a check judged by ``tolerance`` (volplot.check_step), or ``step_rate``."""
        if self.mode != "emission":
            raise SceneError(
                f"{self.object.name!r} is a mode={self.mode!r} plot (light scattered by the "
                "volume, path traced by Cycles); the reference caster computes the "
                "emission-absorption integral only, so there is nothing exact to compare. "
                "Check the same data plotted with mode='emission'")
        camera = read_camera(self.scene)
        w, h = camera.resolution
        if max_side and max(w, h) > max_side:
            s = max_side / max(w, h)
            camera = replace(camera, resolution=(max(1, round(w * s)), max(1, round(h * s))))
        with shown_alone(self.object), render_series(self.scene, background):
            rate = step_rate or self.check_step_rate(background, camera.resolution, tolerance)
            image = self.render("check", background=background,
                                resolution=tuple(camera.resolution), step_rate=rate).rgba
        return image, camera

    def check_step_rate(self, background=(0.0, 0.0, 0.0), resolution=None,
                        tolerance: float = TOLERANCE) -> float:
        """The step rate of this plot's check render (volplot.check_step): pilot renders of
        the plot alone at step rates 1 and ½ (and ¼), at most 64 pixels on a side."""
        budget = budgets(tolerance)[0]
        small = check_step.pilot_resolution(resolution or read_camera(self.scene).resolution)
        with shown_alone(self.object), render_series(self.scene, background):
            return check_step.step_for(lambda rate: self.render(
                "check", background=background, resolution=small, step_rate=rate).rgba, budget)

    def check_options(self, step_voxels: float = CHECK_STEP, options=None) -> dict:
        """The reference caster's options of a check: ``step_voxels`` steps, no early
        termination unless ``options`` say otherwise."""
        options = dict(options or {})
        options.setdefault("step", step_voxels * min(self.volume.spacing))
        options.setdefault("early_termination", 1.0)
        return options


def _reference_step(caster, camera, background, budget, options) -> float:
    """The reference caster's step for a check (volplot.check_step): pilot renders at 1 and
    ½ voxel (and ¼), at most 64 pixels on a side, in this process."""
    voxel = float(caster.spacing.min())
    small = replace(camera, resolution=check_step.pilot_resolution(camera.resolution))
    steps = check_step.REFERENCE_STEPS
    return voxel * check_step.step_for(lambda s: caster.with_step(s * voxel).render(
        small, background=background, workers=1, **options), budget, steps[0], steps)


def compare_check(cycles, reference, background):
    """A check's comparison: RGB, plus alpha when the background is transparent."""
    from .metrics import compare

    return compare(cycles, reference, ignore_alpha=background != "transparent")


def plot(source, *, bounds=((-1.0, 1.0),) * 3, shape=(64, 64, 64), cmap: str = "viridis",
         opacity=None, opacity_from=None, clim=None, unit_distance=None,
         view: str = "figure",
         projection: str = "PERSP", resolution=(512, 512), margin: float = 0.05,
         clip_planes=(), clip_box=None, name: str | None = None, scene=None,
         empty: bool = False, mode: str = "emission", light=(-1.0, -0.5, -1.0),
         cull: bool = True, frame: int | None = None, fit: str = "visible",
         **volume_options) -> Plot:
    """Plot an array, expression, callable, Volume or file in the current Blender scene.

    ``cmap``, ``opacity``, ``opacity_from`` (transparent below this value or percentile of
    the non-background voxels,
    e.g. ``"60%"``) and ``clim`` (value range, default robust percentiles) build the
    transfer function; without ``opacity`` it is the default look (volplot.look: opacity
    t³, unit distance from the visible thickness, so the colormap's top shows).
    ``bounds``/``shape`` sample expressions and callables. ``frame`` picks one frame of a
    time series (a 4-D file, a glob or a list of Volumes). ``view`` frames what the
    transfer function shows inside the clipping (``fit="visible"``) or the whole grid
    (``fit="grid"``). ``empty=True`` plots into a new, empty scene (the user's scenes are
    kept). ``mode="lit"`` makes a shaded figure instead of the integral plot: the volume
    scatters (albedo from the colormap, same σ) the light of a sun shining along ``light``
    and of the background. ``cull=False`` makes Cycles march the full grid instead of
    skipping what the TF hides (the same image, slower; see volplot.culling). The plot's
    camera, framed for ``resolution``, becomes the scene camera; renders of the plot use
    that resolution, and the scene's own output settings do not change. A failed call
    leaves the scene (and the window's scene) as it was.
    """
    try:
        volume = as_volume(source, bounds=bounds, shape=shape, frame=frame, **volume_options)
    except TypeError as exc:
        raise _unknown_argument(exc, volume_options) or exc from None
    check_clip_box(clip_box, volume)
    clip_planes = check_clip_planes(clip_planes)
    tf = transfer_function_for(volume, cmap, opacity, opacity_from, clim, unit_distance)
    volume = label_maps.reconcile(volume, tf)
    volume = with_required_fields(volume, tf)
    ud = float(unit_distance or tf.unit_distance or volume.default_unit_distance)
    camera = frame_view(volume, tf, view, projection, margin, resolution, clip_planes,
                        clip_box, fit)
    with scratch(keep=True):
        scene = new_scene(resolution=resolution) if empty else (scene or bpy.context.scene)
        obj = add_to_scene(volume, tf, name=name, scene=scene, unit_distance=ud,
                           clip_planes=clip_planes, clip_box=clip_box, mode=mode, cull=cull)
        set_camera(camera, scene)
        if mode == "lit":
            add_key_light(light, scene=scene)
    if not empty:
        _warn_if_crowded(obj, volume.bounds)
    return Plot(volume, tf, camera, obj, ud, tuple(clip_planes), clip_box, mode)


@contextmanager
def scratch(keep: bool = False):
    """Data-blocks made inside the block (scenes, objects and their data) are removed when
    it ends, and the window gets its scene back; with ``keep`` only if the block fails
    (any error, not only volplot's)."""
    window = bpy.context.window
    window_scene = window.scene if window is not None else None
    views = [(space.region_3d, space.region_3d.view_perspective)
             for area in (window.screen.areas if window is not None else ())
             if area.type == "VIEW_3D" for space in area.spaces
             if space.type == "VIEW_3D" and space.region_3d is not None]
    before = {kind: set(getattr(bpy.data, kind)) for kind in _CREATED}
    failed = True
    try:
        yield
        failed = False
    finally:
        if failed or not keep:
            if window is not None and window.scene != window_scene:
                window.scene = window_scene
                for region, perspective in views:  # a view through the scratch scene's
                    region.view_perspective = perspective  # camera falls back otherwise
            for kind in _CREATED:  # scenes and objects first, then the data they used
                blocks = getattr(bpy.data, kind)
                for block in set(blocks) - before[kind]:
                    blocks.remove(block)


def frame_object(obj, view: str = "figure", projection: str = "PERSP", scene=None,
                 margin: float = 0.05) -> Camera:
    """Point the scene camera at a volplot volume object from a named view."""
    scene = scene or bpy.context.scene
    info = obj.get(PROP_KEY)
    if obj.type != "VOLUME" or info is None:
        raise SceneError(f"{obj.name!r} is not a volplot volume; add one with volplot.plot")
    from .vdb import read_vdb

    volume = read_vdb(grid_path(obj))
    material = obj.data.materials[0] if len(obj.data.materials) else None
    tf = read_material(material)[0] if material else None
    planes, clip_box = read_clips(material) if material else ((), None)
    camera = frame_view(volume, tf, view, projection, margin, camera_frame(scene)[:2],
                        planes, clip_box)  # the plot's frame, not the scene's output
    set_camera(camera, scene)
    return camera


#: Object types that Cycles draws (cameras, lights and empties do not stand in the way).
_DRAWN = {"MESH", "CURVE", "CURVES", "SURFACE", "META", "FONT", "VOLUME", "POINTCLOUD",
          "GREASEPENCIL", "GPENCIL"}


def _world_box(obj) -> np.ndarray:
    """The object's box in world space (its own transform as set, even before Blender has
    updated matrix_world, for objects without a parent)."""
    matrix = obj.matrix_basis if obj.parent is None else obj.matrix_world
    corners = np.array([matrix @ Vector(c) for c in obj.bound_box])
    return np.stack([corners.min(axis=0), corners.max(axis=0)])


def _warn_if_crowded(obj, box) -> None:
    """Warn when other objects of the plot's scene render inside its ``box`` (world): in a
    script (``python`` with bpy, ``blender -b``) the factory startup's Cube stands at the
    origin and hides a plot there, unseen until the image is opened."""
    scene = obj.users_scene[0]
    inside = [o.name for o in scene.objects
              if o is not obj and o.type in _DRAWN and not o.hide_render
              and np.all(_world_box(o)[0] <= box[1]) and np.all(_world_box(o)[1] >= box[0])]
    if inside:
        names = ", ".join(repr(n) for n in inside[:3]) + (" …" if len(inside) > 3 else "")
        it, them, renders = ("it", "it", "renders") if len(inside) == 1 else \
            ("they", "them", "render")
        warnings.warn(f"the scene {scene.name!r} holds {names}, inside the plot's box: {it} "
                      f"{renders} with the plot and may hide it (a script's startup scene has "
                      "Blender's Cube at the origin); plot(..., empty=True) plots into a "
                      f"scene of its own, or delete {them} or disable {them} in renders "
                      "(checks render the plot alone)", stacklevel=3)


#: TransferFunction.from_colormap options people pass to plot().
_TF_OPTIONS = ("scale", "linthresh", "outside")


def _unknown_argument(exc: TypeError, options: dict) -> VolumeError | None:
    """A TypeError for an argument neither plot nor the volume's reader takes, as a
    VolumeError naming it (and the plot argument it may be a misspelling of); else None."""
    import difflib
    import inspect
    import re

    match = re.search(r"unexpected keyword argument '(\w+)'", str(exc))
    if match is None or match[1] not in options:
        return None
    name = match[1]
    own = [p for p in inspect.signature(plot).parameters if p not in ("source",
                                                                       "volume_options")]
    close = difflib.get_close_matches(name, own, n=1, cutoff=0.6)
    hint = f"; did you mean {close[0]}=?" if close else ""
    if name in ("vmin", "vmax"):
        hint = "; plot takes the colour range as clim=(vmin, vmax)"
    elif name in _TF_OPTIONS:  # a transfer function's, not plot's
        hint = (f"; {name}= belongs to the transfer function: cmap=TransferFunction."
                f"from_colormap('viridis', ..., {name}=...)")
    return VolumeError(f"plot() has no argument {name!r}{hint} (plot's own: "
                       f"{', '.join(own)}; others go to the reader or Volume.from_array, "
                       f"which does not take it either)")


def transfer_function_for(volume: Volume, cmap, opacity=None, opacity_from=None, clim=None,
                          unit_distance=None) -> TransferFunction:
    """The transfer function ``plot`` (and the command line) gives ``volume`` from its
    classification arguments: ``cmap`` itself when it is one; a label map's palette; else
    ``cmap`` over ``clim`` (default: the robust range of the non-background values) with
    the ``opacity`` preset, or without one the default look (volplot.look)."""
    if isinstance(cmap, TransferFunction):
        return cmap
    if volume.is_labels and opacity is None and clim is None:
        return label_maps.label_transfer_function(volume, None if cmap == "viridis" else cmap)
    from .data_summary import robust_range, sample_values, summarize, threshold

    # percentiles of the non-background voxels (the brain, not the empty box around it),
    # as the UI's panel takes them
    values = sample_values(volume)  # a bounded sample, read slab by slab
    summary = summarize(volume, values)
    opacity_from = threshold(volume, opacity_from, summary)
    vmin, vmax = clim if clim is not None else robust_range(summary)
    if opacity is None:  # the default look (volplot.look)
        lo, hi = volume.value_range
        if lo == hi and clim is None:
            warnings.warn(f"every voxel of {volume.name!r} is {lo:g}: the default look makes "
                          "the bottom of the range clear, so the plot shows nothing; give "
                          "opacity= (for example 'flat') to see it as a uniform medium",
                          stacklevel=3)
        tf = default_transfer_function(volume, cmap, vmin, vmax, opacity_from, values)
        return tf.replace(unit_distance=unit_distance) if unit_distance else tf
    return TransferFunction.from_colormap(cmap, vmin=vmin, vmax=vmax, opacity=opacity,
                                          opacity_from=opacity_from, data=values,
                                          unit_distance=unit_distance)
