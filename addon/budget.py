"""How many voxels volplot will hold: a budget checked *before* anything is allocated or
scanned, so a header that claims 32767³ voxels, a huge expression grid or a broadcast view
of 10¹⁵ elements ends in a clear error instead of a MemoryError or a hang.

The default is half this machine's memory as float32 voxels; ``VOLPLOT_MAX_VOXELS`` (an
integer, e.g. ``4e9``) sets it.

>>> check_voxels((64, 64, 64), "a test grid")
262144
"""

from __future__ import annotations

import math
import os

from .errors import VolumeError

#: Bytes per voxel the budget assumes (float32, the grids' type).
BYTES_PER_VOXEL = 4


def max_voxels() -> int:
    """The voxel budget: ``VOLPLOT_MAX_VOXELS``, else half the memory as float32 voxels."""
    text = os.environ.get("VOLPLOT_MAX_VOXELS")
    if text:
        try:
            return int(float(text))
        except ValueError:
            raise VolumeError(f"VOLPLOT_MAX_VOXELS={text!r} is not a number of voxels "
                              "(for example 4e9)") from None
    try:
        memory = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):  # no sysconf (Windows): 16 GiB
        memory = 16 * 2**30
    return int(memory // 2 // BYTES_PER_VOXEL)


def check_voxels(shape, what: str) -> int:
    """The number of voxels of ``shape``; a VolumeError naming ``what`` when it exceeds the
    budget."""
    n = math.prod(int(s) for s in shape)
    limit = max_voxels()
    if n > limit:
        dims = "×".join(str(int(s)) for s in shape)
        raise VolumeError(
            f"{what} has {dims} = {n:.3g} voxels ({n * BYTES_PER_VOXEL / 2**30:.3g} GiB as "
            f"float32), more than the budget of {limit:.3g} voxels (half this machine's "
            "memory); crop or downsample it, or raise VOLPLOT_MAX_VOXELS if it really fits")
    return n
