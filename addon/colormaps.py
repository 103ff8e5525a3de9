"""Colormaps by name, through the bundled ``cmap`` library (pure Python, no matplotlib).

Every matplotlib name works (``viridis``, ``RdBu``, ``gray``, ...), as do cmocean
(``cmocean:thermal`` or ``thermal``), colorcet (``colorcet:fire``, ``CET_L3``), Crameri,
cmasher, ColorBrewer and the rest of cmap's catalogue; ``_r`` reverses any of them.
Short names shared by several collections resolve the way matplotlib would (cmap's
priority order), without cmap's warning; a qualified ``namespace:name`` is never ambiguous.

>>> get_colormap("viridis").shape
(256, 3)
"""

import difflib
from functools import lru_cache

import numpy as np
from cmap import Colormap

from .errors import TransferFunctionError

LUT_SIZE = 256
_CONTINUOUS = ("sequential", "diverging", "cyclic", "miscellaneous")
# Repeating bands rather than scales (and far beyond a 32-stop ramp): resolvable, not offered.
_NOT_OFFERED = {"matlab:flag", "matlab:prism"}


def _catalog():
    return Colormap.catalog()


def _qualified(name):
    """The catalogue's qualified name for ``name`` (alias resolved), or None."""
    try:
        return _catalog().resolve(name)
    except KeyError:
        return None


def _unknown(name):
    names = colormap_names()
    lower = {n.lower(): n for n in names}
    close = difflib.get_close_matches(str(name).lower(), lower, n=5, cutoff=0.6)
    hint = f" Did you mean {', '.join(repr(lower[c]) for c in close)}?" if close else ""
    return TransferFunctionError(
        f"unknown colormap {name!r}.{hint} volplot.colormaps.colormap_names() lists the "
        "continuous maps; 'namespace:name' (e.g. 'cmocean:thermal') picks one collection."
    )


@lru_cache(maxsize=64)
def _lut(name, n):
    qualified = _qualified(name)
    reverse = False
    if qualified is None and name.endswith("_r"):
        qualified, reverse = _qualified(name[:-2]), True
    if qualified is None:
        raise _unknown(name)
    lut = np.asarray(Colormap(qualified).lut(n)[:, :3], dtype=np.float64)
    if len(lut) != n:  # cmap 0.8 returns a map's own samples when it has n + 1 of them
        src = np.linspace(0.0, 1.0, len(lut))
        lut = np.stack([np.interp(np.linspace(0, 1, n), src, c) for c in lut.T], axis=1)
    lut = lut[::-1] if reverse else lut
    lut.flags.writeable = False
    return lut


def get_colormap(name, n=LUT_SIZE):
    """The colormap ``name`` as an ``(n, 3)`` float64 sRGB table in [0, 1], low to high.

    Raises TransferFunctionError, with the closest names, for an unknown name.

    >>> get_colormap("gray")[[0, -1]].tolist()
    [[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]]
    >>> bool((get_colormap("viridis_r")[0] == get_colormap("viridis")[-1]).all())
    True
    """
    if not isinstance(name, str) or not name:
        raise TransferFunctionError(f"a colormap name must be a non-empty string, not {name!r}")
    return _lut(name, int(n)).copy()


@lru_cache(maxsize=1)
def _names():
    catalog = _catalog()
    names = []
    for key in catalog.unique_keys(
        prefer_short_names=False, categories=_CONTINUOUS, interpolation="linear"
    ):
        if key in _NOT_OFFERED:
            continue
        short = key.split(":", 1)[-1]
        same = (_qualified(short) or "").lower() == catalog.resolve(key).lower()
        names.append(short if same else key)
    return tuple(sorted(names, key=str.lower))


def colormap_names():
    """Names of the bundled continuous colormaps, sorted case-insensitively.

    Short names where they are unambiguous, ``namespace:name`` where they are not.
    Qualitative palettes, ColorBrewer's discrete ``_3`` … ``_12`` variants and the banded
    ``flag``/``prism`` are left out (see ``categorical_palette``); every listed name (and
    its ``_r``) works in ``get_colormap``.

    >>> "viridis" in colormap_names() and "thermal" in colormap_names()
    True
    """
    return list(_names())


def categorical_palette(n, palette="tab10"):
    """``n`` distinct sRGB colours ``(n, 3)`` for label maps, repeating the palette if needed.

    A qualitative palette (``tab10``, ``tab20``, ``Set1``, ``glasbey`` ...) gives its own
    colours in order, cycling when ``n`` exceeds its size; a continuous colormap is sampled
    at ``n`` evenly spaced points. ``_r`` reverses the palette's order.

    >>> categorical_palette(12)[10].tolist() == categorical_palette(12)[0].tolist()
    True
    """
    n = int(n)
    if n < 0:
        raise TransferFunctionError(f"categorical_palette needs n >= 0, got {n}")
    if not isinstance(palette, str) or not palette:
        raise TransferFunctionError(f"a palette name must be a non-empty string, not {palette!r}")
    qualified, reverse = _qualified(palette), False
    if qualified is None and palette.endswith("_r"):
        qualified, reverse = _qualified(palette[:-2]), True
    if qualified is None:
        raise _unknown(palette)
    cm = Colormap(qualified)
    if cm.interpolation == "nearest":
        colors = np.asarray(cm.color_stops.color_array[:, :3], dtype=np.float64)
    else:
        colors = _lut(qualified, max(n, 2))
    colors = colors[::-1] if reverse else colors
    if n > len(colors):
        import warnings

        warnings.warn(f"the {palette!r} palette has {len(colors)} colours; classes "
                      f"{len(colors) + 1}–{n} repeat them (palette='glasbey' gives {n} "
                      "distinct colours)", stacklevel=2)
    return colors[np.arange(n) % len(colors)]


def swatch(name, size=(64, 16)):
    """A colormap as a linear-RGBA picture (height, width, 4), left to right, for the UI.

    >>> [round(float(v), 3) for v in swatch("gray", (4, 2))[0, :, 0]]
    [0.0, 0.091, 0.402, 1.0]
    """
    from .colorspace import srgb_to_linear

    w, h = (int(v) for v in size)
    rgb = srgb_to_linear(get_colormap(name, max(w, 2))[np.linspace(0, max(w, 2) - 1, w)
                                                          .round().astype(int)])
    out = np.ones((h, w, 4), np.float32)
    out[..., :3] = rgb[None, :, :]
    return out
