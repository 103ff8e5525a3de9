"""Benchmark: ``plot()`` set-up time and peak memory from 128³ to 1024³, with growth exponents.

Each size runs in a fresh process (peak RSS is per process) on the paper's function
sampled into an in-memory float32 array, with an empty grid cache: first the bare OpenVDB
write of the same array (``FloatGrid.copyFromArray`` + ``write``, the baseline), then
``volplot.plot`` (default look, framing, the grid and its culled copy written for Blender),
optionally followed by ``Plot.check`` at 512² (``--check``). Prints, per size: seconds, the
ratio to the bare write, peak RSS in MiB and as a multiple of the array; then the exponent
of time and of RSS against the voxel count between successive sizes.

    .venv/bin/python bench/bench_scale.py --sizes 128 256 512 [--check]
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import tempfile


def _child(n: int, check: bool) -> dict:
    import os
    import resource
    import time

    os.environ["VOLPLOT_CACHE"] = tempfile.mkdtemp(prefix="volplot-bench-scale-")
    import volplot
    from volplot.vdb import openvdb_module

    vol = volplot.Volume.from_expression("x**2 + y**2 + z**2 - x**4 - y**4 - z**4",
                                         ((-1, 1),) * 3, (n, n, n))
    array = vol.array()
    vdb = openvdb_module()
    t0 = time.perf_counter()
    grid = vdb.FloatGrid()
    grid.copyFromArray(array)
    vdb.write(os.path.join(os.environ["VOLPLOT_CACHE"], "bare.vdb"), grids=[grid])
    bare = time.perf_counter() - t0
    del grid
    t0 = time.perf_counter()
    p = volplot.plot(vol, resolution=(512, 512), empty=True)
    seconds = time.perf_counter() - t0
    out = {"n": n, "array_mib": array.nbytes / 2**20, "bare": bare, "plot": seconds}
    out["plot_rss_mib"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    if check:
        t0 = time.perf_counter()
        out["rmse"] = p.check().rmse
        out["check"] = time.perf_counter() - t0
    out["rss_mib"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[128, 256, 512])
    parser.add_argument("--check", action="store_true", help="also Plot.check() at 512²")
    parser.add_argument("--child", type=int, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        print(json.dumps(_child(args.child, args.check)))
        return
    rows = []
    print(f"{'size':>6} {'bare s':>7} {'plot s':>7} {'× bare':>6} {'plot RSS':>9} {'× array':>7}"
          + ("  check s  RMSE     peak RSS × array" if args.check else ""))
    for n in args.sizes:
        cmd = [sys.executable, __file__, "--child", str(n)] + (["--check"] if args.check else [])
        run = subprocess.run(cmd, capture_output=True, text=True)
        if run.returncode:
            print(f"{n:>5}³ failed: {run.stderr.strip().splitlines()[-1:]}")
            continue
        r = json.loads(run.stdout.strip().splitlines()[-1])
        rows.append(r)
        line = (f"{n:>5}³ {r['bare']:7.2f} {r['plot']:7.2f} {r['plot'] / r['bare']:6.1f} "
                f"{r['plot_rss_mib']:8.0f}M {r['plot_rss_mib'] / r['array_mib']:7.1f}")
        if args.check:
            line += (f"  {r['check']:7.1f}  {r['rmse']:.1e}  {r['rss_mib']:7.0f}M "
                     f"{r['rss_mib'] / r['array_mib']:5.1f}")
        print(line, flush=True)
    for a, b in zip(rows, rows[1:]):
        k = math.log(b["n"] ** 3 / a["n"] ** 3)
        print(f"{a['n']}³ → {b['n']}³: time ∝ voxels^{math.log(b['plot'] / a['plot']) / k:.2f}, "
              f"RSS ∝ voxels^{math.log(b['plot_rss_mib'] / a['plot_rss_mib']) / k:.2f}")


if __name__ == "__main__":
    main()
