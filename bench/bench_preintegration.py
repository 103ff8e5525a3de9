"""Pre-integration (Engel et al. 2001) against plain sampling: error against a fine image
as the step grows, and seconds per frame.

    .venv/bin/python bench/bench_preintegration.py [--size 96] [--resolution 256]

The scene is the paper's function with a narrow opacity peak (a tent 2 % of the range wide
around f = 0.5: nearly an isosurface, the high-frequency transfer function pre-integration
is for); the reference is plain sampling at ⅛ voxel.
"""

from __future__ import annotations

import argparse
import time

from bench_raycast import paper_volume  # the same folder

from volplot.camera import Camera
from volplot.caster import Raycaster
from volplot.metrics import compare
from volplot.transfer import TransferFunction


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=int, default=96)
    ap.add_argument("--resolution", type=int, default=256)
    args = ap.parse_args(argv)
    vol = paper_volume(args.size)
    top = vol.value_range[1]
    tf = TransferFunction.from_colormap(
        "viridis", vmin=0, vmax=top, unit_distance=vol.default_unit_distance,
        opacity=("tent", {"centers": 0.5 / top, "widths": 0.02, "peaks": 0.8}))
    h = vol.spacing[0]
    cam = Camera.frame(vol.bounds, view="iso", projection="PERSP",
                       resolution=(args.resolution,) * 2)
    fine = Raycaster(vol, tf, step=h / 8).render(cam, early_termination=1.0)
    print(f"{args.size}³ → {args.resolution}², reference: plain sampling at ⅛ voxel")
    print(f"  {'step (voxels)':>13} {'plain RMSE':>11} {'s':>6} {'pre-int RMSE':>13} {'s':>6}")
    for steps in (0.5, 1.0, 2.0, 4.0):
        row = []
        for pre in (False, True):
            caster = Raycaster(vol, tf, step=steps * h, preintegrated=pre)
            t = time.perf_counter()
            img = caster.render(cam, early_termination=1.0)
            row += [compare(img, fine, ignore_alpha=True).rmse, time.perf_counter() - t]
        print(f"  {steps:13.1f} {row[0]:11.2e} {row[1]:6.2f} {row[2]:13.2e} {row[3]:6.2f}")


if __name__ == "__main__":
    main()
