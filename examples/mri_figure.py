"""An MRI-style journal figure: a synthetic T1-weighted brain (folded cortex, white matter,
sulci, ventricles) in RAS millimetres, written as NIfTI and read back, in lateral, top and
front orthographic views with a colorbar, scale bar, axes and orientation letters.

    .venv/bin/python examples/mri_figure.py [--out out/mri_figure.png] [--quick]
    blender -b --python examples/mri_figure.py -- [--out out/mri_figure.png] [--quick]

(the second line inside Blender with the extension installed). The NIfTI file is written
beside the figure (``<stem>_t1.nii.gz``), so the figure's sidecar can remake it.
"""

import argparse
import sys
from pathlib import Path

import numpy as np

import volplot

#: T1-like intensities (a.u.): white matter brightest, grey matter darker, CSF dark.
WHITE_MATTER, GREY_MATTER, CSF = 110.0, 70.0, 22.0
#: The brain's half-axes (mm): left-right, posterior-anterior, inferior-superior.
HALF_AXES = (68.0, 84.0, 58.0)


def _folds(points: np.ndarray, rng: np.random.Generator, wavelength: float) -> np.ndarray:
    """A smooth random field on ``points`` (…, 3 mm) whose zero set is a maze of curves a
    gyrus apart: a sum of plane waves in random directions."""
    field = np.zeros(points.shape[:-1], np.float32)
    for _ in range(24):
        k = rng.normal(size=3)
        k *= 2 * np.pi / wavelength / np.linalg.norm(k) * rng.uniform(0.8, 1.25)
        field += np.cos(points @ k.astype(np.float32) + rng.uniform(0, 2 * np.pi))
    return field / np.sqrt(12)


def _blur(a: np.ndarray, sigma: float) -> np.ndarray:
    """A separable Gaussian blur of ``sigma`` voxels (edges held)."""
    r = max(1, int(np.ceil(2.5 * sigma)))
    w = np.exp(-0.5 * (np.arange(-r, r + 1) / sigma) ** 2)
    w /= w.sum()
    for axis in range(a.ndim):
        pad = [(r, r) if k == axis else (0, 0) for k in range(a.ndim)]
        p = np.pad(a, pad, mode="edge")
        n = a.shape[axis]
        a = sum(wk * np.take(p, np.arange(k, k + n), axis=axis) for k, wk in enumerate(w))
    return a.astype(np.float32)


def brain(spacing: float) -> tuple[np.ndarray, np.ndarray]:
    """(T1 intensities (x, y, z), 4×4 RAS affine) of a synthetic brain, zero outside it:
    two hemispheres of folded cortex over white matter, a cerebellum below the back."""
    a, b, c = HALF_AXES
    lo, hi = np.array([-a, -b, -62.0]) - 6, np.array([a, b, c]) + 6  # with a margin
    axes = [np.arange(s0, s1 + spacing / 2, spacing, dtype=np.float32)
            for s0, s1 in zip(lo, hi)]
    x, y, z = np.meshgrid(*axes, indexing="ij")
    points = np.stack([x, y, z], -1)
    rng = np.random.default_rng(7)
    # the cerebrum: an egg, flatter below and wider at the back
    zz = np.where(z < 0, z * 1.35, z)
    rho = np.sqrt((x / (a * (1 - 0.06 * y / b))) ** 2 + (y / b) ** 2 + (zz / c) ** 2)
    depth = 1 - rho  # 0 at the outer surface, rising inwards
    cortex = 0.13  # grey-matter thickness, as a fraction of the half-axes (about 8 mm)
    sulcus = (np.abs(_folds(points, rng, wavelength=22.0)) < 0.3) & (depth < cortex * 0.9)
    fissure = (np.abs(x) < 2.5) & (z > -10) & (depth < 0.45)  # between the hemispheres
    # the lateral fissure, rising backwards from the temporal pole, tapered at its ends
    half_width = 3.0 * np.sqrt(np.clip(1 - ((y - 2) / 40) ** 2, 0, 1))
    sylvian = (np.abs(z + 18 + 0.33 * (y - 40)) < half_width) & (depth < 0.3) \
        & (np.abs(x) > 0.45 * a)
    t1 = np.where(depth > cortex, WHITE_MATTER, GREY_MATTER).astype(np.float32)
    t1[sulcus | fissure | sylvian] = CSF
    ventricles = ((np.abs(x) - 9) / 7) ** 2 + ((y - 4) / 24) ** 2 + ((z - 6) / 9) ** 2 < 1
    t1[ventricles] = CSF
    # the cerebellum: fine horizontal folia, below the back of the cerebrum
    rho_c = np.sqrt((x / 50) ** 2 + ((y + 50) / 30) ** 2 + ((z + 42) / 19) ** 2)
    cerebellum = (rho_c < 1) & (rho > 1.04)
    folia = np.abs(np.sin(np.pi * (z + 0.2 * y) / 6.5)) < 0.3
    t1[cerebellum] = np.where(rho_c[cerebellum] < 0.55, WHITE_MATTER,
                              np.where(folia[cerebellum], CSF, GREY_MATTER))
    t1 += 3 * _folds(points, rng, wavelength=9.0)  # texture within the tissues
    outside = np.minimum(rho, rho_c + 0.02)
    t1[(outside > 1.0) & ~cerebellum] = CSF
    t1[outside > 1.04] = 0.0  # outside the brain and its CSF: background
    t1 = _blur(t1, 0.8)  # partial volume: edges a voxel wide, as scanned
    t1[outside > 1.08] = 0.0
    t1 += rng.normal(0, 1.5, t1.shape).astype(np.float32) * (t1 > 1)  # scanner noise
    affine = np.diag([spacing, spacing, spacing, 1.0])
    affine[:3, 3] = lo  # world (RAS mm) position of voxel (0, 0, 0)
    return np.clip(t1, 0, None).astype(np.float32), affine


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="out/mri_figure.png")
    ap.add_argument("--quick", action="store_true", help="small and fast (for tests)")
    # inside Blender (blender -b --python this.py -- --quick) the script's own arguments
    # follow '--'
    args = ap.parse_args(sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else None)
    spacing, size, samples = (6.0, 64, 4) if args.quick else (1.5, 420, 16)
    import nibabel as nib

    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    t1, affine = brain(spacing)
    img = nib.Nifti1Image(t1, affine)
    img.header.set_xyzt_units("mm")
    nifti = out.with_name(f"{out.stem}_t1.nii.gz")
    nib.save(img, nifti)
    print(f"wrote {nifti} ({'×'.join(map(str, t1.shape))} voxels, {spacing} mm)")

    # grey levels as on a scanner's console; CSF (22) faintly opaque, so that the sulci it
    # fills look dark, grey matter (70) opaque within a few voxels, white matter hidden
    p = volplot.plot(volplot.load(nifti), cmap="gray", clim=(0.0, 90.0),
                     opacity=[(12, 0.0), (30, 0.06), (55, 0.6), (75, 1.0)], unit_distance=1.0,
                     view="+x", projection="ORTHO", resolution=(size, size * 6 // 7),
                     empty=True)
    p.figure(out, views=["+x", "+z", "+y"], samples=samples, colorbar=True, scalebar=True,
             axes=True, space="RAS", width="double", label="T1 intensity (a.u.)")
    print(f"wrote {out}")
    print(p.check())


if __name__ == "__main__":
    main()
