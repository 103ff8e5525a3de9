"""volplot: direct volume rendering as a plotting technique, in Blender.

The scripting API. Names that need Blender (``plot``, ``frame_object``, ``add_to_scene``,
``render``) load on first use, so ``import volplot`` works in plain Python for the rest.

>>> import volplot
>>> v = volplot.Volume.from_expression("x**2 + y**2 + z**2 - x**4 - y**4 - z**4",
...                                    ((-1, 1),) * 3, (32, 32, 32))
"""

import importlib

from .errors import VolplotError
from .readers import load
from .vdb import read_vdb, read_vdb_all, write_vdb
from .version import __version__
from .volume import Volume, as_volume

_LAZY = {
    "plot": "plotting", "frame_object": "plotting", "Plot": "plotting",
    "add_to_scene": "scene", "render": "cycles",
    "TransferFunction": "transfer", "Camera": "camera", "raycast": "caster",
    "compare": "metrics", "render_frames": "frames",
}

__all__ = ["Volume", "VolplotError", "__version__", "as_volume", "load", "read_vdb",
           "read_vdb_all", "write_vdb", *_LAZY]


def __getattr__(name):
    if name in _LAZY:
        return getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
    raise AttributeError(f"module 'volplot' has no attribute {name!r}")
