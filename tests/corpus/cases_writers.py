"""Corpus: faults while writing grids and transfer functions — the target is a folder, its
folder is missing, read-only, full, immutable or another user's. Every write ends in a
``WriteError`` naming the path and the fix, and nothing is lost: the old file is intact and
no temporary file is left. Cases marked ``root`` mount file systems, set ``chattr +i`` or
drop to another user (CI runs as root)."""

import ctypes
import ctypes.util
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np

import volplot
from corpus import case, holds
from volplot.errors import VDBError, WriteError

OLD = np.arange(8, dtype=np.float32).reshape(2, 2, 2)
NEW = volplot.Volume.from_array(np.ones((3, 3, 3), np.float32))
TF = volplot.TransferFunction.from_colormap("gray", 0.0, 1.0)


def write(kind, path):
    """The write under test: a .vdb grid or a transfer-function JSON."""
    if kind == "vdb":
        return lambda: volplot.write_vdb(path, NEW)
    return lambda: TF.to_json(path)


def _old(kind, path):
    if kind == "vdb":
        volplot.write_vdb(path, volplot.Volume.from_array(OLD))
    else:
        volplot.TransferFunction.from_colormap("magma", 0.0, 2.0).to_json(path)
    return path.read_bytes()


def intact(path, data):
    """After: ``path`` holds ``data`` and its folder no temporary files."""
    def after(tmp):
        assert path.read_bytes() == data
        left = [p.name for p in path.parent.iterdir() if p.name != path.name
                and p.name != "filler"]
        assert left == [], left
    return after


def _mount(folder, options):
    folder.mkdir(parents=True, exist_ok=True)
    subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(folder)], check=True)


def unmount(folder):
    libc = ctypes.CDLL(ctypes.util.find_library("c"), use_errno=True)
    libc.umount2(str(folder).encode(), 2)


def _as_nobody(call):
    """Run ``call`` in a child process as user 65534; re-raise its exception here."""
    import pickle

    def run():
        r, w = os.pipe()
        pid = os.fork()
        if pid == 0:  # the child: drop root, call, report
            os.close(r)
            try:
                os.setgid(65534)
                os.setuid(65534)
                call()
                out = None
            except BaseException as exc:  # noqa: BLE001 - sent to the parent as is
                out = exc
            os.write(w, pickle.dumps(out))
            os._exit(0)
        os.close(w)
        with os.fdopen(r, "rb") as f:
            data = f.read()
        os.waitpid(pid, 0)
        exc = pickle.loads(data)
        if exc is not None:
            raise exc
    return run


for kind in ("vdb", "json"):
    name = f"out.{kind}"

    @case(f"write {kind}: the target is a folder", "faults", raises=WriteError,
          match=rf"{name}: it is a folder; give a file name")
    def _(tmp, kind=kind, name=name):
        (tmp / name).mkdir()
        return write(kind, tmp / name)

    @case(f"write {kind}: its folder does not exist", "faults", raises=WriteError,
          match=r"the folder .*missing does not exist; create it first")
    def _(tmp, kind=kind, name=name):
        return write(kind, tmp / "missing" / name)

    @case(f"write {kind}: its folder is a file", "faults", raises=WriteError,
          match=r"the folder .*afile is a file, not a folder")
    def _(tmp, kind=kind, name=name):
        (tmp / "afile").write_text("x")
        return write(kind, tmp / "afile" / name)

    state = {}

    @case(f"write {kind}: an immutable old file (chattr +i)", "faults", raises=WriteError,
          match=r"not writable|permission|immutable|not permitted", root=True,
          after=lambda tmp, name=name, state=state: (
              subprocess.run(["chattr", "-i", str(tmp / name)], check=True),
              intact(tmp / name, state["old"])(tmp)))
    def _(tmp, kind=kind, name=name, state=state):
        state["old"] = _old(kind, tmp / name)
        subprocess.run(["chattr", "+i", str(tmp / name)], check=True)
        return write(kind, tmp / name)

    @case(f"write {kind}: an immutable folder (chattr +i)", "faults", raises=WriteError,
          match=r"not writable", root=True,
          after=lambda tmp, name=name, state=state: (
              subprocess.run(["chattr", "-i", str(tmp / "locked")], check=True),
              intact(tmp / "locked" / name, state["old"])(tmp)))
    def _(tmp, kind=kind, name=name, state=state):
        (tmp / "locked").mkdir()
        state["old"] = _old(kind, tmp / "locked" / name)
        subprocess.run(["chattr", "+i", str(tmp / "locked")], check=True)
        return write(kind, tmp / "locked" / name)

    @case(f"write {kind}: a read-only file system", "faults", raises=WriteError,
          match=r"not writable.*read-only", root=True,
          after=lambda tmp: (unmount(tmp / "ro"),))
    def _(tmp, kind=kind, name=name):
        _mount(tmp / "ro", "size=64k,ro")
        return write(kind, tmp / "ro" / name)

    @case(f"write {kind}: a full disk keeps the old file", "faults", raises=WriteError,
          match=r"full|no space|No space", root=True,
          after=lambda tmp, name=name, state=state: (
              intact(tmp / "disk" / name, state["old"])(tmp), unmount(tmp / "disk")))
    def _(tmp, kind=kind, name=name, state=state):
        _mount(tmp / "disk", "size=256k")
        state["old"] = _old(kind, tmp / "disk" / name)
        st = os.statvfs(tmp / "disk")
        (tmp / "disk" / "filler").write_bytes(b"\0" * (st.f_bavail * st.f_frsize))
        big = volplot.Volume.from_array(np.random.default_rng(0).random((40, 40, 40),
                                                                      dtype=np.float32))
        if kind == "vdb":
            return lambda: volplot.write_vdb(tmp / "disk" / name, big)
        return write(kind, tmp / "disk" / name)

    @case(f"write {kind}: a folder another user cannot enter", "faults", raises=WriteError,
          match=r"private cannot be reached \(permission denied\)", root=True)
    def _(tmp, kind=kind, name=name):
        (tmp / "private").mkdir(mode=0o700)
        return _as_nobody(write(kind, tmp / "private" / name))

    @case(f"write {kind}: another user's folder keeps their file", "faults", raises=WriteError,
          match=r"(?i)not writable \(permission denied\)", root=True,
          after=lambda tmp, name=name, state=state: (
              intact(state["folder"] / name, state["old"])(tmp),
              shutil.rmtree(state["folder"])))
    def _(tmp, kind=kind, name=name, state=state):
        state["folder"] = folder = Path(tempfile.mkdtemp(dir="/tmp"))  # others may enter
        folder.chmod(0o755)
        state["old"] = _old(kind, folder / name)
        return _as_nobody(write(kind, folder / name))


@case("write vdb: overwrite=False keeps an existing grid", "faults", raises=VDBError,
      match=r"exists.*overwrite")
def _(tmp):
    _old("vdb", tmp / "g.vdb")
    return lambda: volplot.write_vdb(tmp / "g.vdb", NEW, overwrite=False)


@case("write vdb: over a symbolic link writes its target", "accepted",
      check=lambda r, tmp: holds((tmp / "link.vdb").is_symlink()
                                 and volplot.read_vdb(tmp / "real.vdb").shape == (3, 3, 3)))
def _(tmp):
    _old("vdb", tmp / "real.vdb")
    (tmp / "link.vdb").symlink_to(tmp / "real.vdb")
    return lambda: volplot.write_vdb(tmp / "link.vdb", NEW)


@case("write vdb: a suffix other than .vdb", "faults", raises=VDBError, match=r"\.vdb")
def _(tmp):
    return lambda: volplot.write_vdb(tmp / "grid.nii", NEW)
