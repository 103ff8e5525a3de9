"""A figure of three views of one plot: its seconds and how many times Cycles loaded the
grid (``render_stats``), for this checkout's library or another's (``--library``: a
checkout's root, to time an older commit on the same machine).

The paper's function at ``--voxels``³, linear opacity above 70 % of the values,
``Plot.figure(views=["+x", "+z", "+y"])`` at 256² with 4 samples, two figures after a
first one that writes the grid.

    .venv/bin/python bench/bench_figure_views.py [--voxels 512] [--library /tmp/old]
"""

from __future__ import annotations

import argparse
import importlib.util
import sys
import tempfile
import time
from pathlib import Path


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--voxels", type=int, default=512)
    ap.add_argument("--library", help="a checkout whose addon/ is imported as volplot")
    args = ap.parse_args(argv)
    import bpy

    if args.library:
        addon = Path(args.library) / "addon"
        spec = importlib.util.spec_from_file_location(
            "volplot", addon / "__init__.py", submodule_search_locations=[str(addon)])
        module = importlib.util.module_from_spec(spec)
        sys.modules["volplot"] = module
        spec.loader.exec_module(module)
    import volplot

    messages = []

    def stats(text):  # Blender calls a handler function, not any callable
        messages.append(text)

    bpy.app.handlers.render_stats.append(stats)
    n = args.voxels
    v = volplot.Volume.from_expression("x**2 + y**2 + z**2 - x**4 - y**4 - z**4",
                                       ((-1, 1),) * 3, (n, n, n))
    p = volplot.plot(v, opacity="linear", opacity_from="70%", resolution=(256, 256),
                     empty=True)
    folder = Path(tempfile.mkdtemp(prefix="volplot-bench-"))
    views = ["+x", "+z", "+y"]
    p.figure(folder / "first.png", views=views, samples=4)
    print(f"{volplot.__file__}: {n}³, three views at 256²")
    for k in range(2):
        messages.clear()
        start = time.perf_counter()
        p.figure(folder / f"f{k}.png", views=views, samples=4)
        loads = sum("Loading density" in m for m in messages)
        print(f"figure {k}: {time.perf_counter() - start:.2f} s, the grid loaded {loads}×")


if __name__ == "__main__":
    main()
