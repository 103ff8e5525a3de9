"""Shared by the bpy and blender tiers: run tests/user_session.py in a Blender and check
that the user's Blender came out of it unharmed."""

import json
import os
import subprocess
from pathlib import Path


def user_session(command, home: Path, timeout: int = 900) -> dict:
    """Run tests/user_session.py through ``command`` with a private HOME; its facts."""
    env = dict(os.environ, HOME=str(home))
    env.pop("BLENDER_USER_RESOURCES", None)
    env.pop("VOLPLOT_CACHE", None)  # the extension's own default cache, under this HOME
    proc = subprocess.run(command, env=env, capture_output=True, text=True, timeout=timeout)
    line = next((ln for ln in proc.stdout.splitlines() if ln.startswith("FACTS ")), None)
    assert line, proc.stdout[-3000:] + proc.stderr[-3000:]
    facts = json.loads(line[6:])
    facts["stdout_tail"], facts["returncode"] = proc.stdout[-3000:], proc.returncode
    return facts


def assert_no_harm(facts: dict) -> None:
    """What a user must find after the session: everything ran, one module per name, the
    extension and its files intact, the user's scene and settings as they were."""
    assert not facts["errors"], "\n".join(facts["errors"])
    assert facts["returncode"] == 0, facts["stdout_tail"]
    assert facts["volplot_in_extension"], facts["volplot_file"]
    assert {"volplot.transfer", "volplot.plotting", "volplot.readers.nifti"} <= set(
        facts["modules"]), facts["unimportable"]
    assert facts["duplicates"] == []
    assert facts["package"] in facts["addons_after"]
    assert facts["addons_after"] == facts["addons_before"]
    assert facts["wheel_entries_after"] == facts["wheel_entries_before"] > 0
    assert facts["user_scenes_after"] == facts["user_scenes_before"]
    assert facts["user_resolution_after"] == [1234, 567]
    assert facts["user_filepath_after"] == "//user_frames/"
    assert len(facts["rounds"]) == 2 and all("rmse" in r["readme0"] for r in facts["rounds"])
    assert facts["images"] and all(size > 0 for size in facts["images"])
    assert facts["figure.png"] > 0 and facts["blob.png"] > 0
    # matplotlib comes with the extension: its copy is among the bundled wheels, and a real
    # Blender (which has none of its own) imports that copy; a tiny figure saves as PDF
    mpl = facts["matplotlib"]
    assert "error" not in mpl, mpl["error"]
    assert mpl["bundled"] and all("/extensions/" in p and ".local" in p
                                  for p in mpl["bundled"]), mpl
    if not facts["bpy_module"]:
        assert "/extensions/" in mpl["file"] and ".local" in mpl["file"], mpl["file"]
        assert mpl["file"].startswith(mpl["bundled"][0]), mpl
    assert mpl["agg_shape"] == [150, 200, 4], mpl
    assert mpl["pdf"] > 0 and mpl["pdf_header"] == "%PDF", mpl
    movie = facts["mp4"]  # MP4s by the FFmpeg bundled with the extension
    assert "error" not in movie, movie["error"]
    assert movie["size"] > 0
    if not facts["bpy_module"]:
        assert "/extensions/" in movie["ffmpeg"], movie
