"""Each worker of a ``LocalCluster`` volplot starts on cores of its own (a Dask worker
plugin; imported only where Dask is)."""

from __future__ import annotations

import os

from distributed.diagnostics.plugin import WorkerPlugin


class CoreShare(WorkerPlugin):
    """A Dask worker plugin for a ``LocalCluster`` volplot started: worker ``name`` k runs
    on ``shares[k]`` only (every thread of it: Cycles, OpenVDB's and numpy's pools), so
    that workers on one machine do not take each other's cores between renders; a worker
    the nanny restarts gets its share again."""

    name = "volplot-core-share"

    def __init__(self, shares):
        self.shares = [sorted(s) for s in shares]

    def setup(self, worker):
        share = set(self.shares[int(worker.name) % len(self.shares)])
        try:
            for tid in os.listdir("/proc/self/task"):
                os.sched_setaffinity(int(tid), share)
        except (OSError, AttributeError):  # not Linux: the threads split the cores instead
            return
        from . import worker as frames_worker

        frames_worker._PINNED = True
