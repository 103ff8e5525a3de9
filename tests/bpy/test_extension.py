"""The built extension zip validates, installs into bpy, registers everything and
unregisters cleanly (issue: foundation)."""

import json
import os
import subprocess
import sys
import tomllib
from pathlib import Path

import volplot

ROOT = Path(__file__).resolve().parents[2]


def test_zip_is_named_by_version_and_excludes_dev_files(built_zip):
    import zipfile

    assert built_zip.name == f"volplot-{volplot.__version__}-linux_x64.zip"
    names = zipfile.ZipFile(built_zip).namelist()
    assert "blender_manifest.toml" in names and "__init__.py" in names
    assert any(n.startswith("wheels/cmap-") for n in names)
    assert not [n for n in names if n.split("/")[0] in ("tests", "bench", "docs", ".ci", "tools")]


def _blender_ext():
    """Blender's own extension tool (its wheel-platform and manifest rules)."""
    import importlib.util

    def load(name, path):
        spec = importlib.util.spec_from_file_location(name, path)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        return module

    build = load("volplot_tools_build", ROOT / "tools" / "build.py")
    return load("blender_ext", build.blender_ext())


def test_linux_zip_bundles_matplotlib_for_python_3_11_and_3_13_only(built_zip):
    """One zip per platform; the Linux x86-64 one holds matplotlib and its compiled
    dependencies for Blender's Python 3.11 and 3.13 and imageio-ffmpeg's Linux FFmpeg, no
    other platform's wheels, no numpy."""
    import zipfile

    ext = _blender_ext()
    version = volplot.__version__
    assert sorted(p.name for p in built_zip.parent.glob("volplot-*.zip")) == [
        f"volplot-{version}-{p}.zip"
        for p in ("linux_x64", "macos_arm64", "macos_x64", "windows_x64")]
    archive = zipfile.ZipFile(built_zip)
    wheels = [n.removeprefix("wheels/") for n in archive.namelist() if n.startswith("wheels/")]
    binary = [w for w in wheels if not w.endswith("-any.whl")]
    for name in ("matplotlib", "kiwisolver", "contourpy", "pillow"):
        for tag in ("cp311", "cp313"):
            found = [w for w in binary if w.startswith(f"{name}-") and f"-{tag}-{tag}-" in w]
            assert len(found) == 1 and "manylinux" in found[0], (name, tag, binary)
            assert found[0].endswith("_x86_64.whl"), found
    ffmpeg = [w for w in binary if w.startswith("imageio_ffmpeg-")]  # MP4s inside Blender
    assert len(ffmpeg) == 1 and "manylinux" in ffmpeg[0] and "-py3-none-" in ffmpeg[0]
    assert len(binary) == 9, binary
    for wheel in binary:  # Blender's own reading of each wheel's platform tag
        assert ext.blender_platforms_from_wheel_platform(
            wheel.removesuffix(".whl").split("-")[-1]) == ["linux-x64"], wheel
    assert not [w for w in wheels if w.lower().startswith("numpy-")]
    assert {"fonttools", "cycler", "pyparsing", "python_dateutil", "packaging"} <= {
        w.split("-")[0] for w in wheels}
    assert any(w.startswith("fonttools-") and w.endswith("-py3-none-any.whl") for w in wheels)
    manifest = tomllib.loads(archive.read("blender_manifest.toml").decode())
    ext.pkg_manifest_dict_apply_build_generated_table(manifest)  # as Blender reads it
    assert manifest["platforms"] == ["linux-x64"]
    assert sorted(manifest["wheels"]) == sorted(f"./wheels/{w}" for w in wheels)
    assert built_zip.stat().st_size < 90 * 2**20  # about 73 MiB: the wheels as PyPI serves them


def test_manifest_version_matches_library():
    manifest = tomllib.loads((ROOT / "blender_manifest.toml").read_text())
    assert manifest["version"] == volplot.__version__
    assert manifest["id"] == "volplot" and manifest["blender_version_min"] == "4.2.0"


def test_install_enable_twice_and_disable(built_zip, tmp_path):
    env = dict(os.environ, HOME=str(tmp_path))
    env.pop("BLENDER_USER_RESOURCES", None)
    proc = subprocess.run(
        [sys.executable, str(ROOT / "tests" / "bpy" / "install_check.py"), str(built_zip)],
        env=env, capture_output=True, text=True, timeout=300)
    line = next((ln for ln in proc.stdout.splitlines() if ln.startswith("FACTS ")), None)
    assert line, proc.stdout[-2000:] + proc.stderr[-2000:]
    facts = json.loads(line[6:])
    assert facts["enabled"]
    assert sorted(facts["registered"]) == sorted(facts["classes"])
    assert sorted(facts["registered_after_second_enable"]) == sorted(facts["classes"])
    assert facts["registered_after_disable"] == []
    assert {"add_expression", "frame_camera", "apply_preset"} <= set(facts["operators"])
    assert facts["volplot_is_addon"] and str(tmp_path) in facts["volplot_file"]
    assert facts["scene_settings"] and not facts["scene_settings_after_disable"]
    assert not facts["volplot_after_disable"]
    # the panel's one click: magma, opacity ramp from the 60th percentile
    assert facts["add_expression"] == ["FINISHED"]
    assert facts["ui_plot_alpha_at_vmin"] == 0.0 and facts["ui_plot_alpha_at_vmax"] > 0.99
    assert facts["check_render"] == ["FINISHED"]
    assert facts["settings_after_check"] == facts["settings_before_check"]  # nothing to undo
    # the panel's plot reads a culled grid; an edit that shows culled values switches
    # Cycles back to the full grid through the depsgraph handler, removed on disable
    assert facts["culled"] and facts["guard_registered"]
    assert facts["full_grid_after_edit"]
    assert not facts["guard_after_disable"]
