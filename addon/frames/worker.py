"""What a frame worker process runs: one job at a time, each in a scene of its own
(render_job.run), with Cycles' threads set so that the workers on one machine share its
cores. The inputs it read are kept for the worker's next jobs (a time series' 4-D file is
read once per worker), and so is the last job's plot for a next job that differs only in
its camera (render_job.WarmPlot: a turntable's frames); the runner has every worker remove
that plot, with everything it made, when the run ends (:func:`close_warm`).

bpy holds one scene per process and is not thread-safe, so jobs in one process run one after
the other whatever the worker's thread count. Blender keeps every grid file it rendered
loaded until its process ends (docs/robustness.md), so a worker that has grown by
:func:`growth_limit` since its first job is paused after the job and restarted by its
nanny at the runner's request: a long time series of large grids does not fill the machine.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import os
import sys
import threading
import time
import warnings
from collections import OrderedDict

from .jobs import FrameJob

#: Inputs a worker keeps (each a Volume, or the frames of one time-series file).
CACHE_SIZE = 4
_CACHE: OrderedDict = OrderedDict()
_LOCK = threading.Lock()
#: Whether this worker runs on a share of the cores of its own (frames.core_share).
_PINNED = False
#: This worker's resident MiB after its first job.
_BASELINE = None
#: The plot this worker keeps between jobs (render_job.WarmPlot), made at its first job.
_WARM = None
#: Whether this worker has asked for a fresh process (once: it is paused until then).
_RESTARTING = False


def run(job: dict, workers_by_host: dict | None = None) -> dict:
    """Render one job (``FrameJob.to_dict()``) in this Dask worker process;
    ``workers_by_host``: worker processes per host, which share its cores and memory."""
    from distributed import get_worker

    _unshadow_bpy()
    os.environ["VOLPLOT_QUIET"] = "1"  # no sample bars from many workers on one terminal
    here = max(1, (workers_by_host or {}).get(get_worker().address.rsplit(":", 1)[0], 1))
    threads = cores() if _PINNED else max(1, cores() // here)
    with _LOCK:
        result = render(FrameJob.from_dict(job, job["output"]), threads, _warm())
        result["recycled"] = _recycle_if_grown(here)
    return result


def _unshadow_bpy() -> None:
    """A spawned worker starts with its parent's ``sys.path``, which after the parent
    imported bpy holds Blender's script folders; the ``bpy`` package of
    ``scripts/modules`` there would then shadow the bpy module. bpy adds them back itself."""
    if "bpy" in sys.modules:
        return
    sys.path[:] = [p for p in sys.path
                   if not os.path.isfile(os.path.join(p, "bpy", "__init__.py"))]


def cores() -> int:
    """The cores this process may run on (a batch system's allocation, not the machine's)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # macOS, Windows
        return os.cpu_count() or 1


def _warm():
    """This worker's render_job.WarmPlot, made at its first job."""
    global _WARM
    if _WARM is None:
        from ..render_job import WarmPlot

        _WARM = WarmPlot()
    return _WARM


def close_warm() -> None:
    """Remove the plot this worker keeps (its scene, grid, Cycles' data and render folder):
    the runner's last task on each worker, so on the thread that renders."""
    with _LOCK:
        if _WARM is not None:
            _WARM.close()


def render(job: FrameJob, threads: int | None = None, warm=None) -> dict:
    """Render ``job`` here (in the plot ``warm`` keeps, when it fits: a
    render_job.WarmPlot); what it did, and the warnings it raised."""
    from ..quiet import quiet
    from ..render_job import run as run_job

    if job.done():
        return {"output": job.output, "skipped": True, "warnings": []}
    recipe = job.recipe
    if threads:
        recipe = dataclasses.replace(recipe, render={**recipe.render, "threads": threads})
    started = time.monotonic()
    with warnings.catch_warnings(record=True) as caught, quiet():
        warnings.simplefilter("always")
        result = run_job(recipe, job.output, volume=_volume(job), sidecar_folder=job.folder,
                         warm=warm)
    return {"output": job.output, "skipped": False, "seconds": result.seconds,
            "wall": time.monotonic() - started, "pid": os.getpid(), "threads": threads,
            "warnings": sorted({str(w.message) for w in caught})}


def resident_mib() -> float:
    """This process's resident memory, after glibc gave back what it could."""
    import ctypes

    with contextlib.suppress(OSError, AttributeError):
        ctypes.CDLL("libc.so.6").malloc_trim(0)
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20


def growth_limit(workers_here: int) -> float:
    """MiB a worker may grow by before it is restarted: ``VOLPLOT_WORKER_GROWTH_MIB``, else
    a quarter of its share of the machine's memory, at least 1 GiB."""
    text = os.environ.get("VOLPLOT_WORKER_GROWTH_MIB")
    if text:
        return float(text)
    memory = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") / 2**20
    return max(1024.0, memory / max(1, workers_here) / 4)


def _recycle_if_grown(workers_here: int) -> str | None:
    """After a job: when this worker has grown past :func:`growth_limit` since its first job
    ended, pause it (no further task reaches it) and return its address, which the runner
    restarts through its nanny once it has the result (Client.restart_workers); else None.

    The worker does not close itself: distributed's graceful restart
    (``close_gracefully(restart=True)``) races with the scheduler dropping the worker, and
    when it loses, the nanny closes for good."""
    global _BASELINE, _RESTARTING
    try:
        now = resident_mib()
    except OSError:  # no /proc (not Linux): never restarted
        return None
    if _BASELINE is None:
        _BASELINE = now
        return None
    if _RESTARTING or now - _BASELINE <= growth_limit(workers_here):
        return None
    from distributed import get_worker
    from distributed.core import Status

    _RESTARTING = True
    worker = get_worker()
    worker.loop.add_callback(setattr, worker, "status", Status.paused)
    return worker.address


def _volume(job: FrameJob):
    """The job's input, from this process's cache when an earlier job read it."""
    from ..render_job import input_frame, read_input

    inp = job.recipe.input
    key = json.dumps({k: v for k, v in inp.items()
                      if k not in ("path", "absolute", "note", "frame")}, sort_keys=True)
    if key in _CACHE:
        _CACHE.move_to_end(key)
    else:
        _CACHE[key] = read_input(job.recipe, job.folder)
        while len(_CACHE) > CACHE_SIZE:
            _CACHE.popitem(last=False)
    return input_frame(_CACHE[key], job.recipe)
