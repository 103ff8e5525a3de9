"""Progress bars (tqdm) for long renders and frame sequences, on an interactive terminal
only: nothing when standard error is not a TTY (pipes, CI, logs) or with
``VOLPLOT_QUIET=1`` (the command line's ``--quiet``).

Bars write to their own copy of the terminal, so they keep drawing while
:func:`volplot.quiet.quiet` holds back Blender's own output.

>>> with bar(3, "frames") as b:   # not a terminal here: a silent stand-in
...     b.update(3)
"""

from __future__ import annotations

import os
import re
from contextlib import contextmanager

from .quiet import terminal_fd

_SAMPLE = re.compile(r"Sample (\d+)/(\d+)")


def enabled() -> bool:
    """Whether bars are drawn: standard error is a terminal and quiet is not asked for."""
    if os.environ.get("VOLPLOT_QUIET", "0") not in ("", "0"):
        return False
    try:
        return os.isatty(terminal_fd())
    except OSError:
        return False


class _Silent:
    def update(self, n=1):
        pass

    def set_postfix_str(self, text):
        pass


@contextmanager
def bar(total: int, desc: str, unit: str = "it"):
    """A tqdm bar of ``total`` steps (or a silent stand-in) for the length of the block."""
    if not enabled():
        yield _Silent()
        return
    from tqdm import tqdm

    terminal = os.fdopen(os.dup(terminal_fd()), "w")
    try:
        with tqdm(total=total, desc=desc, unit=unit, file=terminal, leave=False,
                  dynamic_ncols=True) as b:
            yield b
    finally:
        terminal.close()


@contextmanager
def render_samples(samples: int, desc: str = "Cycles"):
    """A bar of Cycles' samples for one render, fed by Blender's render statistics."""
    import bpy

    with bar(samples, desc, unit="sample") as b:
        if isinstance(b, _Silent):
            yield
            return
        done = [0]

        def stats(text):
            m = _SAMPLE.search(text)
            if m and int(m.group(1)) > done[0]:
                b.update(int(m.group(1)) - done[0])
                done[0] = int(m.group(1))

        bpy.app.handlers.render_stats.append(stats)
        try:
            yield
        finally:
            bpy.app.handlers.render_stats.remove(stats)
