"""The bad-input corpus: every case builds its own input (files are generated here, never
checked in), calls one volplot entry point and states the outcome it must end in — a
``VolplotError`` subclass with a message fragment, a named warning, or an exact accepted
result. Each call runs under a time bound (SIGALRM) and a memory bound (tracemalloc's
peak), so a hang or a blow-up fails its case instead of the run.

Cases register themselves with :func:`case` in the ``cases_*`` modules; the unit tier runs
the ``tier="unit"`` ones (tests/unit/test_corpus.py), the bpy tier the rest
(tests/bpy/test_corpus_scene.py). ``python tests/corpus`` counts them by class.
"""

from __future__ import annotations

import importlib
import os
import pkgutil
import signal
import tracemalloc
import warnings
from collections.abc import Callable
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import pytest

MIB = 2**20

#: The classes of bad input and faults (docs/robustness.md has one row per class).
CLASSES = {
    "lazy": "lazy sources read whole",
    "huge": "claimed huge shapes",
    "wrong-data": "silently wrong data",
    "parameters": "parameters changed without a word",
    "raw-exception": "raw exceptions and tracebacks",
    "special-file": "hangs on special files",
    "native": "hangs and crashes inside C libraries",
    "memory": "memory never given back",
    "message": "unclear messages",
    "corrupt": "corrupt or foreign files",
    "faults": "faults while writing",
    "accepted": "odd but valid input read exactly",
}


@contextmanager
def bounded(seconds: int = 20, peak_mib: float = 64):
    """Fail instead of hanging past ``seconds`` or allocating more than ``peak_mib``
    (Python's and numpy's allocations, as tracemalloc sees them)."""
    def expire(*_):
        raise TimeoutError(f"the case ran past {seconds} s")

    old = signal.signal(signal.SIGALRM, expire)
    signal.alarm(seconds)
    tracemalloc.start()
    try:
        yield
    finally:
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)
    assert peak < peak_mib * MIB, f"peak {peak / MIB:.0f} MiB > {peak_mib} MiB"


@dataclass(frozen=True)
class Case:
    """One bad (or odd) input and the outcome it must end in.

    ``make(tmp)`` writes the input under ``tmp`` and returns the call to bound. Exactly one
    of ``raises`` (with ``match``, a regex searched in the message) and ``check`` (called
    with the result and ``tmp``; asserts the exact result) is given; ``warns``/``warn_match``
    add a warning the call must give; ``after(tmp)`` asserts what must hold afterwards
    (nothing lost: an old file intact, no temporary files left); ``env`` holds environment
    variables set for the call."""

    name: str
    kind: str
    make: Callable[[Path], Callable[[], object]]
    raises: type[BaseException] | None = None
    match: str = ""
    check: Callable[[object, Path], None] | None = None
    warns: type[Warning] | None = None
    warn_match: str = ""
    after: Callable[[Path], None] | None = None
    env: dict | None = None
    tier: str = "unit"
    root: bool = False
    seconds: int = 20
    peak_mib: float = 64

    def __post_init__(self):
        assert self.kind in CLASSES, self.kind
        assert (self.raises is None) != (self.check is None), self.name
        if self.raises is not None:
            from volplot.errors import VolplotError

            assert issubclass(self.raises, (VolplotError, SystemExit)), self.name


CASES: list[Case] = []


def holds(condition, message: str = "") -> None:
    """Assert inside a ``check`` or ``after`` lambda."""
    assert condition, message


def case(name: str, kind: str, **options):
    """Register the decorated ``make(tmp)`` as a corpus case."""
    def register(make):
        CASES.append(Case(name, kind, make, **options))
        return make
    return register


def load_cases() -> list[Case]:
    """Every registered case (importing the ``cases_*`` modules registers them)."""
    for module in pkgutil.iter_modules([str(Path(__file__).parent)]):
        if module.name.startswith("cases_"):
            importlib.import_module(f"{__name__}.{module.name}")
    names = [c.name for c in CASES]
    assert len(names) == len(set(names)), "two corpus cases share a name"
    return CASES


def cases_of(tier: str) -> list:
    """pytest parameters for the cases of ``tier``, with their names as ids."""
    return [pytest.param(c, id=c.name) for c in load_cases() if c.tier == tier]


def run(c: Case, tmp: Path) -> None:
    """Build ``c``'s input under ``tmp`` and assert the outcome it must end in."""
    if c.root and os.geteuid() != 0:
        if os.environ.get("CI") == "true":
            pytest.fail(f"{c.name} needs root, which CI has")
        pytest.skip("needs root (mounts, chattr, other users); CI runs it as root")
    call = c.make(tmp)
    with bounded(c.seconds, c.peak_mib), warnings.catch_warnings(record=True) as seen, \
            _environment(c.env or {}):
        warnings.simplefilter("always")
        if c.raises is not None:
            with pytest.raises(c.raises, match=c.match):
                call()
        else:
            result = call()
    if c.warns is not None:
        assert any(issubclass(w.category, c.warns) and _search(c.warn_match, str(w.message))
                   for w in seen), f"no {c.warns.__name__} matching {c.warn_match!r}: " \
                                   f"{[str(w.message) for w in seen]}"
    if c.check is not None:
        c.check(result, tmp)
    if c.after is not None:
        c.after(tmp)


@contextmanager
def _environment(variables: dict):
    old = {k: os.environ.get(k) for k in variables}
    os.environ.update(variables)
    try:
        yield
    finally:
        for k, v in old.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def _search(pattern: str, text: str) -> bool:
    import re

    return re.search(pattern, text) is not None
