"""What an anti-aliased figure costs: Cycles' publication renders against a converged one
and against VTK's fixed-point CPU mapper, in one run.

For the paper's function (its Figure 3 threshold TF, ``bench_raycast.paper_tf``) at n³,
renders a converged reference (the publication preset's Blackman–Harris filter at 256
samples), then every lever combination — samples × step rate, culling on (plot's
default) and off, and Cycles' adaptive sampling — and reports for each: seconds, the
ratio to VTK's fixed-point time on the same volume, TF, camera and resolution, and the
8-bit error against the reference (the largest difference in levels and the share of
values more than one level off). The target: within 1/255 of the converged render in at
most 20× VTK's time.

    .venv/bin/python bench/bench_publication.py [--size 128] [--resolution 256]
"""

from __future__ import annotations

import argparse
import itertools

import numpy as np
from bench_raycast import paper_tf, paper_volume  # the same folder

from volplot.colorspace import linear_to_srgb
from volplot.plotting import plot
from volplot.vtk_peer import VTKPeer


def srgb8(rgba) -> np.ndarray:
    return np.round(np.clip(linear_to_srgb(np.clip(rgba[..., :3], 0, 1)), 0, 1) * 255)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=int, default=128)
    ap.add_argument("--resolution", type=int, default=256)
    ap.add_argument("--samples", type=int, nargs="+", default=[4, 8, 16, 32, 64])
    ap.add_argument("--step-rates", type=float, nargs="+", default=[1.0, 2.0])
    ap.add_argument("--reference-samples", type=int, default=256,
                    help="samples of the filtered reference (0: only the 8×8-centre one)")
    ap.add_argument("--adaptive", type=float, nargs="*", default=[],
                    help="adaptive-sampling noise thresholds to try, at the largest --samples")
    ap.add_argument("--supersample", type=int, nargs="*", default=[2, 3, 4],
                    help="k×k pixel centres per pixel, filtered in numpy (1 sample each)")
    args = ap.parse_args(argv)
    res = (args.resolution,) * 2
    vol = paper_volume(args.size)
    tf = paper_tf(vol)
    plots = {cull: plot(vol, cmap=tf, view="iso", projection="PERSP", resolution=res,
                        empty=True, cull=cull) for cull in (True, False)}
    peer = VTKPeer(vol, tf, plots[True].camera, step=0.5 * min(vol.spacing))
    vtk = min(peer.render()[0] for _ in range(3))
    peer.close()
    grid = plots[True].render("publication", samples=64, supersample=8, step_rate=1.0)
    refs = [srgb8(grid.rgba)]
    heading = f"8×8 pixel centres ({grid.seconds:.1f} s)"
    if args.reference_samples:  # 0: the grid reference only (large scenes)
        stochastic = plots[True].render("publication", samples=args.reference_samples,
                                        supersample=1, step_rate=1.0)
        refs.insert(0, srgb8(stochastic.rgba))
        heading = (f"{args.reference_samples} filtered samples ({stochastic.seconds:.1f} s) "
                   f"and {heading}, which differ by "
                   f"{np.abs(refs[1] - refs[0]).max():.0f} levels at most")
    print(f"paper's function {args.size}³ → {args.resolution}², VTK fixed-point {vtk:.3f} s; "
          f"references: {heading}")
    columns = " | ".join(["max levels | > 1 level"] * len(refs))
    print(f"| culling | samples | step rate | s | × VTK | {columns} |")
    print("| --- " * (5 + 2 * len(refs)) + "|")
    for cull, samples, rate in itertools.product((True, False), args.samples,
                                                 args.step_rates):
        result = plots[cull].render("publication", samples=samples, step_rate=rate,
                                    supersample=1)
        _row(f"{'on' if cull else 'off'} | {samples} | {rate:g}", result, refs, vtk)
    for threshold in args.adaptive:
        result = plots[True].render("publication", samples=max(args.samples), supersample=1,
                                    adaptive_threshold=threshold)
        _row(f"on | ≤ {max(args.samples)}, adaptive {threshold:g} | 1", result, refs, vtk)
    for k, rate in itertools.product(args.supersample, args.step_rates):
        result = plots[True].render("publication", samples=k * k, supersample=k,
                                    step_rate=rate)
        _row(f"on | {k}×{k} centres | {rate:g}", result, refs, vtk)


def _row(what: str, result, refs, vtk: float) -> None:
    cells = []
    for ref in refs:
        diff = np.abs(srgb8(result.rgba) - ref)
        cells.append(f"{diff.max():.0f} | {100 * np.mean(diff > 1):.3f} %")
    print(f"| {what} | {result.seconds:.2f} | {result.seconds / vtk:.0f} | "
          f"{' | '.join(cells)} |", flush=True)


if __name__ == "__main__":
    main()
