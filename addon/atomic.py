"""Atomic file replacement: write to a temporary path, then rename it over the target.

The temporary file lives in a private folder next to the target, so the writer creates it
new: a file that ``mkstemp`` made and the writer then truncates to zero is flushed to disk
by ext4 when it is closed (``auto_da_alloc``), which costs as much as a sixth of a large
OpenVDB write.

>>> import pathlib, tempfile
>>> target = pathlib.Path(tempfile.mkdtemp()) / "a.txt"
>>> with replacing(target) as tmp:
...     _ = tmp.write_text("done")
>>> target.read_text()
'done'
"""

from __future__ import annotations

import os
import tempfile
from contextlib import contextmanager
from pathlib import Path


@contextmanager
def replacing(path):
    """Yield a temporary path that replaces ``path`` when the block succeeds; on any error
    ``path`` is left as it was and the temporary file is removed."""
    path = Path(path)
    folder = Path(tempfile.mkdtemp(prefix=f".{path.name}.", suffix=".part", dir=path.parent))
    tmp = folder / path.name
    try:
        yield tmp
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
        folder.rmdir()
