"""bpy-tier fixtures: an empty scene per test, the built extension zip."""

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture
def empty_scene():
    """A new scene with no objects, made the window's scene; returns it."""
    from volplot.scene import new_scene

    return new_scene()


@pytest.fixture(scope="session")
def built_zip(tmp_path_factory) -> Path:
    """The extension zip, built by tools/build.py as a release is."""
    out = tmp_path_factory.mktemp("dist")
    subprocess.run([sys.executable, str(ROOT / "tools" / "build.py"), "--output-dir", str(out)],
                   check=True, capture_output=True)
    zips = list(out.glob("volplot-*.zip"))
    assert len(zips) == 1
    return zips[0]
