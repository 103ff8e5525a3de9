"""Benchmark: sampling the paper's function on n³ grids, five ways.

(a) naive: a float32 ``np.meshgrid(..., indexing="ij")`` and the expression with ``**``;
(b) numpy on broadcast axes (``x[:, None, None]``, ...: a sparse grid, no meshgrid);
(c) numexpr 2.10 on the same broadcast axes (its own threads, as many as cores);
(d) ``evaluate_on_grid(compile_expression(text))``: the whitelist compiler, in slabs, threaded;
(e) ``evaluate_on_grid`` with the same expression written as a Python lambda.

Prints seconds (best of ``--repeat``; the naive way runs once), each way's time over (d)'s,
the peak memory beyond the result (tracemalloc, in a separate run) and the largest
difference from naive. ``--slabs`` also times (d) at several slab sizes.

    python bench/bench_expression.py --sizes 128 256 512
"""

from __future__ import annotations

import argparse
import os
import time
import tracemalloc

import numexpr
import numpy as np

from volplot.expression import compile_expression
from volplot.gridfunc import DEFAULT_SLAB_BYTES, evaluate_on_grid, grid_axes

TEXT = "x**2 + y**2 + z**2 - x**4 - y**4 - z**4"
BOUNDS = ((-1.5, 1.5),) * 3
MIB = 1 << 20


def _broadcast_axes(n: int):
    ax = [a.astype(np.float32) for a in grid_axes(BOUNDS, (n, n, n))]
    return ax[0][:, None, None], ax[1][None, :, None], ax[2][None, None, :]


def naive(n: int) -> np.ndarray:
    x, y, z = np.meshgrid(*grid_axes(BOUNDS, (n, n, n)), indexing="ij")
    return x**2 + y**2 + z**2 - x**4 - y**4 - z**4


def broadcast(n: int) -> np.ndarray:
    x, y, z = _broadcast_axes(n)
    return x**2 + y**2 + z**2 - x**4 - y**4 - z**4


def with_numexpr(n: int) -> np.ndarray:
    x, y, z = _broadcast_axes(n)
    return numexpr.evaluate(TEXT, local_dict={"x": x, "y": y, "z": z})


def compiled(n: int, slab_bytes: int = DEFAULT_SLAB_BYTES) -> np.ndarray:
    return evaluate_on_grid(compile_expression(TEXT), BOUNDS, (n, n, n), slab_bytes=slab_bytes)


def with_lambda(n: int) -> np.ndarray:
    return evaluate_on_grid(lambda x, y, z: x**2 + y**2 + z**2 - x**4 - y**4 - z**4,
                            BOUNDS, (n, n, n))


def best_time(run, n: int, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        run(n)
        times.append(time.perf_counter() - start)
    return min(times)


def traced(run, n: int) -> tuple[np.ndarray, float, float]:
    """(result, seconds, peak MiB allocated beyond the result) of one traced run."""
    tracemalloc.start()
    try:
        start = time.perf_counter()
        result = run(n)
        seconds = time.perf_counter() - start
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    return result, seconds, (peak - result.nbytes) / MIB


WAYS = {"broadcast": broadcast, "numexpr": with_numexpr, "compiled": compiled,
        "lambda": with_lambda}
HEADER = ("grid", "naive s", *(f"{w} s" for w in WAYS), "naive/compiled",
          *(f"{w}/compiled" for w in ("broadcast", "numexpr", "lambda")),
          *(f"{w} MiB" for w in ("naive", *WAYS)), "max |diff|")


def row(cells) -> str:
    return "  ".join(f"{c:>{max(len(h), 8)}}" for c, h in zip(cells, HEADER, strict=True))


def bench_size(n: int, repeat: int) -> str:
    reference, t_naive, m_naive = traced(naive, n)
    seconds, memory, error = {}, [f"{m_naive:.0f}"], 0.0
    for name, run in WAYS.items():
        result, _, extra = traced(run, n)
        seconds[name] = best_time(run, n, repeat)
        memory.append(f"{extra:.0f}")
        error = max(error, float(np.max(np.abs(result - reference))))
        del result
    c = seconds["compiled"]
    return row([f"{n}^3", f"{t_naive:.3f}", *(f"{t:.3f}" for t in seconds.values()),
                f"{t_naive / c:.0f}x", *(f"{seconds[w] / c:.1f}x" for w in
                                         ("broadcast", "numexpr", "lambda")),
                *memory, f"{error:.1e}"])


def bench_slabs(n: int, repeat: int) -> None:
    print(f"\ncompiled expression at {n}^3 by slab size (DEFAULT_SLAB_BYTES = "
          f"{DEFAULT_SLAB_BYTES // 1024} KiB)")
    for kib in (256, 1024, 2048, 4096, 8192, 16384, 65536):
        seconds = best_time(lambda m, b=kib * 1024: compiled(m, b), n, repeat)
        print(f"  {kib:>6} KiB  {seconds:8.3f} s")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[128, 256, 512])
    parser.add_argument("--repeat", type=int, default=3, help="runs of (b)–(e), best kept")
    parser.add_argument("--slabs", action="store_true", help="also sweep slab sizes")
    args = parser.parse_args(argv)
    print(f"f = {TEXT} on {BOUNDS[0]}^3, float32, {os.cpu_count()} cores, numpy {np.__version__}")
    print(f"numexpr {numexpr.__version__} with {numexpr.nthreads} threads; seconds (best of "
          "--repeat; naive once), times over compiled, peak MiB beyond the result, max "
          "|difference| from naive")
    print(row(HEADER))
    for n in args.sizes:
        print(bench_size(n, args.repeat), flush=True)
    if args.slabs:
        bench_slabs(max(args.sizes), args.repeat)


if __name__ == "__main__":
    main()
