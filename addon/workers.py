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
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from multiprocessing import Pipe

#: Fork where it is the platform's own way of starting processes.
FORK = sys.platform.startswith("linux")
#: This process's ends of every open worker pipe. Any forked child closes its copies (or
#: the workers would never see their pipe close, and never exit).
_PIPES: set = set()
#: Seconds a closed worker gets to exit before it is killed.
EXIT_WAIT = 5.0


def _close_inherited_pipes() -> None:
    for c in list(_PIPES):
        with contextlib.suppress(OSError):
            c.close()
    _PIPES.clear()


if FORK:
    os.register_at_fork(after_in_child=_close_inherited_pipes)


class Workers:
    """Up to ``n − 1`` forked processes, each running ``fn(task)`` for the tasks sent to it;
    the caller's process runs the first task of every :meth:`map` itself, and every task
    no worker can take.

    ``fn`` is fixed when the workers fork: they run the ``fn`` (and see the data) of that
    moment, so give them functions of state that does not change afterwards. The workers
    belong to the process that made them; a fork of it, or a second thread calling
    :meth:`map` while one runs, gets none of them.
    """

    def __init__(self, fn, n: int):
        self.size = max(int(n), 1)
        self._owner = os.getpid()
        self._lock = threading.Lock()
        self._conns: list = []
        self._pids: list[int] = []
        if not FORK:
            return
        for _ in range(self.size - 1):
            here, there = Pipe()
            blocked = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
            try:
                pid = os.fork()
            except OSError:  # no more processes: the caller runs the rest itself
                here.close()
                there.close()
                break
            finally:
                if os.getpid() == self._owner:
                    signal.pthread_sigmask(signal.SIG_SETMASK, blocked)
            if pid == 0:  # the worker: never returns to the caller's code
                try:
                    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the caller's
                    signal.pthread_sigmask(signal.SIG_SETMASK, blocked)
                    here.close()
                    _serve(fn, there)
                finally:
                    os._exit(1)
            there.close()
            _PIPES.add(here)
            self._conns.append(here)
            self._pids.append(pid)

    def map(self, fn, tasks) -> list:
        """``[fn(t) for t in tasks]`` with the tasks spread over the workers. A task that no
        worker can take, or whose worker fails or dies, runs here, which raises its error or
        returns its result; a worker that died is not used again."""
        tasks = list(tasks)
        if not FORK:
            with ThreadPoolExecutor(max_workers=max(len(tasks), 1)) as pool:
                return list(pool.map(fn, tasks))
        mine = os.getpid() == self._owner and self._lock.acquire(blocking=False)
        if not mine:  # another process (a fork of the owner) or a concurrent call
            return [fn(t) for t in tasks]
        try:
            return self._spread(fn, tasks)
        finally:
            self._lock.release()

    def _spread(self, fn, tasks) -> list:
        sent, dead = [], []
        try:
            for conn, i in zip(self._conns, range(1, len(tasks))):
                try:
                    conn.send(tasks[i])
                    sent.append((i, conn))
                except OSError:  # died since the last call
                    dead.append(conn)
            results = [fn(t) for t in tasks[:1]] + [None] * (len(tasks) - 1)
            done = {0}
            for i, conn in sent:
                try:
                    ok, value = conn.recv()
                except (EOFError, OSError):
                    ok, value = False, None
                    dead.append(conn)
                if ok:
                    results[i] = value
                    done.add(i)
            for i in range(len(tasks)):  # unsent, failed or lost: run here
                if i not in done:
                    results[i] = fn(tasks[i])
        except BaseException:  # a worker may hold an unread answer: end them all now
            self.close(kill=True)
            raise
        if dead:
            self.close()
        return results

    @property
    def alive(self) -> bool:
        """Whether this process owns all ``size − 1`` workers and every one is there."""
        return (not FORK) or (os.getpid() == self._owner
                              and len(self._conns) == self.size - 1)

    def close(self, kill: bool = False) -> None:
        """Stop the workers (they exit at the end of their pipe) and reap them; one that
        has not exited after ``EXIT_WAIT`` seconds, or every one with ``kill=True``, is
        killed. Only the owning process reaps; a fork just forgets them."""
        conns, pids = self._conns, self._pids
        self._conns, self._pids = [], []
        if os.getpid() != self._owner:
            return
        for c in conns:
            _PIPES.discard(c)
            c.close()
        deadline = time.monotonic() + (0.0 if kill else EXIT_WAIT)
        for pid in pids:
            with contextlib.suppress(ChildProcessError):
                while os.waitpid(pid, os.WNOHANG) == (0, 0):
                    if time.monotonic() >= deadline:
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
