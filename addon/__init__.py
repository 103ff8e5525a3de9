"""volplot: direct volume rendering as a plotting technique, in Blender.

The scripting API. Modules that need Blender (``scene``, ``render``) are imported on first
use, so ``import volplot`` works in plain Python for everything else.

>>> import volplot
>>> v = volplot.Volume.from_expression("x**2 + y**2 + z**2 - x**4 - y**4 - z**4",
...                                    ((-1, 1),) * 3, (32, 32, 32))
"""

from .errors import VolplotError
from .vdb import read_vdb, read_vdb_all, write_vdb
from .version import __version__
from .volume import Volume

__all__ = ["Volume", "VolplotError", "__version__", "read_vdb", "read_vdb_all", "write_vdb"]
