"""Frames through Dask (issue: render many frames on many machines): a LocalCluster of two
worker processes renders a time series; a killed worker and a failing job are retried and
reported by frame; a rerun renders nothing it already wrote."""

import os
import signal
import threading
import time

import numpy as np
import pytest
from cli_runner import run
from PIL import Image

from volplot.frames import FrameJob, render_frames, time_series
from volplot.provenance import read_sidecar


def _series(folder, n=6, side=20):
    x, y, z = np.meshgrid(*[np.linspace(-1, 1, side)] * 3, indexing="ij")
    for t in range(n):
        a = np.exp(-6 * ((x - 0.15 * t + 0.4) ** 2 + 2 * y**2 + z**2)) * (1 + 0.2 * t)
        np.save(folder / f"t{t}.npy", a.astype(np.float32))
    return str(folder / "t*.npy")


def _jobs(tmp_path, size="40x40", samples=1, n=6):
    """The frame jobs of a time series (as `volplot animate --series` makes them)."""
    out = tmp_path / "frames" / "t.png"
    out.parent.mkdir(exist_ok=True)
    return time_series({"input": _series(tmp_path, n), "size": size, "samples": samples,
                        "preset": "check"}, out)


def _pixels(path):
    return np.asarray(Image.open(path).convert("RGB"), int)


def test_two_workers_render_a_time_series_and_a_rerun_renders_nothing(tmp_path):
    jobs = _jobs(tmp_path)
    report = render_frames(jobs, workers=2)
    assert report.ok and sorted(report.rendered) == list(range(6)) and report.workers == 2
    mine = sorted(os.sched_getaffinity(0))
    threads = {len(mine[0::2]), len(mine[1::2])}  # each worker on its share of the cores
    ranges = {(j.recipe.transfer().vmin, j.recipe.transfer().vmax) for j in jobs}
    assert len(ranges) == 1  # one colour range for the whole series
    for job in jobs:
        recipe = read_sidecar(job.output)
        assert recipe.render["threads"] in threads
        assert job.done()
    images = [_pixels(j.output) for j in jobs]
    assert all(np.abs(a - b).max() > 10 for a, b in zip(images, images[1:]))  # it moves
    # A worker's frame is the frame this process renders from the same job.
    here = FrameJob(jobs[3].recipe, str(tmp_path / "here.png"), jobs[3].folder)
    assert render_frames([here], workers=0).rendered == [0]
    assert np.abs(_pixels(here.output) - images[3]).max() <= 1
    stamps = [os.stat(j.output).st_mtime_ns for j in jobs]
    again = render_frames(jobs, workers=2)
    assert again.rendered == [] and sorted(again.skipped) == list(range(6))
    assert again.workers == 0  # no cluster was started for nothing
    assert [os.stat(j.output).st_mtime_ns for j in jobs] == stamps


def test_a_task_the_scheduler_drops_is_submitted_again(tmp_path, monkeypatch):
    """A frame whose task ends cancelled (no error of its own: what a worker restarting as
    the task reaches it gives) is submitted again and rendered, not reported as failed."""
    from volplot.frames import runner

    made = runner.local_cluster
    submitted = []

    def dropping_first_try(n, retries=2):
        cluster, client = made(n, retries)
        submit = client.submit

        def wrapped(*args, key, **kw):
            future = submit(*args, key=key, **kw)
            if "-close-" not in key:  # frames, not the workers' last task (close_warm)
                submitted.append(key.rsplit("-", 2)[1:])
            if key.endswith("-0-0"):  # frame 0's first try
                client.cancel(future)
            return future

        client.submit = wrapped
        return cluster, client

    monkeypatch.setattr(runner, "local_cluster", dropping_first_try)
    jobs = _jobs(tmp_path, n=2)
    report = render_frames(jobs, workers=2)
    assert report.ok and sorted(report.rendered) == [0, 1], str(report)
    assert sorted(submitted) == [["0", "0"], ["0", "1"], ["1", "0"]]
    assert all(job.done() for job in jobs)


def test_a_worker_that_grew_is_restarted_after_its_job(tmp_path, monkeypatch):
    monkeypatch.setenv("VOLPLOT_WORKER_GROWTH_MIB", "-1")  # any second job grew "too much"
    jobs = _jobs(tmp_path, n=5)
    report = render_frames(jobs, workers=2)
    assert report.ok and sorted(report.rendered) == list(range(5)), str(report)
    assert report.recycled  # restarted, and the frames after it still rendered
    assert all(job.done() for job in jobs)


def test_a_killed_worker_and_a_failing_job_are_retried_and_reported(tmp_path):
    from distributed import Client, LocalCluster

    jobs = _jobs(tmp_path, size="96x96", samples=8)  # about a second a frame
    (tmp_path / "t2.npy").write_bytes(b"\x93NUMPY damaged")  # frame 2 cannot be read
    killed = []
    with LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=None,
                      silence_logs=50) as cluster, Client(cluster) as watcher:

        def kill_a_busy_worker():
            deadline = time.monotonic() + 120
            while time.monotonic() < deadline and not killed:
                busy = [w for w, keys in watcher.processing().items()
                        if any("volplot-frame" in str(k) for k in keys)]
                if busy:
                    pid = watcher.run(os.getpid, workers=busy[:1])[busy[0]]
                    time.sleep(0.2)  # inside the render
                    keys = watcher.processing()[busy[0]]
                    os.kill(pid, signal.SIGKILL)
                    killed.append([str(k) for k in keys])
                time.sleep(0.05)

        killer = threading.Thread(target=kill_a_busy_worker)
        killer.start()
        report = render_frames(jobs, scheduler=cluster.scheduler_address, retries=2)
        killer.join()
    assert killed and killed[0], "no worker was killed while it rendered"
    assert sorted(report.rendered) == [0, 1, 3, 4, 5]
    assert list(report.failed) == [2] and "t2.npy" in report.failed[2]
    assert "3 tries" in report.failed[2]
    assert "frame 2 (t_0002.png) failed" in str(report)
    for k in (0, 1, 3, 4, 5):
        assert _pixels(jobs[k].output).shape == (96, 96, 3)
        assert jobs[k].done()
    assert not (tmp_path / "frames" / "t_0002.png").exists()
    leftovers = [p.name for p in (tmp_path / "frames").iterdir() if ".part" in p.name]
    assert leftovers == []  # nothing half-written by the killed worker
    rerun = render_frames(jobs, workers=0, retries=0)
    assert rerun.rendered == [] and sorted(rerun.skipped) == [0, 1, 3, 4, 5]
    assert list(rerun.failed) == [2] and "1 tries" not in rerun.failed[2]


def test_render_frames_from_the_command_line(tmp_path):
    pattern = _series(tmp_path, 3)
    small = ("--size", "32x32", "--samples", "1", "--preset", "check")
    out = tmp_path / "sweep" / "s.png"
    out.parent.mkdir()
    proc = run("render-frames", str(tmp_path / "t1.npy"), "-o", str(out), "--sweep",
               "cmap=viridis,magma", "--sweep", "view=+x,+z", *small, "--workers", "2")
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "4 frames: 4 rendered, 0 already there, 0 failed" in proc.stdout
    recipes = [read_sidecar(out.with_name(f"s_{k:04d}.png")) for k in range(4)]
    assert [r.transfer().name for r in recipes] == ["viridis"] * 2 + ["magma"] * 2
    jobs = tmp_path / "jobs.json"
    wrote = run("animate", pattern, "--series", "-o", str(tmp_path / "f" / "t.png"), *small,
                "--write-jobs", str(jobs))
    assert wrote.returncode == 0 and "(3 jobs)" in wrote.stdout, wrote.stderr[-2000:]
    assert not (tmp_path / "f" / "t_0000.png").exists()
    (tmp_path / "f").mkdir()
    first = run("render-frames", str(jobs), "--workers", "0")
    assert first.returncode == 0 and "3 rendered" in first.stdout, first.stderr[-2000:]
    (tmp_path / "f" / "t_0001.png").unlink()
    (tmp_path / "t2.npy").write_bytes(b"damaged")
    (tmp_path / "f" / "t_0002.png").unlink()
    second = run("render-frames", str(jobs), "--workers", "0", "--retries", "0")
    assert second.returncode == 1, second.stderr[-2000:]
    assert "1 rendered, 1 already there, 1 failed" in second.stdout
    assert "frame 2 (t_0002.png) failed" in second.stdout


@pytest.mark.parametrize("bad, message", [(-1, "workers must be a whole number"),
                                          (1.5, "workers must be a whole number")])
def test_render_frames_refuses_bad_arguments(tmp_path, bad, message):
    jobs = _jobs(tmp_path, n=2)
    with pytest.raises(ValueError, match=message):
        render_frames(jobs, workers=bad)
    with pytest.raises(ValueError, match="several jobs write"):
        render_frames([jobs[0], jobs[0]])


def test_each_local_worker_runs_on_cores_of_its_own_also_after_a_restart():
    from volplot.frames.runner import local_cluster

    mine = sorted(os.sched_getaffinity(0))
    if len(mine) < 2:
        pytest.fail("this test needs two cores")

    def shares(client):
        return sorted(sorted(s) for s in client.run(
            lambda: os.sched_getaffinity(int(os.listdir("/proc/self/task")[-1]))).values())

    cluster, client = local_cluster(2)
    with cluster, client:
        first = shares(client)
        assert first == sorted([mine[0::2], mine[1::2]])  # disjoint, together all cores
        pid = next(iter(client.run(os.getpid).values()))
        os.kill(pid, signal.SIGKILL)
        deadline = time.monotonic() + 60
        pids = {}
        while time.monotonic() < deadline and (pid in pids.values() or len(pids) < 2):
            time.sleep(0.2)
            pids = client.run(os.getpid, on_error="ignore")
        assert pid not in pids.values() and len(pids) == 2
        assert shares(client) == first  # the restarted worker got its share again


def test_a_script_without_a_main_guard_gets_a_clear_error(tmp_path):
    import subprocess
    import sys

    _series(tmp_path, 2)
    (tmp_path / "out").mkdir()
    script = tmp_path / "unguarded.py"
    script.write_text("from volplot.frames import render_frames, sweep\n"
                      "jobs = sweep({'input': 't1.npy', 'size': '24x24', 'samples': 1},\n"
                      "             {'view': ['+x', '+z']}, 'out/v.png')\n"
                      "print(render_frames(jobs, workers=2))\n")
    proc = subprocess.run([sys.executable, str(script)], cwd=tmp_path, capture_output=True,
                          text=True, timeout=300)
    assert proc.returncode == 1
    last = proc.stderr.strip().splitlines()[-1]
    assert last.startswith("volplot.frames.jobs.JobsError: the Dask worker processes did not "
                           "start") and 'if __name__ == "__main__":' in last, proc.stderr[-3000:]
    assert not list((tmp_path / "out").iterdir())


def test_a_run_left_without_workers_gets_new_ones_or_reports_its_frames(tmp_path,
                                                                      monkeypatch):
    """It used to wait for ever: its own cluster is scaled back up after a grace period;
    on a cluster of someone else's the waiting frames are reported failed, by name."""
    from distributed import Client, LocalCluster

    from volplot.frames import runner

    monkeypatch.setattr(runner, "NO_WORKER_GRACE_S", 5.0)  # more than a worker takes to start
    monkeypatch.setattr(runner, "NO_WORKER_GIVE_UP_S", 12.0)

    def retire_at_first_submit(client):  # as if every worker died under the first frame
        submit = client.submit

        def wrapped(*args, **kw):
            future = submit(*args, **kw)
            if not getattr(client, "retired", False):
                client.retired = True
                client.retire_workers(list(client.scheduler_info()["workers"]),
                                      close_workers=True)
            return future

        client.submit = wrapped

    made = runner.local_cluster

    def own(n, retries=2):
        cluster, client = made(n, retries)
        retire_at_first_submit(client)
        return cluster, client

    monkeypatch.setattr(runner, "local_cluster", own)
    jobs = _jobs(tmp_path, n=2)
    report = render_frames(jobs, workers=1)
    assert report.ok and sorted(report.rendered) == [0, 1], str(report)
    (tmp_path / "other").mkdir()
    jobs = _jobs(tmp_path / "other", n=2)
    with LocalCluster(n_workers=1, threads_per_worker=1, dashboard_address=None,
                      silence_logs=50) as cluster, Client(cluster) as client:
        retire_at_first_submit(client)
        report = render_frames(jobs, scheduler=client)
    assert sorted(report.failed) == [0, 1], str(report)
    assert all("no Dask worker was left" in why for why in report.failed.values())
