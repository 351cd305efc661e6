"""Action-conditioned video predictors that move designated-pixel distributions (Finn 2016; Ebert 2017).

One file, read top to bottom:

1. `Config`           sizes (a "compact" or "paper" preset plus explicit overrides)
2. `ConvLSTMCell`     one layer-normalised convolutional LSTM
3. `Trunk`            the shared conv-LSTM encoder-decoder; action and state are tiled in at the bottleneck
4. transformations    per-pixel kernels (DNA), whole-image kernels (CDNA), mask compositing
5. `AdvectionPredictor` the recurrent roll-out: scheduled sampling, pixel maps, predicted states
6. the five predictors; each differs only in its heads and in `composite`:
   dna · cdna · sna (eq. 2) · sna-transformed · sna-general (eq. 1)

Every predicted frame is a mask-weighted sum of transformed past frames. The pixel maps P (B, P, H, W) are
stacked onto the image as extra channels, so they get exactly the image's kernels and masks, and are then
renormalised to sum to 1. Kernels are gathering: out(p) = sum_o K(o) x(p + o), the same for DNA and CDNA.
"""

from __future__ import annotations

import contextlib
import warnings
from typing import ClassVar, Literal, NamedTuple

import torch
import torch.nn.functional as F
from pydantic import Field, field_validator, model_validator
from torch import Tensor, nn

from vmpc.interfaces import ComponentConfig, Prediction, VideoPredictor, path_field
from vmpc.malloc import keep_freed_memory

# ----------------------------------------------------------------------------------------------------------
# 1. Config

PRESETS = {
    # ~0.04 GFLOP per predicted 64x64 frame (FlopCounterMode). On CPU this model's cost is memory traffic,
    # not FLOPs, so the conv-LSTMs run at 16x16 and 8x8 and kernels/masks are predicted once per 2x2 pixel
    # block (see docs/predictors.md for the measurements behind these choices).
    # Its 5 x 5 kernels are dilated 2x, so they reach +-4 px like the paper's 9 x 9 (one 0.035 m step moves
    # the arm ~5 px at 64x64) at under a third of the cost.
    "compact": dict(widths=(16, 32, 16), kernel_size=3, dna_kernel=5, dna_dilation=2, num_masks=2,
                    lstm_stride=4, head_stride=2),
    # The authors' Sawyer configuration: 5 conv-LSTMs (16, 32, 64, 32, 16) 5x5 from 32x32 down to an 8x8
    # bottleneck, 9x9 DNA kernels predicted for every pixel of the 64x64 frame.
    "paper": dict(widths=(16, 32, 64, 32, 16), kernel_size=5, dna_kernel=9, dna_dilation=1, num_masks=2,
                  lstm_stride=2, head_stride=1),
}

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

# Architecture fields added after checkpoint API version 1 was fixed, with the value that reproduces the older
# behaviour for checkpoints whose stored config lacks them.
ADDED_FIELDS = {"dna_dilation": 1}


class Config(ComponentConfig):
    added_fields: ClassVar[dict] = ADDED_FIELDS  # read by vmpc.checkpoint for stored configs
    # how to run the model, not what it is: a recipe may set them for a checkpoint (read by vmpc.checkpoint)
    runtime_fields: ClassVar[tuple[str, ...]] = ("autocast", "device", "inference_chunk", "compile")

    size: Literal["compact", "paper"] = Field("compact", description="preset for the fields left unset")
    widths: tuple[int, ...] | None = Field(
        None, description="conv-LSTM widths, encoder -> bottleneck -> decoder; odd length, each encoder "
                          "level halves the resolution")
    kernel_size: int | None = Field(None, ge=1, description="conv-LSTM kernel size (odd)")
    dna_kernel: int | None = Field(None, ge=1, description="side k of the k x k DNA / CDNA kernels (odd)")
    dna_dilation: int | None = Field(None, ge=1, description="spacing of the kernel taps in pixels: k x k taps "
                                                             "with dilation d reach +-d(k-1)/2 px")
    num_masks: int | None = Field(None, ge=1, description="N: transformed images per step (DNA-family: the "
                                                          "previous frame + N-1 per-pixel kernels)")
    lstm_stride: int | None = Field(None, ge=1, description="the first conv-LSTM runs at image_size / "
                                                            "lstm_stride (a power of 2)")
    head_stride: int | None = Field(None, ge=1, description="kernels and masks are predicted once per s x s "
                                                            "pixel block (1: every pixel, as in the paper)")
    image_size: int = Field(64, ge=8, description="H = W of the frames, in pixels")
    action_dim: int = Field(3, ge=1)
    state_dim: int = Field(3, ge=1)
    context_frames: int = Field(2, ge=1, description="real frames the prediction is conditioned on")
    layer_norm: bool = True
    autocast: Literal["none", "bf16", "auto"] = Field(
        "auto", description="bf16 autocast of the trunk and heads (kernels, compositing and pixel maps stay "
                            "float32); auto: bf16 on CUDA and on CPUs with native bf16 (AMX, AVX512-BF16), "
                            "where it is several times faster, float32 elsewhere (emulated bf16 is slower)")
    device: str = Field("cpu", description="torch device the predictor is built on: cpu, cuda, auto")
    inference_chunk: int = Field(50, ge=0, description="without autograd (planning), predict this many "
                                                       "action sequences at a time, to bound memory (0: all "
                                                       "at once)")
    compile: bool = Field(True, description="planning (no autograd, >= 8 action sequences a chunk): run the "
                                            "predicted steps through torch.compile, which fuses the kernel "
                                            "taps and compositing (tens of seconds to compile once per "
                                            "shape; eager if compiling fails)")
    checkpoint: str | None = path_field(None, description="trained weights (.pt from vmpc.checkpoint.save); "
                                                          "the architecture then comes from the file")

    @field_validator("kernel_size", "dna_kernel")
    @classmethod
    def _odd(cls, v):
        if v is not None and v % 2 == 0:
            raise ValueError(f"must be odd (got {v})")
        return v

    @field_validator("widths")
    @classmethod
    def _odd_length(cls, v):
        if v is not None and (len(v) % 2 == 0 or len(v) < 3 or min(v) < 1):
            raise ValueError(f"must be an odd number (>= 3) of positive widths (got {list(v)})")
        return v

    @model_validator(mode="after")
    def _fill_from_preset(self):
        # Resolved here so a checkpoint's config dump holds concrete sizes, not a preset name whose
        # meaning could change later.
        for key, value in PRESETS[self.size].items():
            if getattr(self, key) is None:
                object.__setattr__(self, key, value)
        for key in ("lstm_stride", "head_stride"):
            value = getattr(self, key)
            if value & (value - 1):
                raise ValueError(f"{key} must be a power of 2 (got {value})")
        if self.head_stride > self.lstm_stride:
            raise ValueError(f"head_stride must be <= lstm_stride (got {self.head_stride} > "
                             f"{self.lstm_stride})")
        divisor = self.lstm_stride * 2 ** (len(self.widths) // 2)
        if self.image_size % divisor:
            raise ValueError(f"image_size must be divisible by {divisor} (lstm_stride x 2^encoder levels) "
                             f"(got {self.image_size})")
        return self

# ----------------------------------------------------------------------------------------------------------
# 2. One conv-LSTM layer


class ConvLSTMCell(nn.Module):
    """LSTM whose gates are one convolution over [input, hidden]; layer norm on the output, as in Finn 2016.

    On CPU the pointwise gate math, not the convolution, is most of the cost; it is written to make as few
    passes over the (B, 4C, H, W) gate tensor as plain torch allows.
    """

    def __init__(self, in_channels: int, hidden: int, kernel_size: int, layer_norm: bool):
        super().__init__()
        self.hidden = hidden
        self.gates = nn.Conv2d(in_channels + hidden, 4 * hidden, kernel_size, padding=kernel_size // 2)
        self.norm = nn.GroupNorm(1, hidden) if layer_norm else nn.Identity()  # over (C, H, W) per sample

    def forward(self, x: Tensor, state: tuple[Tensor, Tensor] | None) -> tuple[Tensor, Tensor, Tensor]:
        """-> (output for the next layer, new h, new c)."""
        if state is None:
            zeros = x.new_zeros(x.shape[0], self.hidden, *x.shape[2:])
            state = (zeros, zeros)
        h, c = state
        x, h, c = broadcast_batch(x, h, c)  # planning: B=1 context states meet B samples
        # Under autocast the conv would cast its input to bf16 anyway: concatenating in bf16 writes half the
        # bytes and saves that cast (same numbers).
        device = x.device.type
        dtype = torch.get_autocast_dtype(device) if torch.is_autocast_enabled(device) else x.dtype
        gates = self.gates(torch.cat([x.to(dtype), h.to(dtype)], 1))  # (B, 4C, H, W): input, forget, output, cell
        ifo = torch.sigmoid(gates[:, :3 * self.hidden])
        i, f, o = ifo.chunk(3, 1)
        c = torch.addcmul(f * c, i, torch.tanh(gates[:, 3 * self.hidden:]))
        h = o * torch.tanh(c)
        return self.norm(h), h, c


class PointwiseConv(nn.Conv2d):
    """A 1x1 convolution computed as one batched matmul: on CPU 4-5x faster than oneDNN's 1x1 conv at
    float32 for the (200, 16, 32, 32) planning batch (baddbmm: 2-4x faster than bmm + bias). Same parameters
    (and state-dict keys) as nn.Conv2d."""

    def __init__(self, in_channels: int, out_channels: int):
        super().__init__(in_channels, out_channels, 1)

    def forward(self, x: Tensor) -> Tensor:
        batch, channels, height, width = x.shape
        weight = self.weight[None, :, :, 0, 0].to(x.dtype).expand(batch, -1, -1)
        bias = self.bias[None, :, None].to(x.dtype)
        x = x.reshape(batch, channels, height * width)
        if torch.compiler.is_compiling():  # the compiler adds the bias in the consumer's pass (the softmax)
            return (torch.bmm(weight, x) + bias).view(batch, -1, height, width)
        out = torch.baddbmm(bias, weight, x)  # eager: the bias added inside the matmul (one pass fewer)
        return out.view(batch, -1, height, width)


def full_batch(t: Tensor, batch: int) -> Tensor:
    """`t` as a contiguous tensor of `batch` rows (a batch-1 tensor copied out)."""
    return t.expand(batch, *t.shape[1:]).contiguous()


def broadcast_batch(*tensors: Tensor) -> list[Tensor]:
    """Expand batch-1 tensors to the largest batch (planning runs the shared context once, at B=1)."""
    batch = max(t.shape[0] for t in tensors)
    return [t if t.shape[0] == batch else t.expand(batch, *t.shape[1:]) for t in tensors]


# ----------------------------------------------------------------------------------------------------------
# 3. The shared trunk


class TrunkOutput(NamedTuple):
    features: Tensor  # (B, widths[-1], H/head_stride, W/head_stride) for the per-pixel heads
    bottleneck: Tensor  # (B, widths[L//2], h, w) bottleneck output, for whole-image heads and the state


class Trunk(nn.Module):
    """Conv-LSTM encoder-decoder with U-Net skips; action and state are tiled in at the bottleneck.

    image (H) -> space-to-depth + conv -> H/lstm_stride -> conv-LSTMs widths[0..n-1], each level halving the
    resolution -> bottleneck conv-LSTM widths[n] (+ tiled action and state) -> decoder conv-LSTMs
    widths[n+1..2n], each doubling it and seeing the encoder layer of its resolution -> transposed convs
    up to H/head_stride.
    """

    def __init__(self, config: Config):
        super().__init__()
        widths, k, ln = config.widths, config.kernel_size, config.layer_norm
        self.levels = len(widths) // 2
        # Patchify stem: space-to-depth, then one conv. Much cheaper on CPU than strided convs over a
        # 3-channel 64x64 image, for the same receptive field.
        stride = config.lstm_stride
        self.stem = nn.Sequential(nn.PixelUnshuffle(stride),
                                  nn.Conv2d(3 * stride * stride, widths[0], k, padding=k // 2), nn.ReLU())
        self.down = nn.ModuleList(
            nn.Conv2d(widths[i], widths[i], 3, stride=2, padding=1) for i in range(self.levels))
        cells = []
        for i, width in enumerate(widths):
            if i == 0:
                in_ch = widths[0]
            elif i < self.levels:
                in_ch = widths[i - 1]
            elif i == self.levels:
                in_ch = widths[i - 1] + config.action_dim + config.state_dim
            else:
                in_ch = widths[i - 1] + widths[2 * self.levels - i]  # upsampled + encoder skip
            cells.append(ConvLSTMCell(in_ch, width, k, ln))
        self.cells = nn.ModuleList(cells)
        up = []
        for _ in range((config.lstm_stride // config.head_stride).bit_length() - 1):
            up += [nn.ConvTranspose2d(widths[-1], widths[-1], 4, stride=2, padding=1), nn.ReLU()]
        self.up = nn.Sequential(*up)

    def forward(self, image: Tensor, state: Tensor, action: Tensor, memory: list | None):
        # image (B, 3, H, W); state (B, S); action (B, A); memory: per-layer (h, c) or None
        memory = memory or [None] * len(self.cells)
        new_memory, skips = [], []
        x = self.stem(image)  # (B, w0, H/lstm_stride, W/lstm_stride)
        for i, cell in enumerate(self.cells):
            if i == self.levels:  # bottleneck: condition on where the arm is and what it is told to do
                cond = torch.cat(broadcast_batch(state, action.to(state.dtype)), 1)
                cond = cond[:, :, None, None].expand(-1, -1, *x.shape[2:])
                x = torch.cat(broadcast_batch(x, cond.to(x.dtype)), 1)  # (B, w + S + A, h, w)
            elif i > self.levels:
                x = F.interpolate(x, scale_factor=2.0, mode="nearest")  # (B, w, 2h, 2w)
                x = torch.cat(broadcast_batch(x, skips[2 * self.levels - i]), 1)
            x, h, c = cell(x, memory[i])
            new_memory.append((h, c))
            if i < self.levels:
                skips.append(x)
                x = self.down[i](x)  # halve the resolution
            elif i == self.levels:
                bottleneck = x
        features = self.up(x)  # (B, w_last, H/head_stride, W/head_stride)
        return TrunkOutput(features, bottleneck), new_memory


# ----------------------------------------------------------------------------------------------------------
# 4. Transformations and compositing (pure functions; the tests drive them with known kernels)


def apply_pixel_kernels(x: Tensor, kernels: Tensor, dilation: int = 1) -> Tensor:
    """DNA: a normalised k x k kernel per output pixel, or per s x s block of output pixels.

    x (Bx, C, H, W); kernels (B, k*k, H/s, W/s), summing to 1 over k*k -> (B, C, H, W). Tap (i, j) reads
    the pixel at offset (dilation * (i - k//2), dilation * (j - k//2)). A loop over the k*k taps with
    in-place multiply-adds: on CPU 10x faster than unfold, and its memory
    stays at a few image-sized tensors even for 200 samples with 9x9 kernels. With s > 1 the frame is
    split into its s*s pixel phases (pixel_unshuffle), so every tap is a contiguous slice. The backward
    pass is written by hand (`_PixelKernels`): autograd's own would allocate a padded-frame-sized zero
    tensor for every tap's slice, which made it 3.5x slower than this.
    """
    return _PixelKernels.apply(x, kernels, dilation)


class _TapGeometry(NamedTuple):
    k: int  # kernel side
    d: int  # dilation
    s: int  # output pixels per kernel block side
    height: int
    width: int
    pads: tuple[int, int, int, int]  # F.pad order: left, right, top, bottom

    @classmethod
    def of(cls, x: Tensor, kernels: Tensor, dilation: int) -> _TapGeometry:
        height, width = x.shape[-2:]
        k, s = int(round(kernels.shape[1] ** 0.5)), height // kernels.shape[-2]
        pad = dilation * (k // 2)
        pads = (pad, pad + (-(width + 2 * pad)) % s, pad, pad + (-(height + 2 * pad)) % s)
        return cls(k, dilation, s, height, width, pads)

    def phases(self, x: Tensor) -> Tensor:
        """(Bx, C, H, W) -> zero-padded (Bx, C, s, s, Hp/s, Wp/s) with [..., oy, ox, i, j] = padded[i*s+oy, j*s+ox]."""
        padded = F.pad(x, self.pads)
        s = self.s
        return F.pixel_unshuffle(padded, s).view(x.shape[0], x.shape[1], s, s, padded.shape[-2] // s,
                                                 padded.shape[-1] // s)

    def taps(self):
        """(py, px, tap, index into `phases`) for every output phase and kernel tap."""
        k, d, s, h, w = self.k, self.d, self.s, self.height // self.s, self.width // self.s
        for py in range(s):
            for px in range(s):
                for tap in range(k * k):
                    dy, dx = (d * i for i in divmod(tap, k))
                    qy, oy = divmod(py + dy, s)  # row py+dy of the padded frame = phase oy, block row qy
                    qx, ox = divmod(px + dx, s)
                    yield py, px, tap, (slice(None), slice(None), oy, ox, slice(qy, qy + h), slice(qx, qx + w))


class _PixelKernels(torch.autograd.Function):
    @staticmethod
    def forward(ctx, x: Tensor, kernels: Tensor, dilation: int) -> Tensor:
        geo = _TapGeometry.of(x, kernels, dilation)
        s, batch, channels = geo.s, max(x.shape[0], kernels.shape[0]), x.shape[1]
        phases = geo.phases(x)
        out = x.new_zeros(s, s, batch, channels, geo.height // s, geo.width // s)
        for py, px, tap, index in geo.taps():
            out[py, px].addcmul_(phases[index], kernels[:, tap:tap + 1])
        ctx.save_for_backward(x, kernels)
        ctx.dilation = dilation
        if s == 1:
            return out[0, 0]
        # (s, s, B, C, h, w) -> (B, C, h, s, w, s) -> (B, C, H, W)
        return out.permute(2, 3, 4, 0, 5, 1).reshape(batch, channels, geo.height, geo.width)

    @staticmethod
    def backward(ctx, grad: Tensor):
        x, kernels = ctx.saved_tensors
        geo = _TapGeometry.of(x, kernels, ctx.dilation)
        s, (batch, channels) = geo.s, grad.shape[:2]
        h, w = geo.height // s, geo.width // s
        grad = grad.reshape(batch, channels, h, s, w, s).permute(3, 5, 0, 1, 2, 4)  # (s, s, B, C, h, w)
        grad_x = grad_kernels = None
        if ctx.needs_input_grad[0]:  # scatter each tap's share back into one padded buffer
            hp, wp = geo.height + geo.pads[2] + geo.pads[3], geo.width + geo.pads[0] + geo.pads[1]
            buffer = grad.new_zeros(batch, channels, s, s, hp // s, wp // s)
            for py, px, tap, index in geo.taps():
                buffer[index].addcmul_(grad[py, px], kernels[:, tap:tap + 1])
            padded = F.pixel_shuffle(buffer.view(batch, channels * s * s, hp // s, wp // s), s)
            grad_x = padded[..., geo.pads[2]:geo.pads[2] + geo.height, geo.pads[0]:geo.pads[0] + geo.width]
            grad_x = grad_x.sum(0, keepdim=True) if x.shape[0] != batch else grad_x
        if ctx.needs_input_grad[1]:
            phases = geo.phases(x)
            grad_kernels = grad.new_zeros(batch, kernels.shape[1], h, w)
            for py, px, tap, index in geo.taps():
                grad_kernels[:, tap] += (grad[py, px] * phases[index]).sum(1)
            if kernels.shape[0] != batch:
                grad_kernels = grad_kernels.sum(0, keepdim=True)
        return grad_x, grad_kernels, None


def apply_image_kernels(x: Tensor, kernels: Tensor, dilation: int = 1) -> list[Tensor]:
    """CDNA: N normalised k x k kernels per sample, each applied to the whole image.

    x (Bx, C, H, W); kernels (B, N, k, k) -> N tensors (B, C, H, W).
    """
    batch, n, k, _ = kernels.shape
    x = x.expand(batch, *x.shape[1:]) if x.shape[0] != batch else x
    channels = x.shape[1]
    with torch.autocast(x.device.type, enabled=False):  # pixel maps stay float32
        # Channels become the conv batch and samples the groups: one grouped conv applies every sample's
        # own N kernels to its own image.
        out = F.conv2d(x.transpose(0, 1), kernels.reshape(batch * n, 1, k, k), padding=dilation * (k // 2),
                       dilation=dilation, groups=batch)
    out = out.view(channels, batch, n, *x.shape[2:]).permute(2, 1, 0, 3, 4)  # (N, B, C, H, W)
    return list(out.unbind(0))


def composite(candidates: list[Tensor], masks: Tensor, out: Tensor | None = None) -> Tensor:
    """sum_i M_i * candidate_i; candidates each (B or 1, C, ...), masks (B, M, ...) summing to 1 over M, with
    masks[:, i:i+1] broadcasting against a candidate. `out`: where to write the sum (a view is fine)."""
    out = torch.mul(candidates[0], masks[:, :1], out=out) if out is not None else candidates[0] * masks[:, :1]
    for i, candidate in enumerate(candidates[1:], 1):
        out.addcmul_(candidate, masks[:, i:i + 1])  # in place: one pass fewer per candidate
    return out


def renormalise_(pixel_maps: Tensor, dims=(-2, -1)) -> Tensor:
    """(B, P, H, W), in place: each map divided by its sum (mass leaves at the border via zero padding)."""
    return pixel_maps.div_(pixel_maps.sum(dims, keepdim=True).clamp_min(1e-12))


class FullFrames:
    """How the roll-out stores a frame: here as itself, (B, 3+P, H, W). Every operation is defined in this
    layout; training (autograd) runs in it, and so does planning with a config `PhaseFrames` does not
    apply to."""

    def __init__(self, config: Config, height: int, width: int):
        self.stride, self.dilation = config.head_stride, config.dna_dilation

    def frame(self, full: Tensor) -> Tensor:
        return full

    def image(self, frame: Tensor, out: Tensor | None = None) -> Tensor:  # -> (B, 3, H, W)
        return frame[:, :3] if out is None else out.copy_(frame[:, :3])

    def maps(self, frame: Tensor, out: Tensor | None = None) -> Tensor:  # -> (B, P, H, W)
        return frame[:, 3:] if out is None else out.copy_(frame[:, 3:])

    def pixel_kernels(self, frame: Tensor, kernels: Tensor) -> Tensor:
        return apply_pixel_kernels(frame, kernels, self.dilation)

    def image_kernels(self, frame: Tensor, kernels: Tensor) -> list[Tensor]:
        return apply_image_kernels(frame, kernels, self.dilation)

    def composite(self, candidates: list[Tensor], masks: Tensor) -> Tensor:
        """masks (B, M, H/s, W/s), one value per s x s block; nearest upsampling keeps the sum at 1."""
        if self.stride > 1:
            masks = F.interpolate(masks, scale_factor=float(self.stride), mode="nearest")
        return composite(candidates, masks)

    def renormalise_(self, frame: Tensor) -> None:
        renormalise_(frame[:, 3:])


class PhaseFrames(FullFrames):
    """The planning layout (no autograd): a frame as its s x s pixel phases, each zero-padded by the kernels'
    reach, (B, C, s*s, H/s + 2r, W/s + 2r), phase oy*s + ox holding pixels (y*s + oy, x*s + ox).

    With head stride s and a tap spacing d that s divides, a tap reads the same phase d/s blocks away, and
    kernels and masks (one value per s x s block) broadcast over the phases: each tap is one multiply-add
    over all phases at once, the padding is never redone (composites are written into the interior of a
    zeroed buffer) and masks are never upsampled. Same numbers as `FullFrames` (tested); see
    docs/predictors.md for the timings.
    """

    def __init__(self, config: Config, height: int, width: int):
        super().__init__(config, height, width)
        self.k, self.shift = config.dna_kernel, config.dna_dilation // config.head_stride
        self.r = self.shift * (self.k // 2)
        self.h, self.w = height // self.stride, width // self.stride

    @staticmethod
    def applies(config: Config) -> bool:
        return config.dna_dilation % config.head_stride == 0

    def core(self, x: Tensor) -> Tensor:
        """A padded frame's interior (B, C, s*s, h, w); an unpadded one (a transform) as it is."""
        if x.shape[-1] == self.w:
            return x
        return x[..., self.r:self.r + self.h, self.r:self.r + self.w]

    def frame(self, full: Tensor) -> Tensor:
        batch, channels = full.shape[:2]
        s = self.stride
        phases = F.pixel_unshuffle(full, s).view(batch, channels, s * s, self.h, self.w)
        return F.pad(phases, (self.r,) * 4)

    def _full(self, phases: Tensor, out: Tensor | None) -> Tensor:  # (B, C, s*s, h, w) -> (B, C, H, W)
        batch, channels, s = phases.shape[0], phases.shape[1], self.stride
        pixels = phases.unflatten(2, (s, s)).permute(0, 1, 4, 2, 5, 3)  # (B, C, h, s, w, s)
        if out is None:
            return pixels.reshape(batch, channels, self.h * s, self.w * s)
        out.view(out.shape[0], channels, self.h, s, self.w, s).copy_(pixels)
        return out

    def image(self, frame: Tensor, out: Tensor | None = None) -> Tensor:
        return self._full(self.core(frame)[:, :3], out)

    def maps(self, frame: Tensor, out: Tensor | None = None) -> Tensor:
        return self._full(self.core(frame)[:, 3:], out)

    def pixel_kernels(self, frame: Tensor, kernels: Tensor) -> Tensor:
        """frame padded (Bx, C, s*s, ...), kernels (B, k*k, h, w) -> (B, C, s*s, h, w) (unpadded)."""
        out = None
        for tap in range(self.k * self.k):
            qy, qx = (self.shift * i for i in divmod(tap, self.k))
            source, weight = frame[..., qy:qy + self.h, qx:qx + self.w], kernels[:, tap, None, None]
            out = source * weight if out is None else out.addcmul_(source, weight)
        return out

    def image_kernels(self, frame: Tensor, kernels: Tensor) -> list[Tensor]:
        core = self.core(frame)
        batch, channels, phases = core.shape[:3]
        # a whole-image shift of d px is a shift of d/s blocks within every phase
        out = apply_image_kernels(core.reshape(batch, channels * phases, self.h, self.w), kernels, self.shift)
        return [o.view(o.shape[0], channels, phases, self.h, self.w) for o in out]

    def composite(self, candidates: list[Tensor], masks: Tensor) -> Tensor:
        batch = max(masks.shape[0], *(c.shape[0] for c in candidates))
        channels, phases = candidates[0].shape[1:3]
        cores = [self.core(c) for c in candidates]
        if torch.compiler.is_compiling():  # the interior only: `_planning_step` writes it into a padded buffer
            return composite(cores, masks[:, :, None])
        out = masks.new_zeros(batch, channels, phases, self.h + 2 * self.r, self.w + 2 * self.r)
        composite(cores, masks[:, :, None], out=self.core(out))
        return out

    def renormalise_(self, frame: Tensor) -> None:
        renormalise_(self.core(frame)[:, 3:], dims=(-3, -2, -1))


# ----------------------------------------------------------------------------------------------------------
# 5. The recurrent roll-out shared by all five predictors


class Rollout(NamedTuple):
    images: Tensor  # (B, T, 3, H, W) predicted frames C0 .. C0+T-1
    pixel_dists: Tensor  # (B, T, P, H, W)
    states: Tensor  # (B, T, S) predicted states at the same frames (for the training state loss)


class StepOutputs(NamedTuple):
    """Where a compiled planning step writes its results (see `_planning_step`)."""

    frame: Tensor  # (B, 3+P, s*s, h+2r, w+2r) a zero-bordered phase frame; the step writes its interior
    image: Tensor | None  # (B, 3, H, W); None: not stored
    maps: Tensor  # (B, P, H, W)


class Heads(NamedTuple):
    masks: Tensor  # (B, M, H/s, W/s), softmax over M
    kernels: list  # per-pixel kernels, each (B, k*k, H/s, W/s), softmax over k*k


class AdvectionPredictor(VideoPredictor):
    """Trunk + heads. A subclass says how many masks and per-pixel kernels it needs (`head_sizes`) and how
    it composites the next frame (`composite`); one 1x1 conv predicts all of them.

    Step k (k = 0 .. C0+T-2) takes frame k, state k and action k and predicts frame k+1 and state k+1.
    Frames k < C0 are real; later ones are the model's own predictions (or, under scheduled sampling,
    ground truth with probability `sampling_prob` per sample). The "anchor" I_0 of the skip connections is
    the latest real frame, min(k, C0-1): the last context frame once planning begins, never a future frame.
    """

    Config: ClassVar[type[Config]] = Config
    batch_one_context: ClassVar[bool] = True
    can_skip_images: ClassVar[bool] = True
    history_frames: ClassVar[int] = 1  # past frames the compositing looks at (sna-general: its window)

    def __init__(self, config: Config):
        super().__init__()
        keep_freed_memory()  # a step's buffers are reused, not page-faulted in again (vmpc/malloc.py)
        self.config = config  # with `checkpoint`, vmpc.checkpoint.build resolved it and loads the weights
        self.context_frames = config.context_frames
        self.trunk = Trunk(config)
        feat, bott = config.widths[-1], config.widths[len(config.widths) // 2]
        self.state_head = nn.Sequential(  # residual next state from state, action and the pooled bottleneck
            nn.Linear(config.state_dim + config.action_dim + bott, 32), nn.ReLU(),
            nn.Linear(32, config.state_dim))
        self.num_masks, self.num_kernels = self.head_sizes(config)
        taps = config.dna_kernel ** 2
        self.head = PointwiseConv(feat, self.num_masks + self.num_kernels * taps)
        init_identity(self.head.bias.data[self.num_masks:].view(self.num_kernels, taps), config.dna_kernel)
        self.build_extra_heads(feat, bott)
        device = config.device
        if device == "auto":
            device = "cuda" if torch.cuda.is_available() else "cpu"
        self.to(device)
        self._compiled = None  # torch.compile of `_planning_step`, made on first use
        self.checkpoint_metadata = {}

    # --- what a subclass defines ----------------------------------------------------------------------------
    def head_sizes(self, config: Config) -> tuple[int, int]:
        """(masks, per-pixel kernels) predicted each step."""
        raise NotImplementedError

    def build_extra_heads(self, features: int, bottleneck: int) -> None:
        """Heads beyond the per-pixel ones (CDNA's whole-image kernels)."""

    def composite(self, out: TrunkOutput, current: Tensor, anchor: Tensor, history: list[Tensor],
                  frames: FullFrames) -> Tensor:
        """Next frame from the trunk output, the current frame, the anchor I_0 and the window of past frames
        (oldest first, ending with `current`), each (B or 1, 3+P, H, W) as stored by `frames`, whose
        methods do the transforming and compositing."""
        raise NotImplementedError

    # --- the per-pixel heads --------------------------------------------------------------------------------
    def heads(self, out: TrunkOutput) -> Heads:
        with torch.autocast(out.features.device.type, enabled=False):  # bf16 logits: visibly worse kernels
            logits = self.head(out.features.float())  # (B, M + K*k*k, H/s, W/s)
        batch, _, height, width = logits.shape
        masks = torch.softmax(logits[:, :self.num_masks], dim=1, dtype=torch.float32)  # one per s x s block
        taps = self.config.dna_kernel ** 2
        kernels = logits[:, self.num_masks:].reshape(batch, self.num_kernels, taps, height, width)
        kernels = torch.softmax(kernels, dim=2, dtype=torch.float32)  # transition probabilities
        return Heads(masks, list(kernels.unbind(1)))

    # --- the roll-out ---------------------------------------------------------------------------------------
    def forward(self, images, states, actions, pixel_dists=None, *, ground_truth=None,
                sampling_prob=0.0, with_images=True) -> Prediction:
        """`with_images=False`: Prediction(None, pixel_dists); without autograd the roll-out then stores no
        predicted frames (the planner's candidates: their costs read only the pixel maps)."""
        self._check_lengths(images, states, actions)
        chunk, batch = self.config.inference_chunk, actions.shape[0]
        if torch.is_grad_enabled() or not chunk or batch <= chunk:
            rollout = self.forward_with_states(images, states, actions, pixel_dists, ground_truth=ground_truth,
                                               sampling_prob=sampling_prob, with_images=with_images)
            return Prediction(rollout.images if with_images else None, rollout.pixel_dists)
        # Planning: `chunk` action sequences at a time bound the memory of a step; every chunk writes its
        # slice of the preallocated output.
        out = self._empty_rollout(images, states, actions, pixel_dists, with_images)
        for start in range(0, batch, chunk):
            part = slice(start, start + chunk)
            inputs = [t if t is None or t.shape[0] == 1 else t[part]  # batch 1 is shared by all chunks
                      for t in (images, states, pixel_dists, ground_truth)]
            self.forward_with_states(inputs[0], inputs[1], actions[part], inputs[2], ground_truth=inputs[3],
                                     sampling_prob=sampling_prob, with_images=with_images,
                                     out=Rollout(*(None if t is None else t[part] for t in out)))
        return Prediction(out.images, out.pixel_dists)

    def _check_lengths(self, images, states, actions) -> None:
        c0 = self.context_frames
        if images.shape[1] < c0 or states.shape[1] < c0 or actions.shape[1] < c0:
            raise ValueError(f"need {c0} context frames and states and >= {c0} actions (got "
                             f"{images.shape[1]}, {states.shape[1]}, {actions.shape[1]})")

    def _empty_rollout(self, images, states, actions, pixel_dists, with_images=True) -> Rollout:
        batch, steps = actions.shape[0], actions.shape[1] - self.context_frames + 1
        maps = 0 if pixel_dists is None else pixel_dists.shape[1]
        size = images.shape[-2:]
        dtype = torch.promote_types(images.dtype, torch.float32)  # what the float32 compositing returns
        return Rollout(images.new_empty(batch, steps, 3, *size, dtype=dtype) if with_images else None,
                       images.new_empty(batch, steps, maps, *size, dtype=dtype),
                       states.new_empty(batch, steps, states.shape[-1], dtype=torch.float32))

    def forward_with_states(self, images, states, actions, pixel_dists=None, *, ground_truth=None,
                            ground_truth_states=None, sampling_prob=0.0, out: Rollout | None = None,
                            with_images=True) -> Rollout:
        """images (B|1, C0, 3, H, W); states (B|1, C0, S); actions (B, C0+T-1, A);
        pixel_dists (B|1, P, H, W) at frame C0-1 or None; ground_truth (B, >=C0+T-1, 3, H, W) true frames
        0.. and ground_truth_states (B, >=C0+T-1, S) for scheduled sampling. Images of batch 1 are
        expanded against a batch of action sequences only where they first differ. `out`: tensors of the
        result's shapes to write it into. `with_images=False`: planning stores no predicted frames (the
        result's images are None; with autograd they are kept regardless)."""
        self._check_lengths(images, states, actions)
        c0 = self.context_frames
        steps = actions.shape[1]
        batch = actions.shape[0]
        height, width = images.shape[-2:]
        device = actions.device
        if pixel_dists is None:
            pixel_dists = images.new_zeros(images.shape[0], 0, height, width)
        # While the past actions are shared by the whole batch, the warm-up runs once at batch 1.
        shared = images.shape[0] == 1 and bool((actions[:, :c0 - 1] == actions[:1, :c0 - 1]).all())
        use_truth = None
        if ground_truth is not None and sampling_prob > 0:
            use_truth = torch.rand(steps, batch, device=device) < sampling_prob  # per step, per sample
        # Without autograd the frames are stored as pixel phases (same numbers, fewer copies).
        planning = not torch.is_grad_enabled() and use_truth is None and PhaseFrames.applies(self.config)
        frames = (PhaseFrames if planning else FullFrames)(self.config, height, width)
        if planning:  # each step writes its frame into the result (autograd needs the list and a stack)
            out = out if out is not None else self._empty_rollout(images, states, actions, pixel_dists,
                                                                   with_images)
        else:
            out_images, out_maps, out_states = [], [], []

        memory, history = None, []
        anchor, buffers = None, None
        frame, image, state = None, None, None
        for k in range(steps):
            if k < c0:
                image, state = images[:, k], states[:, k]
                # Pixel maps are only known at the last context frame; earlier context frames carry the same
                # P_0 (so that sna-general's window over them moves probability mass, not zeros).
                frame = frames.frame(torch.cat(broadcast_batch(image, pixel_dists.to(image.dtype)), 1))
                anchor = frame
                if history:  # the real context frame replaces the model's guess of it
                    history[-1] = frame
                else:
                    history = [frame]
            elif use_truth is not None:
                frame, state = self._sample(frame, state, ground_truth, ground_truth_states, use_truth, k)
                image = frame[:, :3]
                history[-1] = frame
            action = actions[:1, k] if shared and k < c0 - 1 else actions[:, k]
            window = ([anchor] * self.history_frames + history)[-self.history_frames:]
            t = k - (c0 - 1)  # index of the predicted frame; < 0: a context frame's own prediction
            # From the last context frame on, every planning step is one compiled graph (which also unpacks
            # the frame's pixel phases into full images). A graph is compiled for one set of shapes and
            # strides, so its inputs come at the full batch and contiguous: at the last context frame the
            # state, frame window and first-layer memory are still the shared batch-1 context.
            compiled = (self._compiled_step() if planning and k >= c0 - 1 and memory is not None
                        and batch >= COMPILE_MIN_BATCH else None)
            if compiled is not None:
                memory = [(full_batch(h, batch), full_batch(c, batch)) for h, c in memory]
                window = [full_batch(f, batch) for f in window]  # (no copy once a frame is the model's own)
                if buffers is None:
                    # Frames rotate through zero-bordered buffers that the compiled step writes the interior
                    # of; one more than the window, so that no buffer is written while a step still reads it.
                    buffers = [torch.zeros_like(window[-1], dtype=out.pixel_dists.dtype)  # float32, as eager
                               for _ in range(self.history_frames + 1)]
                frame = buffers[t % len(buffers)]
                into = StepOutputs(frame, None if out.images is None else out.images[:, t], out.pixel_dists[:, t])
                # (window[-1] is the current frame)
                state, memory = compiled(full_batch(state, batch), action, memory, window[-1], anchor, window,
                                         frames, into)
                history = (history + [frame])[-self.history_frames:]
                image, out.states[:, t] = into.image, state  # (the image for an eager step after a fallback)
                continue
            if image is None:  # after a compiled step that stored no image
                image = frames.image(frame)
            frame, state, memory = self._step(image, state, action, memory, frame, anchor, window, frames)
            history = (history + [frame])[-self.history_frames:]
            if planning:
                if t >= 0:  # (a context frame's own prediction is not used: the next step reads the real one)
                    image = frames.image(frame, out=None if out.images is None else out.images[:, t])
                    frames.maps(frame, out=out.pixel_dists[:, t])
                    out.states[:, t] = state
                continue
            image = frames.image(frame)
            if t >= 0:
                out_images.append(image)
                out_maps.append(frames.maps(frame))
                out_states.append(state)
        if planning:
            return out
        rollout = Rollout(torch.stack(out_images, 1), torch.stack(out_maps, 1), torch.stack(out_states, 1))
        if out is None:
            return rollout
        for result, part in zip(out, rollout, strict=True):
            if result is not None:  # (no images with_images=False)
                result.copy_(part)
        return out

    def _step(self, image, state, action, memory, frame, anchor, window, frames):
        """One step of the roll-out: frame k, state k, action k -> frame k+1, state k+1, new memory."""
        with self._autocast(action.device):  # trunk and heads; the compositing itself runs in float32
            trunk_out, memory = self.trunk(image, state, action, memory)
            frame = self.composite(trunk_out, frame, anchor, window, frames)  # next frame, 3+P channels
        frames.renormalise_(frame)
        pooled = trunk_out.bottleneck.float().mean((-2, -1))
        state_in = torch.cat(broadcast_batch(state.float(), action.float(), pooled), 1)
        state = broadcast_batch(state, state_in)[0] + self.state_head(state_in)  # residual next state
        return frame, state, memory

    def _planning_step(self, state, action, memory, frame, anchor, window, frames, into: StepOutputs):
        """`_step` from a padded phase frame, writing in place: the new frame into the interior of the
        zero-bordered `into.frame`, its image and pixel maps as full frames into `into.image` and `into.maps`
        (views of the result); -> (state, memory). Writing into the result (not returning tensors to copy
        there) and leaving the border alone (not padding again) each save a pass over the frame."""
        image = frames.image(frame)  # the trunk's input, unpacked from the phases
        frame, state, memory = self._step(image, state, action, memory, frame, anchor, window, frames)
        frames.core(into.frame).copy_(frames.core(frame))
        if into.image is not None:
            frames.image(frame, out=into.image)
        frames.maps(frame, out=into.maps)
        return state, memory

    def _compiled_step(self):
        """`_planning_step` through torch.compile (config `compile`), or None: not asked for, or compiling
        failed once in this process (then roll-outs stay eager, with one warning)."""
        if not self.config.compile or _COMPILE_FAILED:
            return None
        if self._compiled is None:
            _raise_recompile_limit()
            self._compiled = torch.compile(self._planning_step, dynamic=False, options=_inductor_options())
        return self._guarded_compiled

    def _guarded_compiled(self, *args):
        global _COMPILE_FAILED
        try:
            return self._compiled(*args)
        except torch.OutOfMemoryError:
            raise
        except Exception as error:  # a missing C++ compiler, an unsupported backend: eager is correct
            result = self._planning_step(*args)  # a genuine error (bad input) raises here, as it would eager
            _COMPILE_FAILED = True
            first_line = str(error).splitlines()[0] if str(error) else ""
            warnings.warn(f"torch.compile of the planning step failed ({type(error).__name__}: {first_line}); "
                          "planning runs eager", stacklevel=2)
            return result

    def _sample(self, frame, state, ground_truth, ground_truth_states, use_truth, k):
        """Scheduled sampling: per sample, the true frame (and state) instead of the model's own."""
        pick = use_truth[k][:, None]
        image = torch.where(pick[:, :, None, None], ground_truth[:, k].to(frame.dtype), frame[:, :3])
        frame = torch.cat([image, frame[:, 3:]], 1)
        if ground_truth_states is not None:
            state = torch.where(pick, ground_truth_states[:, k].to(state.dtype), state)
        return frame, state

    def _autocast(self, device):
        if self.config.autocast == "bf16" or (self.config.autocast == "auto" and fast_bf16(device)):
            return torch.autocast(device.type, dtype=torch.bfloat16)
        return contextlib.nullcontext()


def _cpu_has_native_bf16() -> bool:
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


def init_identity(bias: Tensor, k: int) -> None:
    """bias (n, k*k): favour the centre tap, so softmax kernels start close to the identity."""
    bias.zero_()
    bias[:, (k * k) // 2] = 4.0


# ----------------------------------------------------------------------------------------------------------
# 6. The five predictors


class DNA(AdvectionPredictor):
    """Î_{t+1} = M_1 I_t + sum_{i=2..N} M_i DNA_i(I_t): N masks incl. the untransformed previous frame."""

    name = "dna"

    def head_sizes(self, config):
        return config.num_masks, config.num_masks - 1

    def composite(self, out, current, anchor, history, frames):
        masks, kernels = self.heads(out)
        return frames.composite(transformed(current, kernels, frames), masks)


def transformed(frame: Tensor, kernels: list[Tensor], frames: FullFrames) -> list[Tensor]:
    """A frame's DNA candidates: itself, then one per-pixel-kernel transform per kernel."""
    return [frame] + [frames.pixel_kernels(frame, kernel) for kernel in kernels]


class CDNAConfig(Config):
    num_masks: int | None = Field(4, ge=1, description="N: whole-image kernels (and masks) per step")


class CDNA(AdvectionPredictor):
    """Î_{t+1} = sum_i M_i (K_i * I_t): N normalised whole-image kernels from the bottleneck."""

    name = "cdna"
    Config = CDNAConfig

    def head_sizes(self, config):
        return config.num_masks, 0

    def build_extra_heads(self, features, bottleneck):
        side = self.config.image_size // (self.config.lstm_stride * 2 ** (len(self.config.widths) // 2))
        n, taps = self.config.num_masks, self.config.dna_kernel ** 2
        self.image_kernel_head = nn.Linear(bottleneck * side * side, n * taps)
        init_identity(self.image_kernel_head.bias.data.view(n, taps), self.config.dna_kernel)

    def composite(self, out, current, anchor, history, frames):
        k, n = self.config.dna_kernel, self.config.num_masks
        with torch.autocast(out.bottleneck.device.type, enabled=False):
            logits = self.image_kernel_head(out.bottleneck.float().flatten(1)).view(-1, n, k * k)
        kernels = torch.softmax(logits, -1, dtype=torch.float32).view(-1, n, k, k)  # each sums to 1
        return frames.composite(frames.image_kernels(current, kernels), self.heads(out).masks)


class SNA(AdvectionPredictor):
    """Paper eq. 2: Î_{t+1} = M_{N+1} I_0 + sum_i M_i Ĩ_t^(i) (Ĩ_t: DNA candidates); the skip also carries
    P_0, so a pixel that the arm occludes can come back."""

    name = "sna"

    def head_sizes(self, config):
        return config.num_masks + 1, config.num_masks - 1

    def composite(self, out, current, anchor, history, frames):
        masks, kernels = self.heads(out)
        return frames.composite(transformed(current, kernels, frames) + [anchor], masks)


class SNATransformed(AdvectionPredictor):
    """SNA with Ĩ_0 (I_0 moved by its own predicted per-pixel kernel) in place of I_0."""

    name = "sna-transformed"

    def head_sizes(self, config):
        return config.num_masks + 1, config.num_masks  # the last kernel moves I_0

    def composite(self, out, current, anchor, history, frames):
        masks, kernels = self.heads(out)
        skip = frames.pixel_kernels(anchor, kernels[-1])
        return frames.composite(transformed(current, kernels[:-1], frames) + [skip], masks)


class SNAGeneralConfig(Config):
    window: int = Field(3, ge=1, description="past frames j = t-window+1 .. t the masks see (eq. 1)")


class SNAGeneral(AdvectionPredictor):
    """Paper eq. 1: Î_{t+1} = sum_j sum_i M_{i,j} Ĩ_j^(i) over the past `window` frames, each with its own
    N-1 kernels; frames before I_0 reuse I_0 (and P_0)."""

    name = "sna-general"
    Config = SNAGeneralConfig

    @property
    def history_frames(self) -> int:
        return self.config.window

    def head_sizes(self, config):
        return config.num_masks * config.window, (config.num_masks - 1) * config.window

    def composite(self, out, current, anchor, history, frames):
        masks, kernels = self.heads(out)
        per_frame = len(kernels) // len(history)
        candidates = []
        for j, frame in enumerate(history):  # oldest first
            candidates += transformed(frame, kernels[j * per_frame:(j + 1) * per_frame], frames)
        return frames.composite(candidates, masks)
