"""How planning runs fast: its predicted steps through torch.compile (eager where compiling fails), and
whether bf16 is native on a device (the `autocast: auto` choice)."""

from __future__ import annotations

import os
import warnings

import torch

# Planning chunks smaller than this run eager: compiling (once per shape) would cost more than it saves.
COMPILE_MIN_BATCH = 8
_COMPILE_FAILED = False  # set once torch.compile has failed in this process


def _raise_recompile_limit(at_least: int = 64) -> None:
    """Every predictor instance, class and chunk shape is one entry in dynamo's cache of the shared
    `_planning_step` code (default limit 8, past which it silently runs eager): a benchmark suite with
    several methods needs more."""
    config = torch._dynamo.config
    for name in ("recompile_limit", "cache_size_limit"):
        if hasattr(config, name) and getattr(config, name) < at_least:
            setattr(config, name, at_least)
            return


def _inductor_options() -> dict:
    """Inductor's default inlines a cheap pointwise result into each of its readers; here that recomputes
    every softmax'd kernel tap once per channel and phase (measured: the softmax + taps kernel 4.5 -> 2.1 ms
    stored once; see docs/predictors.md). Only passed where this torch has the option."""
    from torch._inductor import config as inductor_config

    return {"realize_reads_threshold": 1} if hasattr(inductor_config, "realize_reads_threshold") else {}


def compile_failed() -> bool:
    """Whether torch.compile has failed once in this process (roll-outs then stay eager)."""
    return _COMPILE_FAILED


def compile_step(step):
    """`step` (a predictor's `_planning_step`) through torch.compile, for one set of shapes."""
    _raise_recompile_limit()
    return torch.compile(step, dynamic=False, options=_inductor_options())


def run_guarded(compiled, eager, *args):
    """compiled(*args); where that fails for a reason other than memory, eager(*args) instead, and from then
    on no roll-out in this process compiles (one warning, pointing at the roll-out line that ran the
    step)."""
    global _COMPILE_FAILED
    try:
        return compiled(*args)
    except torch.OutOfMemoryError:
        raise
    except Exception as error:  # a missing C++ compiler, an unsupported backend: eager is correct
        result = eager(*args)  # a genuine error (bad input) raises here, as it would eager
        _COMPILE_FAILED = True
        first_line = str(error).splitlines()[0] if str(error) else ""
        warnings.warn(f"torch.compile of the planning step failed ({type(error).__name__}: {first_line}); "
                      "planning runs eager", stacklevel=3)
        return result


# oneDNN instruction sets (its ONEDNN_MAX_CPU_ISA) without bf16 arithmetic: held to one, bf16 is emulated
_ONEDNN_ISAS_WITHOUT_BF16 = {"SSE41", "AVX", "AVX2", "AVX2_VNNI", "AVX2_VNNI_2", "AVX512_CORE", "AVX512_CORE_VNNI"}


def _cpu_has_native_bf16() -> bool:
    if os.environ.get("ONEDNN_MAX_CPU_ISA", "").upper() in _ONEDNN_ISAS_WITHOUT_BF16:
        return False
    try:
        with open("/proc/cpuinfo") as f:
            flags = f.read()
    except OSError:  # not Linux: no cheap way to tell, and emulated bf16 would be the slow case
        return False
    return "amx_bf16" in flags or "avx512_bf16" in flags


# Read once at import: a plain constant is all a compiled planning step sees (no cached call to trace).
CPU_NATIVE_BF16 = _cpu_has_native_bf16()


def fast_bf16(device) -> bool:
    """Whether bf16 matmuls and convolutions run natively (faster than float32) on `device`."""
    return torch.device(device).type == "cuda" or (torch.device(device).type == "cpu" and CPU_NATIVE_BF16)
