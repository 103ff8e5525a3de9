"""Benchmark: peak memory of reading each file format into a grid, against the data's size.

For each reader a dataset of ``--mib`` MiB (float32; uint16 for the scaled NIfTI files) is
written, then read with ``volplot.load``, its value range scanned and written as a .vdb,
in a fresh process each; the table gives the peak of Python's and numpy's allocations
(tracemalloc) and the peak resident memory (VmHWM, which includes OpenVDB's grid, built
whole before it is written, and pages of memory-mapped files) above the process's start,
as multiples of the data's size. Lazy readers stay near the slab size (64 MiB by default);
readers that decompress (``.nii.gz``, ``.npz``, TIFF) hold the stored data once.

    .venv/bin/python bench/bench_reader_memory.py --mib 256
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

FORMATS = ("npy", "raw", "nii", "nii scaled", "nii.gz scaled", "mrc", "h5", "zarr", "tif",
           "nrrd", "vti")


def _write(fmt: str, folder: Path, mib: int) -> tuple[Path, dict]:
    n = round((mib * 2**20 / 4 / 4) ** (1 / 3))
    shape = (n, 2 * n, 2 * n)  # [z, y, x]
    a = np.random.default_rng(0).random(shape, dtype=np.float32)
    path = folder / f"data.{fmt.split()[0]}"
    if fmt == "npy":
        np.save(path, a)
        return path, {"order": "zyx"}
    if fmt == "raw":
        a.tofile(path)
        return path, {"shape": shape[::-1], "dtype": "float32", "byte_order": "<",
                      "order": "zyx"}
    if fmt.startswith("nii"):
        import nibabel as nib

        data = (a * 4000).astype(np.uint16) if "scaled" in fmt else a
        img = nib.Nifti1Image(data.transpose(2, 1, 0), np.eye(4))
        if "scaled" in fmt:
            img.header.set_slope_inter(0.5, -10)
        img.to_filename(path)
        return path, {}
    if fmt == "mrc":
        import mrcfile

        with mrcfile.new(path) as m:
            m.set_data(a)
            m.voxel_size = 1.0
        return path, {}
    if fmt == "h5":
        import h5py

        with h5py.File(path, "w") as f:
            f.create_dataset("v", data=a, chunks=(32, 64, 64))
        return path, {}
    if fmt == "zarr":
        import zarr

        z = zarr.open(str(path), mode="w", shape=shape, chunks=(64, 64, 64), dtype="f4")
        z[:] = a
        return path, {}
    if fmt == "tif":
        import tifffile

        tifffile.imwrite(path, a)
        return path, {}
    if fmt == "nrrd":
        import nrrd

        nrrd.write(str(path), a.transpose(2, 1, 0).copy(), index_order="F")
        return path, {}
    import pyvista as pv

    grid = pv.ImageData(dimensions=shape[::-1])
    grid.point_data["v"] = a.ravel()
    grid.save(path.with_suffix(".vti"))
    return path.with_suffix(".vti"), {}


def _status(key: str) -> int:
    """A /proc/self/status size in bytes (VmHWM: this process image's peak resident set;
    ru_maxrss would carry the parent's peak across exec)."""
    with open("/proc/self/status") as f:
        line = next(ln for ln in f if ln.startswith(key + ":"))
    return int(line.split()[1]) * 1024


def _child(path: str, options: dict, out: str) -> dict:
    import tracemalloc

    import volplot

    start = _status("VmRSS")
    tracemalloc.start()
    v = volplot.load(path, **options)
    volplot.write_vdb(out, v)
    peak = tracemalloc.get_traced_memory()[1]
    return {"peak": peak, "rss": _status("VmHWM") - start, "bytes": int(np.prod(v.shape)) * 4}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mib", type=int, default=256)
    ap.add_argument("--formats", nargs="*", default=FORMATS)
    ap.add_argument("--child", nargs=3, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        print("RESULT " + json.dumps(_child(args.child[0], json.loads(args.child[1]),
                                            args.child[2])))
        return
    print(f"{args.mib} MiB of float32 voxels per file\n")
    print("| format | heap peak MiB | × data | RSS peak MiB | × data |")
    print("| --- | ---: | ---: | ---: | ---: |")
    for fmt in args.formats:
        with tempfile.TemporaryDirectory() as folder:
            path, options = _write(fmt, Path(folder), args.mib)
            out = subprocess.run([sys.executable, __file__, "--child", str(path),
                                  json.dumps(options), str(Path(folder) / "out.vdb")],
                                 capture_output=True, text=True, check=True).stdout
        r = json.loads(next(ln for ln in out.splitlines() if ln.startswith("RESULT "))[7:])
        size = r["bytes"]
        print(f"| {fmt} | {r['peak'] / 2**20:.0f} | {r['peak'] / size:.2f} | "
              f"{r['rss'] / 2**20:.0f} | {r['rss'] / size:.2f} |")


if __name__ == "__main__":
    main()
