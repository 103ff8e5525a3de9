"""File ▸ Import ▸ Volume in the installed extension, with the reader libraries taken from
the extension's bundled wheels only (issue: read the volume files scientists have).

pytest writes small files and runs this module as a script in a fresh bpy process with HOME
pointed at a temporary folder: ``python test_import_operator.py ZIP FOLDER`` installs the
built zip, runs ``bpy.ops.volplot.import_volume`` and prints JSON facts.
"""

import importlib.abc
import importlib.machinery
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
#: Top-level modules of the wheels blender_manifest.toml bundles.
BUNDLED = ("cmap", "pydicom", "nrrd", "mrcfile", "tifffile", "nibabel", "typing_extensions",
           "packaging")
READER_FILES = ("c.nrrd", "d.mrc", "e.tif")


class _BundledOnly(importlib.abc.MetaPathFinder):
    """Find the bundled modules in the extension's site-packages and nowhere else, as in a
    Blender whose own Python lacks them (the venv has them too, earlier on sys.path)."""

    def __init__(self, site: str):
        self.site = site

    def find_spec(self, name, path=None, target=None):
        if path is not None or name not in BUNDLED:
            return None
        spec = importlib.machinery.PathFinder.find_spec(name, [self.site])
        if spec is None:
            raise ModuleNotFoundError(f"{name} is not in {self.site}", name=name)
        return spec


def _objects(bpy) -> list[str]:
    return sorted(o.name for o in bpy.data.objects)


def _menu_entries(bpy) -> list[str]:
    funcs = getattr(bpy.types.TOPBAR_MT_file_import.draw, "_draw_funcs", [])
    return [f.__name__ for f in funcs if f.__module__.endswith("volplot.operators.importing")]


def _import(bpy, path: Path, **props) -> dict:
    """Run the operator on one file: its result or error, and what it added."""
    before = _objects(bpy)
    try:
        fact = {"result": sorted(bpy.ops.volplot.import_volume(filepath=str(path), **props))}
    except RuntimeError as exc:
        fact = {"result": ["CANCELLED"], "error": str(exc)}
    fact["before"], fact["after"] = before, _objects(bpy)
    fact["added"] = {bpy.data.objects[n].type: n for n in sorted(set(fact["after"]) - set(before))}
    return fact


def _colour_errors(bpy, name: str) -> dict:
    """Largest difference of the material's read-back colours from two colormaps."""
    import volplot
    from volplot.node_tree import read_material

    tf, _, _ = read_material(bpy.data.objects[name].data.materials[0])
    s = np.linspace(tf.vmin, tf.vmax, 9)
    rgb = tf.evaluate(s)[0]
    return {cmap: float(np.abs(rgb - volplot.TransferFunction.from_colormap(
        cmap, vmin=tf.vmin, vmax=tf.vmax).evaluate(s)[0]).max()) for cmap in ("magma", "viridis")}


def _facts(zip_path: str, folder: Path) -> dict:
    import bpy

    site = os.path.join(bpy.utils.user_resource("EXTENSIONS"), ".local", "lib",
                        f"python{sys.version_info.major}.{sys.version_info.minor}",
                        "site-packages")
    preloaded = sorted({m.split(".")[0] for m in sys.modules} & set(BUNDLED))
    sys.meta_path.insert(0, _BundledOnly(site))
    bpy.ops.extensions.package_install_files(filepath=zip_path, repo="user_default",
                                             enable_on_install=True)
    import volplot

    facts = {"site": site, "preloaded": preloaded, "volplot_file": volplot.__file__,
             "menu": _menu_entries(bpy),
             "modules": {m: importlib.import_module(m).__file__ for m in BUNDLED},
             "shapes": {f: list(volplot.readers.load(folder / f).shape) for f in READER_FILES}}
    for name in ("a.npy", "b.nii"):
        fact = facts[name] = _import(bpy, folder / name, cmap="magma")
        if "VOLUME" in fact["added"]:
            fact["colour_error"] = _colour_errors(bpy, fact["added"]["VOLUME"])
    facts["corrupt"] = _import(bpy, folder / "x.nii", cmap="magma")
    facts["bad_cmap"] = _import(bpy, folder / "a.npy", cmap="no-such-colormap")
    bpy.ops.preferences.addon_disable(module="bl_ext.user_default.volplot")
    facts["menu_after_disable"] = _menu_entries(bpy)
    return facts


@pytest.fixture(scope="module")
def facts(tmp_path_factory) -> dict:
    import mrcfile
    import nibabel
    import nrrd
    import tifffile

    dist, folder = tmp_path_factory.mktemp("dist"), tmp_path_factory.mktemp("files")
    build = subprocess.run([sys.executable, str(ROOT / "tools" / "build.py"), "--output-dir",
                            str(dist)], capture_output=True, text=True)
    assert build.returncode == 0, build.stdout[-2000:] + build.stderr[-2000:]
    zip_path, = dist.glob("volplot-*-linux_x64.zip")
    x, y, z = np.meshgrid(*(np.linspace(-1, 1, n) for n in (10, 11, 12)), indexing="ij")
    field = np.exp(-4 * (x**2 + y**2 + z**2)).astype(np.float32)
    np.save(folder / "a.npy", field)
    nibabel.Nifti1Image(field, np.diag([2.0, 2.0, 3.0, 1.0])).to_filename(folder / "b.nii")
    nrrd.write(str(folder / "c.nrrd"), field)
    with mrcfile.new(folder / "d.mrc") as mrc:
        mrc.set_data(field.transpose(2, 1, 0).copy())
        mrc.voxel_size = 1.5
    tifffile.imwrite(folder / "e.tif", field.transpose(2, 1, 0))
    (folder / "x.nii").write_bytes(b"garbage")
    home = tmp_path_factory.mktemp("home")
    env = dict(os.environ, HOME=str(home))
    env.pop("BLENDER_USER_RESOURCES", None)
    proc = subprocess.run([sys.executable, __file__, str(zip_path), str(folder)], env=env,
                          capture_output=True, text=True, timeout=300)
    line = next((ln for ln in proc.stdout.splitlines() if ln.startswith("FACTS ")), None)
    assert line, proc.stdout[-2000:] + proc.stderr[-2000:]
    return {**json.loads(line[6:]), "home": str(home), "folder": str(folder)}


def test_bundled_wheels_provide_the_reader_libraries(facts):
    assert facts["preloaded"] == [] and facts["home"] in facts["site"]
    assert facts["home"] in facts["volplot_file"]
    for module, path in facts["modules"].items():
        assert path.startswith(facts["site"]), (module, path)
    assert facts["shapes"] == {f: [10, 11, 12] for f in READER_FILES}


@pytest.mark.parametrize("name, added", [
    ("a.npy", {"CAMERA": "volplot camera", "VOLUME": "a"}),
    ("b.nii", {"VOLUME": "b"}),  # the second import reuses the volplot camera
])
def test_import_adds_a_volume_named_after_the_file_with_the_colormap(facts, name, added):
    fact = facts[name]
    assert fact["result"] == ["FINISHED"], fact.get("error")
    assert fact["added"] == added
    assert fact["after"] == sorted([*fact["before"], *added.values()])
    assert fact["colour_error"]["magma"] < 0.02 < 0.1 < fact["colour_error"]["viridis"]


def test_corrupt_file_is_reported_by_name_and_changes_nothing(facts):
    fact = facts["corrupt"]
    assert fact["result"] == ["CANCELLED"]
    assert str(Path(facts["folder"]) / "x.nii") in fact["error"]
    assert fact["after"] == fact["before"]


def test_failed_plot_leaves_the_scene_as_it_was(facts):
    fact = facts["bad_cmap"]
    assert fact["result"] == ["CANCELLED"] and "no-such-colormap" in fact["error"]
    assert fact["after"] == fact["before"]


def test_file_import_menu_entry_comes_and_goes(facts):
    assert facts["menu"] == ["_menu_import"]
    assert facts["menu_after_disable"] == []


if __name__ == "__main__":
    print("FACTS " + json.dumps(_facts(sys.argv[1], Path(sys.argv[2]))))
