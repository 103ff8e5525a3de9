"""Frames per minute through Dask (volplot.frames): one worker on one core, two workers on
two cores, and one worker whose Cycles takes both cores, all in one run.

A time series of the paper's function (its lobes swelling frame by frame, ``--voxels``³
float32 .npy files) is rendered with the publication preset at ``--size``². Each
configuration gets a fresh ``LocalCluster`` whose workers have imported bpy before the
clock starts (their start is timed on its own), and a fresh output folder. The cores a
worker may use are set through the process's CPU affinity, which the worker processes
inherit and volplot.frames.worker reads to set Cycles' threads.

    .venv/bin/python bench/bench_frames.py [--frames 8] [--voxels 64] [--size 320]
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import numpy as np


def series(folder: Path, frames: int, n: int) -> str:
    x, y, z = np.meshgrid(*[np.linspace(-1, 1, n, dtype=np.float32)] * 3, indexing="ij")
    for t in range(frames):
        s = 1.0 + 0.04 * t
        f = (x * x + y * y + z * z) * s - (x**4 + y**4 + z**4) * s * s
        np.save(folder / f"t{t:03d}.npy", f.astype(np.float32))
    return str(folder / "t*.npy")


def jobs_for(pattern: str, out: Path, size: int):
    from volplot import animation
    from volplot.cli import _job, parser
    from volplot.frames import jobs_from_recipes
    from volplot.readers import load

    args = parser().parse_args(["animate", pattern, "--series", "-o", str(out), "--size",
                                f"{size}x{size}", "--opacity-from", "70%"])
    frames = load(pattern)
    args.clim = animation.series_range(frames)
    _, recipe = _job(args, out, volume=frames[0])
    return jobs_from_recipes(animation.series(recipe, frames, out.parent), out)


def timed(jobs, workers: int, cpus: set) -> tuple[float, float, list]:
    """(seconds to start the warmed cluster, seconds to render, per-frame Cycles seconds)."""
    from distributed import Client, LocalCluster

    from volplot.frames import render_frames
    from volplot.frames.worker import _unshadow_bpy

    before = os.sched_getaffinity(0)
    os.sched_setaffinity(0, cpus)  # the workers inherit it
    try:
        t = time.perf_counter()
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1,
                               dashboard_address=None, silence_logs=50)
    finally:
        os.sched_setaffinity(0, before)
    with cluster, Client(cluster) as client:
        client.run(lambda: (_unshadow_bpy(), __import__("bpy")))
        start = time.perf_counter() - t
        t = time.perf_counter()
        report = render_frames(jobs, scheduler=client, progress=False)
        seconds = time.perf_counter() - t
    assert report.ok and len(report.rendered) == len(jobs), str(report)
    from volplot.provenance import read_sidecar

    threads = {read_sidecar(j.output).render["threads"] for j in jobs}
    return start, seconds, threads


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=8)
    ap.add_argument("--voxels", type=int, default=64)
    ap.add_argument("--size", type=int, default=320)
    args = ap.parse_args(argv)
    cpus = sorted(os.sched_getaffinity(0))
    if len(cpus) < 2:
        raise SystemExit("bench_frames needs two cores")
    runs = (("1 worker × 1 core", 1, set(cpus[:1])), ("2 workers × 1 core", 2, set(cpus[:2])),
            ("1 worker × 2 cores (Cycles threads)", 1, set(cpus[:2])))
    with tempfile.TemporaryDirectory(prefix="volplot-bench-frames-") as tmp:
        tmp = Path(tmp)
        pattern = series(tmp, args.frames, args.voxels)
        print(f"{args.frames} frames of {args.voxels}³ → {args.size}², publication preset")
        print(f"{'configuration':<38}{'start s':>8}{'render s':>9}{'s/frame':>8}"
              f"{'frames/min':>11}{'threads':>8}")
        rates = {}
        for k, (name, workers, use) in enumerate(runs):
            out = tmp / f"run{k}" / "f.png"
            out.parent.mkdir()
            start, seconds, threads = timed(jobs_for(pattern, out, args.size), workers, use)
            rates[name] = 60 * args.frames / seconds
            print(f"{name:<38}{start:>8.1f}{seconds:>9.1f}{seconds / args.frames * workers:>8.2f}"
                  f"{rates[name]:>11.1f}{','.join(map(str, sorted(threads))):>8}")
        base, two, threaded = (rates[name] for name, _, _ in runs)
        print(f"2 workers / 1 worker on one core: {two / base:.2f}×; 2 workers / 1 worker "
              f"with Cycles on both cores: {two / threaded:.2f}×")


if __name__ == "__main__":
    main()
