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

    assert built_zip.name == f"volplot-{volplot.__version__}.zip"
    names = zipfile.ZipFile(built_zip).namelist()
    assert "blender_manifest.toml" in names and "__init__.py" in names
    assert any(n.startswith("wheels/cmap-") for n in names)
    assert not [n for n in names if n.split("/")[0] in ("tests", "bench", "docs", ".ci", "tools")]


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
    # the panel's plot reads a culled grid; an edit that shows culled values switches
    # Cycles back to the full grid through the depsgraph handler, removed on disable
    assert facts["culled"] and facts["guard_registered"]
    assert facts["full_grid_after_edit"]
    assert not facts["guard_after_disable"]
