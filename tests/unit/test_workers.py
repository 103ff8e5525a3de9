"""Kept worker processes: results in order, errors raised in the caller, no zombies."""

import os

import pytest

from volplot import workers
from volplot.workers import Workers


def where(task):
    return task, os.getpid()


def test_tasks_run_in_the_workers_and_come_back_in_order():
    with Workers(where, 3) as pool:
        first = pool.map(where, ["a", "b", "c"])
        again = pool.map(where, ["d", "e"])
    assert [t for t, _ in first] == ["a", "b", "c"]
    pids = [p for _, p in first]
    assert pids[0] == os.getpid() and len(set(pids)) == 3  # two forked workers
    assert [p for _, p in again] == pids[:2]  # the same workers, kept


def test_workers_see_the_state_of_the_moment_they_forked():
    state = {"v": 1}
    with Workers(lambda _: state["v"], 2) as pool:
        state["v"] = 2
        assert pool.map(lambda _: state["v"], [0, 0]) == [2, 1]


def test_an_error_in_a_worker_is_raised_by_the_caller():
    def fails_in_workers(task):
        if os.getpid() != parent:
            raise RuntimeError("worker only")
        if task == "bad":
            raise ValueError(f"bad task {task}")
        return task

    parent = os.getpid()
    with Workers(fails_in_workers, 2) as pool:
        assert pool.map(fails_in_workers, ["ok", "fine"]) == ["ok", "fine"]  # redone here
        assert pool.alive  # a worker that raised is still usable
        with pytest.raises(ValueError, match="bad task bad"):
            pool.map(fails_in_workers, ["ok", "bad"])


def test_close_reaps_the_workers():
    pool = Workers(where, 3)
    pids = list(pool._pids)
    pool.close()
    for pid in pids:
        with pytest.raises(ChildProcessError):
            os.waitpid(pid, os.WNOHANG)
    assert pool.map(where, ["x"]) == [("x", os.getpid())]  # still works, in the caller


def test_threads_where_the_platform_does_not_fork(monkeypatch):
    monkeypatch.setattr(workers, "FORK", False)
    with Workers(where, 2) as pool:
        out = pool.map(where, ["a", "b"])
    assert [t for t, _ in out] == ["a", "b"] and {p for _, p in out} == {os.getpid()}


def test_tasks_no_worker_can_take_run_in_the_caller():
    with Workers(where, 2) as pool:
        out = pool.map(where, [1, 2, 3])
        assert [t for t, _ in out] == [1, 2, 3]
        assert [p == os.getpid() for _, p in out] == [True, False, True]
        pool.close()
        assert pool.map(where, [4, 5]) == [(4, os.getpid()), (5, os.getpid())]
        assert pool.map(where, []) == []


def test_closing_one_pool_does_not_wait_for_another():
    """A second pool's workers must not hold the first pool's pipes open."""
    import time

    first, second = Workers(where, 2), Workers(where, 2)
    try:
        pid = first._pids[0]
        t = time.monotonic()
        first.close()
        assert time.monotonic() - t < 2.0  # its worker saw its pipe close and exited
        with pytest.raises(ChildProcessError):
            os.waitpid(pid, os.WNOHANG)
        assert second.map(where, ["a", "b"])[1][1] != os.getpid()
    finally:
        second.close()


def test_a_worker_that_does_not_exit_is_killed(monkeypatch):
    import signal
    import time

    monkeypatch.setattr(workers, "EXIT_WAIT", 0.2)
    pool = Workers(where, 2)
    pid = pool._pids[0]
    os.kill(pid, signal.SIGSTOP)  # stopped: it cannot see its pipe close
    t = time.monotonic()
    pool.close()
    assert time.monotonic() - t < 2.0
    with pytest.raises(ChildProcessError):
        os.waitpid(pid, os.WNOHANG)


def test_a_fork_of_the_owner_runs_the_tasks_itself_and_leaves_the_workers_alone():
    with Workers(where, 2) as pool:
        read, write = os.pipe()
        pid = os.fork()
        if pid == 0:  # the caller's fork, e.g. a multiprocessing child
            try:
                out = pool.map(where, ["a", "b"])
                ok = out == [("a", os.getpid()), ("b", os.getpid())] and not pool.alive
                os.write(write, b"1" if ok else b"0")
            finally:
                os._exit(0)
        os.close(write)
        os.waitpid(pid, 0)
        assert os.read(read, 1) == b"1"
        os.close(read)
        assert pool.alive and pool.map(where, ["c", "d"])[1][1] != os.getpid()


def test_an_error_in_the_callers_own_task_ends_busy_workers_at_once():
    import time

    def slow_in_workers(task):
        if task == "fail":
            raise RuntimeError("caller's task")
        time.sleep(30)

    pool = Workers(slow_in_workers, 2)
    t = time.monotonic()
    with pytest.raises(RuntimeError, match="caller's task"):
        pool.map(slow_in_workers, ["fail", "slow"])
    assert time.monotonic() - t < 2.0 and not pool.alive


def test_other_forks_do_not_hold_the_workers_pipes_open():
    import multiprocessing
    import time

    pool = Workers(where, 2)
    ctx = multiprocessing.get_context("fork")
    other = ctx.Process(target=time.sleep, args=(10,))
    other.start()
    try:
        t = time.monotonic()
        pool.close()
        assert time.monotonic() - t < 2.0
    finally:
        other.terminate()
        other.join()
