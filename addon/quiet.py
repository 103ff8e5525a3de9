"""Blender's own render chatter ("Fra:1 Mem …", "Saved: '/tmp/volplot-render-…/render.exr'"),
held back unless asked for.

Blender writes those lines from C to the process's standard output, so they are caught at
the file-descriptor level. They are shown again if the block fails, and always with
``VOLPLOT_VERBOSE=1`` (the command line's ``--verbose``).

>>> import os
>>> with quiet():
...     _ = os.write(1, b"hidden\\n")
"""

from __future__ import annotations

import os
import sys
import tempfile
from contextlib import contextmanager

_HELD: list[int] = []  # the real standard error of each quiet() block, innermost last


def terminal_fd() -> int:
    """The process's real standard error, also inside :func:`quiet` (for progress bars)."""
    return _HELD[-1] if _HELD else 2


def verbose() -> bool:
    """Whether Blender's output is shown (``VOLPLOT_VERBOSE`` set to anything but 0)."""
    return os.environ.get("VOLPLOT_VERBOSE", "0") not in ("", "0")


@contextmanager
def quiet():
    """Hold back what is written to file descriptors 1 and 2 inside the block; on an error
    it is written to standard error after all."""
    if verbose():
        yield
        return
    for stream in (sys.stdout, sys.stderr):
        stream.flush()
    saved = [os.dup(1), os.dup(2)]
    with tempfile.TemporaryFile() as held:
        os.dup2(held.fileno(), 1)
        os.dup2(held.fileno(), 2)
        _HELD.append(saved[1])
        failed = True
        try:
            yield
            failed = False
        finally:
            _HELD.pop()
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            for fd in saved:
                os.close(fd)
            if failed:
                held.seek(0)
                sys.stderr.write(held.read().decode(errors="replace"))
