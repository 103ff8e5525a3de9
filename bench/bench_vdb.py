"""Array → .vdb throughput and memory: volplot against bare openvdb calls, same arrays.

    .venv/bin/python bench/bench_vdb.py [--sizes 128 256 512] [--memmap-gib 4]

Bare openvdb is copyFromArray + prune + write of the same float32 array; volplot is
``Volume.from_array(a).write_vdb(path)`` (NaN/range scan, metadata, atomic write). Times
come from one process per size that alternates the two on the same array ``--repeat``
times, bare first in even runs and volplot first in odd ones. The overhead is given two
ways: the median of the paired ratios (each volplot run against the bare run next to it),
and the ratio of the best times (timeit's estimator: the runs least disturbed by the
machine's other tenants). Memory comes from a fresh process per case, so its peak belongs
to that case alone: the process's heap (RssAnon, sampled), which excludes the page cache a
memmap reads through. The chunked case writes a float32 .npy memmap larger than the slab
size.
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np


def paper_function(n: int) -> np.ndarray:
    """The reference paper's f on [−1, 1]³, zero below the 180/255 threshold (sparse)."""
    import volplot

    v = volplot.Volume.from_expression("x**2 + y**2 + z**2 - x**4 - y**4 - z**4",
                                       ((-1, 1),) * 3, (n, n, n))
    a = v.data
    a[a < 0.75 * 180 / 255] = 0
    return a


class PeakAnon:
    """Peak anonymous (heap) memory while the block runs, sampled from /proc every 2 ms.
    File-backed memmap pages are page cache, not the process's own memory, so RSS (which
    counts them) would overstate what a memmap write needs."""

    def __enter__(self):
        import threading

        self.start = self.peak = _anon_mib()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._poll, daemon=True)
        self._thread.start()
        return self

    def _poll(self):
        while not self._stop.wait(0.002):
            self.peak = max(self.peak, _anon_mib())

    def __exit__(self, *exc):
        self._stop.set()
        self._thread.join()
        self.peak = max(self.peak, _anon_mib())


def _anon_mib() -> float:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("RssAnon:"):
                return int(line.split()[1]) / 1024
    return 0.0


def write(kind: str, a, path: Path) -> float:
    """Seconds to write ``a`` to ``path`` the bare openvdb way or the volplot way."""
    import volplot
    from volplot.vdb import openvdb_module

    vdb = openvdb_module()
    t0 = time.perf_counter()
    if kind == "bare":
        g = vdb.FloatGrid()
        g.copyFromArray(a)
        g.prune()
        g.name = "density"
        vdb.write(str(path), grids=[g])
        del g  # freeing the tree is timed on both sides (write_vdb frees its grids inside)
    else:
        volplot.Volume.from_array(a).write_vdb(path)
    return time.perf_counter() - t0


def timing(n: int, folder: str, repeat: int) -> dict:
    """Alternate bare and volplot writes of one array in this process; also time volplot's
    own steps (the value scan of ``from_array``, grids, file) next to the bare calls."""
    import volplot
    from volplot.vdb import openvdb_module, to_grids

    vdb = openvdb_module()
    a = paper_function(n)
    times = {"bare": [], "volplot": [], "scan": [], "grids": [], "bare_copy": []}
    for r in range(repeat):
        order = ("bare", "volplot") if r % 2 == 0 else ("volplot", "bare")  # no order bias
        for kind in order:  # a new file each time: overwriting a file on ext4
            path = Path(folder) / f"t-{kind}-{n}-{r}.vdb"  # costs a flush (auto_da_alloc)
            times[kind].append(write(kind, a, path))
            path.unlink()
        t0 = time.perf_counter()
        g = vdb.FloatGrid()
        g.copyFromArray(a)
        g.prune()
        t1 = time.perf_counter()
        v = volplot.Volume.from_array(a)
        t2 = time.perf_counter()
        to_grids(v)
        t3 = time.perf_counter()
        times["bare_copy"].append(t1 - t0)
        times["scan"].append(t2 - t1)
        times["grids"].append(t3 - t2)
    return times


def case(kind: str, n: int, folder: str) -> dict:
    """Run one case in this process and return seconds and peak memory."""
    path = Path(folder) / f"{kind}-{n}.vdb"
    if kind == "memmap":
        a = np.load(Path(folder) / f"mm-{n}.npy", mmap_mode="r")
    else:
        a = paper_function(n)
    with PeakAnon() as mem:
        seconds = write("bare" if kind == "bare" else "volplot", a, path)
    return {"kind": kind, "n": n, "seconds": seconds, "array_mib": a.nbytes / 2**20,
            "peak_anon_mib": mem.peak, "anon_growth_mib": mem.peak - mem.start,
            "peak_rss_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
            "file_mib": path.stat().st_size / 2**20}


def run(kind: str, n: int, folder: str, repeat: int = 1) -> dict:
    out = subprocess.run([sys.executable, __file__, "--case", kind, str(n), folder,
                          "--repeat", str(repeat)],
                         check=True, capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--sizes", type=int, nargs="+", default=[128, 256, 512])
    p.add_argument("--repeat", type=int, default=15,
                   help="alternating timing runs per size (at least 2**28 voxels' worth)")
    p.add_argument("--memmap-n", type=int, default=1024,
                   help="edge of the float32 memmap case (1024 → 4 GiB)")
    p.add_argument("--case", nargs=3, help=argparse.SUPPRESS)
    args = p.parse_args()
    if args.case:
        kind, n, folder = args.case
        out = timing(int(n), folder, args.repeat) if kind == "timing" else case(kind, int(n),
                                                                                 folder)
        print(json.dumps(out))
        return
    with tempfile.TemporaryDirectory(dir=".") as folder:
        print(f"{'n':>5} {'bare s':>8} {'volplot s':>10} {'best':>6} {'median':>7} {'(range)':>16} "
              f"{'array MiB':>10} {'bare mem+':>10} {'volplot mem+':>13} {'mem+/array':>11}")
        steps = []
        for n in args.sizes:
            # small grids write in milliseconds: more pairs, about 2**28 voxels per size
            t = run("timing", n, folder, max(args.repeat, 2**28 // n**3))
            ratios = np.array(t["volplot"]) / np.array(t["bare"]) - 1
            mem = {kind: run(kind, n, folder) for kind in ("bare", "volplot")}
            vr, br = (mem[k]["anon_growth_mib"] for k in ("volplot", "bare"))
            arr = mem["volplot"]["array_mib"]
            spread = f"{100 * ratios.min():+.0f}…{100 * ratios.max():+.0f} %"
            best = min(t["volplot"]) / min(t["bare"]) - 1
            print(f"{n:>5} {min(t['bare']):8.3f} {min(t['volplot']):10.3f} "
                  f"{100 * best:5.1f}% {100 * np.median(ratios):6.1f}% {spread:>16} {arr:10.1f} "
                  f"{br:10.1f} {vr:13.1f} {vr / arr:11.2f}")
            med = {k: float(np.median(v)) for k, v in t.items()}
            steps.append(f"{n:>5} {1e3 * med['scan']:9.1f} {1e3 * med['grids']:10.1f} "
                         f"{1e3 * med['bare_copy']:10.1f} "
                         f"{100 * med['scan'] / med['bare']:13.1f}%")
        print(f"\nvolplot's own steps (medians, ms; the scan is the NaN/Inf check and range):\n"
              f"{'n':>5} {'scan':>9} {'to_grids':>10} {'bare copy':>10} "
              f"{'scan / bare':>14}")
        print("\n".join(steps))
        n = args.memmap_n
        mm = np.lib.format.open_memmap(Path(folder) / f"mm-{n}.npy", "w+", np.float32,
                                       (n, n, n))
        for i0 in range(0, n, 64):  # a sparse shell pattern, written slab by slab
            x = np.linspace(-1, 1, n, dtype=np.float32)
            r = np.sqrt(x[i0:i0 + 64, None, None] ** 2 + x[None, :, None] ** 2
                        + x[None, None, :] ** 2)
            mm[i0:i0 + 64] = np.where(np.abs(r - 0.7) < 0.05, 1 - r, 0)
        mm.flush()
        del mm
        r = run("memmap", n, folder)
        print(f"memmap {n}³ float32 ({r['array_mib'] / 1024:.2f} GiB): {r['seconds']:.1f} s, "
              f"peak heap {r['peak_anon_mib']:.0f} MiB (+{r['anon_growth_mib']:.0f} MiB while "
              f"writing; RSS incl. page cache {r['peak_rss_mib']:.0f} MiB), "
              f"file {r['file_mib']:.0f} MiB")


if __name__ == "__main__":
    main()
