"""Benchmark: peak memory of plotting an in-memory array of each dtype, over the array.

Each case runs in a fresh process: an n³ array of the paper's function is made slab by slab
in its own dtype (so that making it leaves no high-water mark), then
``volplot.plot(a, empty=True, resolution=(64, 64))`` (or, with ``--volume-only``,
``Volume.from_array(a)``). Prints the kernel's RSS high-water mark and its ratio to the
array's bytes: float32 is the grid's own dtype; float64, int16 and uint8 are read through
``volume.Converted`` a slab at a time.

    .venv/bin/python bench/bench_dtypes.py --sizes 512 --dtypes float64 int16 float32
    .venv/bin/python bench/bench_dtypes.py --sizes 1024 --dtypes float64
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys


def paper_array(n: int, dtype: str = "float64"):
    """The paper's function at n³ points of [−1, 1]³ in ``dtype`` (× 100 for integers),
    made one plane at a time, so that making it leaves no high-water mark above it."""
    import numpy as np

    x = np.linspace(-1, 1, n)
    a = np.empty((n, n, n), np.dtype(dtype))
    scale = 1.0 if a.dtype.kind == "f" else 100.0
    for i in range(n):
        a[i] = scale * (x[i] ** 2 + x[:, None] ** 2 + x[None, :] ** 2
                        - x[i] ** 4 - x[:, None] ** 4 - x[None, :] ** 4)
    return a


def _child(n: int, dtype: str, volume_only: bool) -> dict:
    import resource
    import time
    import warnings

    a = paper_array(n, dtype)
    import volplot

    t = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # float64 rounding: expected here
        if volume_only:
            volplot.Volume.from_array(a)
        else:
            volplot.plot(a, empty=True, resolution=(64, 64))
    return {"seconds": time.perf_counter() - t, "array": a.nbytes,
            "peak": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024}


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[256, 512])
    ap.add_argument("--dtypes", nargs="+", default=["float64", "int16", "float32"])
    ap.add_argument("--volume-only", action="store_true", help="Volume.from_array, no plot")
    ap.add_argument("--child", nargs=2, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        print(json.dumps(_child(int(args.child[0]), args.child[1], args.volume_only)))
        return
    what = "Volume.from_array" if args.volume_only else "plot"
    print(f"{'size':>6} {'dtype':>8} {'array GiB':>10} {'peak GiB':>9} {'× array':>8} "
          f"{what + ' s':>10}")
    for n in args.sizes:
        for dtype in args.dtypes:
            cmd = [sys.executable, __file__, "--child", str(n), dtype]
            out = subprocess.run(cmd + (["--volume-only"] if args.volume_only else []),
                                 capture_output=True, text=True)
            if out.returncode:
                print(f"{n:>5}³ {dtype:>8} failed: {out.stderr.strip().splitlines()[-1]}")
                continue
            r = json.loads(out.stdout.strip().splitlines()[-1])
            print(f"{n:>5}³ {dtype:>8} {r['array'] / 2**30:10.2f} {r['peak'] / 2**30:9.2f} "
                  f"{r['peak'] / r['array']:8.2f} {r['seconds']:10.1f}")


if __name__ == "__main__":
    main()
