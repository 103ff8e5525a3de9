"""Frames per minute through Dask (volplot.frames): one worker on one core, two workers on
two cores, and one worker whose Cycles takes both cores, all in one run; and, as the
machine's ceiling, plain processes without Dask on one and on two cores.

"frame s" is a frame's time in its worker, "Cycles s" the render's part of it. Each cluster
is the one render_frames starts (frames.runner.local_cluster: every worker on its own share
of the cores, dealt from this process's CPU affinity, which is set for each
configuration). The frames are a time series of the paper's function, its lobes swelling
frame by frame (``--voxels``³ float32 .npy files), rendered with the publication preset
at ``--size``². Each configuration gets a fresh cluster whose workers have imported bpy and
probed the build before the clock starts (their start is timed on its own), and a fresh
output folder.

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
    from volplot.frames import time_series

    return time_series({"input": pattern, "size": f"{size}x{size}", "opacity_from": "70%"},
                       out)


def _warm() -> None:
    """What a worker does once, before its first frame: import bpy, probe the build."""
    from volplot.frames.worker import _unshadow_bpy

    _unshadow_bpy()
    from volplot.build_probe import require_grid_volumes

    require_grid_volumes()


def timed(jobs, workers: int, cpus: set) -> tuple[float, float, list]:
    """(seconds to start the warmed cluster, seconds to render, per-frame Cycles seconds)."""
    from volplot.frames import render_frames
    from volplot.frames.runner import local_cluster

    before = os.sched_getaffinity(0)
    os.sched_setaffinity(0, cpus)  # what the workers' shares are dealt from
    try:
        t = time.perf_counter()
        cluster, client = local_cluster(workers)
    finally:
        os.sched_setaffinity(0, before)
    with cluster, client:
        client.run(_warm)
        start = time.perf_counter() - t
        t = time.perf_counter()
        report = render_frames(jobs, scheduler=client, progress=False)
        seconds = time.perf_counter() - t
    assert report.ok and len(report.rendered) == len(jobs), str(report)
    from volplot.provenance import read_sidecar

    threads = {read_sidecar(j.output).render["threads"] for j in jobs}
    wall, cycles = (sum(t[i] for t in report.times.values()) / len(jobs) for i in (0, 1))
    return start, seconds, threads, wall, cycles


def plain(jobs, cpus: list, folder: Path) -> float:
    """Seconds for one plain process per core in ``cpus`` (no Dask, each started cold:
    `volplot render-frames --workers 0`) to render its share of ``jobs``: what the machine
    gives two renders at once, the ceiling of any scheduler."""
    import subprocess
    import sys

    from volplot.frames import write_jobs

    Path(jobs[0].output).parent.mkdir()
    files = [write_jobs(jobs[k::len(cpus)], folder / f"share{k}.json") for k in range(len(cpus))]
    t = time.perf_counter()
    procs = [subprocess.Popen([sys.executable, "-m", "volplot", "render-frames", str(f),
                               "--workers", "0", "--quiet"], stdout=subprocess.DEVNULL,
                              preexec_fn=lambda c=c: os.sched_setaffinity(0, {c}))
             for f, c in zip(files, cpus)]
    if any(p.wait() for p in procs):
        raise SystemExit("a plain render-frames process failed")
    return time.perf_counter() - t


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
        print(f"{'configuration':<38}{'start s':>8}{'render s':>9}{'frames/min':>11}"
              f"{'threads':>8}{'frame s':>8}{'Cycles s':>9}")
        rates = {}
        for k, (name, workers, use) in enumerate(runs):
            out = tmp / f"run{k}" / "f.png"
            out.parent.mkdir()
            start, seconds, threads, wall, cycles = timed(jobs_for(pattern, out, args.size),
                                                          workers, use)
            rates[name] = 60 * args.frames / seconds
            print(f"{name:<38}{start:>8.1f}{seconds:>9.1f}{rates[name]:>11.1f}"
                  f"{','.join(map(str, sorted(threads))):>8}{wall:>8.2f}{cycles:>9.2f}")
        base, two, threaded = (rates[name] for name, _, _ in runs)
        alone, both = (plain(jobs_for(pattern, tmp / f"plain{n}" / "f.png", args.size),
                             cpus[:n], tmp) for n in (1, 2))
        print(f"{'plain processes, no Dask: 1 × 1 core':<38}{'':>8}{alone:>9.1f}"
              f"{60 * args.frames / alone:>11.1f}")
        print(f"{'plain processes, no Dask: 2 × 1 core':<38}{'':>8}{both:>9.1f}"
              f"{60 * args.frames / both:>11.1f}")
        print(f"2 workers / 1 worker on one core: {two / base:.2f}× (the machine gives two "
              f"plain processes {alone / both:.2f}×); 2 workers / 1 worker with Cycles on "
              f"both cores: {two / threaded:.2f}×")


if __name__ == "__main__":
    main()
