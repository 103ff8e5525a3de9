"""The build probe (volplot.build_probe): a Blender that renders grid volumes passes it once
and keeps nothing from it; one that renders them black is refused before any plot render,
with an error naming the build (Debian's Blender 5.2.2: tests/blender/test_real_blender.py)."""

import bpy
import pytest

import volplot
from volplot import build_probe
from volplot.errors import RenderError

BLOCKS = ("scenes", "objects", "volumes", "materials", "cameras", "worlds", "images")


def counts():
    return {kind: len(getattr(bpy.data, kind)) for kind in BLOCKS}


def test_this_build_renders_grids_and_the_probe_leaves_nothing(empty_scene, monkeypatch):
    monkeypatch.setattr(build_probe, "_verdict", None)
    before, window_scene = counts(), bpy.context.window.scene
    brightest = build_probe._probe()
    assert brightest >= build_probe.SHOWS, brightest
    assert counts() == before and bpy.context.window.scene == window_scene
    build_probe.require_grid_volumes()
    assert build_probe._verdict is True


def test_a_build_that_renders_grids_black_is_refused(empty_scene, monkeypatch):
    monkeypatch.setattr(build_probe, "_verdict", None)
    monkeypatch.setattr(build_probe, "_probe", lambda: 0.0)  # what Debian's 5.2.2 renders
    p = volplot.plot("exp(-4*(x*x + y*y + z*z))", shape=(12, 12, 12), resolution=(16, 16))
    with pytest.raises(RenderError, match=r"renders OpenVDB grid volumes black: its Cycles "
                                          r"was built without NanoVDB") as err:
        p.render("check")
    assert bpy.app.version_string in str(err.value) and "blender.org" in str(err.value)
    with pytest.raises(RenderError, match="grid volumes black"):  # decided once per process
        p.check()
