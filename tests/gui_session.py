"""A user's session in Blender's GUI (a real window, not -b), run by tools/gui_session.sh:

    DISPLAY=:77 blender --window-geometry 0 0 1600 1000 --python tests/gui_session.py -- OUT

with the built extension installed and enabled in the user config. Steps, one per timer
call so that Blender redraws in between: write a synthetic T1 brain (examples/mri_figure.py's
``brain``) as NIfTI, import it with ``volplot.import_volume`` in the 3D view, open the
sidebar's volplot tab, show the viewport rendered (Cycles), screenshot; set the object's
colormap to magma (when the object has ``volplot.cmap``, or ``volplot_settings.cmap``),
screenshot. Screenshots are X-level (``xwd -root``; Blender's own screenshot operator gives
black images under Xvfb) PNGs in OUT; OUT/facts.json records the steps, errors, notes (what
the session did that the import had not), screenshots and the pixel boxes (x, y, w, h from
the image's top-left) of the 3D view's regions. Every error is recorded and Blender quits
regardless.
"""

import json
import os
import runpy
import subprocess
import sys
import time
import traceback
from pathlib import Path

import bpy
import numpy as np

OUT = Path(sys.argv[sys.argv.index("--") + 1])
OUT.mkdir(parents=True, exist_ok=True)
REPO = Path(__file__).resolve().parents[1]
WORK = Path("/tmp/volplot-gui")
DISPLAY = os.environ.get("DISPLAY", ":0")
DEADLINE = time.monotonic() + 560  # then the remaining steps are skipped, Blender quits
SPACING = 2.0  # mm: a 75x91x67 grid, small enough for Cycles' viewport on a few CPU cores
PREVIEW_SAMPLES = 16
IMPORT_TIMEOUT = 120.0  # s, for an import that runs in the background (a modal operator)

facts = {"errors": [], "steps": [], "notes": [], "shots": {}, "waits": {},
         "blender": bpy.app.version_string, "display": DISPLAY}
state = {"finished": False}

# the splash screen would cover the 3D view; it is shown after this script has run
bpy.context.preferences.view.show_splash = False
bpy.context.preferences.view.use_save_prompt = False  # quit without a dialog
bpy.context.preferences.use_preferences_save = False  # this session's changes stay here


# ------------------------------------------------------------------ screen capture
def read_xwd(raw: bytes) -> np.ndarray:
    """(height, width, 3) uint8 RGB of an X window dump (ZPixmap, 32 bits per pixel)."""
    h = np.frombuffer(raw[:100], ">u4").astype(np.int64)
    header_size, pixmap_format, width, height = h[0], h[2], h[4], h[5]
    byte_order, bits_per_pixel, bytes_per_line = h[7], h[11], h[12]
    masks, ncolors = h[14:17], h[19]
    if pixmap_format != 2 or bits_per_pixel not in (24, 32):
        raise ValueError(f"xwd: format {pixmap_format}, {bits_per_pixel} bits per pixel")
    offset = int(header_size + 12 * ncolors)
    rows = np.frombuffer(raw, np.uint8, count=int(height * bytes_per_line), offset=offset)
    size = int(bits_per_pixel) // 8
    px = rows.reshape(height, bytes_per_line)[:, :width * size].reshape(height, width, size)
    order = range(size) if byte_order == 0 else range(size - 1, -1, -1)
    words = sum(px[..., i].astype(np.uint32) << (8 * k) for k, i in enumerate(order))
    channels = []
    for mask in masks:
        shift = (int(mask) & -int(mask)).bit_length() - 1
        channels.append(((words & int(mask)) >> shift).astype(np.uint8))
    return np.stack(channels, -1)


def capture() -> tuple[bytes, np.ndarray]:
    raw = subprocess.run(["xwd", "-root", "-display", DISPLAY, "-silent"], check=True,
                         capture_output=True, timeout=60).stdout
    return raw, read_xwd(raw)


def crop(image: np.ndarray, box) -> np.ndarray:
    x, y, w, h = box
    return image[y:y + h, x:x + w]


def shot(name: str) -> np.ndarray:
    """Write OUT/name.png of the whole X screen; record it with the current boxes."""
    raw, image = capture()
    path = OUT / f"{name}.png"
    subprocess.run(["convert", "xwd:-", f"png:{path}"], input=raw, check=True,
                   capture_output=True, timeout=60)
    _, space, _, _ = view3d()
    facts["shots"][name] = {"file": path.name, "size": [image.shape[1], image.shape[0]],
                            "boxes": boxes(), "shading": space.shading.type,
                            "view": space.region_3d.view_perspective,
                            "windows": len(bpy.context.window_manager.windows),
                            "sidebar_tab": sidebar_tab()}
    return image


# ------------------------------------------------------------------ the 3D view
def window():
    return bpy.context.window_manager.windows[0]


def view3d():
    """(area, space, WINDOW region, UI region) of the window's biggest 3D view."""
    areas = [a for a in window().screen.areas if a.type == "VIEW_3D"]
    area = max(areas, key=lambda a: a.width * a.height)
    regions = {r.type: r for r in area.regions}
    return area, area.spaces.active, regions["WINDOW"], regions.get("UI")


def override():
    area, _, region, _ = view3d()
    return bpy.context.temp_override(window=window(), screen=window().screen, area=area,
                                     region=region)


def sidebar_tab():
    _, space, _, ui = view3d()
    return ui.active_panel_category if ui is not None and space.show_region_ui else None


def screen_offset() -> tuple[int, int]:
    """(x, y) of the window's top-left corner in the X screen image."""
    win = window()
    screen_h = state.get("screen_h", win.height)
    # Blender's window position is its bottom-left corner, y up (as region.x/y)
    return int(win.x), int(screen_h - (win.y + win.height))


def box(region) -> list[int]:
    """(x, y, w, h) of a region in the X screen image (y down from the top)."""
    ox, oy = screen_offset()
    win = window()
    return [ox + region.x, oy + win.height - (region.y + region.height), region.width,
            region.height]


def boxes() -> dict:
    area, space, region, ui = view3d()
    out = {"view3d_window": box(region), "view3d_area": box(area)}
    if ui is not None and ui.width > 1 and space.show_region_ui:
        out["view3d_ui"] = box(ui)
    # what the viewport shows of the scene: the window region less what is drawn over it
    # (Blender 4.3 overlaps the headers, the toolbar and the sidebar with the WINDOW region)
    x0, y0, w, h = out["view3d_window"]
    x1, y1 = x0 + w, y0 + h
    for r in area.regions:
        if r.type == "WINDOW" or r.width <= 1 or r.height <= 1:
            continue
        rx, ry, rw, rh = box(r)
        if rx >= x1 or rx + rw <= x0 or ry >= y1 or ry + rh <= y0:
            continue  # beside the viewport, not over it
        if r.type in ("HEADER", "TOOL_HEADER") and ry <= y0 + 1:
            y0 = max(y0, ry + rh)
        elif r.type == "TOOLS" and rx <= x0 + 1:
            x0 = max(x0, rx + rw)
        elif r.type == "UI" and rx + rw >= x1 - 1 and space.show_region_ui:
            x1 = min(x1, rx)
    out["view3d_visible"] = [x0, y0, x1 - x0, y1 - y0]
    return out


def settle(name: str, timeout: float = 60.0, reference=None):
    """Wait (yielding, so Blender draws) until the viewport's pixels stop changing: three
    captures in a row a second apart with no pixel off by more than 2/255. With
    ``reference`` (an earlier crop), first until the viewport differs from it."""
    t0 = time.monotonic()
    vis = boxes()["view3d_visible"]
    prev = crop(capture()[1], vis).astype(np.int16)
    changed, calm, polls = reference is None, 0, 0
    while time.monotonic() - t0 < timeout:
        yield 1.0
        cur = crop(capture()[1], vis).astype(np.int16)
        polls += 1
        if reference is not None and not changed:
            changed = float(np.mean(np.abs(cur - reference).max(-1) > 10)) > 0.002
        moving = float(np.mean(np.abs(cur - prev).max(-1) > 2))
        calm = calm + 1 if moving == 0.0 else 0
        prev = cur
        # (a render that finished before the reference was taken never changes: then a
        # calm viewport after 15 s is taken as done)
        if calm >= 3 and (changed or time.monotonic() - t0 > 15):
            break
    facts["waits"][name] = {"seconds": round(time.monotonic() - t0, 1), "polls": polls,
                            "changed": changed, "settled": calm >= 3}


# ------------------------------------------------------------------ steps
def step_setup():
    win = window()
    raw, image = capture()
    state["screen_h"] = image.shape[0]
    facts["screen"] = [image.shape[1], image.shape[0]]
    facts["window"] = {"x": win.x, "y": win.y, "width": win.width, "height": win.height,
                       "workspace": win.workspace.name,
                       "pixel_size": bpy.context.preferences.system.pixel_size}
    if (win.width, win.height) != (image.shape[1], image.shape[0]):
        facts["notes"].append(f"the window is {win.width}x{win.height}, the screen "
                              f"{image.shape[1]}x{image.shape[0]}")
    facts["addons"] = sorted(a.module for a in bpy.context.preferences.addons
                             if "volplot" in a.module)
    # the factory startup's cube would stand inside the brain; a user deletes it first
    cube = bpy.data.objects.get("Cube")
    if cube is not None:
        bpy.data.objects.remove(cube)
        facts["notes"].append("deleted the startup file's Cube")
    yield 0.5


def step_write_nifti():
    import nibabel as nib  # the extension's bundled wheel

    example = runpy.run_path(str(REPO / "examples" / "mri_figure.py"), run_name="mri_figure")
    t1, affine = example["brain"](SPACING)
    img = nib.Nifti1Image(t1, affine)
    img.header.set_xyzt_units("mm")
    WORK.mkdir(parents=True, exist_ok=True)
    state["nifti"] = WORK / "mni_t1.nii.gz"
    nib.save(img, state["nifti"])
    facts["nifti"] = {"path": str(state["nifti"]), "shape": list(t1.shape),
                      "spacing_mm": SPACING, "bytes": state["nifti"].stat().st_size}
    yield 0.1


def step_import():
    before = set(bpy.data.objects)
    t0 = time.monotonic()
    with override():
        returned = sorted(bpy.ops.volplot.import_volume(filepath=str(state["nifti"])))
    facts["import"] = {"returned": returned, "result": returned[0] if returned else None}
    if returned == ["RUNNING_MODAL"]:  # reading in a thread; the operator's modal() adds it
        mine = "VOLPLOT_OT_import_volume"
        running = True
        while time.monotonic() - t0 < IMPORT_TIMEOUT:
            yield 0.25
            running = any(op.bl_idname == mine for op in window().modal_operators)
            if not running:
                break
        # the modal operator's closing return value is not visible to a script: FINISHED
        # when it ended having added a volume object, else CANCELLED
        added = any(o.type == "VOLUME" for o in set(bpy.data.objects) - before)
        facts["import"].update(modal=True, result="TIMEOUT" if running else (
            "FINISHED" if added else "CANCELLED"))
    facts["import"]["seconds"] = round(time.monotonic() - t0, 2)
    active = bpy.context.view_layer.objects.active
    facts["active_object"] = None if active is None else {"name": active.name,
                                                          "type": active.type}
    new = sorted(set(bpy.data.objects) - before, key=lambda o: o.name)
    facts["new_objects"] = [{"name": o.name, "type": o.type, "selected": o.select_get(),
                             "dimensions": [round(d, 3) for d in o.dimensions],
                             "location": [round(v, 3) for v in o.location]} for o in new]
    volumes = [o for o in new if o.type == "VOLUME"]
    state["volume"] = active if active is not None and active.type == "VOLUME" else (
        volumes[0] if volumes else None)
    facts["scene"] = {"name": bpy.context.scene.name,
                      "engine": bpy.context.scene.render.engine,
                      "camera": getattr(bpy.context.scene.camera, "name", None)}
    yield 0.5


def step_sidebar():
    area, space, region, ui = view3d()
    space.show_region_ui = True
    yield 0.5  # the sidebar is drawn once, so that it knows its tabs
    area, space, region, ui = view3d()
    for _ in range(10):
        try:
            ui.active_panel_category = "volplot"
            break
        except TypeError:  # the tab is not known until the sidebar has been drawn
            yield 0.5
    facts["sidebar"] = {"category": ui.active_panel_category, "width": ui.width}
    area.tag_redraw()
    yield 0.5
    image = shot("00_as_imported")  # the window as the import left it, with the sidebar
    state["as_imported"] = crop(image, boxes()["view3d_visible"]).astype(np.int16)


def step_rendered():
    """The viewport rendered by Cycles, looking at the volume: as the import left it when it
    shows the volume rendered already, else as a user makes it (select the volume, View ▸
    Frame Selected, Cycles, Viewport Shading ▸ Rendered); each change is noted."""
    obj = state.get("volume")
    scene = bpy.context.scene
    _, space, _, _ = view3d()
    r3d = space.region_3d
    facts["viewport_as_imported"] = {
        "shading": space.shading.type, "view": r3d.view_perspective,
        "engine": scene.render.engine,
        "preview_samples": getattr(getattr(scene, "cycles", None), "preview_samples", None)}
    if obj is not None and (bpy.context.view_layer.objects.active != obj
                            or not obj.select_get()):
        facts["notes"].append("the session selected the volume and made it active "
                              "(the import had not)")
        for o in bpy.context.view_layer.objects:
            o.select_set(o == obj)
        bpy.context.view_layer.objects.active = obj
    if space.shading.type != "RENDERED":
        if r3d.view_perspective != "CAMERA":
            with override():
                if obj is not None:
                    bpy.ops.view3d.view_selected()
                else:
                    bpy.ops.view3d.view_all()
            facts["notes"].append("the session framed the view (the import had not)")
            yield 1.0  # the view's smooth framing
            shot("00_framed")  # still solid shading
        if scene.render.engine != "CYCLES":
            scene.render.engine = "CYCLES"
            scene.cycles.preview_samples = PREVIEW_SAMPLES
            facts["notes"].append(f"the session set Cycles, {PREVIEW_SAMPLES} viewport samples")
        space.shading.type = "RENDERED"
        facts["notes"].append("the session set the viewport's shading to RENDERED")
    facts["viewport"] = {"shading": space.shading.type, "view": r3d.view_perspective,
                         "engine": scene.render.engine,
                         "preview_samples": scene.cycles.preview_samples}
    yield from settle("01_imported", reference=state.get("as_imported"))
    state["rendered"] = crop(shot("01_imported"), boxes()["view3d_visible"]).astype(np.int16)


def step_magma():
    obj = state.get("volume")
    if obj is None:
        facts["notes"].append("no volume object")
        return
    # the per-object settings: Object.volplot (as planned) or Object.volplot_settings
    found = [n for n in ("volplot", "volplot_settings")
             if isinstance(getattr(getattr(obj, n, None), "cmap", None), str)]
    if not found:
        facts["notes"].append("no obj.volplot")
        return
    facts["object_settings"] = found[0]
    settings = getattr(obj, found[0])
    facts["cmap_before"] = settings.cmap
    settings.cmap = "magma"
    facts["cmap_after"] = settings.cmap
    yield 0.5
    yield from settle("02_magma", reference=state.get("rendered"))
    after = crop(shot("02_magma"), boxes()["view3d_visible"]).astype(np.int16)
    if state.get("rendered") is not None and after.shape == state["rendered"].shape:
        facts["magma_changed_pixels"] = round(float(np.mean(
            np.abs(after - state["rendered"]).max(-1) > 10)), 4)
    state["magma"] = after


def _settle_shot(name: str, before_key: str, after_key: str):
    yield 0.5
    yield from settle(name, reference=state.get(before_key))
    after = crop(shot(name), boxes()["view3d_visible"]).astype(np.int16)
    before = state.get(before_key)
    if before is not None and after.shape == before.shape:
        facts.setdefault("changed_pixels", {})[name] = round(float(np.mean(
            np.abs(after - before).max(-1) > 10)), 4)
    state[after_key] = after


def step_threshold():
    """Tune as a user would: linear opacity, clear below the 20th percentile of the brain's
    voxels (CSF), unit distance 1 mm (the surface turns opaque: the folds show)."""
    s = state["volume"].volplot_settings
    s.opacity = "linear"
    s.below, s.below_percentile = "percentile", 20.0
    s.unit_distance = 1.0
    facts["threshold_error"] = s.error
    yield from _settle_shot("03_threshold", "magma", "threshold")


def step_clip():
    """Clip box: keep the left half (x from 0 to 0.5 of the grid)."""
    s = state["volume"].volplot_settings
    s.use_clip_box = True
    s.clip_max = (0.5, 1.0, 1.0)
    facts["clip_error"] = s.error
    yield from _settle_shot("04_clipped", "threshold", "clipped")


def _running(idname: str) -> bool:
    return any(op.bl_idname == idname for w in bpy.context.window_manager.windows
               for op in w.modal_operators)


def _wait_modal(idname: str, timeout: float, on_tick=None):
    t0 = time.monotonic()
    ticks = 0
    while time.monotonic() - t0 < timeout:
        yield 0.25
        ticks += 1  # this timer runs on Blender's main thread: Blender is responsive
        if on_tick is not None:
            on_tick(ticks)
        if not _running(idname):
            return ticks, round(time.monotonic() - t0, 1)
    facts["notes"].append(f"{idname} still modal after {timeout} s: " + ", ".join(
        op.bl_idname for w in bpy.context.window_manager.windows for op in w.modal_operators))
    return ticks, None


def step_import_cancel():
    """A long import (a 192³ gzipped NIfTI) cancelled with Esc: nothing is added."""
    import nibabel as nib

    rng = np.random.default_rng(0)
    big = np.cumsum(rng.normal(size=(192, 192, 192)).astype(np.float32), axis=0)
    path = WORK / "big_t1.nii.gz"
    nib.save(nib.Nifti1Image(big, np.eye(4)), path)
    before = (sorted(o.name for o in bpy.data.objects), bpy.context.scene.render.engine,
              bpy.context.view_layer.objects.active.name)
    with override():
        returned = sorted(bpy.ops.volplot.import_volume(filepath=str(path)))

    def esc(ticks):
        if ticks == 1:
            window().event_simulate(type="ESC", value="PRESS")

    ticks, seconds = yield from _wait_modal("VOLPLOT_OT_import_volume", 120, esc)
    after = (sorted(o.name for o in bpy.data.objects), bpy.context.scene.render.engine,
             bpy.context.view_layer.objects.active.name)
    facts["import_cancel"] = {"returned": returned, "seconds": seconds,
                              "unchanged": before == after}


def step_drop():
    """A file dropped on the 3D view: Blender's FileHandler invokes the import operator with
    the file; its options pop up (screenshot), Return confirms, the plot is added."""
    x = np.linspace(-1, 1, 24)
    blob = np.exp(-6 * (x[:, None, None] ** 2 + x[None, :, None] ** 2
                        + (x[None, None, :] - 0.3) ** 2)).astype(np.float32)
    np.save(WORK / "dropped_blob.npy", blob)
    before = set(o.name for o in bpy.data.objects)
    with override():
        returned = sorted(bpy.ops.volplot.import_volume(
            "INVOKE_DEFAULT", filepath=str(WORK / "dropped_blob.npy"), directory=str(WORK),
            files=[{"name": "dropped_blob.npy"}]))
    yield 1.0
    shot("07_drop_dialog")
    window().event_simulate(type="RET", value="PRESS")
    window().event_simulate(type="RET", value="RELEASE")
    yield 0.5
    ticks, seconds = yield from _wait_modal("VOLPLOT_OT_import_volume", 60)
    yield 0.5
    added = sorted(set(o.name for o in bpy.data.objects) - before)
    active = bpy.context.view_layer.objects.active
    facts["drop"] = {"returned": returned, "added": added,
                     "active": None if active is None else active.name}
    handler = bpy.types.FileHandler.bl_rna_get_subclass_py("VOLPLOT_FH_volume")
    op = bpy.ops.volplot.import_volume.get_rna_type()
    facts["drop"].update(handler=handler is not None,
                         extensions=handler.bl_file_extensions.split(";") if handler else [],
                         filter=op.properties["filter_glob"].default.split(";"))


def step_undo():
    """Ctrl+Z after a colormap change brings back the colormap and its material."""
    obj = state["volume"]
    name = obj.name
    s = obj.volplot_settings
    ramp = "volplot.color_ramp"
    top = lambda: [round(c, 4) for c in obj.data.materials[0].node_tree.nodes[ramp]  # noqa: E731
                   .color_ramp.elements[-1].color[:3]]
    before = (s.cmap, top())
    bpy.ops.ed.undo_push(message="before gray")
    s.cmap = "gray"
    bpy.ops.ed.undo_push(message="gray")
    changed = (s.cmap, top())
    yield 0.5
    with override():
        bpy.ops.ed.undo()
    yield 1.0
    obj = state["volume"] = bpy.data.objects[name]  # undo replaces the data-blocks
    s = obj.volplot_settings
    facts["undo"] = {"before": before, "changed": changed, "after": (s.cmap, top())}


def step_check_cancel():
    """Start Check Against Reference and press Esc after a second: nothing changes."""
    obj = state["volume"]
    before = (sorted(o.name for o in bpy.data.objects), sorted(i.name for i in bpy.data.images),
              "volplot_check" in obj)
    with override():  # larger images: the reference takes long enough to be cancelled
        returned = sorted(bpy.ops.volplot.check_render(max_side=640))

    def esc(ticks):
        if ticks == 2:
            window().event_simulate(type="ESC", value="PRESS")

    ticks, seconds = yield from _wait_modal("VOLPLOT_OT_check_render", 120, esc)
    after = (sorted(o.name for o in bpy.data.objects), sorted(i.name for i in bpy.data.images),
             "volplot_check" in obj)
    facts["check_cancel"] = {"returned": returned, "ticks": ticks, "seconds": seconds,
                             "unchanged": before == after, "windows": len(
                                 bpy.context.window_manager.windows)}


def step_check():
    """Check Against Reference to the end; Blender keeps drawing meanwhile (timer ticks);
    an image editor shows Cycles | reference | difference."""
    obj = state["volume"]
    with override():  # 512 px: the reference takes long enough to see Blender keep going
        returned = sorted(bpy.ops.volplot.check_render(max_side=512))
    shots = {}

    def midway(ticks):
        if ticks == 1 and "mid" not in shots:
            shots["mid"] = shot("05_checking")  # the status bar's progress

    ticks, seconds = yield from _wait_modal("VOLPLOT_OT_check_render", 240, midway)
    yield 2.0  # the new window draws
    facts["check"] = {"returned": returned, "ticks": ticks, "seconds": seconds,
                      "numbers": json.loads(obj.get("volplot_check", "null")),
                      "image": f"volplot check: {obj.name}" in bpy.data.images,
                      "windows": len(bpy.context.window_manager.windows),
                      "editors": [a.spaces.active.image.name
                                  for w in bpy.context.window_manager.windows
                                  for a in w.screen.areas if a.type == "IMAGE_EDITOR"
                                  and a.spaces.active.image is not None]}
    shot("06_check_result")
    for w in list(bpy.context.window_manager.windows)[1:]:  # close the image window
        with bpy.context.temp_override(window=w):
            bpy.ops.wm.window_close()
    yield 1.0


def step_export():
    """Export Figure: PDF and PNG with colorbar and scale bar, each with its sidecar."""
    out = {}
    for suffix in (".pdf", ".png"):
        path = OUT / f"figure{suffix}"
        with override():
            returned = sorted(bpy.ops.volplot.export_figure(
                filepath=str(path), quality="preview", colorbar=True, scalebar=True,
                dpi=150))
        out[suffix] = {"returned": returned, "bytes": path.stat().st_size if path.exists()
                       else 0, "sidecar": Path(f"{path}.json").exists()}
        yield 0.2
    facts["export"] = out


STEPS = [("setup", step_setup), ("write_nifti", step_write_nifti), ("import", step_import),
         ("sidebar", step_sidebar), ("rendered", step_rendered), ("magma", step_magma),
         ("threshold", step_threshold), ("clip", step_clip),
         ("undo", step_undo), ("check_cancel", step_check_cancel), ("check", step_check),
         ("export", step_export), ("import_cancel", step_import_cancel), ("drop", step_drop)]


# ------------------------------------------------------------------ the driver
def session():
    for name, step in STEPS:
        if time.monotonic() > DEADLINE:
            facts["errors"].append(f"{name}: skipped, past the session's deadline")
            continue
        t0 = time.monotonic()
        try:
            yield from step()
            facts["steps"].append(name)
        except Exception:
            facts["errors"].append(f"{name}: {traceback.format_exc()[-2000:]}")
        facts.setdefault("step_seconds", {})[name] = round(time.monotonic() - t0, 1)
        try:
            facts.setdefault("view_after", {})[name] = view3d()[1].region_3d.view_perspective
        except Exception:  # no 3D view: recorded as such
            facts["view_after"][name] = None


def finish():
    if state["finished"]:
        return
    state["finished"] = True
    try:
        OUT.mkdir(parents=True, exist_ok=True)
        (OUT / "facts.json").write_text(json.dumps(facts, indent=1, default=str))
    except Exception:
        traceback.print_exc()
    print("FACTS", json.dumps(facts, default=str), flush=True)
    bpy.app.timers.register(lambda: os._exit(3), first_interval=30.0)  # should quit fail
    try:
        with bpy.context.temp_override(window=window()):
            bpy.ops.wm.quit_blender()
    except Exception:
        traceback.print_exc()
        os._exit(4)


RUN = session()


def tick():
    try:
        return next(RUN)
    except StopIteration:
        pass
    except Exception:  # the driver's own failure: still record it and quit
        facts["errors"].append(f"driver: {traceback.format_exc()[-2000:]}")
    finish()
    return None


bpy.app.timers.register(tick, first_interval=2.0)
