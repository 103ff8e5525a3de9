"""Benchmark: what one edit in the transfer-function panel costs (the material rebuilt
from the panel's settings, volplot.retune.retune, as every property change does) against
the plot() that made the volume, in the same process, on n³ grids.

Also times the panel's histogram picture (volplot.histogram_image.draw) and the data
summary computed once at import (volplot.data_summary.summarize).

    .venv/bin/python bench/bench_ui_edit.py --sizes 64 128 256
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from timing import best

import volplot
from volplot import data_summary, histogram_image, retune, tf_settings


def _row(n: int, repeat: int) -> str:
    x = np.linspace(-1, 1, n, dtype=np.float32)
    a = np.exp(-4 * (x[:, None, None] ** 2 + x[None, :, None] ** 2 + x[None, None, :] ** 2))
    vol = volplot.Volume.from_array(a)
    t0 = time.perf_counter()
    p = volplot.plot(vol, resolution=(64, 64), empty=True)
    plot_s = time.perf_counter() - t0
    summary = data_summary.summarize(vol)
    summary_s = best(lambda: data_summary.summarize(vol), repeat)
    p.object[retune.SUMMARY_KEY] = data_summary.dumps(summary)
    settings = tf_settings.for_plot(p.tf, p.unit_distance, "viridis")
    cmaps = iter(["magma", "viridis"] * (repeat + 1))

    def edit():
        settings.cmap = next(cmaps)
        retune.retune(p.object, tf_settings.build(settings, summary))

    edit()  # the first edit reads the grid file once (kept in memory afterwards)
    edit_s = best(edit, repeat)
    tf = tf_settings.build(settings, summary)
    hist_ms = 1e3 * best(lambda: histogram_image.draw(summary, tf, (240, 200)), repeat)
    return (f"{n:>5} {plot_s:>8.3f} {edit_s:>8.3f} {edit_s / plot_s:>9.2f} "
            f"{summary_s:>9.3f} {hist_ms:>12.1f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[64, 128, 256])
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    print(f"{'n':>5} {'plot s':>8} {'edit s':>8} {'edit/plot':>9} {'summary s':>9} "
          f"{'histogram ms':>12}")
    for n in args.sizes:
        print(_row(n, args.repeat))


if __name__ == "__main__":
    main()
