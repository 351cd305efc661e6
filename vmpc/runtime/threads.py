"""Torch's CPU thread count, as `--threads` sets it."""

from __future__ import annotations

from vmpc.errors import ConfigError


def set_threads(threads: int | None) -> None:
    """`--threads N` of `vmpc run` and `vmpc probe`: torch's CPU threads (None: torch's default)."""
    if threads is None:
        return
    if threads < 1:
        raise ConfigError("--threads", f"must be >= 1 (got {threads})")
    import torch  # lazy: `vmpc --help` and `vmpc list` stay light

    torch.set_num_threads(threads)
