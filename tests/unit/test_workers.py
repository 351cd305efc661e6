"""vmpc.runtime.workers: a pool whose lost worker is an error, and workers that know they are workers."""

from __future__ import annotations

import multiprocessing
import os
import time

import pytest

from vmpc.errors import WorkerLost
from vmpc.runtime.workers import close_pool, completed, die_with_parent, in_worker, mapped, process_pool, start_worker


def _square_or_die(x: int) -> int:
    if x == 3:
        os._exit(1)  # as a worker killed by the kernel: no exception reaches the parent
    return x * x


def _sleep(seconds: float) -> float:
    time.sleep(seconds)
    return seconds


def _whoami(_) -> tuple[bool, int]:
    return in_worker(), os.getpid()


def _worker_settings(_) -> tuple[bool, int, bool]:
    import signal

    import torch

    return in_worker(), torch.get_num_threads(), signal.getsignal(signal.SIGINT) == signal.SIG_IGN


@pytest.fixture
def executor():
    pool = process_pool(multiprocessing.get_context("spawn"), 2, die_with_parent, (os.getpid(),))
    yield pool
    pool.shutdown(wait=True, cancel_futures=True)


def test_results_arrive_in_completion_order_or_in_order_and_workers_know_they_are_workers(executor):
    assert sorted(completed(executor, _square_or_die, [0, 1, 2, 4], "lost")) == [0, 1, 4, 16]
    assert mapped(executor, _square_or_die, [4, 2, 1], "lost") == [16, 4, 1]
    flags = mapped(executor, _whoami, range(4), "lost")
    assert all(flag for flag, _ in flags) and os.getpid() not in {pid for _, pid in flags}
    assert not in_worker()


@pytest.mark.parametrize("collect", [completed, mapped])
def test_a_worker_that_dies_is_an_error_not_a_wait(executor, collect):
    with pytest.raises(WorkerLost, match=r"^out: a worker died$"):
        list(collect(executor, _square_or_die, range(6), "out: a worker died"))


def test_start_worker_sets_threads_and_leaves_ctrl_c_to_the_main_process():
    pool = process_pool(multiprocessing.get_context("spawn"), 1, start_worker, (os.getpid(), 1))
    try:
        assert mapped(pool, _worker_settings, [0], "lost") == [(True, 1, True)]
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def _gone(pid: int, within_s: float = 30.0) -> bool:
    """Whether process `pid` has exited (or is a zombie) within `within_s` seconds."""
    deadline = time.monotonic() + within_s
    while time.monotonic() < deadline:
        try:
            with open(f"/proc/{pid}/stat") as stat:
                if stat.read().rsplit(")", 1)[1].split()[0] in ("Z", "X"):
                    return True
        except (FileNotFoundError, ProcessLookupError):  # reaped before the open, or between open and read
            return True
        time.sleep(0.1)
    return False


@pytest.mark.parametrize("interrupted", [False, True])
def test_closing_a_pool_finishes_its_running_task_or_after_an_interruption_ends_its_workers(interrupted):
    pool = process_pool(multiprocessing.get_context("spawn"), 1, die_with_parent, (os.getpid(),))
    assert mapped(pool, _sleep, [0.0], "lost") == [0.0]  # started
    pids = [pool.submit(os.getpid).result(timeout=30)]  # its one worker
    running = pool.submit(_sleep, 2.0 if not interrupted else 600.0)
    queued = [pool.submit(_sleep, 0.0) for _ in range(4)]  # (the first ones are already handed to the worker)
    time.sleep(0.5)
    close_pool(pool, interrupted=interrupted)
    if interrupted:  # a 600 s task: its worker would still be running if it were waited for
        assert all(_gone(pid) for pid in pids)
    else:
        assert running.result(timeout=30) == 2.0
        deadline = time.monotonic() + 30  # (a cancelled future is not "done" for concurrent.futures.wait)
        while not queued[-1].cancelled() and time.monotonic() < deadline:
            time.sleep(0.1)
        assert queued[-1].cancelled()  # never started


_INTERRUPTED_POOL = """
import multiprocessing, os, sys, time
from pathlib import Path
from vmpc.runtime.workers import close_pool, process_pool, start_worker


def busy(i):
    from tqdm import tqdm

    for step in tqdm(range(600), disable=True):  # as a worker's episode does, its bar off
        if step == 0:
            (Path(sys.argv[1]) / f"started-{i}").touch()
        time.sleep(0.1)


if __name__ == "__main__":
    pool = process_pool(multiprocessing.get_context("spawn"), 2, start_worker, (os.getpid(),))
    futures = [pool.submit(busy, i) for i in range(2)]
    deadline = time.monotonic() + 100
    while len(list(Path(sys.argv[1]).glob("started-*"))) < 2:  # both workers mid-task, their bars made
        assert time.monotonic() < deadline, "the workers never started"
        time.sleep(0.05)
    close_pool(pool, interrupted=True)  # as after Ctrl-C or SIGTERM
"""


def test_an_interrupted_pool_leaves_no_semaphores(tmp_path):
    """Workers terminated mid-task leave nothing for Python's resource tracker to warn about at exit (their
    tqdm lock was a named semaphore)."""
    import subprocess
    import sys

    script = tmp_path / "interrupted.py"
    script.write_text(_INTERRUPTED_POOL)
    done = subprocess.run([sys.executable, str(script), str(tmp_path)], capture_output=True, text=True, timeout=150)
    assert done.returncode == 0, done.stderr[-2000:]
    assert len(list(tmp_path.glob("started-*"))) == 2
    assert "leaked semaphore" not in done.stderr, done.stderr[-2000:]
