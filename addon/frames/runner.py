"""Render many frames through Dask's distributed engine: a ``LocalCluster`` of worker
processes sized to this machine by default, or an existing cluster given by its scheduler
address (``tcp://host:8786``; dask-jobqueue for Slurm, PBS, SGE: docs/distributed.md).

Each frame is one task; a task that raises is retried ``retries`` times, and so is one whose
worker dies (the cluster's ``allowed-failures``; a ``LocalCluster``'s nanny restarts the
worker). A frame whose output and sidecar already record the same job is not rendered
again, and outputs are written atomically, so a rerun after a crash or a kill renders only
what is missing; the temporary files of a killed writer are removed.
"""

from __future__ import annotations

import dataclasses
import logging
import os
import secrets
import time
from contextlib import nullcontext
from pathlib import Path

from .jobs import FrameJob, JobsError


@dataclasses.dataclass
class FramesReport:
    """What :func:`render_frames` did, by frame index."""

    outputs: list[str]
    rendered: list[int]
    skipped: list[int]
    failed: dict[int, str]
    seconds: float
    workers: int
    warnings: dict[int, list[str]] = dataclasses.field(default_factory=dict)
    #: Per rendered frame: its seconds in the worker, and Cycles' part of them.
    times: dict[int, tuple[float, float]] = dataclasses.field(default_factory=dict)
    #: Frames after which their worker was restarted to free memory (frames.worker).
    recycled: list[int] = dataclasses.field(default_factory=list)

    @property
    def ok(self) -> bool:
        return not self.failed

    def __str__(self) -> str:
        n = len(self.outputs)
        where = f" on {self.workers} worker{'s' * (self.workers != 1)}" if self.workers else ""
        lines = [f"{n} frames: {len(self.rendered)} rendered, {len(self.skipped)} already "
                 f"there, {len(self.failed)} failed ({self.seconds:.1f} s{where})"]
        lines += [f"  frame {k} ({Path(self.outputs[k]).name}) failed: {why}"
                  for k, why in sorted(self.failed.items())]
        return "\n".join(lines)


def render_frames(jobs, workers: int | None = None, scheduler=None, retries: int = 2,
                  progress: bool = True) -> FramesReport:
    """Render every job (:class:`~volplot.frames.FrameJob`) whose output is not already
    there, on ``workers`` Dask worker processes of a ``LocalCluster`` (None: one per core,
    at most one per frame; inside the Blender application, whose Python cannot start
    workers that import bpy, in this process; 0: one after the other in this process,
    without Dask), or on the cluster of ``scheduler`` (an address or a
    ``distributed.Client``).

    Returns a :class:`FramesReport`; frames that failed after their retries are listed
    there, not raised.
    """
    jobs = list(jobs)
    _check(jobs, workers, retries)
    started = time.monotonic()
    for job in jobs:
        _remove_leftovers(job.output)
    finished = [job.done() for job in jobs]
    pending = [k for k, done in enumerate(finished) if not done]
    report = FramesReport([j.output for j in jobs], [],
                          [k for k, done in enumerate(finished) if done], {}, 0.0, 0)
    from ..progress import _Silent, bar

    if workers is None and scheduler is None and _in_blender_app():
        workers = 0  # its Python cannot start processes that import bpy (docs/distributed.md)
    with bar(len(jobs), "frames", unit="frame") if progress else nullcontext(_Silent()) as b:
        b.update(len(report.skipped))
        if pending and workers == 0 and scheduler is None:
            _in_process(jobs, pending, retries, report, b)
        elif pending:
            _on_dask(jobs, pending, workers, scheduler, retries, report, b)
    for job in jobs:
        _remove_leftovers(job.output)
    report.seconds = time.monotonic() - started
    return report


def _check(jobs, workers, retries) -> None:
    if not all(isinstance(j, FrameJob) for j in jobs):
        raise JobsError("render_frames takes FrameJob objects (volplot.frames: "
                        "jobs_from_recipes, sweep, read_jobs)")
    outputs = [j.output for j in jobs]
    twice = sorted({o for o in outputs if outputs.count(o) > 1})
    if twice:
        raise JobsError(f"several jobs write {twice[0]}; give each frame its own output")
    for name, value in (("workers", workers), ("retries", retries)):
        if value is not None and (isinstance(value, bool) or not isinstance(value, int)
                                  or value < 0):
            raise JobsError(f"{name} must be a whole number ≥ 0, got {value!r}")


def _remove_leftovers(output: str) -> None:
    """What a killed writer left beside ``output`` and its sidecar (volplot.atomic)."""
    from ..atomic import remove_leftovers

    for path in (output, output + ".json"):
        remove_leftovers(path)


def _in_process(jobs, pending, retries, report, b) -> None:
    from ..render_job import WarmPlot
    from .worker import render

    with WarmPlot() as warm:  # a turntable's frames share one plot, removed at the end
        for k in pending:
            for attempt in range(retries + 1):
                try:
                    _record(report, k, render(jobs[k], warm=warm))
                    break
                except Exception as exc:  # a frame's failure is reported, the run goes on
                    if attempt == retries:
                        report.failed[k] = _reason(exc, retries)
            b.update(1)
            b.set_postfix_str(_status(report, 0))


def _in_blender_app() -> bool:
    """Whether this is Blender's own Python (not the bpy module), whose spawned processes
    run a Python without bpy."""
    import sys

    return "bpy" in sys.modules and bool(sys.modules["bpy"].app.binary_path)


def _on_dask(jobs, pending, workers, scheduler, retries, report, b) -> None:
    try:
        from distributed import Client, as_completed
    except ImportError:
        raise JobsError("rendering frames in parallel needs Dask (pip install dask "
                        "distributed, as pinned in constraints.txt); or render them here, "
                        "one after the other, with workers=0 (--workers 0)") from None

    from .worker import cores, run

    cluster = client = None
    tag = f"volplot-frame-{secrets.token_hex(4)}"
    try:
        if scheduler is None:
            n = min(workers or cores(), len(pending))
            cluster, client = local_cluster(n, retries)
        else:
            client = scheduler if isinstance(scheduler, Client) else Client(scheduler)
        by_host = _workers_by_host(client)
        report.workers = sum(by_host.values())
        lost = dict.fromkeys(pending, 0)

        def submit(k):
            return client.submit(run, jobs[k].to_dict(), by_host, key=f"{tag}-{k}-{lost[k]}",
                                 retries=retries, pure=False)

        futures = {submit(k): k for k in pending}
        done = as_completed(futures)
        watch = _WorkerWatch(client, None if cluster is None else (cluster, n), retries)
        while not done.is_empty():
            if not done.has_ready():
                if watch.gave_up():  # no worker left: the frames still waiting fail
                    for k in set(futures.values()) - set(report.rendered) - set(
                            report.skipped) - set(report.failed):
                        report.failed[k] = watch.reason
                        b.update(1)
                    break
                time.sleep(POLL_S)
                continue
            future = next(done)
            k = futures[future]
            if future.status == "finished":
                result = future.result()
                _record(report, k, result)
                if result.get("recycled"):  # it grew: a fresh process (frames.worker)
                    client.restart_workers([result["recycled"]], raise_for_error=False)
            elif future.status != "error" and lost[k] < retries:
                # cancelled or lost without an error of its own (its worker was restarting
                # as the task reached it): submitted again, as a retry
                lost[k] += 1
                new = submit(k)
                futures[new] = k
                done.add(new)
                continue
            else:
                report.failed[k] = _reason(future.exception(), retries, future.status)
            b.update(1)
            b.set_postfix_str(_status(report, _running(client, tag)))
    finally:
        if client is not None:
            _close_warm_plots(client, tag)
        if client is not None and client is not scheduler:
            client.close()
        if cluster is not None:
            cluster.close()


#: Seconds the end of a run waits for its workers to remove the plots they keep.
CLOSE_WAIT_S = 10.0


def _close_warm_plots(client, tag: str) -> None:
    """Have every worker remove the plot it keeps between frames (frames.worker.close_warm),
    as a task of its own: bpy is not thread-safe, and a task runs on the thread that
    renders. A worker that is gone or busy past CLOSE_WAIT_S keeps it until it exits."""
    from distributed import wait

    from .worker import close_warm

    try:
        workers = list(client.scheduler_info(n_workers=-1)["workers"])
        futures = [client.submit(close_warm, key=f"{tag}-close-{k}", workers=[w],
                                 allow_other_workers=False, pure=False)
                   for k, w in enumerate(workers)]
        wait(futures, timeout=CLOSE_WAIT_S)
    except Exception:  # the cluster may be going away; its workers' ends clean up the rest
        pass


#: Seconds between looks at a frame run's progress.
POLL_S = 0.25
#: Seconds without any Dask worker after which a run's own cluster gets new workers (a
#: nanny can lose a restart: distributed's graceful restart races with its own watch), and
#: after which, on any cluster, the frames still waiting are reported as failed.
NO_WORKER_GRACE_S = 20.0
NO_WORKER_GIVE_UP_S = 300.0


_GONE = ("closing", "closing_gracefully", "closed", "failed")


class _WorkerWatch:
    """Whether a run still has Dask workers: ``cluster`` (a run's own LocalCluster and its
    size) is scaled back up after :data:`NO_WORKER_GRACE_S` without any, up to
    ``retries + 1`` times; :meth:`gave_up` after :data:`NO_WORKER_GIVE_UP_S`."""

    def __init__(self, client, cluster, retries: int):
        self.client, self.cluster, self.left = client, cluster, retries + 1
        self.since = None
        self.reason = (f"no Dask worker was left to render it for {NO_WORKER_GIVE_UP_S:g} s "
                       "(every worker died or was restarted and did not come back); render "
                       "it again, or here with workers=0")

    def gave_up(self) -> bool:
        if self.client.scheduler_info().get("workers"):
            self.since = None
            return False
        now = time.monotonic()
        self.since = self.since or now
        if self.cluster is not None and self.left and now - self.since > NO_WORKER_GRACE_S:
            cluster, n = self.cluster
            if any(str(w.status).split(".")[-1] in _GONE for w in cluster.workers.values()):
                cluster.scale(0)  # a closed nanny keeps its place: make room for new ones
            cluster.scale(n)
            self.left -= 1
            self.since = now
        return now - self.since > NO_WORKER_GIVE_UP_S


def local_cluster(n: int, retries: int = 2):
    """A ``LocalCluster`` of ``n`` worker processes of one thread each, each on its share of
    this process's cores (frames.core_share), and a client of it. A task whose worker
    dies is tried ``retries`` more times; a worker holds one task at a time, so that the
    last frames go to whichever worker is free."""
    import dask
    from distributed import Client, LocalCluster

    from .core_share import CoreShare

    if _importing_main_in_a_worker():
        raise JobsError(_MAIN_GUARD)
    with dask.config.set({"distributed.scheduler.allowed-failures": retries,
                          "distributed.scheduler.worker-saturation": 1.0}):
        try:
            cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                   dashboard_address=None, silence_logs=logging.ERROR)
        except RuntimeError as exc:  # "Nanny failed to start."
            raise JobsError(f"the Dask worker processes did not start ({exc}); "
                            f"{_MAIN_GUARD}") from None
    client = Client(cluster)
    client.register_plugin(CoreShare(_shares(n)))
    return cluster, client


#: Python starts each worker process by importing the caller's script again.
_MAIN_GUARD = ("a script that calls render_frames must do so under `if __name__ == "
               "\"__main__\":` (each worker process imports the script again, as Python "
               "does for every process it spawns), or pass workers=0 to render here")


def _importing_main_in_a_worker() -> bool:
    """Whether this is a spawned process importing its parent's script (which then calls
    render_frames at import, without a ``__main__`` guard)."""
    import multiprocessing
    import sys

    main = sys.modules.get("__main__")
    return (multiprocessing.parent_process() is not None
            and getattr(main, "__name__", "") == "__mp_main__")


def _shares(n: int) -> list[list[int]]:
    """This process's cores dealt out to ``n`` workers, as evenly as they go."""
    from .worker import cores

    try:
        mine = sorted(os.sched_getaffinity(0))
    except AttributeError:
        mine = list(range(cores()))
    return [mine[k::n] for k in range(n)] if len(mine) >= n else [mine] * n


def _workers_by_host(client) -> dict:
    """Worker processes per host: Cycles' threads are that host's cores shared among them."""
    hosts: dict = {}
    for address in client.scheduler_info(n_workers=-1)["workers"]:
        host = address.rsplit(":", 1)[0]
        hosts[host] = hosts.get(host, 0) + 1
    if not hosts:
        raise JobsError("the Dask cluster has no workers; start some (dask worker ADDRESS) "
                        "or leave out the scheduler to use this machine")
    return hosts


def _record(report, k: int, result: dict) -> None:
    """A pending frame's result. A worker finds one already done only when this run made it
    (a first try whose result was lost with its worker) or another run did meanwhile."""
    report.rendered.append(k)
    if not result.get("skipped"):
        report.times[k] = (result["wall"], result["seconds"])
    if result.get("recycled"):
        report.recycled.append(k)
    if result.get("warnings"):
        report.warnings[k] = result["warnings"]


def _reason(exc, retries: int, status: str = "error") -> str:
    tries = f" ({retries + 1} tries)" if retries else ""
    if exc is None:  # never raised: the scheduler dropped it
        return f"its task was {status} by the Dask scheduler{tries}"
    if type(exc).__name__ == "KilledWorker":  # distributed's; Dask may not be installed
        return (f"its worker died {retries + 1} times while rendering it (killed, out of "
                "memory or crashed)")
    return f"{type(exc).__name__}: {exc}{tries}"


def _running(client, tag: str) -> int:
    try:
        return sum(str(key).startswith(tag) for keys in client.processing().values()
                   for key in keys)
    except Exception:  # a progress figure only: the scheduler may be going away
        return 0


def _status(report, running: int) -> str:
    return (f"done {len(report.rendered) + len(report.skipped)}, failed "
            f"{len(report.failed)}, running {running}")
