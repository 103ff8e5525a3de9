"""The transfer function a panel describes: a few named settings (colormap, value range,
scale, opacity preset and strength, transparent-below, unit distance, or a CT preset, or a
label map's classes) turned into a :class:`~volplot.transfer.TransferFunction`.

The Blender UI stores these settings on each volume object and calls :func:`build`
whenever one changes; scripts can use the same function.

>>> s = TFSettings(cmap="magma", vmin=0.0, vmax=2.0, opacity="linear", strength=0.5)
>>> float(build(s).evaluate(2.0)[1])
0.5
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import data_summary
from .colorspace import linear_to_srgb
from .errors import TransferFunctionError
from .look import OPACITY as DEFAULT_OPACITY
from .transfer import TransferFunction

#: Opacity presets offered by name: (label, volplot.opacity spec, description).
OPACITIES = {
    "default": ("Default (t³)", DEFAULT_OPACITY,
                "volplot's default look: translucent low values, opaque top"),
    "linear": ("Linear", "linear", "Opacity rises linearly over the value range"),
    "inverse": ("Inverse", "linear_r", "Opaque at the low end, clear at the top"),
    "sigmoid": ("Sigmoid", "sigmoid", "A smooth step at the middle of the range"),
    "step": ("Step", ("threshold", {"at": 0.5}), "Clear below the middle, opaque above"),
    "flat": ("Flat", ("flat", {"alpha": 1.0}), "The same opacity everywhere in the range"),
}
#: Where the transfer function comes from.
SOURCES = ("colormap", "preset", "labels", "custom")
#: How "transparent below" is given.
BELOW = ("none", "value", "percentile")


@dataclass
class LabelClass:
    """One class of a label map: its value, name, sRGB colour and whether it is shown."""

    value: int
    name: str = ""
    color: tuple = (1.0, 1.0, 1.0)
    visible: bool = True


@dataclass
class TFSettings:
    """What the transfer-function panel edits (see :func:`build`)."""

    source: str = "colormap"
    cmap: str = "viridis"
    reverse: bool = False
    vmin: float = 0.0
    vmax: float = 1.0
    scale: str = "linear"
    linthresh: float = 1.0
    opacity: str = "default"
    strength: float = 1.0
    below: str = "none"
    below_value: float = 0.0
    below_percentile: float = 50.0
    unit_distance: float = 1.0
    preset: str = "ct_bone"
    classes: list = field(default_factory=list)
    label_alpha: float = 1.0


def build(s: TFSettings, summary: dict | None = None) -> TransferFunction:
    """The TransferFunction of ``s``; ``summary`` (volplot.data_summary) resolves a
    "transparent below" percentile. ``source="custom"`` has no settings of its own (the
    material is the truth): it is refused here."""
    if s.source == "labels":
        return _labels(s)
    if s.source == "preset":
        from .presets import preset

        tf = preset(s.preset)
        return _strengthen(tf, s.strength).replace(unit_distance=s.unit_distance)
    if s.source != "colormap":
        raise TransferFunctionError(f"a {s.source!r} transfer function is read from its "
                                    "material, not built from settings")
    if not s.vmax > s.vmin:
        raise TransferFunctionError(f"the value range needs min < max, got {s.vmin:g} … "
                                    f"{s.vmax:g}; press Robust or Full to reset it")
    if s.opacity not in OPACITIES:
        raise TransferFunctionError(f"unknown opacity {s.opacity!r}; choose one of "
                                    f"{', '.join(OPACITIES)}")
    below = None
    if s.below == "value":
        below = s.below_value
    elif s.below == "percentile":
        if summary is None:
            raise TransferFunctionError("a percentile threshold needs the data's summary")
        below = data_summary.percentile(summary, s.below_percentile)
    cmap = s.cmap + ("_r" if s.reverse and not s.cmap.endswith("_r") else "")
    tf = TransferFunction.from_colormap(cmap, s.vmin, s.vmax, opacity=OPACITIES[s.opacity][1],
                                        opacity_from=below, scale=s.scale,
                                        linthresh=s.linthresh, unit_distance=s.unit_distance,
                                        name=s.cmap)
    return _strengthen(tf, s.strength)


def _strengthen(tf: TransferFunction, strength: float) -> TransferFunction:
    if not 0.0 <= strength <= 1.0:
        raise TransferFunctionError(f"opacity strength must be within 0 … 1, got {strength}")
    if strength == 1.0:
        return tf
    return tf.replace(opacity_values=tf.opacity_values * strength)


def _labels(s: TFSettings) -> TransferFunction:
    if not s.classes:
        raise TransferFunctionError("a label map needs at least one class")
    return TransferFunction.from_classes(
        [c.value for c in s.classes], [c.color for c in s.classes],
        [s.label_alpha if c.visible else 0.0 for c in s.classes],
        unit_distance=s.unit_distance)


def for_plot(tf: TransferFunction, unit_distance: float, cmap: str = "viridis",
             labels=None) -> TFSettings:
    """Settings that describe a plot just made with ``tf``: its range, scale and unit
    distance; a label map's classes (``labels``: (value, name) pairs) with the TF's colours."""
    s = TFSettings(cmap=cmap.removesuffix("_r"), reverse=cmap.endswith("_r"),
                   vmin=tf.vmin, vmax=tf.vmax, scale=tf.scale, linthresh=tf.linthresh,
                   unit_distance=float(unit_distance))
    if labels is not None:
        s.source = "labels"
        values = np.array([v for v, _ in labels], float)
        rgb, alpha = tf.evaluate(values)
        srgb = np.clip(linear_to_srgb(np.atleast_2d(rgb)), 0.0, 1.0)
        s.classes = [LabelClass(int(v), name, tuple(float(x) for x in c), bool(a > 0))
                     for (v, name), c, a in zip(labels, srgb, np.atleast_1d(alpha))]
        s.label_alpha = float(np.max(alpha)) if np.max(alpha) > 0 else 1.0
    return s

