"""Frame jobs without Blender: sweeps, job files, restart-safety checks and the leftovers of a
killed writer (issue: render many frames on many machines)."""

import json

import numpy as np
import pytest

from volplot.errors import VolplotError
from volplot.frames import FrameJob, JobsError, read_jobs, sweep, write_jobs
from volplot.frames.command import _sweep_values
from volplot.frames.runner import _remove_leftovers
from volplot.provenance import Recipe, describe_input


@pytest.fixture
def blob(tmp_path):
    x, y, z = np.meshgrid(*[np.linspace(-1, 1, 12)] * 3, indexing="ij")
    np.save(tmp_path / "blob.npy", np.exp(-4 * (x**2 + y**2 + z**2)).astype(np.float32))
    return tmp_path / "blob.npy"


def test_a_sweep_makes_every_combination_in_order(blob, tmp_path):
    jobs = sweep({"input": str(blob), "size": "32x32"},
                 {"cmap": ["viridis", "magma"], "opacity_from": ["20%", "60%"]},
                 tmp_path / "s.png")
    assert [j.output for j in jobs] == [str(tmp_path / f"s_{k:04d}.png") for k in range(4)]
    tfs = [j.recipe.transfer() for j in jobs]
    assert [tf.name for tf in tfs] == ["viridis", "viridis", "magma", "magma"]
    below = [tf.opacity_positions[np.flatnonzero(np.asarray(tf.opacity_values) == 0)[-1]]
             for tf in tfs]  # the last transparent stop
    assert below[0] == below[2] < below[1] == below[3]  # 20 % then 60 % of the data
    assert all(j.recipe.to_camera().resolution == (32, 32) for j in jobs)
    with pytest.raises(JobsError, match="at least one option with a list"):
        sweep({"input": str(blob)}, {"cmap": []}, tmp_path / "s.png")


def test_sweep_values_are_typed_as_the_command_line_types_them():
    assert _sweep_values("samples=1,4") == ("samples", [1, 4])
    assert _sweep_values("--opacity-from=20%,0.5") == ("opacity_from", ["20%", "0.5"])
    assert _sweep_values("clim=0 1,0 2.5") == ("clim", [[0.0, 1.0], [0.0, 2.5]])
    assert _sweep_values("colorbar=true,no") == ("colorbar", [True, False])
    for bad, message in (("samples=four", "'four' is not a valid samples"),
                         ("clim=0 1 2", "each clim needs 2 values"),
                         ("speed=1,2", "NAME a volplot render option"),
                         ("cmap", "give NAME=V1,V2"), ("out=a.png", "NAME a volplot render")):
        with pytest.raises(VolplotError, match=message):
            _sweep_values(bad)


def test_a_job_file_round_trips_and_names_its_errors(blob, tmp_path):
    jobs = sweep({"input": str(blob), "size": "24x24"}, {"view": ["+x", "+z"]},
                 tmp_path / "frames" / "v.png")
    path = write_jobs(jobs, tmp_path / "jobs.json")
    entries = json.loads(path.read_text())["jobs"]
    assert [e["output"] for e in entries] == ["frames/v_0000.png", "frames/v_0001.png"]
    back = read_jobs(path)
    assert [b.output for b in back] == [j.output for j in jobs]
    assert all(b.recipe.to_camera().isclose(j.recipe.to_camera()) for b, j in zip(back, jobs))
    hand = tmp_path / "hand.json"
    hand.write_text(json.dumps({"defaults": {"size": "16x16", "cmap": "magma"},
                                "jobs": [{"output": "h/a.png", "input": "blob.npy"},
                                         {"output": "h/b.png", "input": "blob.npy",
                                          "cmap": "gray"}]}))
    a, b = read_jobs(hand)
    assert a.output == str(tmp_path / "h" / "a.png")
    assert (a.recipe.transfer().name, b.recipe.transfer().name) == ("magma", "gray")
    for spec, message in (({"jobs": []}, r"needs \"jobs\""),
                          ({"jobs": [{"input": "blob.npy"}]}, r"job 0 needs an \"output\""),
                          ({"jobs": [{"output": "x.png"}]}, r"job 0 has no \"input\""),
                          ({"jobs": [{"output": "x.png", "input": "blob.npy", "zoom": 2}]},
                           "job 0: unknown option 'zoom'"),
                          ({"jobs": [{"output": "x.png", "recipe": {}}]}, "job 0 is not a "
                           "volplot provenance sidecar"),
                          ({"volplot_frames": 9, "jobs": [{}]}, "newer volplot"),
                          ({"jobs": [{}], "cluster": 1}, r"unknown keys \['cluster'\]")):
        hand.write_text(json.dumps(spec))
        with pytest.raises(VolplotError, match=message):
            read_jobs(hand)
    hand.write_text("{")
    with pytest.raises(JobsError, match="hand.json: cannot read the job file"):
        read_jobs(hand)


def test_a_job_needs_an_input_a_worker_can_read(tmp_path):
    from volplot.camera import Camera
    from volplot.render_settings import preset
    from volplot.transfer import TransferFunction

    tf = TransferFunction.from_colormap("gray", vmin=0, vmax=1)
    array = describe_input(np.zeros((4, 4, 4), np.float32), tmp_path)
    with pytest.raises(JobsError, match="in-memory array.*save it to a file"):
        FrameJob(Recipe(array, tf, Camera(), preset("check")), str(tmp_path / "a.png"))
    expression = {"expression": "x", "bounds": [[0, 1]] * 3, "shape": [4, 4, 4]}
    job = FrameJob(Recipe(expression, tf, Camera(), preset("check")), "a.png")
    assert job.output.endswith("/a.png") and job.folder == str(tmp_path.cwd())
    assert not job.done()


def test_only_a_killed_writers_temporary_files_are_removed(tmp_path):
    out = tmp_path / "t_0001.png"
    kept = [tmp_path / n for n in ("t_0001.png", ".t_0001.notmine.part.png",
                                   ".t_0002.0123456789abcdef.part.png", "t_0001.part.png")]
    gone = [tmp_path / n for n in (".t_0001.0123456789abcdef.part.png",
                                   ".t_0001.png.fedcba9876543210.part.json")]
    for p in kept + gone:
        p.write_bytes(b"x")
    _remove_leftovers(str(out))
    assert all(p.exists() for p in kept) and not any(p.exists() for p in gone)
