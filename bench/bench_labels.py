"""Benchmark: a label map's render against a scalar plot of the same grid.

A 96³ segmentation of 23 classes (Voronoi cells of random seeds, class 0 transparent
around them) is plotted as a label map (one indicator per visible class) and, as the
baseline in the same process, the same integer grid as a scalar field with a colormap and
linear opacity. Both render the ``check`` preset at 192² with the same step rate and
samples; prints the best of ``--repeats`` seconds each and their ratio.

``--memory N`` instead plots an N³ segmentation (no render) in this fresh process and prints
plot()'s time and the process's peak RSS against the label array's size.

    .venv/bin/python bench/bench_labels.py [--size 96] [--classes 23] [--repeats 3]
    .venv/bin/python bench/bench_labels.py --memory 256
"""

from __future__ import annotations

import argparse
import time

import numpy as np


def segmentation(n: int, classes: int) -> np.ndarray:
    """Voronoi cells of ``classes`` random seeds inside a ball; 0 outside it (float32 on
    broadcast axes: a few n³ temporaries, not a coordinate grid)."""
    rng = np.random.default_rng(7)
    seeds = rng.uniform(0.15, 0.85, (classes, 3)) * n
    ax = np.arange(n, dtype=np.float32) + np.float32(0.5)
    x, y, z = ax[:, None, None], ax[None, :, None], ax[None, None, :]
    labels = np.zeros((n, n, n), np.int32)
    best = np.full((n, n, n), np.inf, np.float32)
    for k, (sx, sy, sz) in enumerate(seeds.astype(np.float32), start=1):
        d = (x - sx) ** 2 + (y - sy) ** 2 + (z - sz) ** 2
        closer = d < best
        labels[closer], best[closer] = k, d[closer]
    c = np.float32(n / 2)
    labels[(x - c) ** 2 + (y - c) ** 2 + (z - c) ** 2 > np.float32(0.42 * n) ** 2] = 0
    return labels


def best_render(plot, repeats: int) -> float:
    plot.render("check", step_rate=1.0, samples=4)  # warm: grids loaded, kernels compiled
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        plot.render("check", step_rate=1.0, samples=4)
        times.append(time.perf_counter() - t0)
    return min(times)


def plot_memory(volplot, labels, spacing, tf) -> None:
    """plot() of the label map alone; RSS is the kernel's high-water mark of this process."""
    import resource

    def peak_mib() -> float:
        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**10

    before = peak_mib()
    t0 = time.perf_counter()
    volplot.plot(volplot.Volume.from_array(labels, labels=True, spacing=spacing), cmap=tf,
                 resolution=(64, 64), name="labels")
    seconds = time.perf_counter() - t0
    mib = labels.nbytes / 2**20
    print(f"{len(labels)}³ label map of {len(np.unique(labels)) - 1} classes ({mib:.0f} MiB of "
          f"int32): plot {seconds:.1f} s, peak RSS {peak_mib():.0f} MiB (before plot "
          f"{before:.0f} MiB: segmentation and Blender), +{(peak_mib() - before) / mib:.1f}× "
          "the labels")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--size", type=int, default=96)
    parser.add_argument("--classes", type=int, default=23)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--memory", type=int, metavar="N",
                        help="plot an N³ segmentation and print time and peak RSS instead")
    args = parser.parse_args()
    import bpy

    import volplot

    bpy.ops.wm.read_factory_settings(use_empty=True)  # no default cube in the renders
    labels = segmentation(args.memory or args.size, args.classes)
    spacing = (2.0 / len(labels),) * 3
    tf = volplot.TransferFunction.labels(args.classes + 1, palette="glasbey", alpha=0.3,
                                         unit_distance=0.1)
    if args.memory:
        plot_memory(volplot, labels, spacing, tf)
        return
    label_plot = volplot.plot(volplot.Volume.from_array(labels, labels=True, spacing=spacing),
                              cmap=tf, resolution=(192, 192), name="labels")
    label_s = best_render(label_plot, args.repeats)
    label_plot.remove()
    scalar = volplot.Volume.from_array(labels.astype(np.float32), spacing=spacing)
    scalar_plot = volplot.plot(scalar, cmap="viridis", opacity="linear",
                               clim=(0, args.classes), resolution=(192, 192), name="scalar")
    scalar_s = best_render(scalar_plot, args.repeats)
    print(f"{args.size}³, {args.classes} classes, check preset at 192², best of "
          f"{args.repeats}: label map {label_s:.2f} s, scalar {scalar_s:.2f} s, "
          f"ratio {label_s / scalar_s:.2f}")


if __name__ == "__main__":
    main()
