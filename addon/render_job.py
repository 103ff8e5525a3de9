"""One output from one recipe: read the input, plot it in a scene of its own, render, lay out
the figure (colorbar, scale bar, axes, title), write the file and its provenance sidecar.

``volplot render`` and ``volplot render --from fig.pdf.json`` both end here, so a remade
figure is made by exactly the code that made the first one. Outputs: ``.png``, ``.tif``,
``.exr`` (the bare render, unless figure elements are asked for) and ``.pdf`` / ``.svg``
(always a figure); each gets ``<output>.json`` (volplot.provenance), and PNG files also
carry the recipe in a text chunk.
"""

from __future__ import annotations

import json
import warnings
from contextlib import ExitStack, contextmanager
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from . import provenance
from .check_step import TOLERANCE
from .errors import VolplotError

#: Figure options a recipe records (the keys of ``Recipe.figure``) and their defaults.
FIGURE_DEFAULTS = {"colorbar": False, "scalebar": False, "axes": False, "title": "",
                   "width": "single", "dpi": 300, "label": "", "space": None,
                   "background": [1.0, 1.0, 1.0], "panels": None, "titles": None,
                   "clip_planes": (), "clip_box": None, "panel_recipes": None,
                   "columns": None, "depth": 8, "names": None}
BARE = (".png", ".tif", ".tiff", ".exr")
FIGURES = (".png", ".tif", ".tiff", ".pdf", ".svg")


class JobError(VolplotError, ValueError):
    """A render job that cannot run as asked (output type, options)."""


@dataclass
class JobResult:
    """What a job wrote, and the check it ran (None unless asked)."""

    output: Path
    sidecar: Path
    recipe: provenance.Recipe
    seconds: float
    check: object = None
    extra: dict = field(default_factory=dict)


def is_figure(output: Path, figure: dict) -> bool:
    """Whether ``output`` is a laid-out figure (PDF/SVG, or any figure element asked for)
    rather than the bare render."""
    suffix = output.suffix.lower()
    if suffix not in BARE + FIGURES:
        raise JobError(f"{output}: write one of {', '.join(sorted(set(BARE + FIGURES)))}")
    wants = any(figure.get(k) for k in ("colorbar", "scalebar", "axes", "title"))
    if suffix == ".exr" and wants:
        raise JobError(f"{output}: an EXR holds the bare linear render; write the figure as "
                       ".pdf, .svg, .png or .tif")
    return suffix in (".pdf", ".svg") or wants


#: The name of the volume a job renders in its scratch scene.
SCRATCH_NAME = "volplot job"


class WarmPlot:
    """The scratch plot of the last job, kept for the next job when that one differs only
    in its cameras (the frames of a turntable or a camera path): the scene, the grid and
    Cycles' data stay loaded instead of being made again for every frame. A job of another
    volume, transfer function, clipping, background or resolution replaces it; so does a
    job that cannot use it (a check, panels of other inputs). :meth:`close` (or the end of
    a ``with`` block) removes it with everything it made, and so does any error while it
    serves a job. The warnings raised while the plot was made are raised again for every
    job it serves, as if it were made anew."""

    def __init__(self):
        self._volume = self._key = self._stack = self._made = None
        self._warnings, self._shown = [], {}  # the warnings, and a registry as a module's

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def close(self) -> None:
        stack = self._stack
        self._volume = self._key = self._stack = self._made = None
        self._warnings, self._shown = [], {}
        if stack is not None:
            stack.close()

    @contextmanager
    def plot(self, volume, key, make):
        """What the context manager ``make()`` yields, made once while ``volume`` (the
        same object, held here) and ``key`` stay."""
        if volume is not self._volume or key != self._key:
            self.close()
            with ExitStack() as stack, warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                made = stack.enter_context(make())
                self._stack = stack.pop_all()
            self._volume, self._key, self._made, self._warnings = volume, key, made, caught
        for w in self._warnings:
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno,
                                   registry=self._shown)
        try:
            yield self._made
        except BaseException:
            self.close()
            raise


def run(recipe: provenance.Recipe, output, volume=None, check: bool = False,
        sidecar_folder=None, volumes=None, tolerance: float = TOLERANCE,
        warm: WarmPlot | None = None) -> JobResult:
    """Make ``output`` from ``recipe`` (``volume``: the input already read, else it is read
    from the recipe's input, found from ``sidecar_folder``, default the output's folder).

    Panels: ``recipe.figure["panels"]`` (camera dicts) gives one panel per camera of the
    same plot; ``recipe.figure["panel_recipes"]`` (recipe dicts) adds panels of other
    inputs or transfer functions, each plotted in its own scratch scene (``volumes``: their
    volumes already read, in order). ``check`` compares the first panel with the reference
    caster, its steps chosen for ``tolerance`` (volplot.check_step). ``warm`` keeps the
    plot for the next job of the same volume (a series of frames; not with ``check`` or
    panels of other inputs, whose plots end with the job).
    """
    output = Path(output)
    folder = sidecar_folder or output.parent
    from .figure.layout import width_inches

    figure = {**FIGURE_DEFAULTS, **(recipe.figure or {})}
    width_inches(figure["width"])  # a bad width or names fail before anything is rendered
    class_names(figure["names"])
    extra = [provenance.Recipe.from_dict(d, str(output)) for d in
             figure.get("panel_recipes") or []]
    sources = [(recipe, volume)] + list(zip(extra, volumes or [None] * len(extra)))
    if warm is not None and (check or extra):  # its plot would stand beside this job's
        warm.close()
        warm = None
    panels, seconds, comparison = [], 0.0, None
    for k, (r, vol) in enumerate(sources):
        vol = vol if vol is not None else load_input(r, folder)
        part, time, checked = _render_panels(r, vol, output, figure, bare=not _as_figure(
            output, figure, recipe, extra), check=check and k == 0, tolerance=tolerance,
            warm=warm)
        panels += part
        seconds += time
        comparison = comparison or checked
    if _as_figure(output, figure, recipe, extra):
        _write_figure(output, panels, figure, recipe)
    elif output.suffix.lower() == ".png":
        provenance.embed_png(output, recipe)
    sidecar = provenance.write_sidecar(output, recipe)
    return JobResult(output, sidecar, recipe, seconds, comparison)


def _as_figure(output: Path, figure: dict, recipe, extra) -> bool:
    many = len(figure.get("panels") or []) > 1 or bool(extra)
    if output.suffix.lower() == ".exr" and many:
        raise JobError(f"{output}: an EXR holds one bare render; write the figure as .pdf, "
                       ".svg, .png or .tif")
    return is_figure(output, figure) or many


def panel_camera(camera, image, bounds):
    """The camera as a figure's overlays need it: at the image's own resolution (a preset
    may render smaller than the camera was framed for) and, in perspective, aimed at the
    depth of the data's centre (scale bars hold "at centre"; a camera read back from a
    scene has its target one unit ahead)."""
    h, w = image.shape[:2]
    changes = {}
    if tuple(camera.resolution) != (w, h):
        changes["resolution"] = (w, h)
    if camera.projection != "ORTHO":
        eye = np.asarray(camera.position, float)
        ahead = np.asarray(camera.target, float) - eye
        ahead /= np.linalg.norm(ahead)
        depth = float(np.dot(np.mean(np.asarray(bounds, float), axis=0) - eye, ahead))
        if depth > 0:
            changes["target"] = tuple(eye + depth * ahead)
    return replace(camera, **changes) if changes else camera


def _render_panels(recipe, volume, output: Path, figure: dict, bare: bool, check: bool,
                   tolerance: float, warm: WarmPlot | None = None):
    """Render one recipe's panels (its camera, or the cameras of ``figure["panels"]`` for
    the first recipe) in a scratch scene (``warm``'s, when given); returns ([Panel],
    seconds, comparison)."""
    from .camera import Camera
    from .cycles import render_series

    own = {**FIGURE_DEFAULTS, **(recipe.figure or {})}
    cameras = [Camera(**_camera_args(c)) for c in own.get("panels") or []] \
        or [recipe.to_camera()]
    tf, settings = recipe.transfer(), recipe.settings()
    planes, clip_box = clip_planes(own["clip_planes"]), own["clip_box"]
    args = volume, tf, planes, clip_box, cameras[0].resolution
    if warm is not None:
        key = json.dumps([recipe.transfer_function, own["clip_planes"], clip_box,
                          settings.background, cameras[0].resolution], default=str)
        with warm.plot(volume, key, lambda: _plot_in_series(*args, settings.background)) \
                as made:
            return (*_render_cameras(*made, cameras, tf, volume, output, own, bare,
                                     settings), None)
    with _scratch_plot(*args) as made:
        with render_series(made[0].scene, settings.background):  # the grid loaded once
            panels, seconds = _render_cameras(*made, cameras, tf, volume, output, own, bare,
                                              settings)
        comparison = None
        if check:  # of the first panel, whichever camera rendered last
            from .scene_camera import set_camera

            set_camera(cameras[0], made[0].scene)
            made[0].camera = cameras[0]
            comparison = made[0].check(tolerance=tolerance)
    return panels, seconds, comparison


@contextmanager
def _scratch_plot(volume, tf, planes, clip_box, resolution):
    """(plot, bounds its views frame) in a scene of its own, removed afterwards."""
    from .framing import visible_bounds
    from .plotting import plot, scratch

    box = visible_bounds(volume, tf, planes, clip_box)[0]
    bounds = (tuple(np.maximum(box[0], volume.bounds[0])),  # what the views frame
              tuple(np.minimum(box[1], volume.bounds[1])))
    with scratch():
        # its own name: Cycles' sampling depends on the volume data-block's name, which
        # Blender suffixes when the file holds another of that name (the user's plot);
        # fit="grid": the plot's own framing is not used (each panel sets its camera)
        p = plot(volume, cmap=tf, resolution=resolution, empty=True,
                 unit_distance=tf.unit_distance, clip_planes=planes, clip_box=clip_box,
                 name=SCRATCH_NAME, fit="grid")
        yield p, bounds


@contextmanager
def _plot_in_series(volume, tf, planes, clip_box, resolution, background):
    """:func:`_scratch_plot` with its render series open (volplot.cycles.render_series)."""
    from .cycles import render_series

    with _scratch_plot(volume, tf, planes, clip_box, resolution) as (p, bounds), \
            render_series(p.scene, background):
        yield p, bounds


def _render_cameras(p, bounds, cameras, tf, volume, output: Path, own: dict, bare: bool,
                    settings):
    """Each camera's render of the plot ``p`` as a figure Panel; returns (panels, seconds)."""
    from .figure.layout import Panel
    from .scene_camera import set_camera

    titles = list(own.get("titles") or [])
    names = class_names(own.get("names"))
    panels, seconds = [], 0.0
    for k, camera in enumerate(cameras):
        set_camera(camera, p.scene)
        p.camera = camera
        result = p.render(settings, path=output if bare else None)
        seconds += result.seconds
        panels.append(Panel(
            result.rgba, panel_camera(camera, result.rgba, bounds), tf, bounds=bounds,
            units=volume.length_units,
            label=own["label"] or tf.color_field or volume.quantity, space=own["space"],
            value_units=str(volume.provenance.get("value_units") or ""),
            value_range=volume.value_range, names=names,
            title=titles[k] if k < len(titles) else ""))
    return panels, seconds


def class_names(names) -> dict | None:
    """A legend's class value → name, from a figure option (JSON keeps keys as text)."""
    if names is None:
        return None
    if not isinstance(names, dict):
        raise JobError(f"names={names!r}: give a dict of class value → name, such as "
                       "{1: 'cortex', 2: 'white matter'}")
    try:
        return {float(k): str(v) for k, v in names.items()}
    except (TypeError, ValueError):
        raise JobError(f"names has keys {sorted(map(str, names))} that are no class values "
                       "(numbers)") from None


def _camera_args(d: dict) -> dict:
    return {k: tuple(v) if isinstance(v, list) else v for k, v in d.items()}


def clip_planes(planes) -> tuple:
    """Clip planes as a recipe stores them (JSON lists) back as ``((point, normal), …)``."""
    return tuple((tuple(point), tuple(normal)) for point, normal in planes or ())


def recipe_for(source, volume, tf, cameras, settings, figure: dict, folder,
               reader_options=None) -> provenance.Recipe:
    """The recipe of an output in ``folder``: ``source`` is the expression or path the
    volume was read from (None: the file or the expression in the volume's provenance, else
    the array itself, which makes a recipe that cannot be remade); several ``cameras``
    become ``figure["panels"]``."""
    options = dict(reader_options or {})
    inp = volume.provenance if source is None else {}
    if source is None and inp.get("source") == "file":
        source = inp["file"]
    if source is None and _as_sampled(volume):
        described = provenance.describe_input(inp["expression"], folder, bounds=inp["bounds"],
                                              shape=volume.shape, **inp["options"])
    elif source is None:
        described = provenance.describe_input(volume, folder)
    elif isinstance(source, str) and not names_file(source):
        described = provenance.describe_input(source, folder, **options)
    else:
        described = provenance.describe_input(source, folder,
                                              frame=volume.provenance.get("frame"), **options)
    return provenance.Recipe(described, tf, cameras[0], settings, _with_panels(figure, cameras))


def _with_panels(figure: dict, cameras) -> dict:
    """A figure's layout with its panels' cameras when there are several."""
    import dataclasses

    figure = dict(figure)
    if len(cameras) > 1:
        figure["panels"] = [dataclasses.asdict(c) for c in cameras]
    return figure


def _as_sampled(volume) -> bool:
    """Whether ``volume`` is an expression's samples as Volume.from_expression made them
    (not downsampled, no fields added), so that the expression remakes it."""
    p = volume.provenance
    return (p.get("source") == "expression" and "options" in p and "downsampled" not in p
            and not volume.fields)


def names_file(text) -> bool:
    """Whether a source string names a file or folder (not an expression)."""
    from .volume import _looks_like_path

    return isinstance(text, str) and (_looks_like_path(text) or Path(text).exists())


def load_input(recipe: provenance.Recipe, folder, allow_changed: bool = False):
    """The recipe's input as a Volume: an expression is sampled again, a file is found
    (relative to ``folder``, else at its recorded path), checked against its SHA-256 and
    read with the recorded reader options and frame."""
    return input_frame(read_input(recipe, folder, allow_changed), recipe)


def read_input(recipe: provenance.Recipe, folder, allow_changed: bool = False):
    """What :func:`load_input` reads before it picks the frame: a Volume, or every frame
    of a time series (so that a worker can keep them for the series' other frames)."""
    from .readers import load
    from .volume import as_volume

    inp = recipe.input
    if "expression" in inp:
        return as_volume(inp["expression"], bounds=inp["bounds"], shape=inp["shape"],
                         **inp.get("options", {}))
    path = provenance.resolve_input(recipe, folder, allow_changed=allow_changed)
    return load(path, **inp.get("options", {}))


def input_frame(loaded, recipe: provenance.Recipe):
    """The recipe's frame of what :func:`read_input` read."""
    from .volume import as_volume

    if isinstance(loaded, list):
        return as_volume(loaded, frame=recipe.input.get("frame"))
    return loaded


#: A figure warns when its renders are shown more than this many times enlarged.
MAX_ENLARGEMENT = 2.0


def _warn_if_enlarged(fig, image, dpi: float) -> None:
    """Warn when the first panel's render has far fewer pixels than the panel at ``dpi``
    (they are shown as blocks, not smoothed: every pixel is a measured value)."""
    import warnings

    inches = fig.axes[0].get_position().width * fig.get_figwidth()
    need = inches * float(dpi)
    width = image.shape[1]
    if need > MAX_ENLARGEMENT * width:
        warnings.warn(f"the render is {width} pixels across a panel {inches * 25.4:.0f} mm "
                      f"wide, shown {need / width:.1f}× enlarged at {dpi:g} dpi; render it "
                      f"{round(need)} pixels wide for a sharp figure (plot(resolution=...), "
                      "volplot render --size)", stacklevel=2)


def _write_figure(output: Path, panels, figure: dict, recipe) -> None:
    from .figure.layout import compose, save

    background = figure["background"]
    shared = all(p.tf == panels[0].tf for p in panels)
    colorbar = None if not figure["colorbar"] else ("shared" if shared else "each")
    fig = compose(panels, columns=figure.get("columns"), width=figure["width"],
                  scalebar=figure["scalebar"], axes=figure["axes"],
                  title=figure["title"] or None, colorbar=colorbar,
                  background=None if background == "transparent" else background)
    _warn_if_enlarged(fig, panels[0].image, figure["dpi"])
    suffix = output.suffix.lower()
    metadata = provenance.pdf_metadata(recipe, format=suffix.lstrip(".")) \
        if suffix in (".pdf", ".svg") else None
    save(fig, output, dpi=figure["dpi"], metadata=metadata, depth=figure["depth"])
    if suffix == ".png":
        provenance.embed_png(output, recipe)
