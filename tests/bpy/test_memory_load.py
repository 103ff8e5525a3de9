"""Memory and registration do not leak (issue: bad input and faults, class 7): fifty plots
rendered and deleted in one process give back what volplot holds, and registering and
unregistering the extension again and again leaves Blender as it was."""

import ctypes
import gc
import importlib.util
import os
import sys
import tracemalloc
from pathlib import Path

import bpy
import numpy as np
import pytest

import volplot
from volplot.scene import grid_file

ROOT = Path(__file__).resolve().parents[2]
BLOCKS = ("objects", "volumes", "materials", "images", "node_groups", "textures", "cameras",
          "lights", "worlds", "scenes")
MIB = 2**20


def rss() -> float:
    """Resident bytes, after glibc has given its free pages back (malloc_trim): without it
    the baseline's slope swung between 2 and 4 MiB per file from run to run, with it both
    slopes are straight lines (4.4 MiB per file, 4.5 per plot here)."""
    ctypes.CDLL("libc.so.6").malloc_trim(0)
    return int(open("/proc/self/statm").read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def counts() -> dict:
    return {kind: len(getattr(bpy.data, kind)) for kind in BLOCKS}


def blender_keeps(path: Path, scene) -> None:
    """What Blender alone does with a grid file: a Volume reading it, rendered by Cycles
    (16 px, one sample), then removed."""
    data = bpy.data.volumes.new("baseline")
    data.filepath = str(path)
    obj = bpy.data.objects.new("baseline", data)
    camera = bpy.data.objects.new("baseline camera", bpy.data.cameras.new("baseline camera"))
    camera.location, camera.rotation_euler = (0.5, -3.0, 0.5), (1.5708, 0.0, 0.0)
    for o in (obj, camera):
        scene.collection.objects.link(o)
    scene.camera, scene.render.engine = camera, "CYCLES"
    scene.render.resolution_x = scene.render.resolution_y = 16
    scene.cycles.samples = 1
    bpy.ops.render.render(scene=scene.name)
    cam_data = camera.data
    bpy.data.objects.remove(obj)
    bpy.data.objects.remove(camera)
    bpy.data.volumes.remove(data)
    bpy.data.cameras.remove(cam_data)
    bpy.context.evaluated_depsgraph_get().update()


def slope(values) -> float:
    return float(np.polyfit(np.arange(len(values)), values, 1)[0])


@pytest.mark.slow
def test_fifty_plots_rendered_and_deleted_give_their_memory_back(empty_scene, tmp_path):
    """Half the plots are deleted with Plot.remove, half as a user does in Blender (delete
    the object, then File ▸ Clean Up ▸ Purge). Afterwards the data-blocks are as before and
    Python's heap is back where it started; the process keeps no more per plot than
    Blender alone keeps for a grid file of the same size that it rendered (measured first,
    in this process: Blender keeps every grid file it evaluated until it quits)."""
    side, plots = 64, 50
    rng = np.random.default_rng(0)
    baseline = []
    for _ in range(12):
        vol = volplot.Volume.from_array(rng.random((side,) * 3, dtype=np.float32),
                                        name="density")
        blender_keeps(grid_file(vol, tmp_path), empty_scene)
        gc.collect()
        baseline.append(rss())
    before = None  # after the first plot: the scene camera it adds is reused by the others
    tracemalloc.start()
    heap0, kept = None, []
    for i in range(plots):
        p = volplot.plot(rng.random((side,) * 3, dtype=np.float32), resolution=(16, 16),
                         name=f"plot{i}", cull=False)
        image = p.render("preview", resolution=(16, 16), samples=1).rgba
        assert image[..., 3].max() > 0.05  # it did render the volume
        if i % 2:
            p.remove()
        else:
            bpy.data.objects.remove(p.object)
            bpy.data.orphans_purge(do_recursive=True)
        del p, image
        bpy.context.evaluated_depsgraph_get().update()
        gc.collect()
        if heap0 is None:
            heap0, before = tracemalloc.get_traced_memory()[0], counts()
        kept.append(rss())
    heap = tracemalloc.get_traced_memory()[0] - heap0
    tracemalloc.stop()
    assert counts() == before
    assert heap < 2 * MIB, f"Python's heap grew {heap / MIB:.1f} MiB over {plots} plots"
    per_plot, per_file = slope(kept[5:]), slope(baseline[2:])
    grid = side**3 * 4
    assert per_plot < 1.5 * per_file + 0.25 * grid, (
        f"{per_plot / MIB:.2f} MiB kept per plot; Blender keeps {per_file / MIB:.2f} MiB per "
        f"grid file")


def _extension():
    name = "volplot_leak_test"
    spec = importlib.util.spec_from_file_location(name, ROOT / "__init__.py",
                                                  submodule_search_locations=[str(ROOT)])
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


def _blender_state() -> dict:
    """What an extension can leave behind: handlers, registered types, properties, menu
    entries, preview collections and the ``volplot`` module alias. (Timers: the extension
    registers one only while a check runs, tests/bpy/test_ui.py.)"""
    import bpy.utils.previews

    handlers = {name: len(getattr(bpy.app.handlers, name)) for name in dir(bpy.app.handlers)
                if isinstance(getattr(bpy.app.handlers, name), list)}
    types = sorted(n for n in dir(bpy.types) if "VOLPLOT" in n.upper())
    menus = {name: [f.__module__ for f in getattr(menu.draw, "_draw_funcs", ())
                    if "volplot" in (f.__module__ or "")]
             for name, menu in ((n, getattr(bpy.types, n)) for n in dir(bpy.types)
                                if n.endswith(tuple(f"_MT_{m}" for m in ("file_import", "add",
                                                                          "volume_add"))))}
    props = [p for p in ("volplot_settings", "volplot")
             for owner in (bpy.types.Object, bpy.types.Scene) if hasattr(owner, p)]
    return {"handlers": handlers, "types": types, "menus": menus, "props": props,
            "previews": len(getattr(bpy.utils.previews, "_uuid_open", ())),
            "module": sys.modules.get("volplot")}


def test_register_and_unregister_again_and_again_leaves_nothing_behind():
    module = _extension()
    before = _blender_state()
    module.register()
    registered = _blender_state()
    assert registered["types"] and registered["props"] and any(registered["menus"].values())
    assert registered["handlers"]["depsgraph_update_post"] > \
        before["handlers"]["depsgraph_update_post"]
    module.unregister()
    tracemalloc.start()
    for cycle in range(20):
        module.register()
        assert _blender_state() == registered, f"cycle {cycle}: registering again differs"
        module.unregister()
        assert _blender_state() == before, f"cycle {cycle}: unregister left something"
        if cycle == 4:
            gc.collect()
            heap0 = tracemalloc.get_traced_memory()[0]
    gc.collect()
    heap = tracemalloc.get_traced_memory()[0] - heap0
    tracemalloc.stop()
    assert heap < 256 * 1024, f"15 register/unregister cycles kept {heap / 1024:.0f} KiB"
