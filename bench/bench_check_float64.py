"""Benchmark: a float64 array (numpy's default dtype) plotted and checked, with peak RSS.

The paper's function as an n³ float64 array made plane by plane, ``volplot.plot(a,
empty=True, view="iso", resolution=(512, 512))`` and ``Plot.check()``; prints each step's
seconds and the process's RSS high-water mark after it, and the check's RMSE. The plot
reuses a grid already in volplot's cache (same content), so run ``bench_dtypes.py`` for the
plot's own peak.

    .venv/bin/python bench/bench_check_float64.py --size 1024
"""

from __future__ import annotations

import argparse
import resource
import time
import warnings

from bench_dtypes import paper_array  # the same folder


def _peak_gib() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=int, default=512)
    n = ap.parse_args(argv).size
    a = paper_array(n)
    import volplot

    warnings.simplefilter("ignore")  # float64 rounded to float32: expected
    t = time.perf_counter()
    p = volplot.plot(a, empty=True, view="iso", resolution=(512, 512))
    print(f"{n}³ float64 ({a.nbytes / 2**30:.2f} GiB): plot {time.perf_counter() - t:.1f} s, "
          f"peak {_peak_gib():.2f} GiB", flush=True)
    t = time.perf_counter()
    c = p.check()
    print(f"check at 512²: {time.perf_counter() - t:.1f} s, RMSE {c.rmse:.2e}, peak "
          f"{_peak_gib():.2f} GiB = {_peak_gib() / (a.nbytes / 2**30):.2f}× the array")


if __name__ == "__main__":
    main()
