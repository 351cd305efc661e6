"""vmpc.malloc: freed blocks stay in the process (glibc), and the user's own settings win."""

import ctypes

import vmpc.malloc as malloc


class MallInfo2(ctypes.Structure):
    _fields_ = [(name, ctypes.c_size_t) for name in ("arena", "ordblks", "smblks", "hblks", "hblkhd",
                                                     "usmblks", "fsmblks", "uordblks", "fordblks", "keepcost")]


def mmapped_blocks(libc) -> int:
    libc.mallinfo2.restype = MallInfo2
    return libc.mallinfo2().hblks


def test_blocks_below_32_mib_come_from_the_heap_once_tuned():
    libc = malloc.glibc()
    assert libc is not None  # the CI machine runs glibc; elsewhere the module does nothing
    assert malloc.keep_freed_memory() and malloc.keep_freed_memory()  # idempotent
    libc.malloc.restype, libc.free.argtypes = ctypes.c_void_p, [ctypes.c_void_p]
    before = mmapped_blocks(libc)
    block = libc.malloc(16 << 20)  # glibc's default threshold (128 KiB .. 32 MiB, adaptive) would mmap this
    try:
        assert block and mmapped_blocks(libc) == before
    finally:
        libc.free(block)
    big = libc.malloc(64 << 20)  # above the largest threshold glibc allows: still its own mapping
    try:
        assert big and mmapped_blocks(libc) == before + 1
    finally:
        libc.free(big)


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
    monkeypatch.setenv("VMPC_MALLOC_TUNING", "0")
    assert not malloc.keep_freed_memory()
    monkeypatch.delenv("VMPC_MALLOC_TUNING")
    monkeypatch.setenv("MALLOC_TRIM_THRESHOLD_", "0")
    assert not malloc.keep_freed_memory()
    assert fake.calls == []
    monkeypatch.delenv("MALLOC_TRIM_THRESHOLD_")
    monkeypatch.delenv("MALLOC_MMAP_THRESHOLD_", raising=False)
    assert malloc.keep_freed_memory()
    assert fake.calls == [(malloc.M_MMAP_THRESHOLD, 32 << 20), (malloc.M_TRIM_THRESHOLD, 1 << 30)]
