"""`volplot render`: a figure or a bare render in one command, its sidecar, the remake from
the sidecar, quiet output and one-line errors (issue: publication figures)."""

import json
import re
import shutil
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from cli_runner import run
from PIL import Image

from volplot.provenance import file_sha256, read_sidecar


@pytest.fixture
def nifti(tmp_path):
    import nibabel

    x, y, z = np.meshgrid(*[np.linspace(-1, 1, 28)] * 3, indexing="ij")
    a = (np.exp(-3 * (x**2 + 2 * y**2 + 1.5 * z**2)) * 100).astype(np.float32)
    image = nibabel.Nifti1Image(a, np.diag([2.0, 2.0, 2.5, 1.0]))
    image.header.set_xyzt_units("mm")
    path = tmp_path / "project" / "brain.nii.gz"
    path.parent.mkdir()
    image.to_filename(path)
    return path


FIGURE = ("--colorbar", "--scalebar", "--axes", "--orientation", "RAS", "--size", "96x80",
          "--samples", "2", "--opacity-from", "30%", "--title", "A blob", "--label",
          "intensity")


def test_one_command_makes_a_journal_pdf_with_its_recipe(nifti):
    out = nifti.parent / "fig.pdf"
    proc = run("render", str(nifti), *FIGURE, "-o", str(out))
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert proc.stdout.strip().splitlines() == [proc.stdout.strip()]  # one line, no chatter
    assert "Saved:" not in proc.stdout + proc.stderr and "Fra:" not in proc.stdout
    pdf = out.read_bytes()
    assert b"/Subtype /Image" in pdf and b"/FontFile2" in pdf  # raster render, vector text
    recipe = read_sidecar(out)
    assert recipe.input["path"] == "brain.nii.gz"  # relative: the folder can move
    assert recipe.input["sha256"] == file_sha256(nifti)
    assert recipe.figure["colorbar"] and recipe.figure["axes"] and recipe.figure["scalebar"]
    assert recipe.to_camera().resolution == (96, 80)
    assert b"Keywords" in pdf  # the recipe rides in the PDF too


def test_svg_keeps_every_label_as_text(nifti):
    out = nifti.parent / "fig.svg"
    proc = run("render", str(nifti), *FIGURE, "-o", str(out))
    assert proc.returncode == 0, proc.stderr[-2000:]
    root = ET.parse(out).getroot()
    texts = " ".join("".join(t.itertext()) for t in root.iter() if t.tag.endswith("text"))
    for expected in ("A blob", "intensity", "opacity", "mm (at centre)", "x (mm)", "R"):
        assert expected in texts, (expected, texts)
    assert sum(e.tag.endswith("image") for e in root.iter()) == 2  # the render and the bar


def test_the_sidecar_remakes_the_same_pixels_after_the_folder_moved(nifti, tmp_path):
    out = nifti.parent / "render.png"
    proc = run("render", str(nifti), "--size", "64x48", "--samples", "4", "-o", str(out))
    assert proc.returncode == 0, proc.stderr[-2000:]
    first = np.asarray(Image.open(out))
    moved = tmp_path / "elsewhere"
    shutil.move(nifti.parent, moved)
    proc = run("render", "--from", str(moved / "render.png.json"), "-o",
               str(moved / "again.png"))
    assert proc.returncode == 0, proc.stderr[-2000:]
    np.testing.assert_array_equal(np.asarray(Image.open(moved / "again.png")), first)
    with Image.open(moved / "again.png") as im:  # the PNG carries its recipe too
        assert json.loads(im.text["volplot"])["input"]["sha256"] == file_sha256(
            moved / "brain.nii.gz")


def test_a_changed_input_is_refused_unless_allowed(nifti):
    out = nifti.parent / "render.png"
    assert run("render", str(nifti), "--size", "32x32", "--samples", "1",
               "-o", str(out)).returncode == 0
    data = bytearray(nifti.read_bytes())
    data[-1] ^= 0xFF
    nifti.write_bytes(bytes(data))
    proc = run("render", "--from", str(out) + ".json")
    assert proc.returncode == 2 and "modified since the figure was made" in proc.stderr


def test_check_and_verbose(nifti):
    out = nifti.parent / "c.exr"
    proc = run("render", str(nifti), "--preset", "check", "--size", "40x40", "--check",
               "--tolerance", "1e-2", "-o", str(out), "--verbose")
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert re.search(r"rmse\s+[0-9.e-]+", proc.stdout)
    assert "Saved:" in proc.stdout + proc.stderr  # --verbose shows Blender's own lines


@pytest.mark.parametrize("args, message", [
    (("missing.nii", "-o", "x.png"), "does not exist"),
    (("{nifti}", "-o", "x.jpg"), "write one of"),
    (("{nifti}", "--size", "10", "-o", "x.png"), "WIDTHxHEIGHT"),
    (("{nifti}", "--colorbar", "-o", "x.exr"), "bare linear render"),
    (("{nifti}", "--bogus", "-o", "x.png"), "unrecognized arguments: --bogus"),
    (("{nifti}",), "-o OUT"),
    (("--from", "nothing.json"), "no provenance sidecar"),
])
def test_errors_are_one_line_with_status_2(nifti, args, message):
    proc = run("render", *[a.format(nifti=nifti) for a in args], cwd=nifti.parent)
    assert proc.returncode == 2, proc.stdout + proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], proc.stderr


def test_help_is_plain_text():
    for args in (("--help",), ("render", "--help"), ("info", "--help")):
        proc = run(*args)
        assert proc.returncode == 0 and "``" not in proc.stdout and ":func:" not in proc.stdout
    assert ".vdb file" not in run("info", "--help").stdout


def test_three_views_in_one_command_and_their_remake(nifti):
    out = nifti.parent / "views.png"
    proc = run("render", str(nifti), "--views", "+x,+z,+y", "--projection", "ORTHO",
               "--colorbar", "--scalebar", "--axes", "--orientation", "RAS", "--size",
               "72x64", "--samples", "2", "--width", "double", "--dpi", "150", "-o", str(out))
    assert proc.returncode == 0, proc.stderr[-2000:]
    recipe = read_sidecar(out)
    assert len(recipe.figure["panels"]) == 3 and recipe.figure["scalebar"] == "first"
    with Image.open(out) as im:
        assert im.size[0] == int(183 / 25.4 * 150)  # double column at 150 dpi
        first = np.asarray(im)
    again = nifti.parent / "again.png"
    assert run("render", "--from", str(out) + ".json", "-o", str(again)).returncode == 0
    np.testing.assert_array_equal(np.asarray(Image.open(again)), first)


def test_a_checked_figure_checks_its_first_panel(empty_scene, tmp_path, monkeypatch):
    """render_job.run(check=True) compares the first panel with the reference, as its
    docstring says, although the last panel's camera rendered last."""
    import volplot
    from volplot import render_job
    from volplot.camera import Camera
    from volplot.plotting import Plot
    from volplot.render_settings import preset
    from volplot.scene_camera import read_camera
    from volplot.transfer import TransferFunction

    checked = []
    check_images = Plot.check_images

    def spy(self, *args, **kwargs):
        checked.append(read_camera(self.scene))
        return check_images(self, *args, **kwargs)

    monkeypatch.setattr(Plot, "check_images", spy)
    v = volplot.Volume.from_expression("exp(-4*(x*x + 2*y*y + 3*z*z))", ((-1, 1),) * 3,
                                       (20, 20, 20))
    tf = TransferFunction.from_colormap("viridis", data=v.array(), opacity="linear",
                                        opacity_from="30%")
    cameras = Camera.frame_views(v.bounds, ["+x", "+z"], projection="ORTHO",
                                 resolution=(32, 32))
    recipe = render_job.recipe_for(None, v, tf, cameras, preset("check"), {}, tmp_path)
    result = render_job.run(recipe, tmp_path / "f.png", volume=v, check=True)
    assert len(checked) == 1 and result.check.rmse < 1e-3
    np.testing.assert_allclose(checked[0].forward, cameras[0].forward, atol=1e-6)


def test_plot_figure_in_one_call_leaves_the_scene_alone(empty_scene, tmp_path):
    import bpy

    import volplot

    p = volplot.plot("exp(-4*(x*x + 2*y*y + 3*z*z))", shape=(20, 20, 20),
                     resolution=(48, 40), opacity_from="30%")
    scenes, objects = set(bpy.data.scenes), set(bpy.data.objects)
    result = p.figure(tmp_path / "f.svg", views=["+x", "+z", "+y"], samples=1,
                      colorbar=True, scalebar=True, axes=True, label="density")
    assert set(bpy.data.scenes) == scenes and set(bpy.data.objects) == objects
    assert bpy.context.scene == empty_scene
    root = ET.parse(result.output).getroot()
    texts = ["".join(t.itertext()) for t in root.iter() if t.tag.endswith("text")]
    assert {"a", "b", "c", "density", "← x"} <= set(texts) | {t[:3] for t in texts}
    recipe = read_sidecar(result.output)  # the expression, not the samples, is the input
    scales = {c["ortho_scale"] for c in recipe.figure["panels"]}
    assert len(scales) == 1  # one scale for the three views: the first panel's bar holds
    assert recipe.remakeable and recipe.input["expression"] == "exp(-4*(x*x + 2*y*y + 3*z*z))"
    from volplot.render_job import load_input

    np.testing.assert_array_equal(load_input(recipe, tmp_path).array(), p.volume.array())


def test_convert_writes_the_grid_that_reads_back(nifti, tmp_path):
    import volplot

    out = tmp_path / "brain.vdb"
    proc = run("convert", str(nifti), str(out))
    assert proc.returncode == 0 and "wrote" in proc.stdout, proc.stderr[-2000:]
    back, original = volplot.read_vdb(out), volplot.load(nifti)
    np.testing.assert_array_equal(back.array(), original.array())
    np.testing.assert_allclose(back.spacing, original.spacing)
    np.testing.assert_allclose(back.origin, original.origin)
    bad = run("convert", str(nifti), str(tmp_path / "brain.npy"))
    assert bad.returncode == 2 and "OUT.vdb" in bad.stderr


def test_a_figure_spec_of_two_transfer_functions_and_two_volumes(nifti, tmp_path):
    other = nifti.parent / "other.npy"
    x, y, z = np.meshgrid(*[np.linspace(-1, 1, 20)] * 3, indexing="ij")
    np.save(other, (np.cos(3 * x) * np.cos(3 * y) * np.cos(3 * z)).astype(np.float32))
    spec = nifti.parent / "fig.json"
    spec.write_text(json.dumps({
        "width": "double", "colorbar": True, "title": "Side by side", "dpi": 100,
        "defaults": {"size": "64x56", "samples": 1, "opacity_from": "30%"},
        "panels": [{"input": "brain.nii.gz", "cmap": "magma", "title": "magma"},
                   {"input": "brain.nii.gz", "cmap": "viridis", "title": "viridis"},
                   {"input": "other.npy", "view": "+z", "title": "another volume"}]}))
    proc = run("figure", str(spec), "-o", str(tmp_path / "side.svg"))
    assert proc.returncode == 0, proc.stderr[-2000:]
    root = ET.parse(tmp_path / "side.svg").getroot()
    texts = ["".join(t.itertext()) for t in root.iter() if t.tag.endswith("text")]
    for expected in ("Side by side", "magma", "viridis", "another volume", "a", "b", "c"):
        assert expected in texts, (expected, texts)
    assert sum(e.tag.endswith("image") for e in root.iter()) == 6  # 3 renders, 3 colorbars
    recipe = read_sidecar(tmp_path / "side.svg")
    assert len(recipe.figure["panel_recipes"]) == 2
    assert recipe.figure["panel_recipes"][1]["input"]["sha256"] == file_sha256(other)
    png = tmp_path / "side.png"
    assert run("render", "--from", str(tmp_path / "side.svg.json"), "-o", str(png)
               ).returncode == 0  # the whole figure remade from its one sidecar
    with Image.open(png) as im:
        assert im.size[0] == int(183 / 25.4 * 100)


@pytest.mark.parametrize("spec, message", [
    ({"panels": []}, "needs \"panels\""),
    ({"panels": [{"view": "+x"}], "output": "x.png"}, "panel 0 has no \"input\""),
    ({"panels": [{"input": "brain.nii.gz", "colour": "red"}], "output": "x.png"},
     "unknown option 'colour'"),
    ({"panels": [{"input": "brain.nii.gz"}], "layout": 1}, "unknown keys ['layout']"),
])
def test_bad_figure_specs_say_what_is_wrong(nifti, spec, message):
    path = nifti.parent / "bad.json"
    path.write_text(json.dumps(spec))
    proc = run("figure", str(path), cwd=nifti.parent)
    assert proc.returncode == 2 and message in proc.stderr, proc.stderr


def test_a_sixteen_bit_figure_from_the_command_line(nifti):
    out = nifti.parent / "deep.png"
    proc = run("render", str(nifti), "--colorbar", "--size", "48x40", "--samples", "1",
               "--depth", "16", "--dpi", "100", "-o", str(out))
    assert proc.returncode == 0, proc.stderr[-2000:]
    data = out.read_bytes()
    assert data[24] == 16 and data[25] == 6  # IHDR: 16 bits, RGBA
    assert read_sidecar(out).figure["depth"] == 16
    with Image.open(out) as im:  # the provenance chunk went into the 16-bit file too
        assert "volplot" in im.text


def test_a_two_field_figure_with_axes_from_the_scene_camera(empty_scene, tmp_path):
    """A colour field gets its own colorbar (its values, no opacity axis: opacity follows the
    other field) instead of an error after the render; axes without views refit the scene
    camera's direction so that the box they are drawn on is inside the image."""
    import volplot
    from volplot.framing import visible_bounds

    n = 20
    vol = volplot.Volume.from_expression("exp(-4*(x*x + y*y + 4*z*z))", ((-1, 1),) * 3,
                                         (n, n, n), units="kpc")
    x = np.linspace(-1, 1, n)
    vol = vol.with_field("temperature", np.broadcast_to(
        (1e4 * (1 + 3 * np.exp(-4 * x[:, None, None] ** 2))).astype(np.float32), (n, n, n)))
    tf = volplot.TransferFunction.from_colormap(
        "coolwarm", vmin=0.0, vmax=1.0, opacity="linear", unit_distance=0.3,
        color_field="temperature", color_range=(1e4, 4e4))
    p = volplot.plot(vol, cmap=tf, resolution=(40, 40), empty=True)
    result = p.figure(tmp_path / "f.svg", samples=1, colorbar=True, axes=True)
    root = ET.parse(result.output).getroot()
    texts = {"".join(t.itertext()) for t in root.iter() if t.tag.endswith("text")}
    assert "temperature (×10⁴)" in texts and "opacity" not in texts
    camera = read_sidecar(result.output).to_camera()
    (lo, hi), _ = visible_bounds(vol, tf)
    corners = np.array([[a, b, c] for a in (lo[0], hi[0]) for b in (lo[1], hi[1])
                        for c in (lo[2], hi[2])])
    px, py, _ = camera.project(corners)
    assert np.all((px > 0) & (px < 40) & (py > 0) & (py < 40))


def test_a_render_much_smaller_than_its_panel_warns(empty_scene, tmp_path):
    """Renders are shown as blocks (each pixel a measured value): a figure whose panel needs
    several times the render's pixels says how many to render."""
    import warnings

    import volplot

    p = volplot.plot("exp(-4*(x*x + y*y + z*z))", shape=(12, 12, 12), resolution=(64, 64),
                     empty=True)
    with pytest.warns(UserWarning, match=r"64 pixels across a panel 67 mm wide, shown 12\.4× "
                                         r"enlarged at 300 dpi; render it 792 pixels wide"):
        p.figure(tmp_path / "a.png", samples=1, colorbar=True)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        p.figure(tmp_path / "b.png", samples=1, colorbar=True, dpi=30)  # 79 pixels: enough


def test_an_array_figure_gives_lengths_in_voxels(empty_scene, tmp_path):
    import volplot

    z, y, x = np.mgrid[:20, :20, :20]
    blob = np.exp(-((x - 10.0) ** 2 + (y - 9.0) ** 2 + (z - 10.0) ** 2) / 20).astype(np.float32)
    p = volplot.plot(blob, resolution=(48, 40), empty=True)
    result = p.figure(tmp_path / "f.svg", views=["+z"], samples=1, scalebar=True, axes=True)
    root = ET.parse(result.output).getroot()
    texts = ["".join(t.itertext()) for t in root.iter() if t.tag.endswith("text")]
    assert any(t.endswith(" voxels") and t[0].isdigit() for t in texts), texts  # the bar
    assert any("(voxels)" in t for t in texts), texts  # the axes' names


def test_the_cli_says_how_to_read_a_bare_array_and_names_classes(tmp_path):
    """A .npy holds no spacing, units or NaN policy: --spacing, --units, --name and --nan
    give them (recorded, so --from remakes the same pixels); --names names a legend."""
    field = np.random.default_rng(0).random((16, 16, 16)).astype(np.float32)
    field[3, 3, 3] = np.nan
    np.save(tmp_path / "field.npy", field)
    refused = run("render", str(tmp_path / "field.npy"), "-o", str(tmp_path / "no.png"))
    assert refused.returncode != 0 and "--nan background" in refused.stderr
    out = tmp_path / "field.svg"
    proc = run("render", str(tmp_path / "field.npy"), "-o", str(out), "--colorbar",
               "--scalebar", "--axes", "--view", "+z", "--projection", "ORTHO", "--size",
               "48x48", "--samples", "1", "--spacing", "0.5", "0.5", "2", "--units", "um",
               "--name", "signal", "--nan", "background")
    assert proc.returncode == 0, proc.stderr[-2000:]
    recipe = read_sidecar(out)
    assert recipe.input["options"]["spacing"] == [0.5, 0.5, 2.0]
    assert recipe.input["options"]["nan"] == "background"
    texts = ["".join(t.itertext()) for t in ET.parse(out).getroot().iter()
             if t.tag.endswith("text")]
    assert "signal" in texts and any("(µm)" in t for t in texts), texts
    again = run("render", "--from", str(out), "-o", str(tmp_path / "again.png"))
    assert again.returncode == 0, again.stderr[-2000:]

    labels = np.zeros((16, 16, 16), np.int32)
    labels[2:8, 2:14, 2:14], labels[8:14, 4:12, 4:12] = 1, 2
    np.save(tmp_path / "labels.npy", labels)
    legend = tmp_path / "labels.svg"
    proc = run("render", str(tmp_path / "labels.npy"), "--labels", "-o", str(legend),
               "--colorbar", "--names", "1=cortex,2=white matter", "--size", "32x32",
               "--samples", "1")
    assert proc.returncode == 0, proc.stderr[-2000:]
    texts = ["".join(t.itertext()) for t in ET.parse(legend).getroot().iter()
             if t.tag.endswith("text")]
    assert {"cortex", "white matter", "class"} <= set(texts), texts
    bad = run("render", str(tmp_path / "labels.npy"), "--labels", "-o", str(legend),
              "--names", "1:cortex")
    assert bad.returncode == 2 and "VALUE=NAME" in bad.stderr


def test_plot_figure_takes_the_figure_colour_by_name(empty_scene, tmp_path):
    import volplot

    p = volplot.plot("exp(-4*(x*x + y*y + z*z))", shape=(12, 12, 12), resolution=(24, 24))
    out = p.figure(tmp_path / "f.png", samples=1, figure_background="black", colorbar=True,
                   background="transparent").output
    assert read_sidecar(out).figure["background"] == [0.0, 0.0, 0.0]
    corner = np.asarray(Image.open(out).convert("RGB"))[0, 0]
    assert corner.tolist() == [0, 0, 0]
    from volplot.errors import SceneError

    with pytest.raises(SceneError, match="unknown figure options \\['colour'\\]"):
        p.figure(tmp_path / "g.png", colour="red")


def test_a_figure_does_not_repeat_the_plots_skin_warning(empty_scene, tmp_path):
    """A plot whose transfer function shows the grid background warns once, when it is
    made; its figure renders the same material and says nothing more about it."""
    import warnings

    import volplot
    from volplot.scene import SKIN_WARNING
    from volplot.transfer import TransferFunction

    tf = TransferFunction.from_colormap("viridis", vmin=-1, vmax=1)  # 0 is half opaque
    with pytest.warns(UserWarning, match=SKIN_WARNING):
        p = volplot.plot("exp(-4*(x*x + y*y + z*z))", shape=(12, 12, 12), cmap=tf,
                         resolution=(24, 24))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        p.figure(tmp_path / "f.png", samples=1, dpi=30)
    assert not [w for w in caught if SKIN_WARNING in str(w.message)]
