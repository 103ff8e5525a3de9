"""The reference paper's CT walk-through on a synthetic chest in Hounsfield units: slices
1.1 times as far apart as the pixels, clipping planes that remove the table and the front
of the chest, bone white and soft tissue red (heart, aorta, chest wall) in faint lungs; the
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

#: The scan's field of view across (mm) and its length along the body (mm).
FIELD, LENGTH = 360.0, 300.0
#: Slices are this much farther apart than the pixels (the walk-through's axial scale).
AXIAL = 1.1
#: Keep y ≥ −118 mm (the table lies below) and y ≤ 40 mm (the front of the chest is cut off).
CLIP_PLANES = [((0.0, -118.0, 0.0), (0.0, 1.0, 0.0)), ((0.0, 40.0, 0.0), (0.0, -1.0, 0.0))]


def _blur(a: np.ndarray, sigma: float) -> np.ndarray:
    """A separable Gaussian blur of ``sigma`` voxels (edges held): the scanner's partial
    volume, so that material boundaries are a voxel wide instead of stair steps."""
    r = max(1, int(np.ceil(2.5 * sigma)))
    w = np.exp(-0.5 * (np.arange(-r, r + 1) / sigma) ** 2)
    w /= w.sum()
    for axis in range(a.ndim):
        pad = [(r, r) if k == axis else (0, 0) for k in range(a.ndim)]
        p = np.pad(a, pad, mode="edge")
        n = a.shape[axis]
        a = sum(wk * np.take(p, np.arange(k, k + n), axis=axis) for k, wk in enumerate(w))
    return a.astype(np.float32)


def phantom(n: int) -> volplot.Volume:
    """A chest in air (−1000 HU) on a table (300 HU), ``n`` pixels across: chest wall
    (45 HU) under fat (−90), lungs (−850), heart and aorta (45) in mediastinal fat, spine,
    ribs and sternum (700)."""
    pixel = FIELD / (n - 1)
    spacing = (pixel, pixel, AXIAL * pixel)
    nz = int(round(LENGTH / spacing[2])) + 1
    x, y, z = np.meshgrid(np.linspace(-FIELD / 2, FIELD / 2, n),
                          np.linspace(-FIELD / 2, FIELD / 2, n),
                          (np.arange(nz) - (nz - 1) / 2) * spacing[2], indexing="ij")
    hu = np.full(x.shape, -1000.0, np.float32)
    shell = np.sqrt((x / 160) ** 2 + (y / 110) ** 2)  # 1 at the skin
    hu[shell < 1.0] = -90  # subcutaneous fat
    hu[shell < 0.94] = 45  # chest-wall muscle
    hu[shell < 0.86] = -90  # mediastinal fat fills the cavity between the organs
    lungs = ((np.abs(x) - 68) / 56) ** 2 + (y / 74) ** 2 + (z / 135) ** 2 < 1
    hu[lungs] = -850
    heart = ((x - 18) / 52) ** 2 + ((y - 28) / 44) ** 2 + ((z + 25) / 55) ** 2 < 1
    hu[heart] = 45
    # the aorta: up from the heart, over in an arch (in a sagittal plane), down the spine
    hu[((x - 20) ** 2 + (y - 12) ** 2 < 12**2) & (z > -10) & (z < 40)] = 45
    hu[(np.hypot(np.hypot(y + 20, z - 40) - 32, x - 20) < 12) & (z >= 40)] = 45
    hu[((x - 20) ** 2 + (y + 52) ** 2 < 12**2) & (z < 40)] = 45
    discs = np.abs(((z + 7) % 28) - 14) < 2.5  # intervertebral discs between the vertebrae
    hu[(x**2 + (y + 78) ** 2 < 18**2) & ~discs] = 700  # vertebral bodies
    hu[(np.abs(x) < 4) & (y < -90) & (y > -106) & ~discs] = 700  # spinous processes
    ribs = np.abs(np.sqrt((x / 146) ** 2 + (y / 98) ** 2) - 1) < 0.045
    hu[ribs & (np.cos(2 * np.pi * (z + 0.35 * y) / 30) > 0.55) & (np.abs(z) < 130)] = 700
    hu[(np.abs(x) < 14) & (np.abs(y - 96) < 6) & (np.abs(z) < 110)] = 600  # sternum
    hu[(y < -120) & (y > -132) & (np.abs(x) < 170)] = 300  # the table
    return volplot.Volume.from_array(_blur(hu, 0.7), spacing=spacing,
                                     origin=(-FIELD / 2, -FIELD / 2, -(nz - 1) / 2 * spacing[2]),
                                     units="mm", background=-1000)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="out/ct_phantom.png")
    ap.add_argument("--quick", action="store_true", help="small and fast (for tests)")
    # inside Blender (blender -b --python this.py -- --quick) the script's own arguments
    # follow '--'
    args = ap.parse_args(sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else None)
    n, size, samples = (40, 64, 4) if args.quick else (128, 512, 40)
    # the paper's colours, seen from the front and above where the chest wall is cut away;
    # soft tissue opaque enough (0.6 per 6 mm) that the heart hides the spine behind it
    tf = ct_chest(tissue_alpha=0.6).replace(unit_distance=6.0)
    p = volplot.plot(phantom(n), cmap=tf, clip_planes=CLIP_PLANES, view=(0.3, 1.0, 0.45),
                     projection="PERSP", resolution=(size, size), empty=True)
    p.render("publication", path=args.out, samples=samples, background=(0.02, 0.02, 0.03))
    print(f"wrote {args.out}")
    print(p.check())


if __name__ == "__main__":
    main()
