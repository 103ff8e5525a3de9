"""Benchmark: a label map's render against a scalar plot of the same grid.

A 96³ segmentation of 23 classes (Voronoi cells of random seeds, class 0 transparent
around them) is plotted as a label map (one indicator per visible class) and, as the
baseline in the same process, the same integer grid as a scalar field with a colormap and
linear opacity. Both render the ``check`` preset at 192² with the same step rate and
samples; prints the best of ``--repeats`` seconds each and their ratio.

    .venv/bin/python bench/bench_labels.py [--size 96] [--classes 23] [--repeats 3]
"""

from __future__ import annotations

import argparse
import time

import numpy as np


def segmentation(n: int, classes: int) -> np.ndarray:
    """Voronoi cells of ``classes`` random seeds inside a ball; 0 outside it."""
    rng = np.random.default_rng(7)
    seeds = rng.uniform(0.15, 0.85, (classes, 3)) * n
    x = np.stack(np.meshgrid(*(np.arange(n) + 0.5,) * 3, indexing="ij"), axis=-1)
    labels = np.zeros((n, n, n), np.int32)
    best = np.full((n, n, n), np.inf)
    for k, s in enumerate(seeds, start=1):
        d = np.sum((x - s) ** 2, axis=-1)
        closer = d < best
        labels[closer], best[closer] = k, d[closer]
    labels[np.sum((x - n / 2) ** 2, axis=-1) > (0.42 * n) ** 2] = 0
    return labels


def best_render(plot, repeats: int) -> float:
    plot.render("check", step_rate=1.0, samples=4)  # warm: grids loaded, kernels compiled
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        plot.render("check", step_rate=1.0, samples=4)
        times.append(time.perf_counter() - t0)
    return min(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--size", type=int, default=96)
    parser.add_argument("--classes", type=int, default=23)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    import bpy

    import volplot

    bpy.ops.wm.read_factory_settings(use_empty=True)  # no default cube in the renders
    labels = segmentation(args.size, args.classes)
    spacing = (2.0 / args.size,) * 3
    tf = volplot.TransferFunction.labels(args.classes + 1, palette="glasbey", alpha=0.3,
                                         unit_distance=0.1)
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
