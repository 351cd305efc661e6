"""Worker processes (collection, benchmarks, plugins such as the sim-oracle): pools whose lost workers are
an error rather than a wait forever, and workers that never outlive the main process.

A `concurrent.futures.ProcessPoolExecutor` notices a worker that dies (killed by the kernel when memory runs
out, a crash in native code) and fails every pending future with BrokenProcessPool; `multiprocessing.Pool`
would start a replacement and wait for the lost task's result forever. Here that becomes `WorkerLost`, a
one-line error with exit status 2.
"""

from __future__ import annotations

import os
import select
import signal
import threading
import time
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool

from vmpc.errors import WorkerLost

_IN_WORKER = False


def in_worker() -> bool:
    """Whether this process is a pool worker (its initializer called die_with_parent). A worker starts no
    pool of its own: the cores are already shared out among the workers."""
    return _IN_WORKER


def die_with_parent(main_pid: int) -> None:
    """Call first in a worker: it exits the moment process `main_pid` is gone, so a run killed with SIGKILL
    leaves nothing simulating (a fork server's children would otherwise live on with it). Linux watches
    through a pidfd; elsewhere a thread polls twice a second."""
    global _IN_WORKER
    _IN_WORKER = True
    try:
        handle = os.pidfd_open(main_pid)  # readable once the process has exited
    except ProcessLookupError:  # the main process died before the worker started
        os._exit(1)
    except (AttributeError, OSError):
        handle = None
    threading.Thread(target=_exit_when_gone, args=(main_pid, handle), daemon=True,
                     name="vmpc-watch-main").start()


def start_worker(main_pid: int, threads: int | None = None) -> None:
    """The first lines of every pool initializer: exit with the main process (die_with_parent), leave
    Ctrl-C to the main process, and use `threads` torch threads, so that the workers share the cores
    instead of each claiming all of them (None: leave torch as it is)."""
    die_with_parent(main_pid)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _quiet_progress_lock()
    if threads is not None:
        import torch  # only workers that run models pay for the import

        torch.set_num_threads(threads)


def _quiet_progress_lock() -> None:
    """A worker's progress bars (disabled: the main process draws the bars) share a thread lock, not tqdm's
    default multiprocessing lock: that one is a named semaphore, which a worker terminated mid-task (Ctrl-C,
    SIGTERM, a lost worker) never releases, so that Python warned of "leaked semaphore objects" at exit."""
    from tqdm import tqdm

    tqdm.set_lock(threading.RLock())


def _exit_when_gone(main_pid: int, handle: int | None) -> None:
    if handle is not None:
        select.select([handle], [], [])
        os._exit(1)
    while True:
        time.sleep(0.5)
        try:
            os.kill(main_pid, 0)
        except ProcessLookupError:
            os._exit(1)


def process_pool(ctx, workers: int, initializer: Callable, initargs: tuple) -> ProcessPoolExecutor:
    """A process pool of `workers` processes started by multiprocessing context `ctx`."""
    return ProcessPoolExecutor(workers, mp_context=ctx, initializer=initializer, initargs=initargs)


def close_pool(executor: ProcessPoolExecutor, *, interrupted: bool) -> None:
    """Shut a pool down without waiting: queued tasks are cancelled and, after an interruption (Ctrl-C,
    SIGTERM, a lost worker), the running ones are abandoned too: their workers are terminated, since a
    resumable run keeps only what has finished and would otherwise wait at exit for results it discards."""
    terminate = getattr(executor, "terminate_workers", None)  # Python >= 3.14
    if interrupted and terminate is not None:
        terminate()
        return
    processes = list((getattr(executor, "_processes", None) or {}).values())  # (shutdown forgets them)
    executor.shutdown(wait=False, cancel_futures=True)
    if interrupted:
        for process in processes:
            if process.is_alive():
                process.terminate()


def completed(executor: ProcessPoolExecutor, fn: Callable, items: Iterable, lost: str) -> Iterator:
    """fn(item) for every item, in the order the workers finish them. A worker that dies raises
    WorkerLost(`lost`): say what is kept and how to go on."""
    futures = [executor.submit(fn, item) for item in items]
    try:
        for future in as_completed(futures):
            yield future.result()
    except BrokenProcessPool:
        raise WorkerLost(lost) from None


def mapped(executor: ProcessPoolExecutor, fn: Callable, items: Iterable, lost: str) -> list:
    """[fn(item) for item in items], computed by the workers; a worker that dies raises WorkerLost(`lost`)."""
    try:
        return list(executor.map(fn, items))
    except BrokenProcessPool:
        raise WorkerLost(lost) from None
