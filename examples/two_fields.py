"""Two quantities in one plot: opacity from a gas density, colour from its temperature,
with the density's boundaries picked out by a gradient-magnitude ramp (a 2-D transfer
function), checked against the reference caster.

    .venv/bin/python examples/two_fields.py [--out out/two_fields.png] [--quick]
    blender -b --python examples/two_fields.py -- [--out out/two_fields.png] [--quick]

(the second line inside Blender with the extension installed)
"""

import argparse
import sys

import numpy as np

import volplot


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="out/two_fields.png")
    ap.add_argument("--quick", action="store_true", help="small and fast (for tests)")
    # inside Blender (blender -b --python this.py -- --quick) the script's own arguments
    # follow '--'
    args = ap.parse_args(sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else None)
    n, size = (32, 64) if args.quick else (128, 512)
    bounds = ((-1, 1),) * 3
    density = volplot.Volume.from_expression(
        "exp(-((x*x + y*y)/0.15 + z*z/0.01)) + exp(-((x - 0.55)**2 + (y - 0.3)**2 + z*z)/0.02)",
        bounds, (n, n, n), units="kpc")
    axis = np.linspace(-1, 1, n)
    r2 = axis[:, None, None] ** 2 + axis[None, :, None] ** 2  # hot centre, cool outskirts
    temperature = np.broadcast_to(1e4 * (1 + 3 * np.exp(-r2 / 0.1)), (n, n, n))
    volume = density.with_field("temperature", temperature.astype(np.float32))
    tf = volplot.TransferFunction.from_colormap(
        "coolwarm", vmin=0.0, vmax=0.8, opacity=("linear", {"high": 0.9}), unit_distance=0.08,
        color_field="temperature", color_range=(1e4, 4e4),
        gradient_ramp=([0.0, 2.0, 8.0], [0.3, 0.7, 1.0]))
    p = volplot.plot(volume, cmap=tf, view=(1.0, 0.35, 0.8), projection="PERSP",
                     resolution=(size, size), empty=True)
    p.render("publication", path=args.out)  # 2×2 pixel centres per pixel, no filter noise
    print(f"wrote {args.out}")
    print(p.check())


if __name__ == "__main__":
    main()
