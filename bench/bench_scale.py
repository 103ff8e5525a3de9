"""Benchmark: ``plot()`` set-up time and peak memory from 128³ to 1024³, with growth exponents.

Each size runs in a fresh process on the paper's function sampled into an in-memory
float32 array, with an empty grid cache: ``volplot.plot`` (default look, framing, the grid
and its culled copy written for Blender), optionally ``Plot.check`` at 512² (``--check``),
the same plot with ``cull=False`` into an empty cache (one grid written), the paper's look
(clear below 180/255 of the maximum, which culls most voxels: two grids), and last the
bare OpenVDB write of the same array (``FloatGrid.copyFromArray`` + ``write``, the
baseline). Peak RSS is the kernel's high-water mark after each
phase; the bare write's peak comes from a process of its own (array and bare write only).
Prints, per size: seconds and the ratio to the bare write (and how many grids the default
plot wrote); the peak RSS of the bare write
and of plot() in MiB and as multiples of the array; with ``--check``, the check's seconds,
RMSE and peak; with ``--hdf5``, plot() of the same values read lazily from an HDF5 file
and its peak beyond the OpenVDB tree; then the exponents of time and RSS against the
voxel count.

    .venv/bin/python bench/bench_scale.py --sizes 128 256 512 1024 [--check] [--hdf5]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile


def _child(n: int, mode: str, check: bool) -> dict:
    """One size in this process: ``mode`` "bare" (the bare write only: its peak RSS),
    "make-hdf5" and "hdf5" (write the array to HDF5; plot it from there, lazily) or
    "plot" (plot, optionally check, then the no-cull plot and the bare write for timing;
    peaks are read from the kernel's high-water mark after each phase, since OpenVDB's
    calls hold the GIL and no sampling thread would run during them)."""
    import atexit
    import resource
    import shutil
    import time

    def peak_mib():
        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024

    def fresh_cache():
        folder = tempfile.mkdtemp(prefix="volplot-bench-scale-")
        atexit.register(shutil.rmtree, folder, ignore_errors=True)  # GBs at 1024³
        os.environ["VOLPLOT_CACHE"] = folder

    fresh_cache()
    import volplot
    from volplot.vdb import openvdb_module

    if mode == "hdf5":  # the same values read lazily, slab by slab, from an HDF5 file
        t0 = time.perf_counter()
        volplot.plot(volplot.load(os.environ["VOLPLOT_BENCH_H5"]), resolution=(512, 512),
                     empty=True)
        return {"n": n, "plot": time.perf_counter() - t0, "plot_rss_mib": peak_mib()}
    vol = volplot.Volume.from_expression("x**2 + y**2 + z**2 - x**4 - y**4 - z**4",
                                         ((-1, 1),) * 3, (n, n, n))
    array = vol.array()
    out = {"n": n, "array_mib": array.nbytes / 2**20}
    if mode == "make-hdf5":
        import h5py

        with h5py.File(os.environ["VOLPLOT_BENCH_H5"], "w") as f:
            f.create_dataset("density", data=array, chunks=(min(n, 64),) * 3)
        return out

    def bare():
        vdb = openvdb_module()
        t0 = time.perf_counter()
        grid = vdb.FloatGrid()
        grid.copyFromArray(array)
        vdb.write(os.path.join(os.environ["VOLPLOT_CACHE"], "bare.vdb"), grids=[grid])
        return time.perf_counter() - t0

    if mode == "bare":
        out["bare"] = bare()
        out["bare_rss_mib"] = peak_mib()
        return out
    t0 = time.perf_counter()
    p = volplot.plot(vol, resolution=(512, 512), empty=True)
    out["plot"] = time.perf_counter() - t0
    out["plot_rss_mib"] = peak_mib()
    out["grids"] = len(os.listdir(os.path.join(os.environ["VOLPLOT_CACHE"], "vdb")))
    if check:
        t0 = time.perf_counter()
        out["rmse"] = p.check().rmse
        out["check"] = time.perf_counter() - t0
        out["check_rss_mib"] = peak_mib()
    fresh_cache()  # the same plot writing the full grid only
    t0 = time.perf_counter()
    volplot.plot(vol, resolution=(512, 512), empty=True, cull=False, name="uncull")
    out["uncull"] = time.perf_counter() - t0
    fresh_cache()  # the paper's look (clear below 180/255 of the maximum): a culled grid too
    t0 = time.perf_counter()
    volplot.plot(vol, resolution=(512, 512), empty=True, name="paper",
                 opacity_from=180 / 255 * vol.value_range[1])
    out["paper"] = time.perf_counter() - t0
    out["bare"] = bare()
    return out


def _run(n: int, mode: str, check: bool, env=None) -> dict | None:
    cmd = [sys.executable, __file__, "--child", str(n), "--mode", mode] + (
        ["--check"] if check else [])
    run = subprocess.run(cmd, capture_output=True, text=True,
                         env=None if env is None else {**os.environ, **env})
    if run.returncode:
        print(f"{n:>5}³ {mode} failed: {run.stderr.strip().splitlines()[-1:]}")
        return None
    return json.loads(run.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[128, 256, 512])
    parser.add_argument("--check", action="store_true", help="also Plot.check() at 512²")
    parser.add_argument("--hdf5", action="store_true",
                        help="also plot() from an HDF5 file read lazily (peak beyond the tree)")
    parser.add_argument("--child", type=int, help=argparse.SUPPRESS)
    parser.add_argument("--mode", default="plot", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        print(json.dumps(_child(args.child, args.mode, args.check)))
        return
    rows = []
    print(f"{'size':>6} {'bare s':>7} {'plot s':>7} {'× bare':>6} {'grids':>5} {'no cull':>7} "
          f"{'× bare':>6} {'paper TF':>8} {'× bare':>6} {'bare RSS':>9} {'× array':>7} "
          f"{'plot RSS':>9} {'× array':>7}"
          + ("  check s  RMSE     check RSS × array" if args.check else ""))
    for n in args.sizes:
        bare, r = _run(n, "bare", False), _run(n, "plot", args.check)
        if bare is None or r is None:
            continue
        r["bare_rss_mib"] = bare["bare_rss_mib"]
        rows.append(r)
        a = r["array_mib"]
        line = (f"{n:>5}³ {r['bare']:7.2f} {r['plot']:7.2f} {r['plot'] / r['bare']:6.1f} "
                f"{r['grids']:>5} {r['uncull']:7.2f} {r['uncull'] / r['bare']:6.1f} "
                f"{r['paper']:8.2f} {r['paper'] / r['bare']:6.1f} "
                f"{r['bare_rss_mib']:8.0f}M {r['bare_rss_mib'] / a:7.2f} "
                f"{r['plot_rss_mib']:8.0f}M {r['plot_rss_mib'] / a:7.2f}")
        if args.check:
            line += (f"  {r['check']:7.1f}  {r['rmse']:.1e}  {r['check_rss_mib']:8.0f}M "
                     f"{r['check_rss_mib'] / a:5.2f}")
        print(line, flush=True)
    if args.hdf5:
        print("\nthe same, read lazily from HDF5 (64³ chunks); the tree ≈ bare peak − array")
        print(f"{'size':>6} {'plot s':>7} {'plot RSS':>9} {'beyond the tree':>16}")
        for r in rows:
            with tempfile.TemporaryDirectory() as folder:
                env = {"VOLPLOT_BENCH_H5": os.path.join(folder, "f.h5")}
                if _run(r["n"], "make-hdf5", False, env) is None:
                    continue
                lazy = _run(r["n"], "hdf5", False, env)
            if lazy is not None:
                tree = r["bare_rss_mib"] - r["array_mib"]
                print(f"{r['n']:>5}³ {lazy['plot']:7.2f} {lazy['plot_rss_mib']:8.0f}M "
                      f"{lazy['plot_rss_mib'] - tree:15.0f}M", flush=True)
    for a, b in zip(rows, rows[1:]):
        k = math.log(b["n"] ** 3 / a["n"] ** 3)
        print(f"{a['n']}³ → {b['n']}³: time ∝ voxels^{math.log(b['plot'] / a['plot']) / k:.2f}, "
              f"RSS ∝ voxels^{math.log(b['plot_rss_mib'] / a['plot_rss_mib']) / k:.2f}")


if __name__ == "__main__":
    main()
