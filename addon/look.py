"""The default look: what ``volplot.plot(array)`` uses when no opacity is given.

Emission–absorption colours are averages along each ray, weighted by σ·T: with a linear
opacity and VTK's unit distance (about one voxel diagonal) the outer, lower-valued layers
are nearly opaque, so a plot shows the colour of its outer level and the top of the
colormap never appears. The rule here (measured on a Gaussian, the reference paper's
function, an MRI-like ball and the thresholded demo, 48³ and 96³ alike):

- opacity ``t³`` over the value range (``opacity.power``): the lower half of the range has
  opacity ≤ 1/8 and stays translucent, the top is opaque;
- unit distance ``L / 4``, where ``L`` is the 90th percentile of the lengths of the columns
  of shown voxels along the three axes (how thick the visible data is): so the top reaches
  full opacity within a quarter of the data's thickness, whatever the grid's resolution.

With it the brightest regions show the colormap's top colour (99.5th percentile of the
pixels' colormap positions ≥ 0.89 on all four test volumes, `tests/unit/test_look.py`).
Give ``opacity=`` (or a TransferFunction) to choose otherwise; then the unit distance is
VTK's, so the same settings look as they do in PyVista.

>>> import numpy as np
>>> from volplot import Volume
>>> x = np.linspace(-1, 1, 16)
>>> v = Volume.from_array(np.exp(-4 * (x[:, None, None]**2 + x[None, :, None]**2
...                                    + x[None, None, :]**2)).astype(np.float32))
>>> tf = default_transfer_function(v)
>>> tf.unit_distance > v.default_unit_distance
True
"""

from __future__ import annotations

import numpy as np

#: The opacity of the default look (volplot.opacity preset, parameters).
OPACITY = ("power", {"exponent": 3.0})
#: The unit distance is the visible thickness divided by this.
THICKNESS_DIVISOR = 4.0


def default_transfer_function(volume, cmap="viridis", vmin=None, vmax=None,
                              opacity_from=None, values=None, **fields):
    """The TransferFunction of the default look (module docstring) for ``volume``; a
    range or threshold left out is taken from ``values``, a bounded sample of its values
    read slab by slab (data_summary.sample_values, taken here when not given)."""
    from .data_summary import sample_values
    from .transfer import TransferFunction

    tf = TransferFunction.from_colormap(
        cmap, vmin=vmin, vmax=vmax, opacity=OPACITY, opacity_from=opacity_from,
        data=sample_values(volume) if values is None else values, **fields)
    return tf.replace(unit_distance=visible_thickness(volume, tf) / THICKNESS_DIVISOR)


def visible_thickness(volume, tf) -> float:
    """The 90th percentile of the lengths (world units) of the columns of voxels that
    ``tf`` shows, along x, y and z; the grid's diagonal when nothing shows."""
    from .framing import VISIBLE

    shape, spacing = volume.shape, np.asarray(volume.spacing, float)
    along_x = np.zeros(shape[1:], np.int64)
    along_y, along_z = [], []
    for _, slab in volume.slabs():
        seen = tf.shows(slab, VISIBLE / max(shape))
        along_x += seen.sum(axis=0)
        along_y.append(seen.sum(axis=1))
        along_z.append(seen.sum(axis=2))
    lengths = [along_x * spacing[0], np.concatenate(along_y) * spacing[1],
               np.concatenate(along_z) * spacing[2]]
    shown = np.concatenate([np.ravel(c)[np.ravel(c) > 0] for c in lengths])
    if not shown.size:
        return float(np.linalg.norm((np.asarray(shape) - 1) * spacing))
    return float(np.percentile(shown, 90))
