"""The eager planning step's compositing as one compiled C function (composite.c), where it gives torch's
numbers to the bit: on Linux on x86-64 CPUs where torch runs its AVX2 or AVX-512 kernels (which round a
multiply-add once, as the C code does).

Eager, torch makes a pass over the (B, 3+P, s*s, h, w) frame for every kernel tap and every candidate of
the mask-weighted sum, after five over the kernels for their softmax: for the shipped SNA, 25 + 3 passes
over 5 MB per predicted step, at memory speed. The C function takes the softmax from the head's logits,
reads each input once and writes the next frame, border included, once. Where torch's matmul sums the 1x1
head's products in the order the C code does (checked on random features of each shape), it computes the
kernels' logits from the trunk's features itself and never stores them (`HeadRows`). phases.c, in the same
library, copies between the planning layout's phases and pixels (the stem's patches, the result's frames).
The library is built with the system's C compiler (about a second) when `make` installs vmpc
(scripts/setup.sh), else on first use, into the user's cache folder ($XDG_CACHE_HOME/vmpc, else
~/.cache/vmpc), once per version of the sources; without a compiler, planning stays on the torch code (one
warning). VMPC_NATIVE=0 turns it off.
"""

from __future__ import annotations

import contextlib
import ctypes
import hashlib
import os
import platform
import shutil
import subprocess
import tempfile
import warnings
from functools import cache
from pathlib import Path
from typing import NamedTuple

import torch
from torch import Tensor

SOURCES = tuple(Path(__file__).with_name(name) for name in ("composite.c", "phases.c"))  # one library
FLAGS = ("-O3", "-mavx2", "-mfma", "-ffp-contract=off", "-fopenmp", "-shared", "-fPIC")
ENV_VAR = "VMPC_NATIVE"

_I64 = ctypes.c_int64
_FEATURE_FIELDS = [(name, _I64) for name in ("feature_count", "feature_stride", "channel_stride", "row_stride",
                                              "column_stride")]


class _Composite(ctypes.Structure):  # composite.c's `Composite`, field for field
    _fields_ = [("count", _I64), ("frames", ctypes.POINTER(ctypes.c_void_p)),
                ("frame_stride", ctypes.POINTER(_I64)), ("kernels", ctypes.POINTER(ctypes.c_void_p)),
                ("kernel_stride", ctypes.POINTER(_I64)), ("logits", ctypes.POINTER(_I64)),
                ("exp", ctypes.c_void_p), ("masks", ctypes.c_void_p), ("mask_stride", _I64),
                ("mask_plane", _I64), ("out", ctypes.c_void_p), ("out_stride", _I64), ("planes", _I64),
                ("padded_h", _I64), ("padded_w", _I64), ("h", _I64), ("w", _I64), ("k", _I64), ("shift", _I64),
                ("bias", ctypes.POINTER(ctypes.c_void_p)), ("features", ctypes.c_void_p),
                *_FEATURE_FIELDS]


class _Head(ctypes.Structure):  # composite.c's `Head`
    _fields_ = [("features", ctypes.c_void_p), *_FEATURE_FIELDS, ("h", _I64), ("w", _I64),
                ("weight", ctypes.c_void_p), ("bias", ctypes.c_void_p), ("rows", _I64), ("out", ctypes.c_void_p),
                ("out_stride", _I64), ("exp", ctypes.c_void_p)]


class _Phases(ctypes.Structure):  # phases.c's `Phases`
    _fields_ = [("input", ctypes.c_void_p), *((name, _I64) for name in ("in_sample", "in_channel", "in_phase",
                                                                      "in_row")),
                ("out", ctypes.c_void_p), *((name, _I64) for name in ("out_sample", "out_channel", "out_row",
                                                                    "channels", "s", "h", "w", "m"))]


class HeadRows(NamedTuple):
    """Logits of the 1x1 head not yet computed: features (B, F, h, w) through weight rows (R, F) and bias
    (R); `composite` computes them as it reads them, as torch's `PointwiseConv` would."""

    features: Tensor
    weight: Tensor
    bias: Tensor

    def rows(self, start: int, stop: int) -> HeadRows:
        return HeadRows(self.features, self.weight[start:stop], self.bias[start:stop])


class TapLogits(NamedTuple):
    """Per-pixel kernels not yet normalised: `composite` takes the softmax over their taps as it reads them."""

    logits: Tensor | HeadRows  # (B, k*k, h, w), or k*k rows of the head


class Taps(NamedTuple):
    """A phase frame through per-pixel kernels, not yet computed: `composite` computes it as it sums."""

    frame: Tensor  # (B|1, C, s*s, h+2r, w+2r), zero-bordered
    kernels: Tensor | TapLogits  # (B, k*k, h, w)


def cache_folder() -> Path:
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "vmpc"


def source_key() -> str:
    """What names a build: the source and the flags (a changed source builds anew)."""
    return hashlib.sha256(b"".join(s.read_bytes() for s in SOURCES) + " ".join(FLAGS).encode()).hexdigest()[:16]


def _cpu_runs_fma_kernels() -> bool:
    """Whether torch's CPU kernels here are its AVX2 or AVX-512 ones, whose multiply-adds are fused (what the
    C code does): Linux on an x86-64 CPU (where the C code is built with gcc's flags and OpenMP), and no
    ATEN_CPU_CAPABILITY asking torch for less."""
    if platform.system() != "Linux" or platform.machine().lower() not in ("x86_64", "amd64"):
        return False
    get = getattr(torch.backends.cpu, "get_cpu_capability", None)
    return get is not None and get() in ("AVX2", "AVX512")


def _build(compiler: str, library: Path) -> None:
    library.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=library.parent) as scratch:  # then renamed: no half-written library
        built = Path(scratch) / library.name
        subprocess.run([compiler, *FLAGS, *map(str, SOURCES), "-o", str(built)], check=True, capture_output=True,
                       text=True)
        os.replace(built, library)
    for stale in library.parent.glob("composite-*.so"):  # earlier versions' builds (a process using one keeps
        if stale != library:                              # its mapping; another version rebuilds in a second)
            stale.unlink(missing_ok=True)


@cache
def library() -> ctypes.CDLL | None:
    """The compiled composite.c and phases.c, built on first use; None where they do not apply or cannot be
    built."""
    if os.environ.get(ENV_VAR) == "0" or not _cpu_runs_fma_kernels():
        return None
    compiler = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
    path = cache_folder() / f"composite-{source_key()}.so"
    try:
        if not path.exists():
            if compiler is None:
                raise OSError("no C compiler (cc) found")
            _build(compiler, path)
        lib = ctypes.CDLL(str(path))
    except (OSError, subprocess.CalledProcessError) as error:
        detail = getattr(error, "stderr", None) or str(error)
        names = ", ".join(s.name for s in SOURCES)
        warnings.warn(f"the compiled compositing ({names}) is not available ({detail.strip()[:200]}); "
                      "eager planning composites with torch", stacklevel=2)
        return None
    lib.composite.argtypes = [ctypes.POINTER(_Composite), _I64, ctypes.c_int]
    lib.composite.restype = ctypes.c_int
    lib.head.argtypes, lib.head.restype = [ctypes.POINTER(_Head), _I64, ctypes.c_int], None
    lib.phases.argtypes, lib.phases.restype = [ctypes.POINTER(_Phases), _I64, ctypes.c_int, ctypes.c_int], None
    return lib


def _torch_cpu() -> ctypes.CDLL | None:
    """torch's own CPU library, which carries the MKL and Sleef functions its kernels call."""
    try:
        return ctypes.CDLL(str(Path(torch.__file__).parent / "lib" / "libtorch_cpu.so"))
    except OSError:
        return None


@cache
def torch_exp() -> int | None:
    """The address of what torch's exp of a float32 tensor runs on this CPU: MKL's vsExp, which torch
    carries (checked on a sample); None where it is something else, and the kernels' softmax stays on
    torch."""
    vs_exp = getattr(_torch_cpu(), "vsExp", None)
    if vs_exp is None:
        return None
    vs_exp.argtypes, vs_exp.restype = [ctypes.c_int, ctypes.c_void_p, ctypes.c_void_p], None
    sample = torch.linspace(-80.0, 0.0, 4099)  # a tap's logit less the maximum: at most 0
    mine = torch.empty_like(sample)
    vs_exp(sample.numel(), sample.data_ptr(), mine.data_ptr())
    return ctypes.cast(vs_exp, ctypes.c_void_p).value if torch.equal(mine, torch.exp(sample)) else None


@contextlib.contextmanager
def turned_off():
    """Within: eager planning composites with torch, as with VMPC_NATIVE=0 (for comparisons)."""
    before = os.environ.get(ENV_VAR)
    os.environ[ENV_VAR] = "0"
    library.cache_clear()
    try:
        yield
    finally:
        if before is None:
            del os.environ[ENV_VAR]
        else:
            os.environ[ENV_VAR] = before
        library.cache_clear()


def _eager_cpu_float32(t: Tensor) -> bool:
    return not torch.compiler.is_compiling() and t.device.type == "cpu" and t.dtype == torch.float32


def _planes_of_rows_of_8(t: Tensor) -> bool:
    """(..., k*k, h, w) laid out as k*k contiguous h x w planes, rows a multiple of 8 floats."""
    h, w = t.shape[-2:]
    return t.stride()[-3:] == (h * w, w, 1) and not w % 8


def applies(frame: Tensor, kernels: Tensor | TapLogits | None = None) -> bool:
    """Whether `composite` takes this frame (and these kernels): eager, float32 on the CPU, laid out as the
    planning roll-out makes them, rows a multiple of 8 floats, and the library built."""
    if not _eager_cpu_float32(frame) or not frame.is_contiguous() or frame.dim() != 5:
        return False
    if isinstance(kernels, TapLogits):
        kernels = kernels.logits
    if isinstance(kernels, HeadRows):
        kernels = None  # (`computes_head` checked its features)
    if kernels is not None and not (_eager_cpu_float32(kernels) and _planes_of_rows_of_8(kernels)):
        return False
    return library() is not None


def applies_to_logits(logits: Tensor) -> bool:
    """Whether `composite` can take the softmax of these (B, K, k*k, h, w) head logits itself."""
    return (_eager_cpu_float32(logits) and _planes_of_rows_of_8(logits) and library() is not None
            and torch_exp() is not None)


def _sample_stride(t: Tensor) -> int:
    """Floats from one sample of `t` to the next, 0 for a batch of one (shared by every sample)."""
    return t.stride(0) if t.shape[0] > 1 else 0


def _threads(batch: int) -> int:
    return max(1, min(torch.get_num_threads(), batch))


def _feature_fields(features: Tensor) -> tuple:
    return (features.shape[1], _sample_stride(features), *features.stride()[1:])


def head(rows: HeadRows, softmax: bool = False) -> Tensor:
    """The logits (B, R, h, w) of these rows of the head, as `composite` computes them: float32 features
    (B, F, h, w) on the CPU with w a multiple of 8, weight (R, F) and bias (R,) float32. `softmax`: their
    softmax over the R rows instead, as torch.softmax(logits, 1) computes it (needs `sleef_exp`)."""
    features = rows.features
    batch, count, _, w = features.shape
    if w % 8 or not all(t.dtype == torch.float32 and t.device.type == "cpu" for t in rows) or (
            rows.weight.shape[1:] != (count,) or rows.bias.shape != rows.weight.shape[:1]):
        raise ValueError(f"the C head takes float32 CPU features with rows of 8k floats and matching weight rows; "
                         f"got features {tuple(features.shape)}, weight {tuple(rows.weight.shape)}")
    return _head(rows, sleef_exp() if softmax else None, _threads(batch))


def _head(rows: HeadRows, exp: int | None, threads: int) -> Tensor:
    features = rows.features
    batch, _, h, w = features.shape
    out = features.new_empty(batch, rows.weight.shape[0], h, w)
    weight, bias = rows.weight.contiguous(), rows.bias.contiguous()
    args = _Head(features.data_ptr(), *_feature_fields(features), h, w, weight.data_ptr(), bias.data_ptr(),
                 weight.shape[0], out.data_ptr(), out.stride(0), exp)
    library().head(ctypes.byref(args), batch, threads)
    return out


@cache
def sleef_exp() -> int | None:
    """The address of the vectorised exponential torch's softmax over a dimension that is not the innermost
    runs here (Sleef's, 8 floats at a time, which libtorch_cpu carries), checked on a sample of mask logits;
    None where the C code's softmax is not torch's, and the masks' softmax stays on torch."""
    exp = getattr(_torch_cpu(), "Sleef_expf8_u10", None)
    if exp is None or library() is None:
        return None
    address = ctypes.cast(exp, ctypes.c_void_p).value
    sample = torch.randn(4, 8, 4, 16, generator=torch.Generator().manual_seed(0)) * 8
    rows = HeadRows(sample, torch.eye(8)[:3], torch.zeros(3))  # logits: the first 3 features, + 0
    return address if torch.equal(_head(rows, address, 1), torch.softmax(sample[:, :3] + 0, 1)) else None


_head_agrees: dict[tuple, bool] = {}


def computes_head(module: torch.nn.Conv2d, features: Tensor, masks: int) -> bool:
    """Whether the C code computes the 1x1 head for these (B, F, h, w) features, the softmax of its first
    `masks` rows (the masks) included: eager float32 on the CPU, rows a multiple of 8 floats, a float32 1x1
    convolution with a bias, both softmaxes in C (`torch_exp`, `sleef_exp`), and its numbers those of `module`
    (a `PointwiseConv`, torch's batched matmul then the bias) and of torch.softmax to the bit, compared on
    random features of each shape, layout and thread count: MKL picks its matmul's kernel, so its order of
    sums, by shape and CPU."""
    if not (_eager_cpu_float32(features) and not features.shape[-1] % 8 and module.bias is not None
            and module.weight.dtype == torch.float32 and module.kernel_size == (1, 1)
            and module.weight.shape[1] == features.shape[1] and library() is not None
            and torch_exp() is not None and sleef_exp() is not None):
        return False
    weight = module.weight[:, :, 0, 0]
    key = (tuple(features.shape), features.stride(), tuple(weight.shape), masks, torch.get_num_threads())
    if key not in _head_agrees:
        sample = torch.empty_strided(features.shape, features.stride()).normal_(
            generator=torch.Generator().manual_seed(0))  # not the first features, which might be all zeros
        logits, rows = module(sample), HeadRows(sample, weight, module.bias)
        _head_agrees[key] = (torch.equal(logits, head(rows))
                             and torch.equal(torch.softmax(logits[:, :masks], 1), head(rows.rows(0, masks), True)))
    return _head_agrees[key]


def copies_phases(core: Tensor) -> bool:
    """Whether `patches` and `full` take this phase frame's interior (B, C, s*s, h, w): eager float32 on the
    CPU, rows of unit stride, and the library built."""
    return _eager_cpu_float32(core) and core.stride(-1) == 1 and library() is not None


def _phases(core: Tensor, out: Tensor, s: int, m: int, full: bool) -> Tensor:
    batch, channels, _, h, w = core.shape
    args = _Phases(core.data_ptr(), _sample_stride(core), *core.stride()[1:4],
                   out.data_ptr(), out.stride(0), out.stride(1), out.stride(2), channels, s, h, w, m)
    library().phases(ctypes.byref(args), batch, int(full), _threads(batch))
    return out


def patches(core: Tensor, s: int, m: int) -> Tensor:
    """The image's space-to-depth patches (B, C*(m*s)^2, h/m, w/m), patches of m x m blocks of s x s phases,
    from a phase frame's interior (B, C, s*s, h, w): `PhaseFrames.patches`'s permutation, copied in C."""
    batch, channels, _, h, w = core.shape
    out = core.new_empty(batch, channels * (m * s) ** 2, h // m, w // m)
    return _phases(core, out, s, m, False)


def full(core: Tensor, s: int, out: Tensor) -> Tensor:
    """A phase frame's interior (B, C, s*s, h, w) as full frames into `out` (B, C, h*s, w*s; rows of unit
    stride): `PhaseFrames._full`'s permutation, copied in C."""
    return _phases(core, out, s, 1, True)


def composite(candidates: list[Tensor | Taps], masks: Tensor, shift: int, k: int) -> Tensor:
    """sum_i masks[:, i] * candidate_i as a zero-bordered phase frame (B, C, s*s, h+2r, w+2r): candidates
    zero-bordered phase frames or `Taps` of one (k x k kernels, tap spacing `shift` blocks); masks (B, M, h, w)
    with M >= len(candidates). The caller checked `applies` for every frame and kernel."""
    frames = [c.frame if isinstance(c, Taps) else c for c in candidates]
    kernels = [c.kernels if isinstance(c, Taps) else None for c in candidates]
    kernels = [kk.logits if isinstance(kk, TapLogits) else kk for kk in kernels]
    rows = [kk for kk in kernels if isinstance(kk, HeadRows)]
    # per candidate: 0 normalised kernels (or none), 1 logits, 2 rows of the head (computed in C)
    logits = [2 if isinstance(kk, HeadRows) else int(isinstance(c, Taps) and isinstance(c.kernels, TapLogits))
              for kk, c in zip(kernels, candidates, strict=True)]
    biases = [kk.bias.contiguous() if isinstance(kk, HeadRows) else None for kk in kernels]
    kernels = [kk.weight.contiguous() if isinstance(kk, HeadRows) else kk for kk in kernels]
    features = rows[0].features if rows else None
    if any(r.features is not features or r.weight.shape[0] != k * k for r in rows) or (
            rows and features.shape[-2:] != masks.shape[-2:]):
        raise ValueError("the candidates' head rows must read the same features, at the masks' size, k*k rows each")
    batch = max(masks.shape[0], *(f.shape[0] for f in frames))
    _, channels, phases, padded_h, padded_w = frames[0].shape
    h, w = masks.shape[-2:]
    if masks.stride()[2:] != (w, 1):
        masks = masks.contiguous()
    out = frames[0].new_empty(batch, channels, phases, padded_h, padded_w)
    count = len(candidates)
    args = _Composite(
        count, (ctypes.c_void_p * count)(*(f.data_ptr() for f in frames)),
        (_I64 * count)(*(_sample_stride(f) for f in frames)),
        (ctypes.c_void_p * count)(*(None if kk is None else kk.data_ptr() for kk in kernels)),
        (_I64 * count)(*(0 if kk is None or mode == 2 else _sample_stride(kk)
                         for kk, mode in zip(kernels, logits, strict=True))),
        (_I64 * count)(*logits), torch_exp() if any(logits) else None,
        masks.data_ptr(), _sample_stride(masks), masks.stride(1), out.data_ptr(),
        out.stride(0), channels * phases,
        padded_h, padded_w, h, w, k, shift,
        (ctypes.c_void_p * count)(*(None if b is None else b.data_ptr() for b in biases)),
        None if features is None else features.data_ptr(),
        *(_feature_fields(features) if features is not None else (0,) * len(_FEATURE_FIELDS)))
    if library().composite(ctypes.byref(args), batch, _threads(batch)):
        raise MemoryError(f"the compiled compositing could not allocate the kernels of {batch} samples")
    return out
