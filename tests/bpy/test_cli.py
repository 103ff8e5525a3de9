"""The command line: demo, check (expression and saved .blend) and error exits."""

import bpy
import numpy as np
import pytest
from cli_runner import run
from PIL import Image

import volplot
from volplot.plotting import Plot
from volplot.provenance import read_sidecar
from volplot.provenance import sidecar_path as recipe_path


def test_demo_writes_the_figure(tmp_path):
    out = tmp_path / "demo.png"
    proc = run("demo", "--out", str(out), "--size", "48", "--voxels", "24", "--samples", "2")
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert str(out) in proc.stdout and "demo.png.json" in proc.stdout
    recipe = read_sidecar(out)
    assert recipe.figure["colorbar"] and recipe.figure["scalebar"]
    assert recipe.render["samples"] == 2 and recipe.camera["resolution"] == [48, 48]
    img = np.asarray(Image.open(out).convert("RGB"), float)
    h, w, _ = img.shape
    assert w > h  # the colorbar beside the panel
    assert img[0, 0].min() > 250  # the figure's white page
    dark = img.max(axis=2) < 5  # the render's black background
    rows, cols = np.nonzero(dark)
    panel = img[rows.min():rows.max() + 1, cols.min():cols.max() + 1]
    assert panel.shape[0] > h / 3 and panel.max() > 100  # the lobes on black
    # the sidecar remakes it: the expression is the input, not an in-memory array
    assert recipe.remakeable and recipe.input["shape"] == [24, 24, 24]
    again = tmp_path / "again.png"
    proc = run("render", "--from", str(recipe_path(out)), "-o", str(again))
    assert proc.returncode == 0, proc.stderr[-2000:]
    np.testing.assert_array_equal(np.asarray(Image.open(again).convert("RGB")), img)


def test_check_an_expression_prints_the_comparison(tmp_path):
    proc = run("check", "exp(-8*(x*x + y*y + z*z))", "--voxels", "24", "--size", "32",
               "--save", str(tmp_path))
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "rmse" in proc.stdout and (tmp_path / "density_diff.png").exists()
    line = next(ln for ln in proc.stdout.splitlines() if ln.split()[:1] == ["rmse"])
    rmse = float(line.split()[-1])
    assert rmse < 1e-3 and "volplot check: passed" in proc.stdout
    proc = run("check", "exp(-8*(x*x + y*y + z*z))", "--voxels", "24", "--size", "32",
               "--tolerance", "1e-12")
    assert proc.returncode == 1
    assert "FAILED" in proc.stderr and "exceeds --tolerance 1e-12" in proc.stderr


@pytest.mark.parametrize("command", ["check", "render"])
def test_a_tolerance_that_is_not_positive_is_refused_before_rendering(tmp_path, command):
    output = ["--save", str(tmp_path)] if command == "check" else \
        ["--check", "-o", str(tmp_path / "r.png")]
    proc = run(command, "exp(-8*(x*x + y*y + z*z))", *output, "--tolerance", "0")
    assert proc.returncode == 2, proc.stderr[-2000:]
    assert "tolerance=0.0: give the largest RMSE that passes" in proc.stderr
    assert not list(tmp_path.iterdir())  # nothing rendered, nothing written


def test_the_command_line_gives_the_default_look_of_plot(tmp_path):
    expression = "exp(-4*(x*x + y*y + z*z))"
    out = tmp_path / "r.png"
    proc = run("render", expression, "--voxels", "16", "--size", "16x16", "--samples", "1",
               "-o", str(out))
    assert proc.returncode == 0, proc.stderr[-2000:]
    p = volplot.plot(expression, shape=(16, 16, 16), resolution=(16, 16), empty=True)
    assert read_sidecar(out).transfer().isclose(p.tf)
    assert p.tf.unit_distance > p.volume.default_unit_distance  # the default look's


def test_check_a_saved_blend(empty_scene, tmp_path):
    p = volplot.plot("exp(-4*(x*x + y*y + z*z))", bounds=((-1, 1),) * 3, shape=(24, 24, 24),
                     cmap="magma", opacity="sigmoid", resolution=(32, 32),
                     clip_planes=[((0.1, 0, 0), (1, 0.2, 0))])  # read back from the .blend
    again = Plot.from_object(p.object)
    assert again.unit_distance == pytest.approx(p.unit_distance, rel=1e-6)
    np.testing.assert_array_equal(again.volume.data, p.volume.data)
    blend = tmp_path / "plot.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    proc = run("check", str(blend))
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    assert "density: Cycles 'check' preset" in proc.stdout


def test_errors_exit_2_with_one_line():
    proc = run("check", "__import__('os').system('true')")
    assert proc.returncode == 2
    assert proc.stderr.startswith("volplot: ") and "Traceback" not in proc.stderr


@pytest.mark.parametrize("case", ["missing", "garbage", "damaged property"])
def test_check_of_a_bad_blend_exits_2_with_one_line(empty_scene, tmp_path, case):
    blend = tmp_path / f"{case.replace(' ', '_')}.blend"
    if case == "garbage":
        blend.write_bytes(b"not a blend file")
    elif case == "damaged property":
        p = volplot.plot("exp(-4*(x*x + y*y + z*z))", shape=(8, 8, 8), resolution=(16, 16))
        p.object["volplot"] = "{broken json"
        bpy.ops.wm.save_as_mainfile(filepath=str(blend), copy=True)
    proc = run("check", str(blend))
    assert proc.returncode == 2, proc.stdout[-1000:] + proc.stderr[-1000:]
    last = [ln for ln in proc.stderr.splitlines() if ln.startswith("volplot: ")]
    assert last and "Traceback" not in proc.stderr, proc.stderr[-2000:]
    assert {"missing": "does not exist", "garbage": "Blender cannot open it",
            "damaged property": "volplot property is damaged"}[case] in last[-1]
