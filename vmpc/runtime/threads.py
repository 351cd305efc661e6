"""How many torch threads a command uses: `--threads N`, or by default the cores other work leaves free.

Two torch threads on two cores that another process also keeps busy wait on each other at every parallel
region, so a plan can take several times as long as with one thread; a command therefore starts with as many
threads as the cores other processes leave free. On Linux that is measured as the command starts: what the
usable CPUs spent busy over a quarter of a second (`/proc/stat`), less this process's own CPU time; `vmpc run`
then measures it again over every plan and follows it (`FreeCores`). Elsewhere it is the 1-minute load
average, which lags by about a minute either way: it still counts a job that has just ended and not yet one
that has just begun. `--threads` overrides it. Worker pools split those cores between their workers."""

from __future__ import annotations

import logging
import os
import time

from vmpc.errors import ConfigError

SAMPLE_S = 0.25  # how long `busy_cores` watches the CPUs

log = logging.getLogger(__name__)


def usable_cores() -> int:
    """The CPUs this process may run on."""
    return len(_usable_cpus())


def _usable_cpus() -> set[int]:
    try:
        return os.sched_getaffinity(0)
    except AttributeError:  # not on Linux
        return set(range(os.cpu_count() or 1))


def cpu_jiffies(cpus: set[int], path: str = "/proc/stat") -> tuple[int, int] | None:
    """(busy, total) clock ticks the CPUs `cpus` have spent since boot, from the per-CPU lines of Linux's
    /proc/stat (busy: all but idle and iowait; steal counts as busy, the hypervisor ran something else); None
    where it cannot be read or names none of them."""
    try:
        with open(path) as f:
            lines = f.readlines()
    except OSError:
        return None
    busy = total = seen = 0
    for line in lines:
        name, *fields = line.split()
        if not (name.startswith("cpu") and name[3:].isdigit() and int(name[3:]) in cpus):
            continue
        ticks = [int(v) for v in fields[:8]]  # user nice system idle iowait irq softirq steal
        total += sum(ticks)
        busy += sum(ticks) - sum(ticks[3:5])
        seen += 1
    return (busy, total) if seen else None


def _descendants_cpu_s() -> float:
    """CPU seconds of the live processes this one started, and theirs (a simulator's roll-out workers, the
    compiler's): /proc/PID/stat's utime and stime, found through /proc/PID/task/*/children; 0 where Linux does
    not list them."""
    total, pids = 0.0, [str(os.getpid())]
    tick = os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 100
    seen = set()
    while pids:
        parent = pids.pop()
        try:
            tasks = os.listdir(f"/proc/{parent}/task")
        except OSError:
            continue
        for task in tasks:
            try:
                with open(f"/proc/{parent}/task/{task}/children") as f:
                    children = f.read().split()
            except OSError:
                continue
            for child in children:
                if child in seen:
                    continue
                seen.add(child)
                try:
                    with open(f"/proc/{child}/stat") as f:
                        fields = f.read().rsplit(")", 1)[1].split()  # after the command name, which may hold spaces
                    total += (int(fields[11]) + int(fields[12])) / tick  # utime, stime
                except (OSError, IndexError, ValueError):
                    continue
                pids.append(child)
    return total


def _mark(cpus: set[int]) -> tuple:
    """What `_others_busy` compares: the CPUs' ticks, the CPU seconds of this process and the ones it started,
    the time."""
    return cpu_jiffies(cpus), time.process_time() + _descendants_cpu_s(), time.monotonic()


def _others_busy(before: tuple, after: tuple, cores: int) -> float | None:
    """The cores other processes kept busy between two `_mark`s: the CPUs' busy share times their count, less
    the cores this process and the ones it started used meanwhile (their CPU time over the wall time); None
    without ticks, or over fewer than 20 ticks a CPU (the ticks are 10 ms: a shorter window is noise)."""
    (ticks0, own0, t0), (ticks1, own1, t1) = before, after
    if ticks0 is None or ticks1 is None or ticks1[1] - ticks0[1] < 20 * cores or t1 <= t0:
        return None
    busy = (ticks1[0] - ticks0[0]) / (ticks1[1] - ticks0[1]) * cores
    return max(0.0, busy - (own1 - own0) / (t1 - t0))


def busy_cores(window_s: float = SAMPLE_S) -> float | None:
    """How many of the usable cores other processes keep busy over the next `window_s` seconds (None without
    /proc/stat)."""
    cpus = _usable_cpus()
    before = _mark(cpus)
    if before[0] is None:
        return None
    time.sleep(window_s)
    return _others_busy(before, _mark(cpus), len(cpus))


def cores_left(cores: int, busy: float) -> int:
    """The thread count for `cores` usable cores of which `busy` are taken: the rest, rounded, 1 to `cores`."""
    return max(1, min(cores, round(cores - busy)))


def free_cores() -> int:
    """The usable cores less those other processes keep busy (`busy_cores`; without it the 1-minute load
    average), rounded, at least 1."""
    cores = usable_cores()
    busy = busy_cores()
    if busy is None:
        try:
            busy = os.getloadavg()[0]
        except OSError:  # no load average on this platform
            busy = 0.0
    return cores_left(cores, busy)


class FreeCores:
    """Keeps torch's thread count on the cores other processes leave free while a command runs: `update()`,
    called before every plan, measures what they kept busy since the last call (the plan before, from the
    second call on) and sets the count anew where the cores they left differ from it by more than half a core,
    or a tenth of the cores where that is more (so that a process using about half a core, or the ebb and flow
    of a large machine's load, does not flip it back and forth). A window too short to measure (fewer than 20
    ticks a CPU) is left to grow into the next. What `vmpc run` does without `--threads`."""

    def __init__(self):
        self.cpus = _usable_cpus()
        self.last = None

    def update(self) -> int:
        """The thread count from now on."""
        import torch

        now, threads = _mark(self.cpus), torch.get_num_threads()
        if self.last is None:
            self.last = now
            return threads
        busy = _others_busy(self.last, now, len(self.cpus))
        if busy is None:  # too short a window, or no ticks: measured with the next one
            return threads
        self.last = now
        if abs(len(self.cpus) - busy - threads) > max(0.5, len(self.cpus) / 10):
            before, threads = threads, cores_left(len(self.cpus), busy)
            if threads != before:
                log.info("torch threads %d -> %d: other processes kept %.1f of the %d cores busy", before,
                         threads, busy, len(self.cpus))
                torch.set_num_threads(threads)
        return threads


def cores_per_worker(workers: int) -> int:
    """The torch threads of each of `workers` processes that share the free cores."""
    return max(1, free_cores() // max(1, workers))


def set_threads(threads: int | None) -> int:
    """`--threads N` of `vmpc run` and `vmpc probe` (None: the free cores); returns the count set."""
    if threads is not None and threads < 1:
        raise ConfigError("--threads", f"must be >= 1 (got {threads})")
    import torch  # lazy: `vmpc --help` and `vmpc list` stay light

    threads = free_cores() if threads is None else threads
    torch.set_num_threads(threads)
    return threads
