"""Frames of a turntable: one plot for all of them (render_frames in this process, the
frames sharing render_job.WarmPlot) against a plot per frame (render_job.run for each
frame's recipe alone), alternating runs in one process, best of ``--repeats``.

The volume is the paper's function at ``--voxels``³ saved as .npy (its grid files already
written by a first, untimed frame), with the publication preset at ``--size``² and
``--samples`` samples; "Cycles s" is the render's part of a frame.

    .venv/bin/python bench/bench_turntable.py [--voxels 256] [--size 256] [--frames 8]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--voxels", type=int, default=256)
    ap.add_argument("--size", type=int, default=256)
    ap.add_argument("--frames", type=int, default=8)
    ap.add_argument("--samples", type=int, default=4)
    ap.add_argument("--repeats", type=int, default=2)
    args = ap.parse_args(argv)

    import volplot
    from volplot import animation, render_job
    from volplot.frames import jobs_from_recipes, render_frames
    from volplot.render_settings import preset
    from volplot.transfer import TransferFunction

    folder = Path(tempfile.mkdtemp(prefix="volplot-bench-"))
    n = args.voxels
    paper = volplot.Volume.from_expression("x**2 + y**2 + z**2 - x**4 - y**4 - z**4",
                                           ((-1, 1),) * 3, (n, n, n))
    np.save(folder / "paper.npy", paper.array())
    volume = volplot.load(folder / "paper.npy")
    tf = TransferFunction.from_colormap("viridis", data=volume.array(), opacity="linear",
                                        opacity_from="70%")
    camera = volplot.Camera.frame(volume.bounds, view="iso", resolution=(args.size,) * 2)
    recipe = render_job.recipe_for(str(folder / "paper.npy"), volume, tf, [camera],
                                   preset("publication", samples=args.samples), {}, folder)
    recipes = animation.turntable(recipe, volume, args.frames)
    render_job.run(recipes[0], folder / "first.png", volume=volume)  # writes the grids

    def per_frame(k):
        out = folder / f"alone{k}"
        start = time.perf_counter()
        cycles = [render_job.run(r, out / f"f{i}.png", volume=volume).seconds
                  for i, r in enumerate(recipes)]
        return (time.perf_counter() - start) / len(recipes), float(np.mean(cycles))

    def one_plot(k):
        jobs = jobs_from_recipes(recipes, folder / f"warm{k}" / "f.png")
        start = time.perf_counter()
        report = render_frames(jobs, workers=0, progress=False)
        assert report.ok, report
        cycles = [c for _, c in report.times.values()]
        return (time.perf_counter() - start) / len(recipes), float(np.mean(cycles))

    best = {"a plot per frame": (np.inf, 0.0), "one plot": (np.inf, 0.0)}
    for k in range(args.repeats):
        for name, run in (("a plot per frame", per_frame), ("one plot", one_plot)):
            took = run(k)
            print(f"run {k}, {name}: {took[0]:.2f} s a frame (Cycles {took[1]:.2f} s)")
            best[name] = min(best[name], took)
    print(f"\n{n}³ → {args.size}², {args.frames} frames, {args.samples} samples, best of "
          f"{args.repeats}:")
    print("| frames | s a frame | Cycles s a frame |\n| --- | --- | --- |")
    for name, (frame, cycles) in best.items():
        print(f"| {name} | {frame:.2f} | {cycles:.2f} |")
    ratio = best["a plot per frame"][0] / best["one plot"][0]
    print(f"one plot is {ratio:.2f}× as fast")


if __name__ == "__main__":
    main()
