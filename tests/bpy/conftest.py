"""bpy-tier fixtures: an empty scene per test, the built extension zip."""

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture
def empty_scene():
    """A new scene with no objects, made the window's scene; returns it. What earlier tests
    made is removed first (a test's own clean-up, not volplot's): object names, and with
    them Cycles' per-object random seeds, are then the same whatever ran before."""
    import bpy

    from volplot.scene import new_scene

    scene = new_scene()
    for kind in ("objects", "volumes", "materials", "cameras", "lights", "meshes", "images"):
        blocks = getattr(bpy.data, kind)
        for block in list(blocks):
            if kind != "images" or block.name != "Render Result":
                blocks.remove(block)
    for old in [s for s in bpy.data.scenes if s != scene]:
        bpy.data.scenes.remove(old)
    for world in [w for w in bpy.data.worlds if w != scene.world]:
        bpy.data.worlds.remove(world)
    return scene


@pytest.fixture
def blob(tmp_path):
    """``blob.npy`` in the test's folder: a 24³ Gaussian, elongated unevenly along the axes
    so that a turntable's frames differ."""
    import numpy as np

    x, y, z = np.meshgrid(*[np.linspace(-1, 1, 24)] * 3, indexing="ij")
    a = np.exp(-5 * (x**2 + 3 * y**2 + 1.5 * z**2)).astype(np.float32)
    np.save(tmp_path / "blob.npy", a)
    return tmp_path / "blob.npy"


@pytest.fixture(scope="session")
def built_zip(tmp_path_factory) -> Path:
    """The extension zip a Linux x86-64 user installs, built by tools/build.py as a release
    is (one zip per platform: ``volplot-<version>-linux_x64.zip`` and its siblings)."""
    out = tmp_path_factory.mktemp("dist")
    subprocess.run([sys.executable, str(ROOT / "tools" / "build.py"), "--output-dir", str(out)],
                   check=True, capture_output=True)
    zips = list(out.glob("volplot-*-linux_x64.zip"))
    assert len(zips) == 1, sorted(p.name for p in out.iterdir())
    return zips[0]
