"""Benchmark: memory a process keeps after plots are deleted, against Blender's own.

Each mode runs in a fresh process: ``--plots`` n³ volumes of random values are plotted
(and rendered at 32 px), then deleted with ``Plot.remove``; the resident memory kept per
plot is the slope of RSS after each deletion. The baseline is Blender alone: a Volume
data-block reading a .vdb file of the same grid, evaluated by the depsgraph, then removed
(Blender's global VDB file cache keeps every grid file it has evaluated until the process
ends: docs/robustness.md). ``heap`` is what Python and numpy keep (tracemalloc).

    .venv/bin/python bench/bench_memory.py --side 128 --plots 10
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys

MODES = ("blender", "plot", "plot+render")


def _child(mode: str, side: int, plots: int) -> dict:
    import gc
    import os
    import tempfile
    import tracemalloc

    import bpy
    import numpy as np

    import volplot

    def rss() -> float:
        return int(open("/proc/self/statm").read().split()[1]) * os.sysconf("SC_PAGE_SIZE")

    rng = np.random.default_rng(0)
    folder = tempfile.mkdtemp()
    after = []
    tracemalloc.start()
    heap0 = None
    for i in range(plots):
        a = rng.random((side,) * 3, dtype=np.float32)
        if mode == "blender":
            path = f"{folder}/g{i}.vdb"
            volplot.write_vdb(path, volplot.Volume.from_array(a))
            data = bpy.data.volumes.new(f"v{i}")
            data.filepath = path
            obj = bpy.data.objects.new(f"o{i}", data)
            bpy.context.scene.collection.objects.link(obj)
            bpy.context.evaluated_depsgraph_get().update()
            bpy.data.objects.remove(obj)
            bpy.data.volumes.remove(data)
        else:
            p = volplot.plot(a, resolution=(32, 32), name=f"v{i}")
            if mode == "plot+render":
                p.render("preview", resolution=(32, 32), samples=1)
            else:
                bpy.context.evaluated_depsgraph_get().update()
            p.remove()
            del p
        bpy.context.evaluated_depsgraph_get().update()
        del a
        gc.collect()
        heap0 = tracemalloc.get_traced_memory()[0] if heap0 is None else heap0
        after.append(rss())
    kept = np.polyfit(np.arange(len(after)), after, 1)[0] / 2**20
    heap = (tracemalloc.get_traced_memory()[0] - heap0) / max(plots - 1, 1) / 2**20
    return {"mode": mode, "kept_mib": kept, "heap_mib": heap, "blocks": len(bpy.data.volumes)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--side", type=int, default=128)
    ap.add_argument("--plots", type=int, default=10)
    ap.add_argument("--child", choices=MODES, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        print("RESULT " + json.dumps(_child(args.child, args.side, args.plots)))
        return
    grid = args.side**3 * 4 / 2**20
    print(f"{args.plots} plots of {args.side}³ float32 ({grid:.1f} MiB each)\n")
    print("| mode | kept per plot MiB | × grid | Python heap per plot MiB |")
    print("| --- | ---: | ---: | ---: |")
    for mode in MODES:
        out = subprocess.run([sys.executable, __file__, "--child", mode, "--side",
                              str(args.side), "--plots", str(args.plots)],
                             capture_output=True, text=True, check=True).stdout
        r = json.loads(next(ln for ln in out.splitlines() if ln.startswith("RESULT "))[7:])
        print(f"| {mode} | {r['kept_mib']:.1f} | {r['kept_mib'] / grid:.2f} | "
              f"{r['heap_mib']:.3f} |")


if __name__ == "__main__":
    main()
