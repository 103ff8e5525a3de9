"""Cycles render presets against VTK's fixed-point ray caster, and their accuracy.

For the paper's function at each size, renders 512² with the ``check``, ``preview`` and
``publication`` presets (and ``check`` at coarser step rates), times VTK's fixed-point CPU
mapper on the same volume, transfer function and camera in the same run, and reports each
Cycles image's RMSE and PSNR against the reference caster (⅛-voxel steps). Preview renders
at its own 256² and is compared with a 256² reference. The ``check`` rows run twice: on
the full grid (``cull=False``) and on the culled grid that ``plot`` makes by default
(volplot.culling); the one-off cost of writing the culled grid is printed too. Last,
``Plot.check()`` end to end, with the step rate its pilot renders choose
(volplot.check_step), best of 3 like VTK.

    .venv/bin/python bench/bench_render.py [--sizes 128 256] [--resolution 512]
"""

from __future__ import annotations

import argparse
import time

from bench_raycast import paper_tf, paper_volume  # the same folder

from volplot.caster import raycast
from volplot.metrics import compare
from volplot.plotting import plot
from volplot.vtk_peer import VTKPeer


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[128, 256])
    ap.add_argument("--resolution", type=int, default=512)
    ap.add_argument("--publication-samples", type=int, default=None,
                    help="override the publication preset's samples (default: the preset's)")
    args = ap.parse_args(argv)
    res = (args.resolution,) * 2
    for n in args.sizes:
        vol = paper_volume(n)
        tf = paper_tf(vol)
        t = time.perf_counter()
        full = plot(vol, cmap=tf, view="iso", projection="PERSP", resolution=res, empty=True,
                    cull=False)
        full_s = time.perf_counter() - t
        t = time.perf_counter()
        p = plot(vol, cmap=tf, view="iso", projection="PERSP", resolution=res, name="culled")
        cull_s = time.perf_counter() - t
        fine = 0.125 * vol.spacing[0]
        t = time.perf_counter()
        reference = p.reference(step=fine, early_termination=1.0)
        ref_s = time.perf_counter() - t
        peer = VTKPeer(vol, tf, p.camera, step=0.5 * vol.spacing[0])
        vtk_s = min(peer.render()[0] for _ in range(3))
        peer.close()
        print(f"\n{n}³ → {res[0]}²: VTK fixed-point {vtk_s:.3f} s (½-voxel steps); "
              f"reference caster {ref_s:.1f} s (⅛-voxel steps); plot set-up {full_s:.2f} s "
              f"full grid, {cull_s:.2f} s culled")
        print(f"  {'preset':<28}{'seconds':>9}{'× VTK':>8}{'RMSE':>11}{'PSNR dB':>9}")
        checks = [("check", {}), ("check step rate 1", {"step_rate": 1.0}),
                  ("check step rate 2", {"step_rate": 2.0})]
        runs = [(f"{label}, full grid", changes, full) for label, changes in checks] + [
            (f"{label}, culled", changes, p) for label, changes in checks] + [
            ("preview, culled", {}, p),
            ("publication, culled", {"samples": args.publication_samples}, p)]
        for label, changes, which in runs:
            name = label.split()[0].rstrip(",")
            full.object.hide_render = which is not full
            p.object.hide_render = which is not p
            # at the plot's resolution, which preview scales down to its own max_side
            result = min((which.render(name, **changes)
                          for _ in range(1 if name == "publication" else 2)),
                         key=lambda r: r.seconds)
            ref = reference
            if result.rgba.shape[:2] != reference.shape[:2]:
                cam = p.camera.replace(resolution=result.rgba.shape[1::-1])
                ref = raycast(vol, tf.tabulated(), cam, step=fine, early_termination=1.0)
            c = compare(result.rgba, ref, ignore_alpha=True)
            print(f"  {label:<28}{result.seconds:9.2f}{result.seconds / vtk_s:8.1f}"
                  f"{c.rmse:11.2e}{c.psnr:9.1f}")
        full.object.hide_render, p.object.hide_render = True, False
        t = time.perf_counter()
        rate = p.check_step_rate()
        pilots = time.perf_counter() - t
        seconds = []
        for _ in range(3):  # best of 3, as VTK's: the runs least disturbed by other work
            t = time.perf_counter()
            c = p.check()
            seconds.append(time.perf_counter() - t)
        check_s = min(seconds)
        print(f"  Plot.check() end to end (render, reference, compare): step rate {rate:g} "
              f"from the pilots ({pilots:.2f} s), best of 3 {check_s:.2f} s = "
              f"{check_s / vtk_s:.1f}× VTK (runs: {', '.join(f'{s:.2f}' for s in seconds)} "
              f"s), RMSE {c.rmse:.2e}")


if __name__ == "__main__":
    main()
