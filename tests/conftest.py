"""Test tiers by folder (tests/unit → unit, tests/bpy → bpy, tests/blender → blender) and
shared fixtures. A test outside those folders must carry a tier marker itself."""

import os
from pathlib import Path

import pytest

TIERS = ("unit", "bpy", "blender")
ARTIFACTS = Path(__file__).resolve().parent.parent / "out" / "tests"


class _RootIsAFolder:
    """The repository root is the Blender extension, a package: pytest would import its
    ``__init__.py`` (for xunit set-up) under the checkout folder's name, which fails when that
    name is no Python identifier (``mktemp -d`` makes ``tmp.XXXX``). No test lives there, so
    it is collected as a plain folder."""

    @pytest.hookimpl(tryfirst=True)
    def pytest_collect_directory(self, path, parent):
        if path == parent.config.rootpath:
            return pytest.Dir.from_parent(parent, path=path)
        return None


def pytest_configure(config):
    config.pluginmanager.register(_RootIsAFolder(), "volplot-root-is-a-folder")


def pytest_collection_modifyitems(config, items):
    for item in items:
        parts = Path(str(item.fspath)).parts
        for tier in TIERS:
            if tier in parts:
                item.add_marker(getattr(pytest.mark, tier))
        if not any(item.get_closest_marker(t) for t in TIERS):
            raise pytest.UsageError(f"{item.nodeid} has no tier marker ({', '.join(TIERS)})")


@pytest.fixture(scope="session", autouse=True)
def _private_cache(tmp_path_factory):
    """Grids written by tests go to a temporary cache, never the user's (or to
    ``$VOLPLOT_TEST_GRIDS``, the folder tools/bpy_wheel.sh shares between two wheels)."""
    os.environ["VOLPLOT_CACHE"] = (os.environ.get("VOLPLOT_TEST_GRIDS")
                                   or str(tmp_path_factory.mktemp("volplot-cache")))


@pytest.fixture
def artifacts(request) -> Path:
    """A git-ignored folder for images a person may want to look at (out/tests/<test>)."""
    path = ARTIFACTS / request.node.name.replace("/", "_")
    path.mkdir(parents=True, exist_ok=True)
    return path


def _mount_tmpfs(folder: Path, options: str) -> bool:
    """Mount a tmpfs at ``folder`` (root only); whether it worked."""
    import subprocess

    if os.geteuid() != 0:
        return False
    folder.mkdir(parents=True, exist_ok=True)
    proc = subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(folder)],
                          capture_output=True)
    return proc.returncode == 0


def _unmount(folder: Path) -> None:
    """Detach the tmpfs by the system call itself: umount(8) needs a mount table, which a
    chroot without /proc (the real-Blender tier's) lacks."""
    import ctypes
    import ctypes.util

    libc = ctypes.CDLL(ctypes.util.find_library("c"), use_errno=True)
    if libc.umount2(str(folder).encode(), 2) != 0:  # MNT_DETACH
        raise OSError(ctypes.get_errno(), f"could not unmount the test tmpfs {folder}")


class FullDisk:
    """A folder whose file system has ``free`` bytes left: a 1 MiB tmpfs filled up (root),
    or else a file-size limit (RLIMIT_FSIZE) that fails writes past ``free`` bytes."""

    def __init__(self, folder: Path, mounted: bool):
        self.folder, self.mounted = folder, mounted

    def fill(self, free: int = 16 << 10) -> None:
        """Leave about ``free`` bytes for new files."""
        st = os.statvfs(self.folder)
        spare = st.f_bavail * st.f_frsize - free
        if self.mounted and spare > 0:
            with open(self.folder / "filler", "wb") as f:
                f.write(b"\0" * spare)

    def limit(self, free: int = 16 << 10):
        """A context in which writes past ``free`` bytes of a file fail (no-op on a tmpfs)."""
        import contextlib
        import resource
        import signal

        @contextlib.contextmanager
        def limited():
            if self.mounted:
                yield
                return
            old = resource.getrlimit(resource.RLIMIT_FSIZE)
            handler = signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
            resource.setrlimit(resource.RLIMIT_FSIZE, (free, old[1]))
            try:
                yield
            finally:
                resource.setrlimit(resource.RLIMIT_FSIZE, old)
                signal.signal(signal.SIGXFSZ, handler)

        return limited()


@pytest.fixture(params=["tmpfs", "rlimit"] if os.geteuid() == 0 else ["rlimit"])
def full_disk(request, tmp_path):
    """A folder on a nearly full file system (see FullDisk), both ways when root; fill() it
    after writing the files that must survive."""
    folder = tmp_path / "disk"
    mounted = request.param == "tmpfs" and _mount_tmpfs(folder, "size=1m")
    if request.param == "tmpfs" and not mounted:
        pytest.fail("root could not mount a tmpfs for the full-disk test")
    folder.mkdir(exist_ok=True)
    try:
        yield FullDisk(folder, mounted)
    finally:
        if mounted:
            _unmount(folder)


@pytest.fixture
def read_only_folder(tmp_path):
    """A folder that refuses writes: a read-only tmpfs (root), else mode 0555."""
    folder = tmp_path / "read-only"
    mounted = _mount_tmpfs(folder, "size=64k,ro")
    if not mounted:
        folder.mkdir(exist_ok=True)
        folder.chmod(0o555)
    try:
        yield folder
    finally:
        if mounted:
            _unmount(folder)
        else:
            folder.chmod(0o755)
