"""Keep freed memory in the process instead of handing it back to the kernel (glibc malloc).

A planning or training step allocates and frees tens of tensors of 1-30 MB. glibc serves blocks above its
mmap threshold (128 KiB at start, raised as blocks are freed) with fresh `mmap`s and gives them back to the
kernel on free, and trims the heap top above its trim threshold: every step then page-faults its buffers
in again, which on this 2-core VM cost a third of the time (measured: one CEM iteration of the compact sna,
compiled, 0.84 -> 0.61 s; eager bf16 1.48 -> 1.08 s; see docs/predictors.md). Whether a process was fast
depended on which blocks it happened to free first.

`keep_freed_memory()` fixes both thresholds: blocks up to 32 MiB (glibc's largest allowed mmap threshold on
64-bit) come from the heap, and up to 1 GiB of free heap stays mapped for reuse. The cost is that the
process keeps its peak heap (a few hundred MB when planning). The setting is process-wide and forked
children (DataLoader and collection workers) inherit it. It does nothing on other C libraries, when the
user set MALLOC_MMAP_THRESHOLD_ / MALLOC_TRIM_THRESHOLD_ or glibc.malloc.* GLIBC_TUNABLES themselves, or
with VMPC_MALLOC_TUNING=0.
"""

from __future__ import annotations

import ctypes
import os
import platform

M_TRIM_THRESHOLD, M_MMAP_THRESHOLD = -1, -3  # mallopt parameters (malloc.h)
MMAP_THRESHOLD = 32 << 20
TRIM_THRESHOLD = 1 << 30
USER_SETTINGS = ("MALLOC_MMAP_THRESHOLD_", "MALLOC_TRIM_THRESHOLD_")
OPT_OUT = "VMPC_MALLOC_TUNING"

_tuned = False


def glibc():
    """This process's glibc as a ctypes library, or None (another C library, or not Linux)."""
    if platform.system() != "Linux" or platform.libc_ver()[0] != "glibc":
        return None
    try:
        return ctypes.CDLL("libc.so.6")
    except OSError:
        return None


def keep_freed_memory() -> bool:
    """Set glibc's mmap and trim thresholds once per process; True if they are set (now or before)."""
    global _tuned
    if _tuned:
        return True
    if (os.environ.get(OPT_OUT, "1") == "0" or any(name in os.environ for name in USER_SETTINGS)
            or "glibc.malloc." in os.environ.get("GLIBC_TUNABLES", "")):
        return False
    libc = glibc()
    if libc is None:
        return False
    # mallopt returns 1 on success; fixing either threshold also stops glibc's own adjusting of them
    _tuned = libc.mallopt(M_MMAP_THRESHOLD, MMAP_THRESHOLD) == 1 and libc.mallopt(M_TRIM_THRESHOLD,
                                                                                    TRIM_THRESHOLD) == 1
    return _tuned
