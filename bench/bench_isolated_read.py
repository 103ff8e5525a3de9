"""Benchmark: what reading a .vdb in a child process costs (readers.isolated), against
reading it in-process, on n³ grids of random values; best of 3.

    .venv/bin/python bench/bench_isolated_read.py --sizes 64 256 400
"""

from __future__ import annotations

import argparse
import os
import tempfile
from pathlib import Path

import numpy as np
from timing import best

import volplot
from volplot.readers import isolated


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[64, 256])
    args = ap.parse_args()
    print("| n | MiB | in-process s | child process s | child / in-process |")
    print("| --: | --: | --: | --: | --: |")
    for n in args.sizes:
        with tempfile.TemporaryDirectory() as folder:
            path = Path(folder) / "g.vdb"
            a = np.random.default_rng(0).random((n, n, n), dtype=np.float32)
            volplot.write_vdb(path, volplot.Volume.from_array(a))
            del a
            child = best(lambda path=path: volplot.load(path))
            os.environ[isolated.CHILD] = "1"
            try:
                inline = best(lambda path=path: volplot.load(path))
            finally:
                del os.environ[isolated.CHILD]
        print(f"| {n} | {n**3 * 4 / 2**20:.0f} | {inline:.3f} | {child:.3f} | "
              f"{child / inline:.2f} |")


if __name__ == "__main__":
    main()
