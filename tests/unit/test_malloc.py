"""vmpc.runtime.malloc: freed blocks stay in the process (glibc), and the user's own settings win."""

import json
import os
import subprocess
import sys

import pytest

import vmpc.runtime.malloc as malloc

# Run in a fresh process (glibc adapts its own thresholds to what a process has freed before, so only a
# new one shows the default): a 16 MiB block is mmapped or not, and a freed 20 MiB heap block is kept or not.
PROBE = """
import ctypes, json, sys
import vmpc.runtime.malloc as malloc
tuned = malloc.keep_freed_memory()
libc = malloc.glibc()
class Info(ctypes.Structure):
    _fields_ = [(n, ctypes.c_size_t) for n in ("arena", "ordblks", "smblks", "hblks", "hblkhd", "usmblks",
                                              "fsmblks", "uordblks", "fordblks", "keepcost")]
libc.mallinfo2.restype = Info
libc.malloc.restype, libc.free.argtypes = ctypes.c_void_p, [ctypes.c_void_p]
before = libc.mallinfo2().hblks
block = libc.malloc(16 << 20)
mmapped = libc.mallinfo2().hblks - before
libc.free(block)
big = libc.malloc(64 << 20)
big_mmapped = libc.mallinfo2().hblks - before
libc.free(big)
heap = libc.malloc(20 << 20)
libc.free(heap)
print(json.dumps({"tuned": tuned, "mmapped": mmapped, "big_mmapped": big_mmapped,
                  "heap_kept": libc.mallinfo2().arena >= (20 << 20)}))
"""


def probe(**env) -> dict:
    environment = {k: v for k, v in os.environ.items()
                   if k not in (malloc.OPT_OUT, "GLIBC_TUNABLES", *malloc.USER_SETTINGS)}
    out = subprocess.run([sys.executable, "-c", PROBE], env={**environment, **env}, capture_output=True,
                         text=True, check=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def test_freed_blocks_below_32_mib_stay_in_the_heap_once_tuned():
    if malloc.glibc() is None:
        pytest.skip("not glibc: vmpc.runtime.malloc does nothing here")
    tuned, default = probe(), probe(VMPC_MALLOC_TUNING="0")
    assert default == {"tuned": False, "mmapped": 1, "big_mmapped": 1, "heap_kept": False}  # glibc's own
    assert tuned == {"tuned": True, "mmapped": 0, "big_mmapped": 1, "heap_kept": True}  # 64 MiB: still mmap
    assert probe(GLIBC_TUNABLES="glibc.malloc.trim_threshold=0")["tuned"] is False


class RecordingLibc:
    def __init__(self):
        self.calls = []

    def mallopt(self, param, value):
        self.calls.append((param, value))
        return 1


def test_opt_out_and_user_settings_leave_malloc_alone(monkeypatch):
    fake = RecordingLibc()
    monkeypatch.setattr(malloc, "glibc", lambda: fake)
    monkeypatch.setattr(malloc, "_tuned", False)
    for name in (malloc.OPT_OUT, "GLIBC_TUNABLES", *malloc.USER_SETTINGS):
        monkeypatch.delenv(name, raising=False)
    for name, value in ((malloc.OPT_OUT, "0"), ("MALLOC_TRIM_THRESHOLD_", "0"),
                        ("MALLOC_MMAP_THRESHOLD_", "65536"), ("GLIBC_TUNABLES", "glibc.malloc.arena_max=2")):
        monkeypatch.setenv(name, value)
        assert not malloc.keep_freed_memory(), name
        monkeypatch.delenv(name)
    assert fake.calls == []
    monkeypatch.setenv("GLIBC_TUNABLES", "glibc.rtld.optional_static_tls=2048")  # not malloc's: ignored
    assert malloc.keep_freed_memory() and malloc.keep_freed_memory()  # once per process
    assert fake.calls == [(malloc.M_MMAP_THRESHOLD, 32 << 20), (malloc.M_TRIM_THRESHOLD, 1 << 30)]
