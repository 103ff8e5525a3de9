"""Image metrics and difference images for checking renders against the reference caster.

>>> import numpy as np
>>> a = np.zeros((4, 4, 4), np.float32)
>>> c = compare(a, a + 0.01)
>>> round(c.rmse, 6), round(c.psnr, 2)
(0.01, 40.0)
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .atomic import replacing
from .errors import VolplotError
from .file_checks import check_image


@dataclass
class Comparison:
    """Per-channel and overall error between two images of the same shape (a − b)."""

    channels: tuple[str, ...]
    rmse_per_channel: np.ndarray
    mean_abs_per_channel: np.ndarray
    max_abs_per_channel: np.ndarray
    rmse: float
    mean_abs: float
    max_abs: float
    diff: np.ndarray

    @property
    def psnr_per_channel(self) -> np.ndarray:
        """PSNR in dB for peak 1.0 (inf where the channel is identical)."""
        with np.errstate(divide="ignore"):
            return -20.0 * np.log10(self.rmse_per_channel)

    @property
    def psnr(self) -> float:
        """Overall PSNR in dB for peak 1.0."""
        return math.inf if self.rmse == 0 else -20.0 * math.log10(self.rmse)

    def difference_image(self, scale: float | None = None) -> np.ndarray:
        """|a − b| in RGB, multiplied by ``scale`` (default: so the largest error is 1), clipped.

        >>> import numpy as np
        >>> compare(np.zeros((2, 2, 3)), np.full((2, 2, 3), 0.1)).difference_image().max()
        1.0
        """
        d = np.abs(self.diff[..., :3]).astype(np.float32)
        if d.shape[-1] == 1:
            d = np.repeat(d, 3, axis=-1)
        if scale is None:
            peak = float(d.max())
            scale = 1.0 / peak if peak > 0 else 1.0
        return np.clip(d * np.float32(scale), 0.0, 1.0)

    def __str__(self) -> str:
        head = f"{'':>8}" + "".join(f"{c:>11}" for c in self.channels) + f"{'all':>11}"
        rows = [head]
        for name, per, overall in (
            ("rmse", self.rmse_per_channel, self.rmse),
            ("mean|d|", self.mean_abs_per_channel, self.mean_abs),
            ("max|d|", self.max_abs_per_channel, self.max_abs),
            ("psnr dB", self.psnr_per_channel, self.psnr),
        ):
            rows.append(f"{name:>8}" + "".join(f"{v:11.4g}" for v in per) + f"{overall:11.4g}")
        return "\n".join(rows)


def compare(a, b, ignore_alpha: bool = False) -> Comparison:
    """Compare two float images (H, W), (H, W, 3) or (H, W, 4) in linear units.

    >>> import numpy as np
    >>> print(compare(np.zeros((2, 2, 4)), np.ones((2, 2, 4)), ignore_alpha=True).max_abs)
    1.0
    """
    a = np.asarray(a, float)
    b = np.asarray(b, float)
    if a.shape != b.shape:
        raise VolplotError(f"images differ in shape: {a.shape} and {b.shape}; render both at "
                           "the same resolution")
    if a.ndim == 2:
        a, b = a[..., None], b[..., None]
    if a.ndim != 3 or a.shape[-1] not in (1, 3, 4):
        raise VolplotError(f"image shape {a.shape} is not (H, W), (H, W, 3) or (H, W, 4)")
    names = {1: ("v",), 3: ("r", "g", "b"), 4: ("r", "g", "b", "a")}[a.shape[-1]]
    if ignore_alpha and a.shape[-1] == 4:
        a, b, names = a[..., :3], b[..., :3], names[:3]
    d = a - b
    flat = d.reshape(-1, d.shape[-1])
    return Comparison(
        channels=names,
        rmse_per_channel=np.sqrt(np.mean(flat**2, axis=0)),
        mean_abs_per_channel=np.mean(np.abs(flat), axis=0),
        max_abs_per_channel=np.max(np.abs(flat), axis=0),
        rmse=float(np.sqrt(np.mean(flat**2))),
        mean_abs=float(np.mean(np.abs(flat))),
        max_abs=float(np.max(np.abs(flat))),
        diff=d,
    )


def save_comparison(a, b, folder, stem: str, scale: float | None = None) -> list[Path]:
    """Write ``a``, ``b`` and their amplified difference for a person to look at.

    PNGs (``<stem>_a.png``, ``_b.png``, ``_diff.png``; linear values clipped to [0, 1] and
    written as they are) through matplotlib when it is installed, else ``.npy`` files of the
    float arrays. A text file ``<stem>.txt`` holds the metrics table. Returns the paths.

    >>> import numpy as np, tempfile
    >>> paths = save_comparison(np.zeros((2, 2, 3)), np.ones((2, 2, 3)), tempfile.mkdtemp(), "x")
    >>> len(paths)
    4
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    c = compare(a, b)
    images = {"a": np.asarray(a, float), "b": np.asarray(b, float),
              "diff": c.difference_image(scale)}
    try:
        from matplotlib.image import imsave
    except ImportError:
        imsave = None
    paths = []
    for key, img in images.items():
        img = np.clip(img, 0.0, 1.0)
        if imsave is not None:
            path = folder / f"{stem}_{key}.png"
            if img.ndim == 3 and img.shape[-1] == 1:
                img = img[..., 0]
            check = functools.partial(check_image, width=img.shape[1], height=img.shape[0])
            with replacing(path, check=check) as tmp:
                imsave(tmp, img, cmap="gray" if img.ndim == 2 else None, vmin=0.0, vmax=1.0)
        else:
            path = folder / f"{stem}_{key}.npy"
            with replacing(path) as tmp:
                np.save(tmp, np.asarray(images[key]))
        paths.append(path)
    text = folder / f"{stem}.txt"
    with replacing(text) as tmp:
        tmp.write_text(str(c) + "\n")
    paths.append(text)
    return paths


__all__ = ["Comparison", "compare", "save_comparison"]
