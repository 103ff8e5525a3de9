"""Worker processes for many-call numpy work, kept between calls.

The caster makes hundreds of short numpy calls per step; threads serialise on the GIL at
each of them (on this project's machines two threads ran it no faster than one), so its
batches run in processes forked from the caller, which share its arrays copy-on-write.
Forking once and keeping the workers saves, at every later call, the fork and the
copy-on-write faults of a fresh child touching its heap (about a tenth of a 512² frame).
Where ``fork`` is not the platform's way (macOS, Windows: fresh interpreters would have
to copy every array) the batches run on threads.

>>> with Workers(lambda x: x * x, 2) as pool:
...     pool.map(lambda x: x * x, [1, 2, 3])
[1, 4, 9]
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from multiprocessing import Pipe

#: Fork where it is the platform's own way of starting processes.
FORK = sys.platform.startswith("linux")
#: This process's ends of every open worker pipe: a new worker closes its copies, or the
#: workers of other pools would never see their pipe close and never exit.
_PIPES: set = set()
#: Seconds a closed worker gets to exit before it is killed.
EXIT_WAIT = 5.0


class Workers:
    """``n − 1`` forked processes, each running ``fn(task)`` for the tasks sent to it; the
    caller's process runs one task of every :meth:`map` itself.

    ``fn`` is fixed when the workers fork: they run the ``fn`` (and see the data) of that
    moment, so give them functions of state that does not change afterwards.
    """

    def __init__(self, fn, n: int):
        self.size = max(int(n), 1)
        self._conns: list = []
        self._pids: list[int] = []
        if not FORK:
            return
        try:
            for _ in range(self.size - 1):
                here, there = Pipe()
                pid = os.fork()
                if pid == 0:  # the worker: never returns to the caller's code
                    for c in (here, *_PIPES):
                        c.close()
                    _serve(fn, there)
                there.close()
                _PIPES.add(here)
                self._conns.append(here)
                self._pids.append(pid)
        except BaseException:
            self.close()
            raise

    def map(self, fn, tasks) -> list:
        """``[fn(t) for t in tasks]`` with the tasks spread over the workers (at most
        ``size`` tasks). A task whose worker fails or dies runs again here, which raises
        its error or returns its result; a worker that died is not used again."""
        tasks = list(tasks)
        if len(tasks) > self.size:
            raise ValueError(f"{len(tasks)} tasks for {self.size} workers")
        if not FORK:
            if len(tasks) == 1:
                return [fn(tasks[0])]
            with ThreadPoolExecutor(max_workers=len(tasks)) as pool:
                return list(pool.map(fn, tasks))
        sent = []
        try:
            for conn, task in zip(self._conns, tasks[1:]):
                conn.send(task)
                sent.append(conn)
            results = [fn(tasks[0])]
            failed = []
            for i, conn in enumerate(sent, start=1):
                try:
                    ok, value = conn.recv()
                except (EOFError, OSError):
                    ok, value = False, None
                    failed.append(conn)
                results.append(value if ok else None)
                if not ok:
                    results[i] = fn(tasks[i])
        except BaseException:  # a worker may still hold an unread answer: start afresh
            self.close()
            raise
        if failed:
            self.close()
        return results

    @property
    def alive(self) -> bool:
        """Whether every worker is still there (forked pools only)."""
        return len(self._conns) == self.size - 1 if FORK else True

    def close(self) -> None:
        """Stop the workers (they exit at the end of their pipe) and reap them; one that
        has not exited after ``EXIT_WAIT`` seconds is killed."""
        conns, pids = self._conns, self._pids
        self._conns, self._pids = [], []
        for c in conns:
            _PIPES.discard(c)
            c.close()
        deadline = time.monotonic() + EXIT_WAIT
        for pid in pids:
            with contextlib.suppress(ChildProcessError):
                while os.waitpid(pid, os.WNOHANG) == (0, 0):
                    if time.monotonic() > deadline:
                        os.kill(pid, signal.SIGKILL)
                        os.waitpid(pid, 0)
                        break
                    time.sleep(0.001)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def _serve(fn, conn):
    """A worker's life: answer ``(True, fn(task))`` or ``(False, None)`` per task until the
    pipe closes, then exit without running the caller's exit handlers."""
    code = 0
    try:
        signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the caller's to handle
        while True:
            try:
                task = conn.recv()
            except (EOFError, OSError):
                break
            try:
                answer = (True, fn(task))
            except BaseException:
                answer = (False, None)
            conn.send(answer)
    except BaseException:
        code = 1
    finally:
        os._exit(code)
