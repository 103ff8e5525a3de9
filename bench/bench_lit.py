"""Benchmark: what denoising buys a lit figure.

The isosurface panel of examples/paper_figure1.py (the paper's function on 96³, an opaque
skin lit by a sun, 2 volume bounces, step rate 2) rendered at ``--size``² in one process:
``--samples`` plain and denoised (OpenImageDenoise, as lit plots render by default). For
each render prints its seconds and its grain: the spread of each pixel's difference from
its four neighbours' mean inside the surface, against the plain render of the most samples
(the baseline).

    .venv/bin/python bench/bench_lit.py [--size 400] [--samples 8 32 128]
"""

from __future__ import annotations

import argparse
import runpy
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def grain(rgba: np.ndarray) -> float:
    """Pixel-to-pixel noise where the surface covers the pixel and its neighbours."""
    img = rgba[..., :3].mean(axis=2)
    cover = rgba[..., 3] > 0.99
    core = img[1:-1, 1:-1]
    around = (img[:-2, 1:-1] + img[2:, 1:-1] + img[1:-1, :-2] + img[1:-1, 2:]) / 4
    inside = cover[1:-1, 1:-1] & cover[:-2, 1:-1] & cover[2:, 1:-1] & cover[1:-1, :-2] \
        & cover[1:-1, 2:]
    return float(np.std((core - around)[inside]))


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=int, default=400)
    ap.add_argument("--samples", type=int, nargs="+", default=[8, 32, 128])
    args = ap.parse_args(argv)
    import volplot

    example = runpy.run_path(str(ROOT / "examples" / "paper_figure1.py"), run_name="bench")
    volume = volplot.Volume.from_expression(example["FUNCTION"], example["BOUNDS"], (96,) * 3)
    iso = example["isosurface"](volume, args.size)
    rows = []
    for denoise in (False, True):
        for samples in args.samples:
            r = iso.render("publication", samples=samples, background="transparent",
                           volume_bounces=2, step_rate=2.0, denoise=denoise)
            rows.append((samples, denoise, r.seconds, grain(r.rgba)))
    base = next(g for s, d, _, g in rows if s == max(args.samples) and not d)
    print(f"isosurface {args.size}², paper's function 96³; grain baseline: "
          f"{max(args.samples)} plain samples ({base:.2e})")
    print(f"  {'samples':>8} {'denoised':>9} {'seconds':>8} {'grain':>9} {'× baseline':>11}")
    for samples, denoise, seconds, g in rows:
        print(f"  {samples:8d} {str(denoise):>9} {seconds:8.1f} {g:9.2e} {g / base:11.2f}")


if __name__ == "__main__":
    main()
