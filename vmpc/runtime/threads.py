"""How many torch threads a command uses: `--threads N`, or by default the cores other work leaves free.

Two torch threads on two cores that another process also keeps busy wait on each other at every parallel
region, so a plan can take several times as long as with one thread; a command therefore starts with as many
threads as the machine's cores minus its recent load (the 1-minute load average, which lags: `--threads`
overrides it). Worker pools split those cores between their workers."""

from __future__ import annotations

import os

from vmpc.errors import ConfigError


def usable_cores() -> int:
    """The CPUs this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def free_cores() -> int:
    """The usable cores less the 1-minute load average (rounded), at least 1."""
    cores = usable_cores()
    try:
        load = os.getloadavg()[0]
    except OSError:  # no load average on this platform
        load = 0.0
    return max(1, min(cores, round(cores - load)))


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
