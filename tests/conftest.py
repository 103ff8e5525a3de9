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
    """Grids written by tests go to a temporary cache, never the user's."""
    os.environ["VOLPLOT_CACHE"] = str(tmp_path_factory.mktemp("volplot-cache"))


@pytest.fixture
def artifacts(request) -> Path:
    """A git-ignored folder for images a person may want to look at (out/tests/<test>)."""
    path = ARTIFACTS / request.node.name.replace("/", "_")
    path.mkdir(parents=True, exist_ok=True)
    return path
