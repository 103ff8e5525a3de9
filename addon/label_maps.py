"""Label maps (segmentations, masks) told apart from scalar fields: a label map is coloured
class by class, and neither kind is classified with the other's transfer function without
a word (Cycles blends the values between neighbouring voxels, so a label TF on a scalar grid
draws skins of in-between classes at every boundary).

>>> import numpy as np
>>> from volplot.volume import Volume
>>> looks_like_labels(Volume.from_array(np.arange(27, dtype=np.uint8).reshape(3, 3, 3) % 5))
True
"""

from __future__ import annotations

import warnings

import numpy as np

from .volume import Volume

#: Integer data whose values span fewer classes than this look like a label map.
MAX_CLASSES = 64


def looks_like_labels(volume: Volume) -> bool:
    """Integer (or bool) values spanning fewer than MAX_CLASSES classes, not yet loaded as
    labels: a segmentation or a mask more likely than a measured field."""
    lo, hi = volume.value_range
    return not volume.is_labels and _integer(volume) and 0 < hi - lo < MAX_CLASSES


def _integer(volume: Volume) -> bool:
    """Whether the source data were integers or bools (before they became a float32 grid)."""
    return np.dtype(volume.provenance.get("dtype", volume.data.dtype)).kind in "biu"


def label_transfer_function(volume: Volume, palette: str | None = None):
    """One colour per class present (class 0, the usual background, transparent)."""
    from .transfer import TransferFunction

    values = np.unique(volume.array())
    return TransferFunction.labels(values, **({"palette": palette} if palette else {}))


def reconcile(volume: Volume, tf) -> Volume:
    """The volume to plot with ``tf``, warning where the kinds do not match: a label TF on
    integer data turns it into a label grid (exact, said so); on real-valued data, or a
    scalar TF on what looks like a label map, a warning names the fix."""
    label_tf = tf.interpolation == "constant"
    if label_tf and not volume.is_labels:
        if _integer(volume):
            warnings.warn(f"{volume.name!r}: a label transfer function on integer data; "
                          "plotted as a label map (labels=True), each voxel one class",
                          UserWarning, stacklevel=3)
            return Volume.from_array(volume.array().astype(np.int32), volume.spacing,
                                     volume.origin, volume.name, volume.units, labels=True,
                                     provenance=dict(volume.provenance),
                                     background=volume.background)
        warnings.warn(f"{volume.name!r}: a label transfer function on real-valued data draws "
                      "skins of in-between classes at every class boundary (Cycles blends "
                      "neighbouring voxels); load the classes as integers with labels=True",
                      UserWarning, stacklevel=3)
    elif not label_tf and looks_like_labels(volume):
        lo, hi = volume.value_range
        warnings.warn(f"{volume.name!r} holds integer values {lo:g} … {hi:g} only, like a label "
                      "map: plotted as a scalar field, whose colours blend between classes "
                      "at their boundaries; pass labels=True to colour each class exactly",
                      UserWarning, stacklevel=3)
    return volume
