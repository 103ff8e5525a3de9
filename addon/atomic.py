"""Atomic file replacement: write to a temporary path, then rename it over the target.

The temporary path is a fresh random name next to the target, so the writer creates the
file: a file that ``mkstemp`` made and the writer then truncates to zero is flushed to disk
by ext4 when it is closed (``auto_da_alloc``), which cost 6 % of a 512³ OpenVDB write.

>>> import pathlib, tempfile
>>> target = pathlib.Path(tempfile.mkdtemp()) / "a.txt"
>>> with replacing(target) as tmp:
...     _ = tmp.write_text("done")
>>> target.read_text()
'done'
"""

from __future__ import annotations

import errno
import os
import re
import secrets
import shutil
import stat
from contextlib import contextmanager, suppress
from pathlib import Path

from .errors import WriteError

_CAUSES = {errno.ENOSPC: "the disk is full", errno.EDQUOT: "the disk quota is exceeded",
           errno.EFBIG: "the file is larger than this system allows",
           errno.EROFS: "the folder is on a read-only file system",
           errno.EACCES: "permission denied", errno.EPERM: "permission denied"}


@contextmanager
def replacing(path, check=None):
    """Yield a temporary path (same folder and suffix, a random name that does not exist)
    that replaces ``path`` when the block succeeds, with ``path``'s permissions.

    Before the rename the temporary file must exist, be non-empty and pass ``check(tmp)``
    (which raises :class:`WriteError` for an incomplete file: writers such as OpenVDB do
    not report a full disk). On any error ``path`` is left as it was, the temporary file is
    removed, and file-system errors come back as a :class:`WriteError` that names ``path``
    and the cause.
    """
    path = Path(os.path.realpath(path))  # through symbolic links: the link stays a link
    _check_target(path)
    if not os.access(path.parent, os.W_OK):
        raise WriteError(f"cannot write {path}: {path.parent} is not writable "
                         f"({_cause(path.parent)}); choose another folder")
    while True:  # 64 random bits: a second try is all but impossible
        tmp = _temporary(path, secrets.token_hex(8))
        if not tmp.exists():
            break
    try:
        try:
            yield tmp
            if not tmp.is_file() or tmp.stat().st_size == 0:
                raise WriteError(f"could not write {path}: the writer produced "
                                 f"{'an empty file' if tmp.is_file() else 'no file'} "
                                 f"({_space(path.parent)}); {path.name} is unchanged")
            if check is not None:
                try:
                    check(tmp)
                except WriteError as exc:
                    raise WriteError(f"could not write {path}: {exc}; {path.name} is "
                                     "unchanged") from None
            if path.exists():
                shutil.copymode(path, tmp)  # the replaced file keeps its permissions
            os.replace(tmp, path)
        except WriteError:
            raise
        except OSError as exc:
            cause = _CAUSES.get(exc.errno, exc.strerror or str(exc))
            raise WriteError(f"could not write {path}: {cause}; {path.name} is unchanged "
                             f"({exc})") from exc
    finally:  # a folder that refuses the clean-up must not hide the real error
        with suppress(OSError):
            tmp.unlink(missing_ok=True)


def _temporary(path: Path, token: str) -> Path:
    """The temporary name :func:`replacing` writes ``path`` under (hidden, same suffix)."""
    return path.with_name(f".{path.stem}.{token}.part{path.suffix}")


def remove_leftovers(path) -> list[Path]:
    """Remove the temporary files that writers of ``path`` killed inside :func:`replacing`
    left behind (a killed process runs no clean-up); the paths removed."""
    path = Path(os.path.realpath(path))
    pattern = re.compile(re.escape(_temporary(path, "@").name).replace("@", "[0-9a-f]{16}"))
    if not path.parent.is_dir():
        return []
    found = [p for p in path.parent.glob(f".{path.stem}.*.part{path.suffix}")
             if pattern.fullmatch(p.name)]
    for p in found:
        with suppress(OSError):
            p.unlink()
    return found


def _check_target(path: Path) -> None:
    """Refuse a target that is a folder, or whose folder is missing, a file, or out of this
    user's reach."""
    folder = path.parent
    if os.path.isdir(path):
        raise WriteError(f"cannot write {path}: it is a folder; give a file name, such as "
                         f"{path / ('out' + (path.suffix or '.vdb'))}")
    try:
        mode = os.stat(folder).st_mode
    except FileNotFoundError:
        what = "does not exist; create it first or choose another"
    except NotADirectoryError:
        what = "is inside a file, not a folder; choose another"
    except PermissionError:
        what = "cannot be reached (permission denied); choose a folder of your own"
    else:
        if stat.S_ISDIR(mode):
            return
        what = "is a file, not a folder; choose another"
    raise WriteError(f"cannot write {path}: the folder {folder} {what}")


def incomplete(path) -> WriteError:
    """The error for a file that a check found incomplete (:func:`replacing` adds which
    target it was for)."""
    return WriteError(f"the file was written incompletely ({_space(Path(path).parent)})")


def _cause(folder: Path) -> str:
    try:
        if os.statvfs(folder).f_flag & os.ST_RDONLY:
            return "a read-only file system"
    except OSError as exc:
        return exc.strerror or str(exc)
    return "permission denied" if folder.exists() else "it does not exist"


def _space(folder: Path) -> str:
    try:
        st = os.statvfs(folder)
    except OSError:
        return "the folder cannot be inspected"
    free = st.f_bavail * st.f_frsize
    if free < 1 << 20:
        return f"the disk is full: {free} bytes free in {folder}"
    return f"{free / 2**30:.1f} GiB free in {folder}"
