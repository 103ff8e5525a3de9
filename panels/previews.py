"""Pictures in the panels: the histogram with the transfer function, and colormap swatches,
as Blender preview icons made from volplot's numpy rasters (volplot.histogram_image,
volplot.colormaps.swatch) and redrawn only when what they show changes."""

import bpy.utils.previews
import numpy as np

from ..addon import colormaps, histogram_image, retune
from ..addon.errors import VolplotError
from ..addon.node_tree import read_material

HISTOGRAM_SIZE = (240, 200)  # near square: Blender draws previews in square buttons
SWATCH_SIZE = (128, 16)
_collection = None
_keys: dict = {}


def _previews():
    global _collection
    if _collection is None:
        _collection = bpy.utils.previews.new()
    return _collection


def _put(name: str, key, make) -> int:
    """The icon id of preview ``name``, redrawn by ``make()`` (RGBA, row 0 at the top)
    when ``key`` changed."""
    pcoll = _previews()
    preview = pcoll.get(name) or pcoll.new(name)
    if _keys.get(name) != key:
        rgba = make()
        h, w = rgba.shape[:2]
        preview.image_size = (w, h)
        preview.image_pixels_float = np.ascontiguousarray(rgba[::-1]).ravel()
        _keys[name] = key
    return preview.icon_id


def histogram_icon(obj) -> int:
    """The histogram of ``obj``'s data with its material's transfer function (0 when the
    material cannot be read)."""
    material = obj.data.materials[0] if len(obj.data.materials) else None
    if material is None:
        return 0
    key = (retune.material_digest(material), obj.get(retune.SUMMARY_KEY, "")[:64])
    try:
        return _put(f"hist:{obj.name}", key, lambda: histogram_image.draw(
            retune.summary(obj), read_material(material)[0], HISTOGRAM_SIZE))
    except VolplotError:
        return 0


def swatch_icon(name: str, square: bool = False) -> int:
    """A swatch of colormap ``name``, a strip or (``square``, for the picker's grid) a
    square (0 for an unknown name)."""
    size = (SWATCH_SIZE[1] * 2,) * 2 if square else SWATCH_SIZE
    try:
        return _put(f"cmap:{name}:{size}", name, lambda: colormaps.swatch(name, size))
    except VolplotError:
        return 0


def clear() -> None:
    """Free every preview (on unregister)."""
    global _collection
    if _collection is not None:
        bpy.utils.previews.remove(_collection)
        _collection = None
    _keys.clear()
