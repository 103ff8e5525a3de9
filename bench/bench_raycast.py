"""Benchmark volplot's reference caster against VTK's fixed-point CPU and GPU mappers.

Renders the paper's function f = x² + y² + z² − x⁴ − y⁴ − z⁴ on [−1, 1]³ at 128³ and 256³
into 512 × 512 images with one transfer function, step, camera and early ray termination
(VTK's, at opacity 1 − 255/32767) for all three renderers, alternating runs in one process,
and prints seconds per frame, the caster/VTK ratio and how far the images agree (mean
absolute error in 8-bit units of the linear values). For each ``--workers`` count the
fixed-point mapper gets as many threads (``SetNumberOfThreads``; it takes every core
otherwise); the GPU mapper (Mesa's software OpenGL here) is shown as it comes.

VTK is set up by ``volplot.vtk_peer`` (same padded field, unit distance, linear colours,
camera and sample distance); its 8-bit output is compared with the caster's linear values.

    .venv/bin/python bench/bench_raycast.py [--sizes 128 256] [--repeats 11] [--workers 1 2]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import volplot
from volplot.camera import Camera
from volplot.caster import Raycaster
from volplot.transfer import TransferFunction
from volplot.vtk_peer import VTKPeer

#: VTK's fixed-point mapper stops a ray when its remaining opacity drops below 0xff in
#: 15-bit fixed point (VTKKWRCHelper_CompositeColorAndCheckEarlyTermination).
VTK_TERMINATION = 1 - 0xFF / 0x7FFF


def paper_volume(n):
    """The paper's function on [−1, 1]³ sampled at n³ points."""
    return volplot.Volume.from_expression("x**2 + y**2 + z**2 - x**4 - y**4 - z**4",
                                          ((-1, 1),) * 3, (n, n, n))


def paper_tf(volume):
    """The paper's Figure 3 opacity (transparent below 180/255) with viridis colours."""
    return TransferFunction.from_colormap(
        "viridis", vmin=0, vmax=volume.value_range[1], unit_distance=volume.default_unit_distance,
        opacity=("threshold", {"at": 180 / 255, "ramp": True}))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[128, 256])
    ap.add_argument("--resolution", type=int, default=512)
    ap.add_argument("--repeats", type=int, default=11)
    ap.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--tile", type=int, default=128)
    args = ap.parse_args(argv)
    for n in args.sizes:
        for workers in args.workers:
            _bench(n, workers, args)


def _bench(n, workers, args):
    vol = paper_volume(n)
    tf = paper_tf(vol)
    step = 0.5 * vol.spacing[0]
    cam = Camera.frame(vol.bounds, view="iso", projection="PERSP",
                       resolution=(args.resolution,) * 2)
    t = time.perf_counter()
    caster = Raycaster(vol, tf, step=step)
    setup = time.perf_counter() - t
    plotters = {m: VTKPeer(vol, tf, cam, step, m, threads=workers if m == "fixed_point"
                           else None) for m in ("fixed_point", "gpu")}
    times = {"volplot": [], **{m: [] for m in plotters}}
    images = {}
    for _ in range(args.repeats):
        t = time.perf_counter()
        images["volplot"] = caster.render(cam, workers=workers, tile=args.tile,
                                          early_termination=VTK_TERMINATION)
        times["volplot"].append(time.perf_counter() - t)
        for m, pl in plotters.items():
            dt, images[m] = pl.render()
            times[m].append(dt)
    print(f"\n{n}³ → {args.resolution}², step {step:.5f} (½ voxel), {workers} worker(s) "
          f"and fixed-point threads; caster set-up {setup:.3f} s (once per volume and TF)")
    ours = np.clip(images["volplot"][..., :3], 0, 1) * 255
    best = min(times["volplot"])
    print(f"  volplot      {best:8.3f} s/frame (first frame, which forks the workers: "
          f"{times['volplot'][0]:.3f} s)")
    for m in plotters:
        vt = min(times[m])
        mae = float(np.abs(ours - images[m][..., :3].astype(float)).mean())
        print(f"  vtk {m:<11}{vt:8.3f} s/frame   ratio caster/VTK {best / vt:6.2f}   "
              f"image MAE {mae:.2f}/255 (max {np.abs(ours - images[m][..., :3]).max():.0f})")
    for m in plotters:
        plotters[m].close()

if __name__ == "__main__":
    main()
