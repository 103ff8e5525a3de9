"""Shared pieces of the reader cases (``cases_readers_*.py``): the two entry points, checks
for exactly read volumes and headers, a call run as another user, and byte surgery."""

from __future__ import annotations

import os
import pickle
import signal

import numpy as np

import volplot
from volplot.errors import ReaderError

ENTRIES = {"load": volplot.load, "info": volplot.readers.info}
NOBODY = 65534


def call(entry: str, path, **options):
    """The zero-argument call of ``volplot.load`` or ``volplot.readers.info``."""
    return lambda: ENTRIES[entry](path, **options)


def exact(xyz, spacing=(1.0, 1.0, 1.0), origin=(0.0, 0.0, 0.0), units=None, dtype=None):
    """A check: the Volume holds exactly the ``[x, y, z]`` values ``xyz``, with exactly this
    spacing, origin (and units and stored dtype, where given)."""
    def check(v, tmp):
        assert isinstance(v, volplot.Volume), type(v)
        np.testing.assert_array_equal(v.array(), np.asarray(xyz))
        assert v.spacing == tuple(float(s) for s in spacing), v.spacing
        assert v.origin == tuple(float(o) for o in origin), v.origin
        assert units is None or v.units == units, v.units
        stored = getattr(v.data, "source", v.data)  # what Volume.data converts, if anything
        assert dtype is None or stored.dtype == np.dtype(dtype), stored.dtype
    return check


def frames(*xyz):
    """A check: a list of Volumes holding exactly these ``[x, y, z]`` arrays, in order."""
    def check(vols, tmp):
        assert isinstance(vols, list) and len(vols) == len(xyz), vols
        for v, a in zip(vols, xyz):
            np.testing.assert_array_equal(v.array(), np.asarray(a))
    return check


def described(shape, **entries):
    """A check of ``info``'s dictionary: the shape and the given entries, exactly."""
    def check(d, tmp):
        assert d["shape"] == tuple(shape), d
        for key, value in entries.items():
            assert d[key] == value, (key, d[key])
    return check


def patched(data: bytes, offset: int, new: bytes) -> bytes:
    """``data`` with ``new`` written over it at ``offset``."""
    return data[:offset] + new + data[offset + len(new):]


def as_user(fn, folder, uid: int = NOBODY):
    """Run ``fn`` in a forked child that has changed into ``folder`` and then to user
    ``uid`` (root only); re-raise a ReaderError it ends in, any other error as a
    RuntimeError naming its type."""
    r, w = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child: never returns into the test run
        os.close(r)
        try:
            os.chdir(folder)
            os.setgid(uid)
            os.setuid(uid)
            fn()
            out = ("", "")
        except BaseException as exc:  # noqa: BLE001 - reported to the parent
            out = (type(exc).__name__, str(exc))
        os.write(w, pickle.dumps(out))
        os._exit(0)
    os.close(w)
    try:
        with os.fdopen(r, "rb") as f:
            kind, text = pickle.loads(f.read())
    finally:  # the child has written (or the case's time ran out): never leave it running
        os.kill(pid, signal.SIGKILL)
        os.waitpid(pid, 0)
    if kind == "ReaderError":
        raise ReaderError(text)
    if kind:
        raise RuntimeError(f"{kind}: {text}")
