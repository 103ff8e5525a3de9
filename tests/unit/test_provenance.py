"""Provenance sidecars: recipes round-trip, find their input again, notice changed inputs and
ride along inside PNG, PDF and SVG files."""

import dataclasses
import doctest
import hashlib
import json
import os
import shutil
import sys
import tracemalloc
import types
import warnings
import xml.etree.ElementTree as ET
from pathlib import Path

import matplotlib.image as mpimg
import numpy as np
import pytest
from matplotlib.figure import Figure

import volplot.provenance as provenance
from volplot.camera import Camera
from volplot.errors import ProvenanceError, VolplotError
from volplot.provenance import (
    CHUNK,
    Recipe,
    describe_input,
    embed_png,
    file_sha256,
    matches,
    pdf_metadata,
    png_text_chunks,
    read_png_recipe,
    read_sidecar,
    resolve_input,
    sidecar_path,
    versions,
    write_sidecar,
)
from volplot.render_settings import RenderSettings, preset
from volplot.transfer import TransferFunction

CAMERA = Camera(position=(3.0, -4.0, 2.0), target=(0.0, 0.0, 0.5), resolution=(64, 48),
                lens=35.0, shift_x=0.1)


def tf():
    return TransferFunction.from_colormap("viridis", vmin=-1, vmax=2, opacity="linear")


def recipe_for(source, folder, camera=CAMERA, figure=None, **options):
    return Recipe(describe_input(source, folder, **options), tf(), camera,
                  preset("publication"), figure=figure)


@pytest.fixture
def volume_file(tmp_path):
    path = tmp_path / "data" / "vol.npy"
    path.parent.mkdir()
    np.save(path, np.arange(27, dtype=np.float32).reshape(3, 3, 3))
    return path


def test_the_examples_in_the_docstrings_run():
    modules = [provenance, provenance.inputs, provenance.recipe]
    results = [doctest.testmod(m, optionflags=doctest.ELLIPSIS) for m in modules]
    assert all(r.failed == 0 for r in results)
    assert all(r.attempted > 0 for r in results) and sum(r.attempted for r in results) > 5


def test_a_recipe_round_trips_through_its_sidecar(tmp_path, volume_file):
    figure = {"dpi": np.int64(300), "size": (3.5, 2), "ticks": np.array([0.0, 0.5]),
              "font": Path("fonts/a.ttf"), "bar": np.bool_(True), "pad": np.float32(0.25)}
    recipe = recipe_for(volume_file, tmp_path, figure=figure, frame=2, mmap=True)
    written = write_sidecar(tmp_path / "fig.pdf", recipe)
    assert written == tmp_path / "fig.pdf.json"
    text = written.read_text()
    assert text.startswith('{\n "schema": 1,')
    back = read_sidecar(tmp_path / "fig.pdf")
    assert back == recipe
    assert back.transfer() == tf() and back.transfer().isclose(recipe.transfer())
    assert back.to_camera().isclose(CAMERA) and back.to_camera() == CAMERA
    assert back.settings() == preset("publication")
    assert isinstance(back.settings(), RenderSettings)
    assert back.figure == {"dpi": 300, "size": [3.5, 2], "ticks": [0.0, 0.5],
                           "font": "fonts/a.ttf", "bar": True, "pad": 0.25}
    assert back.input["options"] == {"mmap": True} and back.input["frame"] == 2
    assert back.input["size"] == volume_file.stat().st_size
    assert back.input["sha256"] == hashlib.sha256(volume_file.read_bytes()).hexdigest()
    assert back.input["path"] == "data/vol.npy"
    assert back.versions["volplot"] == versions()["volplot"]
    assert back.created.endswith("Z") and back.created[:2] == "20"
    assert read_sidecar(written) == recipe  # the sidecar's own path works too
    assert resolve_input(back, tmp_path) == volume_file


def test_relative_input_paths_survive_moving_the_project(tmp_path):
    project = tmp_path / "project"
    (project / "data").mkdir(parents=True)
    (project / "figs").mkdir()
    np.save(project / "data" / "vol.npy", np.ones((2, 2, 2), np.float32))
    recipe = recipe_for(project / "data" / "vol.npy", project / "figs")
    write_sidecar(project / "figs" / "fig.png", recipe)
    assert recipe.input["path"] == "../data/vol.npy"
    moved = tmp_path / "elsewhere" / "renamed"
    moved.parent.mkdir()
    shutil.move(project, moved)
    assert not project.exists()
    back = read_sidecar(moved / "figs" / "fig.png")
    assert resolve_input(back, moved / "figs") == moved / "data" / "vol.npy"


def test_the_figures_alone_can_move_too_through_the_absolute_path(tmp_path, volume_file):
    write_sidecar(tmp_path / "fig.png", recipe_for(volume_file, tmp_path))
    away = tmp_path / "a" / "b" / "c"
    away.mkdir(parents=True)
    shutil.move(tmp_path / "fig.png.json", away / "fig.png.json")
    assert resolve_input(read_sidecar(away / "fig.png"), away) == volume_file


def test_write_sidecar_recomputes_the_relative_path_for_its_own_folder(tmp_path, volume_file):
    recipe = recipe_for(volume_file, tmp_path / "somewhere_else")
    (tmp_path / "figs").mkdir()
    write_sidecar(tmp_path / "figs" / "f.png", recipe)
    assert read_sidecar(tmp_path / "figs" / "f.png").input["path"] == "../data/vol.npy"


def test_a_changed_input_is_refused_unless_allowed(tmp_path, volume_file):
    write_sidecar(tmp_path / "fig.png", recipe_for(volume_file, tmp_path))
    recipe = read_sidecar(tmp_path / "fig.png")
    data = bytearray(volume_file.read_bytes())
    data[-1] ^= 1  # same size, different content
    volume_file.write_bytes(bytes(data))
    with pytest.raises(ProvenanceError, match=r"vol.npy was modified since the figure was made "
                       r"\(sha256 [0-9a-f]{16}….*--allow-changed-input"):
        resolve_input(recipe, tmp_path)
    with pytest.warns(UserWarning, match="was modified"):
        assert resolve_input(recipe, tmp_path, allow_changed=True) == volume_file
    volume_file.write_bytes(bytes(data) + b"more")
    with pytest.raises(ProvenanceError, match=r"size \d+ then, \d+ now"):
        resolve_input(recipe, tmp_path)
    volume_file.unlink()
    with pytest.raises(ProvenanceError, match="vol.npy of .*fig.png.json is missing"):
        resolve_input(recipe, tmp_path, allow_changed=True)


def _series(folder, contents):
    folder.mkdir(parents=True)
    for name, data in contents:
        (folder / name).write_bytes(data)
    return folder


def test_a_folder_input_hashes_its_members_deterministically(tmp_path):
    members = [("IM0003.dcm", b"third slice"), ("IM0001.dcm", b"first"), ("IM0002.dcm", b"2nd")]
    one = _series(tmp_path / "one" / "ct", members)
    two = _series(tmp_path / "two" / "ct", list(reversed(members)))  # other creation order
    a, b = describe_input(one, tmp_path), describe_input(two, tmp_path)
    assert a["kind"] == "folder" and a["files"] == 3
    assert a["size"] == sum(len(d) for _, d in members)
    assert a["sha256"] == b["sha256"] == describe_input(one, tmp_path)["sha256"]
    recipe = Recipe(a, tf(), CAMERA, preset("check"))
    assert resolve_input(recipe, tmp_path) == one
    (one / "IM0002.dcm").write_bytes(b"2ND")  # same size
    changed = describe_input(one, tmp_path)
    assert changed["sha256"] != a["sha256"] and changed["size"] == a["size"]
    with pytest.raises(ProvenanceError, match="ct was modified since the figure was made"):
        resolve_input(recipe, tmp_path)
    (one / "IM0002.dcm").write_bytes(b"2nd")
    (one / "IM0004.dcm").write_bytes(b"")  # one more (empty) member
    with pytest.raises(ProvenanceError, match="files 3 then, 4 now"):
        resolve_input(recipe, tmp_path)


def test_a_glob_pattern_input_records_its_matches(tmp_path):
    frames = tmp_path / "frames"
    frames.mkdir()
    for i in (1, 2, 10):
        np.save(frames / f"f{i}.npy", np.full((2, 2, 2), i, np.float32))
    d = describe_input(str(frames / "f*.npy"), tmp_path, frame=1)
    assert d["kind"] == "pattern" and d["files"] == 3 and d["path"] == "frames/f*.npy"
    moved = tmp_path / "moved"
    moved.mkdir()
    shutil.move(frames, moved / "frames")
    recipe = Recipe(d, tf(), CAMERA, preset("check"))
    assert resolve_input(recipe, moved) == moved / "frames" / "f*.npy"


def test_sidecar_names_add_json_to_the_full_name():
    assert sidecar_path("fig.pdf") == Path("fig.pdf.json")
    assert sidecar_path(Path("out/frame.0001.png")) == Path("out/frame.0001.png.json")
    assert sidecar_path("a/b.tf.json") == Path("a/b.tf.json.json")


def test_a_failed_sidecar_write_leaves_the_old_sidecar(tmp_path, volume_file, monkeypatch):
    recipe = recipe_for(volume_file, tmp_path)
    path = write_sidecar(tmp_path / "fig.png", recipe)
    before = path.read_bytes()
    good = recipe.to_dict()

    def broken(self):
        return {**good, "figure": {"note": "x" * 100_000, "bad": object()}}

    monkeypatch.setattr(Recipe, "to_dict", broken)
    with pytest.raises(VolplotError, match=r"cannot write .*fig.png.json: a object .*cannot be "
                       r"stored in JSON; fig.png.json is unchanged"):
        write_sidecar(tmp_path / "fig.png", recipe)
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["data", "fig.png.json"]
    monkeypatch.setattr(Recipe, "to_dict", lambda self: {**good, "figure": {"x": float("nan")}})
    with pytest.raises(ProvenanceError, match="not JSON compliant"):
        write_sidecar(tmp_path / "fig.png", recipe)
    assert path.read_bytes() == before


def _png(tmp_path, name="plot.png"):
    rng = np.random.default_rng(7)
    path = tmp_path / name
    mpimg.imsave(path, rng.random((20, 30, 4)), format="png")
    return path


def _pixels(path):
    from PIL import Image

    with Image.open(path) as im:
        return mpimg.imread(path, format="png"), np.asarray(im.convert("RGBA")), dict(im.text)


def test_embed_png_adds_the_recipe_and_keeps_every_other_byte(tmp_path, volume_file):
    path = _png(tmp_path)
    original = path.read_bytes()
    mpl_before, pil_before, text_before = _pixels(path)
    assert read_png_recipe(path) is None
    recipe = recipe_for(volume_file, tmp_path)
    embed_png(path, recipe)
    mpl_after, pil_after, text_after = _pixels(path)
    assert np.array_equal(mpl_before, mpl_after) and np.array_equal(pil_before, pil_after)
    assert json.loads(text_after["volplot"]) == json.loads(json.dumps(recipe.to_dict()))
    assert {k: v for k, v in text_after.items() if k != "volplot"} == text_before
    assert read_png_recipe(path) == recipe
    new = path.read_bytes()
    start = new.index(b"tEXtvolplot\0") - 4
    (length,) = np.frombuffer(new[start:start + 4], ">u4")
    assert new[:start] + new[start + 12 + int(length):] == original
    assert new.index(b"tEXtvolplot") < new.index(b"IDAT")

    other = recipe_for(volume_file, tmp_path, camera=CAMERA.replace(lens=80.0))
    embed_png(path, other)  # replaces, never duplicates
    assert path.read_bytes().count(b"tEXtvolplot\0") == 1
    assert read_png_recipe(path) == other
    assert np.array_equal(_pixels(path)[1], pil_before)


def test_embed_png_works_on_any_file_name_and_refuses_what_is_not_png(tmp_path, volume_file):
    recipe = recipe_for(volume_file, tmp_path)
    plain = _png(tmp_path, "render")
    os.replace(plain, tmp_path / "render.0001")
    embed_png(tmp_path / "render.0001", recipe)
    assert read_png_recipe(tmp_path / "render.0001") == recipe
    fake = tmp_path / "fake.png"
    fake.write_bytes(b"GIF89a not a png at all, not at all")
    with pytest.raises(ProvenanceError, match="fake.png is not a whole PNG"):
        embed_png(fake, recipe)
    assert fake.read_bytes().startswith(b"GIF89a")
    cut = tmp_path / "cut.png"
    cut.write_bytes(_png(tmp_path).read_bytes()[:-20])
    with pytest.raises(ProvenanceError, match="cut.png is not a whole PNG"):
        embed_png(cut, recipe)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cut.png", "data", "fake.png",
                                                          "plot.png", "render.0001"]


def test_png_text_chunks_are_ascii_json_for_a_png_writer(tmp_path, volume_file):
    recipe = recipe_for(volume_file, tmp_path, figure={"title": "Dichte ρ (g/cm³)"})
    chunks = png_text_chunks(recipe)
    assert list(chunks) == ["volplot"] and chunks["volplot"].isascii()
    path = tmp_path / "via_metadata.png"
    mpimg.imsave(path, np.zeros((4, 4, 3)), metadata=chunks)
    assert read_png_recipe(path) == recipe


def _pdf_string(data: bytes, key: bytes) -> str:
    """A literal string from matplotlib's PDF info dictionary."""
    i = data.index(b"/" + key + b" (") + len(key) + 3
    out = bytearray()
    escapes = {ord("n"): b"\n", ord("r"): b"\r"}
    while data[i] != ord(")"):
        if data[i] == ord("\\"):
            i += 1
            out += escapes.get(data[i], bytes([data[i]]))
        else:
            out.append(data[i])
        i += 1
    return out.decode("latin-1")


def test_pdf_and_svg_metadata_carry_the_recipe(tmp_path, volume_file):
    recipe = recipe_for(volume_file, tmp_path, figure={"note": "a (bracketed) \\ value"})
    fig = Figure(figsize=(1, 1))
    fig.add_subplot().plot([0, 1])
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # an unknown metadata key would warn
        fig.savefig(tmp_path / "f.pdf", metadata=pdf_metadata(recipe))
        fig.savefig(tmp_path / "f.svg", metadata=pdf_metadata(recipe, format="svg"))
    pdf = (tmp_path / "f.pdf").read_bytes()
    assert Recipe.from_dict(json.loads(_pdf_string(pdf, b"Keywords"))) == recipe
    assert _pdf_string(pdf, b"Creator").startswith("volplot ")
    assert "vol.npy" in _pdf_string(pdf, b"Subject")
    li = [e.text for e in ET.parse(tmp_path / "f.svg").iter() if e.tag.endswith("}li")]
    assert Recipe.from_dict(json.loads(li[0])) == recipe
    assert set(pdf_metadata(recipe)) == {"Creator", "Subject", "Keywords"}
    with pytest.raises(ProvenanceError, match="format"):
        pdf_metadata(recipe, format="eps")


def test_matches_ignores_when_and_where_but_not_what(tmp_path, volume_file):
    recipe = recipe_for(volume_file, tmp_path)
    remade = dataclasses.replace(recipe_for(volume_file, tmp_path / "other"),
                                 created="2001-01-01T00:00:00Z", versions={"volplot": "0.0"})
    assert remade.created != recipe.created and remade.input["path"] != recipe.input["path"]
    assert matches(recipe, remade) and matches(remade, recipe)
    write_sidecar(tmp_path / "f.png", recipe)
    assert matches(read_sidecar(tmp_path / "f.png"), recipe)
    moved = CAMERA.replace(position=(3.0 + 1e-3, -4.0, 2.0))
    assert not matches(recipe, recipe_for(volume_file, tmp_path, camera=moved))
    assert not matches(recipe, dataclasses.replace(recipe, transfer_function=tf().replace(
        vmax=2.5).to_dict()))
    assert not matches(recipe, dataclasses.replace(recipe, figure={"dpi": 300}))
    assert not matches(recipe, recipe_for(volume_file, tmp_path, frame=1))
    faster = dataclasses.replace(recipe, render=preset("publication", threads=2))
    assert matches(recipe, faster)  # the thread count changes the speed, not the image
    assert not matches(recipe, dataclasses.replace(recipe, render=preset("publication",
                                                                         samples=65)))


def test_hashing_streams_a_big_file_in_chunks(tmp_path):
    data = os.urandom(3 * CHUNK + 123)
    path = tmp_path / "big.raw"
    path.write_bytes(data)
    tracemalloc.start()
    try:
        digest = file_sha256(path)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert digest == hashlib.sha256(data).hexdigest()
    assert peak < 1.5 * CHUNK  # one 1 MiB buffer, never the whole 3 MiB file
    d = describe_input(path, tmp_path, dtype="float32", shape=(3, 3, 3))
    assert d["sha256"] == digest and d["size"] == len(data)
    assert d["options"] == {"dtype": "float32", "shape": [3, 3, 3]}


def test_expressions_and_arrays_are_described_but_arrays_cannot_be_remade(tmp_path):
    expr = describe_input("x*y*z", tmp_path, bounds=((-1, 1),) * 3, shape=(8, 8, 8))
    assert expr == {"expression": "x*y*z", "bounds": [[-1, 1]] * 3, "shape": [8, 8, 8],
                    "options": {}}
    recipe = Recipe(expr, tf(), CAMERA, preset("check"))
    assert recipe.remakeable
    with pytest.raises(ProvenanceError, match="expression 'x\\*y\\*z', not a file"):
        resolve_input(recipe, tmp_path)
    with pytest.raises(ProvenanceError, match="needs bounds"):
        describe_input("x + y", tmp_path)
    with pytest.raises(ProvenanceError, match="'scan_01' is neither an existing file"):
        describe_input("scan_01", tmp_path)
    with pytest.raises(ProvenanceError, match="ct.nii.gz does not exist"):
        describe_input("ct.nii.gz", tmp_path)

    a = np.random.default_rng(1).random((5, 6, 7)).astype(np.float32)
    d = describe_input(a, tmp_path)
    assert d["array"]["shape"] == [5, 6, 7] and d["array"]["dtype"] == "float32"
    assert d["array"]["sha256"] == hashlib.sha256(a.tobytes()).hexdigest()
    assert describe_input(np.asfortranarray(a), tmp_path)["array"] == d["array"]
    b = a.copy()
    b[4, 5, 6] += 1
    assert describe_input(b, tmp_path)["array"]["sha256"] != d["array"]["sha256"]
    array_recipe = Recipe(d, tf(), CAMERA, preset("check"))
    assert not array_recipe.remakeable and "cannot be remade" in d["note"]
    write_sidecar(tmp_path / "a.png", array_recipe)
    assert read_sidecar(tmp_path / "a.png") == array_recipe
    with pytest.raises(ProvenanceError, match="cannot be remade from its sidecar"):
        resolve_input(array_recipe, tmp_path)


def _good_sidecar(tmp_path, volume_file):
    write_sidecar(tmp_path / "fig.png", recipe_for(volume_file, tmp_path))
    return json.loads((tmp_path / "fig.png.json").read_text())


def _drop(key):
    def edit(d):
        del d[key]
    return edit


def _set(path, value):
    def edit(d):
        *head, last = path
        for k in head:
            d = d[k]
        d[last] = value
    return edit


@pytest.mark.parametrize("edit, message", [
    (_drop("camera"), "key 'camera' is missing"),
    (_drop("schema"), "not a volplot provenance sidecar: key 'schema' is missing"),
    (_set(["schema"], 2), r"written by a newer volplot \(sidecar schema 2"),
    (_set(["schema"], "1"), "key 'schema' should be a positive integer"),
    (_set(["camera", "lens"], "fifty"), "key 'camera.lens' should be a number, got \"fifty\""),
    (_set(["camera", "resolution"], [64]), "key 'camera.resolution' should be two integers"),
    (_set(["camera", "lens"], -1.0), "key 'camera': lens must be positive"),
    (_drop("render"), "key 'render' is missing"),
    (_set(["render", "samples"], 6.5), "key 'render.samples' should be an integer"),
    (_set(["input", "sha256"], "abc"), "key 'input.sha256' should be a SHA-256"),
    (_set(["input"], {"nothing": 1}), "key 'input' should hold exactly one of"),
    (_set(["transfer_function", "vmin"], 5.0), r"transfer_function.*vmin < vmax"),
    (_set(["transfer_function"], []), "key 'transfer_function'.*not a volplot transfer"),
    (_set(["figure"], [1, 2]), "key 'figure' should be an object or null"),
    (_set(["extra"], 1), r"unknown key\(s\) \['extra'\]"),
])
def test_bad_sidecars_raise_errors_that_name_the_file(tmp_path, volume_file, edit, message):
    d = _good_sidecar(tmp_path, volume_file)
    edit(d)
    (tmp_path / "fig.png.json").write_text(json.dumps(d))
    with pytest.raises(ProvenanceError, match=message) as caught:
        read_sidecar(tmp_path / "fig.png")
    assert isinstance(caught.value, VolplotError)
    assert str(tmp_path / "fig.png.json") in str(caught.value)


def test_unreadable_sidecars_name_the_file(tmp_path):
    (tmp_path / "fig.png.json").write_text('{"schema": 1, "input": ')
    with pytest.raises(ProvenanceError, match=r"fig.png.json is not valid JSON"):
        read_sidecar(tmp_path / "fig.png")
    (tmp_path / "list.png.json").write_text("[1, 2]")
    with pytest.raises(ProvenanceError, match="list.png.json is not a volplot provenance"):
        read_sidecar(tmp_path / "list.png.json")
    with pytest.raises(ProvenanceError, match="no provenance sidecar .*missing.png.json"):
        read_sidecar(tmp_path / "missing.png")
    png = _png(tmp_path)
    data = bytearray(png.read_bytes())
    chunk = provenance.embedded._png_chunk(b"tEXt", b"volplot\0{not json")
    at = data.index(b"IDAT") - 4
    png.write_bytes(bytes(data[:at]) + chunk + bytes(data[at:]))
    with pytest.raises(ProvenanceError, match="'volplot' text chunk of .*plot.png is not valid"):
        read_png_recipe(png)


def test_the_validation_tables_cover_every_camera_and_render_field():
    schema = provenance.schema
    assert set(schema.CAMERA_FIELDS) == {f.name for f in dataclasses.fields(Camera)}
    assert set(schema.RENDER_FIELDS) | set(schema.RENDER_ADDED) == \
        {f.name for f in dataclasses.fields(RenderSettings)}
    assert not set(schema.RENDER_FIELDS) & set(schema.RENDER_ADDED)


def test_a_sidecar_older_than_a_render_setting_reads_and_matches_its_default(tmp_path,
                                                                              volume_file):
    """A sidecar without ``render.denoise`` (written before it existed) validates, reads
    the default and matches a new recipe of the same job; a bad value is refused."""
    recipe = recipe_for(volume_file, tmp_path)
    d = json.loads(json.dumps(recipe.to_dict()))
    assert d["render"]["denoise"] is False
    old = {**d, "render": {k: v for k, v in d["render"].items() if k != "denoise"}}
    back = Recipe.from_dict(old, "old.json")
    assert back.settings().denoise is False and matches(back, recipe)
    with pytest.raises(ProvenanceError, match="'render.denoise' should be true or false"):
        Recipe.from_dict({**d, "render": {**d["render"], "denoise": "yes"}}, "bad.json")


def test_versions_reads_blender_only_when_it_is_already_imported(monkeypatch):
    monkeypatch.delitem(sys.modules, "bpy", raising=False)
    monkeypatch.delitem(sys.modules, "_cycles", raising=False)
    plain = versions()
    assert plain["blender"] is None and plain["cycles"] is None
    assert "bpy" not in sys.modules  # versions() never imports it
    app = types.SimpleNamespace(version_string="4.2.3 LTS", build_hash=b"abc123")
    monkeypatch.setitem(sys.modules, "bpy", types.SimpleNamespace(app=app))
    assert versions()["blender"] == "4.2.3 LTS" and versions()["cycles"] is None
    assert versions()["blender_build"] == "abc123"
    monkeypatch.setitem(sys.modules, "_cycles", types.SimpleNamespace())
    assert versions()["cycles"] == "built into Blender 4.2.3 LTS"
