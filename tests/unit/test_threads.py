"""Thread counts follow the cores that other work leaves free."""

from __future__ import annotations

import logging
import os
import signal
import subprocess
import sys
import threading
import time

import pytest
import torch

from vmpc.errors import ConfigError
from vmpc.runtime import threads


@pytest.fixture
def machine(monkeypatch):
    def set_machine(cores: int, busy: float | None, load: float = 0.0):
        monkeypatch.setattr(os, "sched_getaffinity", lambda pid: set(range(cores)))
        monkeypatch.setattr(threads, "busy_cores", lambda: busy)
        monkeypatch.setattr(os, "getloadavg", lambda: (load, load, load))
    return set_machine


@pytest.mark.parametrize(("cores", "busy", "free"), [(2, 0.1, 2), (2, 0.9, 1), (2, 1.6, 1), (2, 5.0, 1),
                                                     (16, 3.4, 13), (16, 0.0, 16)])
def test_free_cores_are_the_cores_less_the_busy_ones(machine, cores, busy, free):
    machine(cores, busy, load=0.0)
    assert threads.free_cores() == free


def test_without_proc_stat_the_load_average_counts(machine):
    machine(2, None, load=1.2)
    assert threads.free_cores() == 1
    machine(2, 0.0, load=1.2)  # measured: the load average's lag is not what counts
    assert threads.free_cores() == 2


def test_workers_share_the_free_cores(machine):
    machine(16, 4.0)
    assert threads.cores_per_worker(4) == 3
    assert threads.cores_per_worker(32) == 1


def test_set_threads_defaults_to_the_free_cores_and_takes_an_explicit_count(machine):
    before = torch.get_num_threads()
    try:
        machine(2, 1.2)
        assert threads.set_threads(None) == 1 and torch.get_num_threads() == 1
        assert threads.set_threads(2) == 2 and torch.get_num_threads() == 2
        with pytest.raises(ConfigError, match="--threads"):
            threads.set_threads(0)
    finally:
        torch.set_num_threads(before)


def test_cpu_jiffies_sum_the_usable_cpus_lines(tmp_path):
    stat = tmp_path / "stat"
    stat.write_text("cpu  30 0 10 100 5 0 0 0 0 0\n"
                    "cpu0 10 0 5 50 2 0 0 1 0 0\n"
                    "cpu1 20 0 5 50 3 0 0 0 0 0\n"
                    "intr 12345\nctxt 99\n")
    assert threads.cpu_jiffies({0}, str(stat)) == (16, 68)  # busy: all but idle and iowait; steal counts
    assert threads.cpu_jiffies({0, 1}, str(stat)) == (16 + 25, 68 + 78)
    assert threads.cpu_jiffies({5}, str(stat)) is None
    assert threads.cpu_jiffies({0}, str(tmp_path / "missing")) is None


@pytest.mark.skipif(not os.path.exists("/proc/stat"), reason="measured from Linux's /proc/stat")
def test_a_busy_process_counts_at_once_and_this_ones_own_work_does_not(load_benchmark):
    pid = load_benchmark("bench_load").busy_loop()  # not this process's descendant
    try:
        time.sleep(0.3)  # started, not yet in any load average
        assert threads.busy_cores() >= 0.7
    finally:
        os.kill(pid, signal.SIGKILL)
    others = threads.busy_cores()  # whatever else this machine runs meanwhile
    child = subprocess.Popen([sys.executable, "-c", "while True: pass"])  # this process's own work, in a child
    try:
        time.sleep(0.5)
        assert threads._descendants_cpu_s() >= 0.2
        assert threads.busy_cores() < others + 0.5
    finally:
        child.kill()
        child.wait()
    stop = threading.Event()

    def own_work():  # a thread of this process keeping a core busy (the matmul releases the GIL)
        a = torch.ones(256, 256)
        while not stop.is_set():
            a @ a

    before = torch.get_num_threads()
    torch.set_num_threads(1)
    others = threads.busy_cores()  # whatever else this machine runs meanwhile
    worker = threading.Thread(target=own_work)
    worker.start()
    try:
        time.sleep(0.1)
        assert threads.busy_cores() < others + 0.5
    finally:
        stop.set()
        worker.join()
        torch.set_num_threads(before)


@pytest.mark.parametrize(("count", "busy", "after"), [(2, 0.67, 1), (2, 0.4, 2), (1, 1.0, 1), (1, 0.5, 1),
                                                      (1, 0.0, 2), (2, 1.4, 1)])
def test_free_cores_follows_the_load_between_plans_by_more_than_half_a_core(monkeypatch, caplog, count, busy,
                                                                            after):
    # two usable cores; over a window of 1 s this process used half a core and the others `busy`
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {0, 1})
    marks = iter([((0, 200), 0.0, 0.0), ((int(100 * (busy + 0.5)), 400), 0.5, 1.0)])
    monkeypatch.setattr(threads, "_mark", lambda cpus: next(marks))
    before = torch.get_num_threads()
    torch.set_num_threads(count)
    try:
        follower = threads.FreeCores()
        assert follower.update() == count  # the first call starts the window
        with caplog.at_level(logging.INFO, logger="vmpc.runtime.threads"):
            assert follower.update() == after == torch.get_num_threads()
        said = f"torch threads {count} -> {after}: other processes kept {busy:.1f} of the 2 cores busy"
        assert (said in caplog.text) == (after != count)
    finally:
        torch.set_num_threads(before)


def test_free_cores_leaves_the_count_without_ticks(monkeypatch):
    marks = iter([(None, 0.0, 0.0), (None, 0.5, 1.0)])
    monkeypatch.setattr(threads, "_mark", lambda cpus: next(marks))
    follower = threads.FreeCores()
    assert follower.update() == follower.update() == torch.get_num_threads()


def test_free_cores_lets_a_window_too_short_to_measure_grow_into_the_next(monkeypatch):
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {0, 1})
    # 20 ticks of 2 CPUs, all busy: too few to measure; then 200 more, 130 of the 220 busy, over 1 s
    marks = iter([((0, 0), 0.0, 0.0), ((20, 20), 0.1, 0.1), ((130, 220), 0.5, 1.0)])
    monkeypatch.setattr(threads, "_mark", lambda cpus: next(marks))
    before = torch.get_num_threads()
    torch.set_num_threads(2)
    try:
        follower = threads.FreeCores()
        assert follower.update() == 2 and follower.update() == 2  # started; too short, not measured
        assert follower.update() == 1  # the whole window: 1.18 cores busy, 0.5 of them this process's
    finally:
        torch.set_num_threads(before)


def test_on_many_cores_free_cores_changes_the_count_only_by_more_than_a_tenth_of_them(monkeypatch):
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: set(range(40)))
    before = torch.get_num_threads()
    try:
        for busy, after in ((3.0, 40), (5.0, 35)):  # 37 free: within 4 of 40; 35 free: not
            marks = iter([((0, 4000), 0.0, 0.0), ((int(100 * (busy + 0.5)), 8000), 0.5, 1.0)])
            monkeypatch.setattr(threads, "_mark", lambda cpus, marks=marks: next(marks))
            torch.set_num_threads(40)
            follower = threads.FreeCores()
            follower.update()
            assert follower.update() == after
    finally:
        torch.set_num_threads(before)
