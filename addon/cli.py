"""The volplot command line: demo, render, figure, animate, render-frames, check, convert
and info.

Errors volplot raises on purpose, and bad arguments, are printed as one line and exit with
status 2; a check that fails its tolerance exits with 1.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .check_step import TOLERANCE, budgets
from .errors import VolplotError

PAPER_FUNCTION = "x**2 + y**2 + z**2 - x**4 - y**4 - z**4"


def demo(args) -> None:
    """A figure of the reference paper's implicit function with its threshold: values below
    180/255 of the maximum transparent, colour and opacity rising above in the default
    look (volplot.look), so the lobes' cores show the colormap's top; with a colorbar of
    colour and opacity, a scale bar and the function as its title."""
    from .look import default_transfer_function
    from .plotting import plot
    from .volume import Volume

    volume = Volume.from_expression(PAPER_FUNCTION, ((-1, 1),) * 3, (args.voxels,) * 3)
    top = volume.value_range[1]
    tf = default_transfer_function(volume, args.cmap, vmin=top * 180 / 255, vmax=top,
                                   outside="transparent")
    if args.unit_distance:
        tf = tf.replace(unit_distance=args.unit_distance)
    p = plot(volume, cmap=tf, view=args.view, projection="PERSP",
             resolution=(args.size, args.size), empty=True)
    out = Path(args.out)
    result = p.figure(out, samples=args.samples, background=tuple(args.background),
                      colorbar=True, scalebar=True, label="f",
                      title="f = x² + y² + z² − x⁴ − y⁴ − z⁴")
    print(f"volplot demo: wrote {out.resolve()} (a {args.size}×{args.size} render of "
          f"{args.voxels}³ voxels, {result.recipe.render['samples']} samples, "
          f"{result.seconds:.1f} s Cycles; how it was made: {result.sidecar.name})")


def _open_blend(path: str) -> None:
    """Open a .blend, or a VolplotError saying why Blender cannot."""
    import os

    import bpy

    if not os.path.isfile(path):
        raise VolplotError(f"{path} does not exist (or is not a file); give a saved .blend")
    try:
        bpy.ops.wm.open_mainfile(filepath=path)
    except RuntimeError as exc:
        reason = str(exc).removeprefix("Error: ").strip()
        raise VolplotError(f"{path}: Blender cannot open it ({reason})") from None


def check(args) -> int:
    """Render a plot with Cycles (``check`` preset) and the reference caster; print the
    comparison. SOURCE is an expression, a volume file or a .blend whose volplot volumes are
    checked as saved. Exit status 1 when the RMSE exceeds ``--tolerance``."""
    import bpy

    budgets(args.tolerance)  # a bad tolerance fails before anything renders

    from .metrics import save_comparison
    from .plotting import Plot, plot

    if args.source.endswith(".blend"):
        _open_blend(args.source)
        plots = [Plot.from_object(o) for o in bpy.context.scene.objects
                 if o.type == "VOLUME" and "volplot" in o]
        if not plots:
            raise VolplotError(f"{args.source} holds no volplot volumes")
    else:
        bounds = ((-1, 1),) * 3
        plots = [plot(args.source, bounds=bounds, shape=(args.voxels,) * 3, cmap=args.cmap,
                      opacity=args.opacity, view=args.view, projection=args.projection,
                      resolution=(args.size, args.size), empty=True)]
    worst = 0.0
    step = f"step {args.step:g} voxel" if args.step is not None else "steps chosen by pilot renders"
    for p in plots:
        c, cycles, reference = p.check_images(step_voxels=args.step, tolerance=args.tolerance)
        print(f"{p.object.name}: Cycles 'check' preset against the reference caster "
              f"({step})\n{c}")
        if args.save:
            for path in save_comparison(cycles, reference, args.save, p.object.name):
                print(f"  wrote {path}")
        worst = max(worst, c.rmse)
    return _verdict("volplot check", worst, args.tolerance)


def _verdict(command: str, rmse: float, tolerance: float) -> int:
    """Say whether a check passed its tolerance; its exit status (1: failed)."""
    if rmse > tolerance:
        print(f"{command}: FAILED: the RMSE {rmse:.3g} exceeds --tolerance {tolerance:g}, the "
              "largest that passes (docs/rendering.md, 'The reference caster')",
              file=sys.stderr)
        return 1
    print(f"{command}: passed: RMSE {rmse:.3g} ≤ --tolerance {tolerance:g}")
    return 0


def render(args) -> int:
    """Render a volume file (or an expression on [-1, 1]³) to a bare image or a figure,
    with its provenance sidecar; or remake an output from a sidecar (``--from``)."""
    import warnings

    from .quiet import quiet

    budgets(args.tolerance)  # a bad tolerance fails before anything renders
    with warnings.catch_warnings(record=True) as caught, quiet():
        warnings.simplefilter("always")
        result = _remake(args) if args.from_ else _first_render(args)
    for w in caught:
        print(f"volplot: warning: {w.message}", file=sys.stderr)
    print(f"volplot render: wrote {result.output} and {result.sidecar.name} "
          f"({result.seconds:.1f} s Cycles)")
    if result.check is not None:
        print(result.check)
        return _verdict("volplot render", result.check.rmse, args.tolerance)
    return 0


def _first_render(args):
    from . import render_job

    if not args.input:
        raise VolplotError("give an INPUT file (or --from a sidecar)")
    if not args.out:
        raise VolplotError("give the output file with -o OUT.{png,tif,exr,pdf,svg}")
    volume, recipe = _job(args, Path(args.out))
    return render_job.run(recipe, args.out, volume=volume, check=args.check,
                          tolerance=args.tolerance)


def _job(args, out: Path, volume=None):
    """The volume and recipe the arguments describe (``volume``: already read, such as a
    time series' first frame; its provenance then names the input)."""
    from . import framing, label_maps, render_job
    from .figure.layout import axes_margin
    from .render_settings import background_value, preset
    from .volume import as_volume

    options = {"labels": True} if args.labels else {}
    options.update(_data_options(args))
    expression = not render_job.names_file(args.input)
    sampling = {"bounds": ((-1, 1),) * 3, "shape": (args.voxels,) * 3} if expression else {}
    source = args.input if volume is None else None
    if volume is None:
        volume = as_volume(args.input, frame=args.frame, **sampling, **options)
    tf = _transfer_function(args, volume)
    volume = label_maps.reconcile(volume, tf)
    size = _size(args.size)
    views = args.views.split(",") if args.views else [args.view]
    margin = axes_margin(args.width, len(views)) if args.axes else 0.05
    cameras = framing.frame_views(volume, tf, views, projection=args.projection,
                                  resolution=size, margin=margin, whole_box=args.axes)
    settings = preset(args.preset, samples=args.samples,
                      background=background_value(args.background, "--background"))
    figure = {"colorbar": args.colorbar, "scalebar": "first" if args.scalebar and
              len(views) > 1 else args.scalebar, "axes": args.axes,
              "title": args.title or "", "width": args.width, "dpi": args.dpi,
              "label": args.label or "", "space": args.orientation,
              "background": background_value(args.figure_background, "--figure-background"),
              "depth": args.depth, "names": _names(args.names)}
    folder = out.parent if str(out.parent) else Path(".")
    recipe = render_job.recipe_for(source, volume, tf, cameras, settings, figure, folder,
                                   {**sampling, **options})
    return volume, recipe


#: Figure-wide keys of a `volplot figure` spec; every other key of a panel (or of
#: "defaults") is a `volplot render` option, written as in JSON ("opacity_from": "30%").
_SPEC_LAYOUT = ("width", "columns", "colorbar", "scalebar", "axes", "title", "dpi",
                "figure_background", "orientation", "depth")


def figure(args) -> int:
    """A multi-panel figure from a JSON spec: panels of other views, transfer functions or
    volumes, each a `volplot render` job; one sidecar remakes the whole figure."""
    import dataclasses
    import json

    from . import render_job
    from .quiet import quiet

    spec_path = Path(args.spec)
    try:
        spec = json.loads(spec_path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise VolplotError(f"{spec_path}: cannot read the figure spec ({exc})") from None
    panels = spec.get("panels") if isinstance(spec, dict) else None
    if not panels or not isinstance(panels, list):
        raise VolplotError(f"{spec_path}: a figure spec needs \"panels\": [{{\"input\": …}}, …]")
    unknown = set(spec) - {"panels", "defaults", "output", *_SPEC_LAYOUT}
    if unknown:
        raise VolplotError(f"{spec_path}: unknown keys {sorted(unknown)}; use panels, "
                           f"defaults, output, {', '.join(_SPEC_LAYOUT)}")
    out = Path(args.out or spec.get("output") or "")
    if not out.name:
        raise VolplotError(f"{spec_path}: give the output with -o or \"output\"")
    layout = {k: spec[k] for k in _SPEC_LAYOUT if k in spec}
    figure_wide = {k: v for k, v in layout.items() if k != "columns"}
    jobs = []
    with quiet():
        for k, panel in enumerate(panels):
            own = {key: value for key, value in panel.items() if key != "title"}
            job = _options_namespace({**spec.get("defaults", {}), **own, **figure_wide},
                                     spec_path.parent, f"{spec_path}: panel {k}")
            volume, recipe = _job(job, out)
            jobs.append((volume, dataclasses.replace(
                recipe, figure={**recipe.figure, "titles": [panel.get("title", "")]})))
        (volume, first), rest = jobs[0], jobs[1:]
        figure_ = {**first.figure, "columns": layout.get("columns"),
                   "panel_recipes": [r.to_dict() for _, r in rest]}
        recipe = dataclasses.replace(first, figure=figure_)
        result = render_job.run(recipe, out, volume=volume, volumes=[v for v, _ in rest])
    print(f"volplot figure: wrote {result.output} ({len(panels)} panels) and "
          f"{result.sidecar.name}")
    return 0


def _options_namespace(options: dict, base: Path, where: str):
    """The `volplot render` arguments that ``options`` give (paths relative to ``base``;
    ``where`` names them in errors)."""
    from .render_job import names_file

    if "input" not in options:
        raise VolplotError(f"{where} has no \"input\"")
    args = parser().parse_args(["render", "placeholder"])
    for key, value in options.items():
        name = key.replace("-", "_")
        if name in ("input", "tf") and names_file(value):
            value = str(base / value) if not Path(value).is_absolute() else value
        if not hasattr(args, name) or name in ("out", "from_", "check"):
            raise VolplotError(f"{where}: unknown option {key!r}")
        setattr(args, name, value)
    return args


def job_from_options(options: dict, out: Path, base: Path, where: str, volume=None):
    """The volume and recipe of one `volplot render` job given as a dict of its options
    (JSON names: ``"opacity_from": "30%"``), relative paths from ``base`` (``volume``:
    the input already read, as for :func:`_job`)."""
    return _job(_options_namespace(options, base, where), out, volume=volume)


def animate(args) -> int:
    """Frames of a turntable, camera path or time series, each with its sidecar, rendered
    as frame jobs (volplot.frames), then a GIF or MP4."""
    from . import animation
    from .frames.command import render_options, run_jobs
    from .frames.jobs import jobs_from_recipes, time_series
    from .quiet import quiet

    out = Path(args.out)
    if out.suffix.lower() not in (".png", ".tif", ".tiff"):
        raise VolplotError(f"{out}: frames are written as .png or .tif")
    for movie in (args.gif, args.mp4):
        if movie and Path(movie).suffix.lower() not in (".gif", ".mp4"):
            raise VolplotError(f"{movie}: write the animation as .gif or .mp4")
    with quiet():
        if args.series:
            jobs = time_series(render_options(args), out)
        else:
            volume, recipe = _job(args, out)
            recipes = (animation.camera_path(recipe, volume, args.path.split(","), args.frames)
                       if args.path else animation.turntable(recipe, volume, args.turntable,
                                                             args.axis, args.view))
            jobs = jobs_from_recipes(recipes, out)
    status = run_jobs(jobs, args, "volplot animate")
    if status or args.write_jobs:
        return status
    for movie in (args.gif, args.mp4):
        if movie:
            written = animation.write_movie([job.output for job in jobs], movie, args.fps)
            print(f"volplot animate: wrote {written}")
    return 0


def _remake(args):
    from . import provenance, render_job

    recipe = provenance.read_sidecar(args.from_)
    sidecar = Path(args.from_)
    default = sidecar.with_name(sidecar.name[:-len(".json")]) \
        if sidecar.name.endswith(".json") else sidecar
    out = Path(args.out) if args.out else default
    volume = render_job.load_input(recipe, sidecar.parent, args.allow_changed_input)
    return render_job.run(recipe, out, volume=volume, check=args.check,
                          tolerance=args.tolerance)


def _transfer_function(args, volume):
    from .transfer import TransferFunction

    if args.tf:
        return TransferFunction.from_json(Path(args.tf))
    from .plotting import transfer_function_for

    return transfer_function_for(volume, args.cmap, args.opacity,
                                 _value_or_percent(args.opacity_from), args.clim)


def _value_or_percent(text):
    if text is None or str(text).endswith("%"):
        return text
    try:
        return float(text)
    except ValueError:
        raise VolplotError(f"--opacity-from {text!r}: give a data value (0.3) or a "
                           "percentile of the data (60%)") from None


def _size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise VolplotError(f"--size {text!r}: give WIDTHxHEIGHT in pixels, e.g. 800x600") \
            from None
    if w < 4 or h < 4 or w * h > 64_000_000:
        raise VolplotError(f"--size {text}: each side at least 4 px, at most 64 Mpx in all")
    return w, h


def _data_options(args) -> dict:
    """The reader options --spacing, --units, --name and --nan give (recorded in the
    sidecar, so a remake reads the file the same way)."""
    options = {}
    if args.spacing:
        options["spacing"] = tuple(args.spacing)
    for key in ("units", "name"):
        if getattr(args, key):
            options[key] = getattr(args, key)
    if args.nan is not None:
        try:
            options["nan"] = float(args.nan)
        except ValueError:
            if args.nan != "background":
                raise VolplotError(f"--nan {args.nan!r}: use background or a number") from None
            options["nan"] = "background"
    return options


def _names(text: str | None) -> dict | None:
    """--names '1=cortex,2=white matter' as {1.0: 'cortex', 2.0: 'white matter'}."""
    if not text:
        return None
    names = {}
    for part in text.split(","):
        value, sep, name = part.partition("=")
        try:
            names[float(value)] = name.strip()
        except ValueError:
            sep = ""
        if not sep or not name.strip():
            raise VolplotError(f"--names {text!r}: give VALUE=NAME pairs separated by commas, "
                               "such as 1=cortex,2=white matter")
    return names


def convert(args) -> None:
    """Read any volume file volplot reads and write it as an OpenVDB grid (atomically)."""
    from .vdb import write_vdb
    from .volume import as_volume

    if not args.out.lower().endswith(".vdb"):
        raise VolplotError(f"{args.out}: convert writes OpenVDB files; name it OUT.vdb")
    options = {"labels": True} if args.labels else {}
    volume = as_volume(args.input, frame=args.frame, **options)
    report = write_vdb(args.out, volume)
    print(f"volplot convert: wrote {report.path} ({'×'.join(map(str, volume.shape))} voxels, "
          f"{report.file_bytes / 2**20:.1f} MiB, {volume.units or 'no units'})")


def info(args) -> None:
    """Print what a volume file holds without loading voxel data, one key per line."""
    from .readers import info as file_info

    for key, value in file_info(args.path).items():
        print(f"{key}: {value}")


def parser() -> argparse.ArgumentParser:
    """The argument parser (one sub-command per job)."""
    from .frames.command import add_parser as frames_parser
    top = _Parser(prog="volplot", description=__doc__.splitlines()[0],
                  epilog="--verbose anywhere shows Blender's own output; --quiet hides the "
                  "progress bars (shown on a terminal only); --debug shows the traceback of "
                  "an error")
    sub = top.add_subparsers(dest="command", required=True, parser_class=_Parser)
    d = sub.add_parser("demo", help="render the demo figure from built-in data")
    d.add_argument("--out", default="out/demo.png",
                   help="figure to write: .png, .pdf, .svg or .tif (default out/demo.png)")
    d.add_argument("--size", type=int, default=512,
                   help="the render's width and height in pixels (the figure adds its colorbar)")
    d.add_argument("--voxels", type=int, default=96, help="grid points per axis")
    d.add_argument("--samples", type=int, help="Cycles samples per pixel (default: the "
                   "publication preset's 4, on a 2×2 grid of pixel centres)")
    d.add_argument("--cmap", default="viridis")
    d.add_argument("--view", default="figure", help="+x, -x, +y, -y, +z, -z, iso or figure")
    d.add_argument("--unit-distance", type=float,
                   help="opacity unit distance in world units (the box is 2 wide; default: "
                   "a quarter of the visible thickness)")
    d.add_argument("--background", type=float, nargs=3, default=(0.0, 0.0, 0.0),
                   metavar=("R", "G", "B"), help="linear RGB background")
    d.set_defaults(run=demo)
    c = sub.add_parser("check", help="render with Cycles and the reference caster, compare")
    c.add_argument("source", nargs="?", default=PAPER_FUNCTION,
                   help="expression on [-1, 1]³, volume file, or .blend (default: the paper's f)")
    c.add_argument("--voxels", type=int, default=48)
    c.add_argument("--size", type=int, default=64)
    c.add_argument("--cmap", default="viridis")
    c.add_argument("--opacity", help="opacity preset (default: the default look, as plot())")
    c.add_argument("--view", default="iso")
    c.add_argument("--projection", default="PERSP", choices=["PERSP", "ORTHO"])
    c.add_argument("--step", type=float, default=None,
                   help="caster step in voxels (default: the coarsest of ½ to 1/16 within the "
                        "error budget, from pilot renders)")
    c.add_argument("--tolerance", type=float, default=TOLERANCE,
                   help="largest RMSE that passes (the check's own steps are chosen to add at "
                        "most a quarter of it)")
    c.add_argument("--save", metavar="DIR", help="write both images and their difference")
    c.set_defaults(run=check)
    i = sub.add_parser("info", help="print what a volume file holds (any format volplot "
                                    "reads) without reading its voxels")
    i.add_argument("path", help="a volume file, a DICOM or TIFF folder, or a glob pattern")
    i.set_defaults(run=info)
    v = sub.add_parser("convert", help="write a volume file (any format volplot reads) as .vdb")
    v.add_argument("input", help="a volume file, a DICOM or TIFF folder, or a glob pattern")
    v.add_argument("out", help="the OpenVDB file to write (OUT.vdb)")
    v.add_argument("--frame", type=int, help="frame of a time series")
    v.add_argument("--labels", action="store_true", help="the file is a label map")
    v.set_defaults(run=convert)
    _render_parser(sub)
    frames_parser(sub, _job_arguments)
    f = sub.add_parser("figure", help="a multi-panel figure from a JSON spec (views, transfer "
                       "functions or volumes side by side)",
                       description="SPEC is JSON: {\"panels\": [{\"input\": \"a.nii.gz\", "
                       "\"view\": \"+x\", \"cmap\": \"magma\", \"title\": \"lateral\"}, …], "
                       "\"defaults\": {render options for every panel}, \"width\": \"double\", "
                       "\"colorbar\": true, \"scalebar\": true, \"axes\": true}. Panel keys are "
                       "the options of volplot render (opacity_from, size, samples, …); paths "
                       "are relative to SPEC.")
    f.add_argument("spec", help="the figure spec (JSON)")
    f.add_argument("-o", "--out", help="output (default: the spec's \"output\")")
    f.set_defaults(run=figure)
    return top


def _render_parser(sub) -> None:
    from .frames.command import add_frames_options

    r = sub.add_parser("render", help="render a volume to an image or a journal figure, with a "
                       "provenance sidecar; or remake one (--from)",
                       description="Render INPUT (a volume file, or an expression on [-1, 1]^3) "
                       "to OUT. PNG, TIFF and EXR hold the bare render unless figure elements "
                       "(--colorbar, --scalebar, --axes, --title) are asked for; PDF and SVG are "
                       "always figures. OUT.json records how it was made.")
    r.add_argument("input", nargs="?", help="volume file or folder, or an expression")
    r.add_argument("-o", "--out", help="output file: .png, .tif, .exr, .pdf or .svg")
    r.add_argument("--from", dest="from_", metavar="SIDECAR",
                   help="remake the output recorded in SIDECAR (OUT.json)")
    r.add_argument("--allow-changed-input", action="store_true",
                   help="with --from: remake even if the input's bytes changed")
    _job_arguments(r)
    r.add_argument("--check", action="store_true",
                   help="also compare Cycles with the reference caster; exit 1 past --tolerance")
    r.add_argument("--tolerance", type=float, default=TOLERANCE,
                   help="largest RMSE that passes")
    r.set_defaults(run=render)
    a = sub.add_parser("animate", help="a turntable, camera path or time series as numbered "
                       "frames (each with its sidecar) and a GIF or MP4",
                       description="Render the frames OUT_0000.png, OUT_0001.png, ... of a "
                       "turntable (--turntable N), a camera path (--path) or a time series "
                       "(--series: a 4-D file or a glob such as 'run/t*.npy', one colour range "
                       "for all frames). Frames already written with a matching sidecar are not "
                       "rendered again.")
    a.add_argument("input", help="volume file, 4-D file or glob pattern")
    a.add_argument("-o", "--out", required=True, help="frame name, e.g. frames/spin.png")
    kind = a.add_mutually_exclusive_group(required=True)
    kind.add_argument("--turntable", type=int, metavar="N", help="N frames around the data")
    kind.add_argument("--series", action="store_true", help="one frame per time step")
    kind.add_argument("--path", metavar="V1,V2,...", help="a camera path through these views "
                      "(e.g. +x,iso,+z), --frames frames along it")
    a.add_argument("--frames", type=int, default=36, help="frames of a --path (default 36)")
    a.add_argument("--axis", default="z", choices=["x", "y", "z"], help="turntable axis")
    a.add_argument("--gif", help="also write this GIF of the frames")
    a.add_argument("--mp4", help="also write this MP4 (needs imageio-ffmpeg)")
    a.add_argument("--fps", type=float, default=12.0, help="frames per second (default 12)")
    add_frames_options(a)
    _job_arguments(a)
    a.set_defaults(run=animate)


def _job_arguments(r) -> None:
    """Classification, view, render and figure options shared by render and animate."""
    tf = r.add_argument_group("classification")
    tf.add_argument("--cmap", default="viridis", help="colormap name (default viridis)")
    tf.add_argument("--tf", help="a transfer function JSON file (TransferFunction.to_json)")
    tf.add_argument("--clim", type=float, nargs=2, metavar=("LO", "HI"),
                    help="value range (default: 1st to 99th percentile)")
    tf.add_argument("--opacity", help="opacity preset (default: volplot's default look, "
                    "as plot() gives it: clear at the low end, rising as t³)")
    tf.add_argument("--opacity-from", metavar="VALUE|P%",
                    help="transparent below this value or percentile, e.g. 60%%")
    tf.add_argument("--labels", action="store_true", help="the file is a label map")
    tf.add_argument("--names", metavar="V=NAME,…", help="class names of a label map's "
                    "legend, e.g. '1=cortex,2=white matter'")
    tf.add_argument("--frame", type=int, help="frame of a time series")
    tf.add_argument("--voxels", type=int, default=64, help="grid points per axis for an "
                    "expression (default 64)")
    data = r.add_argument_group("data (override what the file says)")
    data.add_argument("--spacing", type=float, nargs=3, metavar=("SX", "SY", "SZ"),
                      help="voxel spacing in world units")
    data.add_argument("--units", help="the world's length unit, e.g. mm or um")
    data.add_argument("--name", help="the quantity, e.g. 'density' (the colorbar's label)")
    data.add_argument("--nan", metavar="background|VALUE",
                      help="what NaN and Inf voxels become (default: refused)")
    view = r.add_argument_group("view and render")
    view.add_argument("--view", default="figure", help="+x, -x, +y, -y, +z, -z, iso, figure")
    view.add_argument("--views", help="several views, one panel each, e.g. +x,+z,+y (with "
                      "--projection ORTHO: plain axes in world units)")
    view.add_argument("--projection", default="PERSP", choices=["PERSP", "ORTHO"])
    view.add_argument("--size", default="800x800", help="render size WxH in pixels")
    view.add_argument("--preset", default="publication",
                      choices=["check", "preview", "publication", "unbiased"])
    view.add_argument("--samples", type=int, help="Cycles samples (default: the preset's)")
    view.add_argument("--background", default="black",
                      help="black, white, transparent or linear R,G,B")
    fig = r.add_argument_group("figure")
    fig.add_argument("--colorbar", action="store_true", help="colorbar with the opacity curve")
    fig.add_argument("--scalebar", action="store_true", help="scale bar in the data's units")
    fig.add_argument("--axes", action="store_true", help="bounding box with ticks")
    fig.add_argument("--orientation", choices=["RAS", "LPS"],
                     help="anatomical orientation letters for RAS (NIfTI) or LPS (DICOM) data")
    fig.add_argument("--title", help="figure title")
    fig.add_argument("--label", help="the quantity's name on the colorbar")
    fig.add_argument("--width", default="single",
                     help="single (89 mm), double (183 mm), or e.g. 120mm, 3.5in")
    fig.add_argument("--dpi", type=float, default=300, help="raster resolution (default 300)")
    fig.add_argument("--depth", type=int, choices=[8, 16], default=8,
                     help="bits per channel of a PNG or TIFF figure (16 keeps the renders' "
                     "precision)")
    fig.add_argument("--figure-background", default="white",
                     help="the figure's colour around the renders: white, black, transparent "
                     "or linear R,G,B")


class _Parser(argparse.ArgumentParser):
    """Bad arguments: one line and status 2 (argparse prints the whole usage)."""

    def error(self, message):
        self.exit(2, f"volplot: {message} (see {self.prog} --help)\n")


def main(argv=None) -> int:
    """Entry point; returns the exit status."""
    import os

    argv = list(argv if argv is not None else sys.argv[1:])
    for flag, variable in (("--verbose", "VOLPLOT_VERBOSE"), ("--quiet", "VOLPLOT_QUIET")):
        if flag in argv:
            os.environ[variable] = "1"
            argv = [a for a in argv if a != flag]
    debug = "--debug" in argv
    argv = [a for a in argv if a != "--debug"]
    args = parser().parse_args(argv)
    for name, value in vars(args).items():  # "~/data/ct.nii" as the shell would mean it
        if isinstance(value, str) and value.startswith("~"):
            setattr(args, name, os.path.expanduser(value))
    try:
        status = args.run(args)
    except VolplotError as exc:
        if debug:
            raise
        print(f"volplot: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("volplot: interrupted; files being written were left as they were",
              file=sys.stderr)
        return 130
    except Exception as exc:  # a bug in volplot: one line, the traceback on request
        if debug:
            raise
        print(f"volplot: internal error ({type(exc).__name__}: {exc}); run again with --debug "
              "for the traceback and report it", file=sys.stderr)
        return 1
    return int(status or 0)
