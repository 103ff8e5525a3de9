"""volplot in Blender 4.3's GUI: a real window on Xvfb (Mesa's software OpenGL) in the
Debian root of tools/real_blender.sh, driven by tests/gui_session.py through
tools/gui_session.sh (root needed). The screenshots are X-level captures; copies are kept in
out/gui/ for a person to look at."""

import json
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

ROOT = Path(__file__).resolve().parents[2]
KEEP = ROOT / "out" / "gui"
#: The sidebar's panel (labels, fields, buttons) against the viewport it is drawn over:
#: the volplot panel's top measured 33-35 grey levels of standard deviation, bare viewport
#: (grid, overlay text) 6-18.
SIDEBAR_MIN_STD = 25.0
#: Pixels off the viewport's background (its most common colour) by more than 10/255: an
#: empty viewport has about 2 % (grid, axes, gizmo, overlay text), the imported brain 27 %.
VOLUME_MIN_FRACTION = 0.05
PANEL_ROWS = 260  # the sidebar's top, where the volplot panel is


@pytest.fixture(scope="module")
def session(tmp_path_factory):
    out = tmp_path_factory.mktemp("gui")
    proc = subprocess.run([str(ROOT / "tools" / "gui_session.sh"), "trixie", str(out)],
                          cwd=ROOT, capture_output=True, text=True, timeout=1200)
    if out.is_dir():
        shutil.rmtree(KEEP, ignore_errors=True)
        shutil.copytree(out, KEEP)
    tail = proc.stdout[-3000:] + proc.stderr[-3000:]
    assert proc.returncode == 0, tail
    facts = json.loads((out / "facts.json").read_text())
    return out, facts


def _image(out: Path, shot: dict) -> np.ndarray:
    return np.asarray(Image.open(out / shot["file"]).convert("RGB")).astype(np.int16)


def _crop(image: np.ndarray, box) -> np.ndarray:
    x, y, w, h = box
    return image[y:y + h, x:x + w]


def _off_background(pixels: np.ndarray) -> float:
    """The fraction of pixels off the most common colour by more than 10/255."""
    colours, counts = np.unique(pixels.reshape(-1, 3), axis=0, return_counts=True)
    background = colours[counts.argmax()]
    return float(np.mean(np.abs(pixels - background).max(-1) > 10))


def test_session_ran_every_step_without_errors(session):
    _, facts = session
    assert facts["errors"] == [], "\n".join(facts["errors"])
    assert facts["steps"] == ["setup", "write_nifti", "import", "sidebar", "rendered",
                              "magma", "threshold", "clip", "undo", "check_cancel",
                              "check", "export", "import_cancel", "drop"], facts
    assert facts["blender"].startswith("4.3"), facts["blender"]
    assert facts["window"]["width"] == 1600 and facts["window"]["height"] == 1000
    assert any(m.endswith(".volplot") for m in facts["addons"]), facts["addons"]


def test_import_operator_finishes_with_the_volume_active(session):
    _, facts = session
    assert facts["import"]["result"] == "FINISHED", facts["import"]
    assert any(o["type"] == "VOLUME" for o in facts["new_objects"]), facts["new_objects"]
    assert facts["active_object"] is not None and facts["active_object"]["type"] == "VOLUME", \
        f"after File > Import the active object is {facts['active_object']}"


def test_sidebar_shows_the_volplot_tab(session):
    out, facts = session
    assert facts["sidebar"]["category"] == "volplot", facts["sidebar"]
    for name, shot in facts["shots"].items():
        if name.startswith(("05", "06")):  # the check's image window covers the main one
            continue
        assert shot["sidebar_tab"] == "volplot", (name, shot)
        x, y, w, h = shot["boxes"]["view3d_ui"]
        panel = _crop(_image(out, shot), (x, y, w, min(h, PANEL_ROWS)))
        assert panel.std() > SIDEBAR_MIN_STD, f"{name}: the sidebar looks blank ({panel.std()})"


def test_rendered_viewport_shows_the_volume(session):
    out, facts = session
    assert "01_imported" in facts["shots"], facts["shots"].keys()
    for name in ("01_imported", "02_magma"):  # once the viewport had settled
        if name not in facts["shots"]:
            continue
        shot = facts["shots"][name]
        assert shot["shading"] == "RENDERED" and facts["waits"][name]["settled"], \
            (shot, facts["waits"])
        seen = _off_background(_crop(_image(out, shot), shot["boxes"]["view3d_visible"]))
        assert seen > VOLUME_MIN_FRACTION, f"{name}: {seen:.1%} of the viewport off background"


def test_the_import_alone_shows_the_volume_rendered_through_its_camera(session):
    _, facts = session
    assert facts["viewport_as_imported"] == {"shading": "RENDERED", "view": "CAMERA",
                                             "engine": "CYCLES", "preview_samples": 4}
    assert not [n for n in facts["notes"] if n.startswith("the session")], facts["notes"]
    assert all(o["selected"] == (o["type"] == "VOLUME") for o in facts["new_objects"])


def test_object_colormap_recolours_the_viewport(session):
    out, facts = session
    assert facts["object_settings"] == "volplot_settings"
    assert "02_magma" in facts["shots"], facts
    assert facts["cmap_after"] == "magma", facts
    assert facts["waits"]["02_magma"]["settled"], facts["waits"]
    # magma's purples and oranges against viridis's blue-greens: much of the volume changes
    assert facts["magma_changed_pixels"] > 0.05, facts["magma_changed_pixels"]


def test_threshold_and_clip_box_from_the_panel_change_the_viewport(session):
    _, facts = session
    assert facts["threshold_error"] == "" and facts["clip_error"] == ""
    for name in ("03_threshold", "04_clipped"):
        assert facts["waits"][name]["settled"], facts["waits"]
        assert facts["changed_pixels"][name] > 0.02, facts["changed_pixels"]


def test_check_runs_without_freezing_cancels_cleanly_and_shows_its_images(session):
    _, facts = session
    cancel, check = facts["check_cancel"], facts["check"]
    assert cancel["returned"] == ["RUNNING_MODAL"] and cancel["seconds"] is not None
    assert cancel["unchanged"], cancel  # Esc: no image, no numbers, no new objects
    # the session's own timer ran while the check worked: Blender kept handling events
    assert check["returned"] == ["RUNNING_MODAL"] and check["ticks"] >= 2, check
    assert check["seconds"] is not None and check["image"], check
    assert check["editors"] == ["volplot check: mni_t1"], check
    assert check["numbers"]["size"] == [512, 288] and check["numbers"]["rmse"] < 0.01, check


def test_export_figure_writes_pdf_and_png_with_sidecars(session):
    out, facts = session
    # the figure renders in a scratch scene; the user's view still looks through the camera
    assert facts["view_after"]["export"] == "CAMERA", facts["view_after"]
    for suffix, fact in facts["export"].items():
        assert fact["returned"] == ["FINISHED"] and fact["bytes"] > 10_000, (suffix, fact)
        assert fact["sidecar"], (suffix, fact)
    figure = np.asarray(Image.open(out / "figure.png").convert("RGB"))
    assert figure.shape[1] > 400 and figure.std() > 10  # a render with its colorbar


def test_undo_restores_the_colormap_and_its_material(session):
    _, facts = session
    undo = facts["undo"]
    assert undo["changed"][0] == "gray" and undo["changed"][1] != undo["before"][1], undo
    assert undo["after"] == undo["before"], undo


def test_a_long_import_cancelled_with_esc_adds_nothing(session):
    _, facts = session
    cancel = facts["import_cancel"]
    assert cancel["returned"] == ["RUNNING_MODAL"] and cancel["seconds"] is not None, cancel
    assert cancel["unchanged"], cancel


def test_a_dropped_file_is_imported_after_its_options_dialog(session):
    out, facts = session
    drop = facts["drop"]
    assert drop["handler"] and drop["added"] == ["dropped_blob"], drop
    assert drop["active"] == "dropped_blob", drop
    # this Blender has no pyvista: .vti is neither offered nor accepted on drop
    assert ".nii.gz" in drop["extensions"] and ".vti" not in drop["extensions"], drop
    assert "*.nii.gz" in drop["filter"] and "*.vti" not in drop["filter"], drop
