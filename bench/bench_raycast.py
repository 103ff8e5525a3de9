"""Benchmark volplot's reference caster against VTK's fixed-point CPU and GPU mappers.

Renders the paper's function f = x² + y² + z² − x⁴ − y⁴ − z⁴ on [−1, 1]³ at 128³ and 256³
into 512 × 512 images with one transfer function, step and camera for all three renderers,
alternating runs in one process, and prints seconds per frame, the caster/VTK ratio and how
far the images agree (mean absolute error in 8-bit units of the linear values).

Matching VTK honestly: VTK integrates only the box of the voxel centres, so it gets the array
padded with one zero voxel on each side (then its field and box are exactly volplot's
dilated box with the fall-off); its opacity unit distance is set to the TF's; colours are
given to VTK as the same linear RGB numbers (VTK blends whatever numbers it gets, with no
colour-space conversion), and its 8-bit output is compared with the caster's linear values.

    .venv/bin/python bench/bench_raycast.py [--sizes 128 256] [--repeats 3] [--threads 2]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import volplot
from volplot.camera import Camera
from volplot.caster import Raycaster

STOPS = np.array([0.0, 0.25, 0.45, 0.6, 0.75])  # value
ALPHA = np.array([0.0, 0.0, 0.08, 0.3, 0.9])  # opacity per unit distance
RGB = np.array([[0.05, 0.05, 0.4], [0.05, 0.05, 0.4], [0.1, 0.6, 0.6], [0.9, 0.6, 0.1],
                [1.0, 1.0, 0.9]])  # linear RGB at each stop


class BenchTF:
    """Piecewise-linear colour and opacity (the duck type raycast needs)."""

    unit_distance = None  # the volume's default (VTK's convention)

    def __init__(self, unit_distance):
        self.unit_distance = unit_distance

    def evaluate(self, s):
        s = np.asarray(s, float)
        rgb = np.stack([np.interp(s, STOPS, RGB[:, c]) for c in range(3)], axis=-1)
        return rgb, np.interp(s, STOPS, ALPHA)


def paper_volume(n):
    x = np.linspace(-1, 1, n, dtype=np.float32)
    gx, gy, gz = np.meshgrid(x, x, x, indexing="ij")
    f = (gx**2 + gy**2 + gz**2 - gx**4 - gy**4 - gz**4).astype(np.float32)
    return volplot.Volume.from_array(f, spacing=2.0 / (n - 1), origin=(-1, -1, -1))


def vtk_plotter(vol, tf, cam, step, mapper):
    import pyvista as pv
    import vtk

    sp = vol.spacing[0]
    padded = np.pad(vol.array(), 1)
    grid = pv.ImageData(dimensions=padded.shape, spacing=vol.spacing,
                        origin=tuple(np.asarray(vol.origin) - sp))
    grid.point_data["f"] = padded.ravel(order="F")
    pl = pv.Plotter(off_screen=True, window_size=cam.resolution)
    pl.set_background("black")
    actor = pl.add_volume(grid, scalars="f", mapper=mapper, show_scalar_bar=False)
    ctf = vtk.vtkColorTransferFunction()
    otf = vtk.vtkPiecewiseFunction()
    for s, a, c in zip(STOPS, ALPHA, RGB):
        ctf.AddRGBPoint(float(s), *map(float, c))
        otf.AddPoint(float(s), float(a))
    prop = actor.prop
    prop.SetColor(ctf)
    prop.SetScalarOpacity(otf)
    prop.SetScalarOpacityUnitDistance(tf.unit_distance)
    prop.SetInterpolationTypeToLinear()
    prop.ShadeOff()
    actor.mapper.SetAutoAdjustSampleDistances(False)
    actor.mapper.SetSampleDistance(step)
    vc = pl.camera
    vc.SetPosition(*cam.position)
    vc.SetFocalPoint(*cam.target)
    vc.SetViewUp(*cam.up)
    vc.SetViewAngle(np.degrees(cam.fov_y))
    vc.SetClippingRange(cam.clip_start, cam.clip_end)
    return pl


def vtk_frame(pl):
    t = time.perf_counter()
    pl.render()
    img = pl.screenshot(return_img=True)
    return time.perf_counter() - t, img


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[128, 256])
    ap.add_argument("--resolution", type=int, default=512)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--tile", type=int, default=128)
    args = ap.parse_args(argv)
    try:
        import pyvista  # noqa: F401
    except ImportError:
        pyvista = None
        print("pyvista is not importable: timing the caster only")
    for n in args.sizes:
        vol = paper_volume(n)
        tf = BenchTF(vol.default_unit_distance)
        step = 0.5 * vol.spacing[0]
        cam = Camera.frame(vol.bounds, view="iso", projection="PERSP",
                           resolution=(args.resolution,) * 2)
        t = time.perf_counter()
        caster = Raycaster(vol, tf, step=step)
        setup = time.perf_counter() - t
        plotters = {}
        if pyvista is not None:
            plotters = {m: vtk_plotter(vol, tf, cam, step, m) for m in ("fixed_point", "gpu")}
            for pl in plotters.values():
                vtk_frame(pl)  # first render builds VTK's own tables
        times = {"volplot": [], **{m: [] for m in plotters}}
        images = {}
        for _ in range(args.repeats):
            t = time.perf_counter()
            images["volplot"] = caster.render(cam, threads=args.threads, tile=args.tile)
            times["volplot"].append(time.perf_counter() - t)
            for m, pl in plotters.items():
                dt, images[m] = vtk_frame(pl)
                times[m].append(dt)
        print(f"\n{n}³ → {args.resolution}², step {step:.5f} (½ voxel), threads "
              f"{args.threads}; caster set-up {setup:.3f} s (once per volume and TF)")
        ours = np.clip(images["volplot"][..., :3], 0, 1) * 255
        best = min(times["volplot"])
        print(f"  volplot      {best:8.3f} s/frame")
        for m in plotters:
            vt = min(times[m])
            mae = float(np.abs(ours - images[m][..., :3].astype(float)).mean())
            print(f"  vtk {m:<11}{vt:8.3f} s/frame   ratio caster/VTK {best / vt:6.2f}   "
                  f"image MAE {mae:.2f}/255 (max {np.abs(ours - images[m][..., :3]).max():.0f})")
        for m in plotters:
            plotters[m].close()


if __name__ == "__main__":
    main()
