"""The ``volplot`` command line: ``volplot demo``, ``volplot check``, ``volplot info FILE``.

Errors volplot raises on purpose are printed as one line and exit with status 2.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .errors import VolplotError

PAPER_FUNCTION = "x**2 + y**2 + z**2 - x**4 - y**4 - z**4"


def demo(args) -> None:
    """Render the reference paper's implicit function with its transfer function: values
    below 180/255 of the maximum transparent, colour and opacity rising above."""
    from .plotting import plot
    from .transfer import TransferFunction
    from .volume import Volume

    volume = Volume.from_expression(PAPER_FUNCTION, ((-1, 1),) * 3, (args.voxels,) * 3)
    top = volume.value_range[1]
    tf = TransferFunction.from_colormap(args.cmap, vmin=top * 180 / 255, vmax=top,
                                        opacity=("linear", {"high": 0.8}), outside="transparent",
                                        unit_distance=args.unit_distance)
    p = plot(volume, cmap=tf, view=args.view, projection="PERSP",
             resolution=(args.size, args.size), empty=True)
    out = Path(args.out)
    result = p.render("publication", path=out, samples=args.samples,
                      background=tuple(args.background))
    print(f"volplot demo: wrote {out.resolve()} ({args.size}×{args.size}, {args.voxels}³ voxels, "
          f"{result.settings.samples} samples, {result.seconds:.1f} s Cycles)")


def check(args) -> int:
    """Render a plot with Cycles (``check`` preset) and the reference caster; print the
    comparison. SOURCE is an expression, a volume file or a .blend whose volplot volumes are
    checked as saved. Exit status 1 when the RMSE exceeds ``--tolerance``."""
    import bpy

    from .metrics import save_comparison
    from .plotting import CHECK_STEP, Plot, plot

    if args.source.endswith(".blend"):
        bpy.ops.wm.open_mainfile(filepath=args.source)
        plots = [Plot.from_object(o) for o in bpy.context.scene.objects
                 if o.type == "VOLUME" and "volplot" in o]
        if not plots:
            raise VolplotError(f"{args.source} holds no volplot volumes")
    else:
        bounds = ((-1, 1),) * 3
        plots = [plot(args.source, bounds=bounds, shape=(args.voxels,) * 3, cmap=args.cmap,
                      opacity=args.opacity, view=args.view, projection=args.projection,
                      resolution=(args.size, args.size), empty=True)]
    step = args.step or CHECK_STEP
    worst = 0.0
    for p in plots:
        c, cycles, reference = p.check_images(step_voxels=step)
        print(f"{p.object.name}: Cycles 'check' preset against the reference caster "
              f"(step {step:g} voxel)\n{c}")
        if args.save:
            for path in save_comparison(cycles, reference, args.save, p.object.name):
                print(f"  wrote {path}")
        worst = max(worst, c.rmse)
    return 1 if worst > args.tolerance else 0


def info(args) -> None:
    """Print what a volume file holds without loading voxel data, one key per line."""
    from .readers import info as file_info

    for key, value in file_info(args.path).items():
        print(f"{key}: {value}")


def parser() -> argparse.ArgumentParser:
    """The argument parser (one sub-command per job)."""
    top = argparse.ArgumentParser(prog="volplot", description=__doc__.splitlines()[0])
    sub = top.add_subparsers(dest="command", required=True)
    d = sub.add_parser("demo", help="render the demo figure from built-in data")
    d.add_argument("--out", default="out/demo.png", help="PNG to write (default out/demo.png)")
    d.add_argument("--size", type=int, default=512, help="image width and height in pixels")
    d.add_argument("--voxels", type=int, default=96, help="grid points per axis")
    d.add_argument("--samples", type=int, default=16, help="Cycles samples per pixel")
    d.add_argument("--cmap", default="viridis")
    d.add_argument("--view", default="figure", help="+x, -x, +y, -y, +z, -z, iso or figure")
    d.add_argument("--unit-distance", type=float, default=0.2,
                   help="opacity unit distance in world units (the box is 2 wide)")
    d.add_argument("--background", type=float, nargs=3, default=(0.0, 0.0, 0.0),
                   metavar=("R", "G", "B"), help="linear RGB background")
    d.set_defaults(run=demo)
    c = sub.add_parser("check", help="render with Cycles and the reference caster, compare")
    c.add_argument("source", nargs="?", default=PAPER_FUNCTION,
                   help="expression on [-1, 1]³, volume file, or .blend (default: the paper's f)")
    c.add_argument("--voxels", type=int, default=48)
    c.add_argument("--size", type=int, default=64)
    c.add_argument("--cmap", default="viridis")
    c.add_argument("--opacity", default="linear")
    c.add_argument("--view", default="iso")
    c.add_argument("--projection", default="PERSP", choices=["PERSP", "ORTHO"])
    c.add_argument("--step", type=float, default=None, help="caster step in voxels (default ⅛)")
    c.add_argument("--tolerance", type=float, default=1e-3, help="largest RMSE that passes")
    c.add_argument("--save", metavar="DIR", help="write both images and their difference")
    c.set_defaults(run=check)
    i = sub.add_parser("info", help="print the grids and metadata of a .vdb file")
    i.add_argument("path")
    i.set_defaults(run=info)
    return top


def main(argv=None) -> int:
    """Entry point; returns the exit status."""
    args = parser().parse_args(argv)
    try:
        status = args.run(args)
    except VolplotError as exc:
        print(f"volplot: {exc}", file=sys.stderr)
        return 2
    return int(status or 0)
