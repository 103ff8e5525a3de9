"""Plot.save writes a .blend that survives moving its folder and clearing the cache, and
never half-overwrites an existing one (issues: figures and provenance, do no harm)."""

import json
import shutil
import subprocess
import sys

import pytest

import volplot
import volplot.blend_save
from volplot.blend_save import check_blend
from volplot.errors import VolplotError, WriteError

REOPEN = """
import sys, json, bpy, volplot
bpy.ops.wm.open_mainfile(filepath=sys.argv[1])
obj = next(o for o in bpy.context.scene.objects if o.type == "VOLUME")
p = volplot.Plot.from_object(obj)
print("FACTS " + json.dumps({"filepath": obj.data.filepath, "rmse": p.check().rmse}))
"""


def test_a_saved_blend_works_after_moving_and_clearing_the_cache(empty_scene, tmp_path):
    p = volplot.plot("exp(-5*(x*x + y*y + z*z))", shape=(20, 20, 20), resolution=(32, 32),
                     opacity_from="20%")
    session_path = p.object.data.filepath
    saved = p.save(tmp_path / "project" / "plot.blend")
    assert p.object.data.filepath == session_path  # the open session is not redirected
    grids = sorted(f.name for f in (saved.parent / "plot_grids").iterdir())
    assert grids and all(g.endswith(".vdb") for g in grids)
    moved = tmp_path / "moved"
    shutil.move(saved.parent, moved)
    empty_cache = tmp_path / "no-cache"
    proc = subprocess.run([sys.executable, "-c", REOPEN, str(moved / "plot.blend")],
                          capture_output=True, text=True, timeout=300,
                          env={**__import__("os").environ, "VOLPLOT_CACHE": str(empty_cache)})
    line = next((ln for ln in proc.stdout.splitlines() if ln.startswith("FACTS ")), None)
    assert line, proc.stdout[-2000:] + proc.stderr[-2000:]
    facts = json.loads(line[6:])
    assert facts["filepath"].startswith("//plot_grids/") and facts["rmse"] < 1e-3
    assert not empty_cache.exists() or not list(empty_cache.rglob("*.vdb"))


def test_a_full_disk_keeps_the_old_blend(empty_scene, full_disk, monkeypatch):
    p = volplot.plot("x*y*z", shape=(12, 12, 12), resolution=(16, 16))
    target = full_disk.folder / "plot.blend"
    p.save(target)
    good = target.read_bytes()
    check_blend(target)
    full_disk.fill(free=8 << 10)
    big = volplot.plot("sin(9*x)*cos(7*y)*z", shape=(48, 48, 48), resolution=(16, 16),
                       name="big")
    save = volplot.blend_save._save_copy

    def limited(path):  # without a tmpfs, the file-size limit holds for this writer only
        with full_disk.limit(8 << 10):
            return save(path)

    monkeypatch.setattr(volplot.blend_save, "_save_copy", limited)
    with pytest.raises((WriteError, VolplotError)):
        big.save(target)
    assert target.read_bytes() == good
    assert not [f for f in full_disk.folder.rglob("*.part*")]


def test_only_blend_files(empty_scene, tmp_path):
    p = volplot.plot("x", shape=(8, 8, 8), resolution=(8, 8))
    with pytest.raises(VolplotError, match="must end in .blend"):
        p.save(tmp_path / "plot.blnd")
