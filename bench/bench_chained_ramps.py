"""Benchmark: what chained colour ramps cost a render.

The same smooth 64³ Gaussian plotted with viridis (one Color Ramp) and with maps that need
chained ramps (jet, ncar), rendered with the ``check`` preset at 256², step rate ½, 8
samples; prints each map's ramp count, the best of ``--repeats`` seconds and the ratio to
viridis, measured in the same process.

    .venv/bin/python bench/bench_chained_ramps.py [--repeats 3]
"""

from __future__ import annotations

import argparse
import time


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--maps", nargs="+", default=["viridis", "jet", "ncar"])
    args = parser.parse_args()
    import bpy

    import volplot
    from volplot.node_tree import colour_splits

    bpy.ops.wm.read_factory_settings(use_empty=True)  # no default cube in the renders

    volume = volplot.Volume.from_expression("exp(-(x*x + y*y + z*z) / (2 * 0.35**2))",
                                            ((-1, 1),) * 3, (64, 64, 64))
    base = None
    for cmap in args.maps:
        p = volplot.plot(volume, cmap=cmap, opacity="linear", clim=(0, 1),
                         resolution=(256, 256), name=cmap)
        p.render("check", step_rate=1.0, samples=2)  # warm: grid loaded, kernels compiled
        times = []
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            p.render("check", step_rate=0.5, samples=8)
            times.append(time.perf_counter() - t0)
        ramps = len(colour_splits(p.object.data.materials[0])) + 1
        best = min(times)
        base = base or best
        print(f"{cmap:>10}: {ramps} colour ramp(s), {best:.2f} s, {best / base:.2f}× "
              f"{args.maps[0]}", flush=True)
        p.remove()


if __name__ == "__main__":
    main()
