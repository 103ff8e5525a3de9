"""Frame jobs: what one frame of many needs (its recipe and output path), made from an
animation (:func:`jobs_from_recipes`), a time series (:func:`time_series`), a parameter
sweep (:func:`sweep`) or a JSON job file (:func:`read_jobs`), and written as one.

A job carries file paths and settings, never arrays, so it travels to a worker on another
machine as a few kilobytes. ``folder`` is where the recipe's relative input path is found
(by default the output's folder, as for a sidecar).

A JSON job file::

    {"volplot_frames": 1,
     "defaults": {"cmap": "magma", "size": "256x256", "preset": "preview"},
     "jobs": [{"output": "frames/t0.png", "input": "run/t0.npy", "opacity_from": "60%"},
              {"output": "frames/t1.png", "recipe": {...a sidecar's JSON...}}]}

An entry with ``input`` takes `volplot render` options (as in a `volplot figure` spec, over
``defaults``); one with ``recipe`` is remade exactly. Relative paths are relative to the
job file. :func:`write_jobs` writes every job as a recipe.
"""

from __future__ import annotations

import dataclasses
import itertools
import json
import os
from pathlib import Path

from .. import provenance
from ..errors import VolplotError

#: The job file format this volplot writes and reads.
FORMAT = 1


class JobsError(VolplotError, ValueError):
    """Frame jobs that cannot be made or read as given."""


@dataclasses.dataclass(frozen=True)
class FrameJob:
    """One frame: ``recipe`` rendered to ``output``, its input found from ``folder``."""

    recipe: provenance.Recipe
    output: str
    folder: str = ""

    def __post_init__(self):
        output = os.path.abspath(self.output)
        object.__setattr__(self, "output", output)
        object.__setattr__(self, "folder", os.path.abspath(self.folder or
                                                           os.path.dirname(output)))
        if not self.recipe.remakeable:
            raise JobsError(f"{output}: its input is an in-memory array, which a frame job "
                            "cannot carry to a worker; save it to a file (np.save) and "
                            "plot that")

    def done(self) -> bool:
        """Whether the output exists with a sidecar recording this same job (the frame
        need not be rendered again)."""
        if not os.path.isfile(self.output):
            return False
        try:
            return provenance.matches(provenance.read_sidecar(self.output), self.recipe)
        except VolplotError:
            return False

    def to_dict(self) -> dict:
        return {"output": self.output, "folder": self.folder, "recipe": self.recipe.to_dict()}

    @classmethod
    def from_dict(cls, d: dict, source: str = "<job>") -> FrameJob:
        return cls(provenance.Recipe.from_dict(d["recipe"], source), d["output"],
                   d.get("folder", ""))


def frame_paths(output, n: int) -> list[str]:
    """``n`` numbered paths from ``output``: ``spin.png`` → ``spin_0000.png`` …

    >>> frame_paths("out/spin.png", 3)
    ['out/spin_0000.png', 'out/spin_0001.png', 'out/spin_0002.png']
    """
    p = Path(output)
    return [str(p.with_name(f"{p.stem}_{k:04d}{p.suffix}")) for k in range(n)]


def jobs_from_recipes(recipes, output) -> list[FrameJob]:
    """One job per recipe (an animation's frames), written to numbered ``output`` paths."""
    return [FrameJob(r, path) for r, path in zip(recipes, frame_paths(output, len(recipes)))]


def sweep(options: dict, vary: dict, output, folder=".") -> list[FrameJob]:
    """One job per combination of the ``vary`` values (`volplot render` option → list of
    values), each over ``options`` (which name the ``input``), to numbered ``output``
    paths in the order of :func:`itertools.product`.

    >>> sweep({"input": "ct.nii"}, {"opacity_from": ["40%", "60%"], "cmap": ["bone"]},
    ...       "out/s.png")  # doctest: +SKIP
    """
    if not vary or not all(isinstance(v, list | tuple) and v for v in vary.values()):
        raise JobsError(f"a sweep needs at least one option with a list of values, got "
                        f"{vary!r}")
    combos = [dict(zip(vary, values)) for values in itertools.product(*vary.values())]
    paths = frame_paths(output, len(combos))
    return [_job_from_options({**options, **c}, path, Path(folder), f"sweep {c}")
            for c, path in zip(combos, paths)]


def time_series(options: dict, output, folder=".") -> list[FrameJob]:
    """One job per frame of the time series ``options["input"]`` names (a 4-D file or a
    glob such as ``run/t*.npy``), each over the other `volplot render` options, to
    numbered ``output`` paths; one value range for all frames (volplot.animation
    .series_range) unless ``options`` give ``clim``."""
    from ..animation import series, series_range
    from ..cli import job_from_options
    from ..readers import load

    base = Path(folder)
    source = Path(str(options.get("input", "")))
    frames = load(source if source.is_absolute() else base / source,
                  **({"labels": True} if options.get("labels") else {}))
    if not isinstance(frames, list):
        raise JobsError(f"{source} holds one volume, not a time series; give a 4-D file or "
                        "a glob (run/t*.npy)")
    if options.get("clim") is None:
        options = {**options, "clim": list(series_range(frames))}
    _, recipe = job_from_options(options, Path(output), base, f"the series {source}",
                                 volume=frames[0])
    return jobs_from_recipes(series(recipe, frames, Path(output).parent), output)


def read_jobs(path) -> list[FrameJob]:
    """The jobs of a JSON job file (module docstring); errors name the file and entry."""
    path = Path(path)
    try:
        spec = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise JobsError(f"{path}: cannot read the job file ({exc})") from None
    entries = spec.get("jobs") if isinstance(spec, dict) else None
    if not isinstance(entries, list) or not entries:
        raise JobsError(f"{path}: a job file needs \"jobs\": [{{\"output\": …, \"input\": …}}, "
                        "…]")
    if spec.get("volplot_frames", FORMAT) > FORMAT:
        raise JobsError(f"{path} was written by a newer volplot (job file format "
                        f"{spec['volplot_frames']}); upgrade volplot")
    unknown = set(spec) - {"volplot_frames", "defaults", "jobs"}
    if unknown:
        raise JobsError(f"{path}: unknown keys {sorted(unknown)}; use jobs, defaults")
    base, defaults = path.parent, spec.get("defaults") or {}
    jobs = []
    for k, entry in enumerate(entries):
        where = f"{path}: job {k}"
        if not isinstance(entry, dict) or not isinstance(entry.get("output"), str):
            raise JobsError(f"{where} needs an \"output\" path")
        output = base / entry["output"]
        if "recipe" in entry:
            folder = base / entry.get("folder", os.path.dirname(entry["output"]))
            jobs.append(FrameJob(provenance.Recipe.from_dict(entry["recipe"], where),
                                 str(output), str(folder)))
        else:
            options = {**defaults, **{key: v for key, v in entry.items() if key != "output"}}
            jobs.append(_job_from_options(options, str(output), base, where))
    return jobs


def write_jobs(jobs, path) -> Path:
    """Write ``jobs`` as a JSON job file (each a recipe; paths relative to its folder),
    atomically."""
    from ..atomic import replacing

    path = Path(path)
    base = Path(os.path.abspath(path.parent))
    entries = [{"output": os.path.relpath(j.output, base),
                "folder": os.path.relpath(j.folder, base), "recipe": j.recipe.to_dict()}
               for j in jobs]
    with replacing(path) as tmp:
        tmp.write_text(json.dumps({"volplot_frames": FORMAT, "jobs": entries}, indent=1)
                       + "\n", encoding="utf-8")
    return path


def _job_from_options(options: dict, output: str, base: Path, where: str) -> FrameJob:
    """A job from `volplot render` options (relative paths from ``base``)."""
    from ..cli import job_from_options

    _, recipe = job_from_options(options, Path(output), base, where)
    return FrameJob(recipe, output)
