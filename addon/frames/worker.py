"""What a frame worker process runs: one job at a time, each in a clean scene, with Cycles'
threads set so that the workers on one machine share its cores; the inputs it read are kept
for the worker's next jobs (a time series' 4-D file is read once per worker).

bpy holds one scene per process and is not thread-safe, so jobs in one process run one after
the other whatever the worker's thread count.
"""

from __future__ import annotations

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


def run(job: dict, workers_by_host: dict | None = None) -> dict:
    """Render one job (``FrameJob.to_dict()``) in this Dask worker process, from a clean
    scene; ``workers_by_host``: worker processes per host, which share its cores."""
    from distributed import get_worker

    _unshadow_bpy()
    os.environ["VOLPLOT_QUIET"] = "1"  # no sample bars from many workers on one terminal
    host = get_worker().address.rsplit(":", 1)[0]
    threads = cores() if _PINNED else max(1, cores() // max(1, (workers_by_host or {}).get(
        host, 1)))
    with _LOCK:
        return render(FrameJob.from_dict(job, job["output"]), threads, clean=True)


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


def render(job: FrameJob, threads: int | None = None, clean: bool = False) -> dict:
    """Render ``job`` here (``clean``: reset Blender to an empty factory scene first, which
    only a worker process of volplot's own may do); what it did, and the warnings it
    raised."""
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
        if clean:
            import bpy

            bpy.ops.wm.read_factory_settings(use_empty=True)
        result = run_job(recipe, job.output, volume=_volume(job), sidecar_folder=job.folder)
    return {"output": job.output, "skipped": False, "seconds": result.seconds,
            "wall": time.monotonic() - started, "pid": os.getpid(), "threads": threads,
            "warnings": sorted({str(w.message) for w in caught})}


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
