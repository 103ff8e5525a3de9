"""Transfer-function presets for CT in Hounsfield units (HU).

Ranges used: air −1000, lung −900 … −500, fat −100 … −50, soft tissue +20 … +80,
bone above +300 (up to about +1900). Each material preset is opaque only over its range
(trapezoid: zero 50 HU outside, full inside, or a ramp from +300 for bone), on a window a
little wider than the range so the Color Ramp's resolution is spent where it matters.
``ct_chest`` combines them as in the reference paper's step-by-step example: white bone,
red soft tissue, faint lungs, air and fat transparent.

>>> tf = preset("ct_chest")
>>> [round(float(c), 3) for c in tf.evaluate(1000)[0]]  # bone is white
[1.0, 1.0, 1.0]
"""

import difflib

from .errors import TransferFunctionError
from .transfer import TransferFunction

AIR, LUNG, FAT, SOFT_TISSUE, BONE = -1000, (-900, -500), (-100, -50), (20, 80), (300, 1900)
WHITE, RED, YELLOW, PINK = (1.0, 1.0, 1.0), (0.8, 0.1, 0.1), (0.95, 0.85, 0.4), (0.9, 0.6, 0.6)
_EDGE = 50  # HU over which a material's opacity rises from zero


def _material(name, hu, color, alpha, window):
    lo, hi = hu
    return TransferFunction(
        window, [color, color], [window[0], lo - _EDGE, lo, hi, hi + _EDGE, window[1]],
        [0.0, 0.0, alpha, alpha, 0.0, 0.0], window[0], window[1], name=name,
    )


def ct_lung(alpha=0.1):
    """Lung parenchyma (−900 … −500 HU), pink; air (−1000) stays transparent.

    >>> float(ct_lung().evaluate(-1000)[1])
    0.0
    """
    return _material("ct_lung", LUNG, PINK, alpha, (-1000, -400))


def ct_fat(alpha=0.3):
    """Fat (−100 … −50 HU), yellow.

    >>> float(ct_fat().evaluate(-75)[1])
    0.3
    """
    return _material("ct_fat", FAT, YELLOW, alpha, (-200, 50))


def ct_soft_tissue(alpha=0.3):
    """Soft tissue (+20 … +80 HU), red.

    >>> float(ct_soft_tissue().evaluate(50)[1])
    0.3
    """
    return _material("ct_soft_tissue", SOFT_TISSUE, RED, alpha, (-50, 150))


def ct_bone(alpha=0.9):
    """Bone, white: transparent below +300 HU, opacity rising to ``alpha`` at +700, held
    to +1900 and beyond.

    >>> float(ct_bone().evaluate(1500)[1])
    0.9
    """
    return TransferFunction([200, BONE[1]], [WHITE, WHITE], [200, BONE[0], 700, BONE[1]],
                            [0.0, 0.0, alpha, alpha], 200, BONE[1], name="ct_bone")


def ct_chest(tissue_alpha=0.05, bone_alpha=0.9, lung_alpha=0.02):
    """The paper's chest example over −1000 … +1900 HU: white bone, red soft tissue,
    faint pink lungs; air, fat and everything between stay transparent.

    >>> [round(float(c), 3) for c in ct_chest().evaluate(50)[0]]  # tissue is red
    [0.604, 0.01, 0.01]
    """
    lung, tissue = LUNG, SOFT_TISSUE
    colors = [(-1000, PINK), (lung[1], PINK), (tissue[0] - _EDGE, RED), (tissue[1], RED),
              (BONE[0], WHITE), (BONE[1], WHITE)]
    opacity = [(AIR, 0.0), (lung[0], lung_alpha), (lung[1], lung_alpha),
               (lung[1] + _EDGE, 0.0), (tissue[0] - _EDGE, 0.0), (tissue[0], tissue_alpha),
               (tissue[1], tissue_alpha), (tissue[1] + _EDGE, 0.0), (BONE[0], 0.0),
               (700, bone_alpha), (BONE[1], bone_alpha)]
    return TransferFunction([p for p, _ in colors], [c for _, c in colors],
                            [p for p, _ in opacity], [a for _, a in opacity], AIR, BONE[1],
                            name="ct_chest")


PRESETS = {f.__name__: f for f in (ct_lung, ct_fat, ct_soft_tissue, ct_bone, ct_chest)}


def preset(name, **params):
    """The preset ``name`` (``PRESETS``) with its keyword ``params``.

    >>> preset("ct_bone").name
    'ct_bone'
    """
    if name not in PRESETS:
        close = difflib.get_close_matches(str(name), PRESETS, n=3)
        hint = f" Did you mean {', '.join(map(repr, close))}?" if close else ""
        raise TransferFunctionError(
            f"unknown preset {name!r}.{hint} Presets: {', '.join(PRESETS)}"
        )
    return PRESETS[name](**params)
