"""One output from one recipe: read the input, plot it in a scene of its own, render, lay out
the figure (colorbar, scale bar, axes, title), write the file and its provenance sidecar.

``volplot render`` and ``volplot render --from fig.pdf.json`` both end here, so a remade
figure is made by exactly the code that made the first one. Outputs: ``.png``, ``.tif``,
``.exr`` (the bare render, unless figure elements are asked for) and ``.pdf`` / ``.svg``
(always a figure); each gets ``<output>.json`` (volplot.provenance), and PNG files also
carry the recipe in a text chunk.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import provenance
from .errors import VolplotError

#: Figure options a recipe records (the keys of ``Recipe.figure``) and their defaults.
FIGURE_DEFAULTS = {"colorbar": False, "scalebar": False, "axes": False, "title": "",
                   "width": "single", "dpi": 300, "label": "", "space": None,
                   "background": [1.0, 1.0, 1.0]}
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


def run(recipe: provenance.Recipe, output, volume=None, check: bool = False,
        sidecar_folder=None) -> JobResult:
    """Make ``output`` from ``recipe`` (``volume``: the input already read, else it is read
    from the recipe's input, found from ``sidecar_folder``, default the output's folder)."""
    from .plotting import plot
    from .scene import set_camera

    output = Path(output)
    figure = {**FIGURE_DEFAULTS, **(recipe.figure or {})}
    as_figure = is_figure(output, figure)
    if volume is None:
        volume = load_input(recipe, sidecar_folder or output.parent)
    tf, camera, settings = recipe.transfer(), recipe.to_camera(), recipe.settings()
    p = plot(volume, cmap=tf, resolution=camera.resolution, empty=True,
             unit_distance=tf.unit_distance)
    set_camera(camera, p.scene)
    p.camera = camera
    paths = [] if as_figure else [output]
    result = p.render(settings, path=paths[0] if paths else None)
    if as_figure:
        _write_figure(output, p, result.rgba, figure, recipe)
    elif output.suffix.lower() == ".png":
        provenance.embed_png(output, recipe)
    sidecar = provenance.write_sidecar(output, recipe)
    comparison = p.check() if check else None
    return JobResult(output, sidecar, recipe, result.seconds, comparison)


def load_input(recipe: provenance.Recipe, folder, allow_changed: bool = False):
    """The recipe's input as a Volume: an expression is sampled again, a file is found
    (relative to ``folder``, else at its recorded path), checked against its SHA-256 and
    read with the recorded reader options and frame."""
    from .readers import load
    from .volume import as_volume

    inp = recipe.input
    if "expression" in inp:
        return as_volume(inp["expression"], bounds=inp["bounds"], shape=inp["shape"],
                         **inp.get("options", {}))
    path = provenance.resolve_input(recipe, folder, allow_changed=allow_changed)
    frames = load(path, **inp.get("options", {}))
    return as_volume(frames, frame=inp.get("frame")) if isinstance(frames, list) else frames


def _write_figure(output: Path, p, rgba, figure: dict, recipe) -> None:
    from .figure.layout import Panel, compose, save
    from .framing import visible_bounds

    volume = p.volume
    box = visible_bounds(volume, p.tf)[0]  # what the view frames; the grid box if all shows
    bounds = (tuple(np.maximum(box[0], volume.bounds[0])),
              tuple(np.minimum(box[1], volume.bounds[1])))
    panel = Panel(rgba, p.camera, p.tf, bounds=bounds, units=volume.units,
                  label=figure["label"] or volume.name, space=figure["space"])
    background = figure["background"]
    fig = compose([panel], width=figure["width"], scalebar=figure["scalebar"],
                  axes=figure["axes"], title=figure["title"] or None,
                  colorbar="shared" if figure["colorbar"] else None,
                  background=None if background == "transparent" else background)
    suffix = output.suffix.lower()
    metadata = provenance.pdf_metadata(recipe, format=suffix.lstrip(".")) \
        if suffix in (".pdf", ".svg") else None
    save(fig, output, dpi=figure["dpi"], metadata=metadata)
    if suffix == ".png":
        provenance.embed_png(output, recipe)
