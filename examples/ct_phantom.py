"""A CT-style figure: a synthetic chest phantom in Hounsfield units, the table clipped
away, bone white and tissue red as in the reference paper's step-by-step example, and the
render checked against the reference caster.

    .venv/bin/python examples/ct_phantom.py [--out out/ct_phantom.png] [--quick]
    blender -b --python examples/ct_phantom.py -- [--out out/ct_phantom.png] [--quick]

(the second line inside Blender with the extension installed)
"""

import argparse
import sys

import numpy as np

import volplot
from volplot.presets import ct_chest


def phantom(n: int) -> volplot.Volume:
    """Soft tissue (40 HU) with a spine and ribs (700 HU) on a table (300 HU), in air."""
    x, y, z = np.meshgrid(*[np.linspace(-1, 1, n)] * 3, indexing="ij")
    hu = np.full((n, n, n), -1000.0, np.float32)
    body = (x / 0.8) ** 2 + (y / 0.55) ** 2 < 1
    hu[body & (np.abs(z) < 0.9)] = 40
    hu[((x**2 + (y + 0.35) ** 2) < 0.012) & (np.abs(z) < 0.85)] = 700  # spine
    ribs = np.abs(((x / 0.72) ** 2 + (y / 0.48) ** 2) - 1) < 0.06
    hu[ribs & (np.cos(z * 18) > 0.3) & (np.abs(z) < 0.7)] = 700
    hu[(y < -0.62) & (y > -0.72)] = 300  # the table
    return volplot.Volume.from_array(hu, spacing=(2 / (n - 1),) * 3, origin=(-1, -1, -1),
                                     units="mm", background=-1000)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="out/ct_phantom.png")
    ap.add_argument("--quick", action="store_true", help="small and fast (for tests)")
    # inside Blender (blender -b --python this.py -- --quick) the script's own arguments
    # follow '--'
    args = ap.parse_args(sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else None)
    n, size, samples = (40, 64, 4) if args.quick else (128, 512, 32)
    p = volplot.plot(phantom(n), cmap=ct_chest().replace(unit_distance=0.05),
                     clip_planes=[((0, -0.6, 0), (0, 1, 0))],  # keep y ≥ −0.6: no table
                     view=(0.3, -1.0, 0.5), projection="PERSP", resolution=(size, size),
                     empty=True)
    p.render("publication", path=args.out, samples=samples, background=(0.02, 0.02, 0.03))
    print(f"wrote {args.out}")
    print(p.check())


if __name__ == "__main__":
    main()
