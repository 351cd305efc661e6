"""Transformations and compositing: per-pixel kernels (DNA), whole-image kernels (CDNA), mask-weighted sums,
and the two layouts a roll-out stores its frames in. Pure functions and layouts; the tests drive them with
known kernels.

Kernels are gathering: out(p) = sum_o K(o) x(p + o), the same for DNA and CDNA.
"""

from __future__ import annotations

from typing import NamedTuple

import torch
import torch.nn.functional as F
from torch import Tensor

from vmpc_predictors import native
from vmpc_predictors.config import Config

CACHE_LINE = 64  # bytes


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


def spaced_planes(x: Tensor) -> Tensor:
    """x (..., H, W) with the same values, each H x W plane stored one cache line (64 bytes) past the end of
    the one before.

    For compiled code that reads many planes at once (the k*k taps of the per-pixel kernels): planes of a
    power-of-two size, 32 x 32 floats = 4 KiB, all start on the same L1 cache sets, which hold 8 lines each,
    and a loop over 25 of them kept evicting its own lines. Measured on an AVX2 CPU: the compiled planning
    step's taps 2.4x faster with the planes spaced out (docs/predictors.md)."""
    *lead, height, width = x.shape
    flat = F.pad(x.reshape(*lead, height * width), (0, CACHE_LINE // x.element_size()))
    return flat[..., :height * width].view(*lead, height, width)


def tap_softmax(logits: Tensor) -> Tensor:
    """(B, K, k*k, h, w) logits -> kernels: the softmax over the taps (transition probabilities), written
    out: torch.softmax over a middle dimension of the head's strided output copies it first and runs its
    slow non-innermost path (on CPU 1.8x the time). Shifting by the (constant) maximum changes nothing but
    the range."""
    kernels = (logits - logits.amax(2, keepdim=True).detach()).exp()
    return kernels / kernels.sum(2, keepdim=True)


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

    @staticmethod
    def head_outputs(head: torch.nn.Module, features: Tensor, masks: int) -> tuple[Tensor, Tensor]:
        """The 1x1 head on the trunk's features (B, F, h, w) -> the masks (B, masks, h, w), a softmax over
        them, and the kernels' logits (B, K*k*k, h, w)."""
        logits = head(features)
        return torch.softmax(logits[:, :masks], dim=1, dtype=torch.float32), logits[:, masks:]

    @staticmethod
    def kernels(logits: Tensor) -> list[Tensor]:
        """(B, K, k*k, h, w) head logits -> K per-pixel kernels (B, k*k, h, w), each a softmax over its taps."""
        kernels = tap_softmax(logits)
        if torch.compiler.is_compiling():  # the taps' loop reads every kernel plane at once (`spaced_planes`)
            kernels = spaced_planes(kernels)
        return list(kernels.unbind(1))

    def image(self, frame: Tensor, out: Tensor | None = None) -> Tensor:  # -> (B, 3, H, W)
        return frame[:, :3] if out is None else out.copy_(frame[:, :3])

    def maps(self, frame: Tensor, out: Tensor | None = None) -> Tensor:  # -> (B, P, H, W)
        return frame[:, 3:] if out is None else out.copy_(frame[:, 3:])

    def patches(self, frame: Tensor, size: int) -> Tensor:  # -> (B, 3*size*size, H/size, W/size)
        """The frame's image as size x size patches: F.pixel_unshuffle(image, size)."""
        return F.pixel_unshuffle(self.image(frame), size)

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
        if (out is not None and out.stride(-1) == 1 and out.shape == (batch, channels, self.h * s, self.w * s)
                and native.copies_phases(phases)):
            return native.full(phases, s, out)
        pixels = phases.unflatten(2, (s, s)).permute(0, 1, 4, 2, 5, 3)  # (B, C, h, s, w, s)
        if out is None:
            return pixels.reshape(batch, channels, self.h * s, self.w * s)
        out.view(out.shape[0], channels, self.h, s, self.w, s).copy_(pixels)
        return out

    def image(self, frame: Tensor, out: Tensor | None = None) -> Tensor:
        return self._full(self.core(frame)[:, :3], out)

    def maps(self, frame: Tensor, out: Tensor | None = None) -> Tensor:
        return self._full(self.core(frame)[:, 3:], out)

    def patches(self, frame: Tensor, size: int) -> Tensor:
        """Straight from the phases, one copy (the stride s divides `size`, both powers of 2): pixel
        (Y*size + a*s + oy, X*size + b*s + ox) is phase (oy, ox) at block (Y*size/s + a, X*size/s + b)."""
        s, m = self.stride, size // self.stride
        image = self.core(frame)[:, :3]
        if native.copies_phases(image) and not (self.h % m or self.w % m):
            return native.patches(image, s, m)
        batch = image.shape[0]
        blocks = image.reshape(batch, 3, s, s, self.h // m, m, self.w // m, m)  # [c, oy, ox, Y, a, X, b]
        return blocks.permute(0, 1, 5, 2, 7, 3, 4, 6).reshape(batch, 3 * size * size, self.h // m, self.w // m)

    def head_outputs(self, head: torch.nn.Module, features: Tensor,
                     masks: int) -> tuple[Tensor, Tensor | native.HeadRows]:
        """As `FullFrames.head_outputs`; where the C code computes the head (`native.computes_head`), the masks
        come from it and the kernels' logits are left to the one-pass compositing (`native.HeadRows`)."""
        if native.computes_head(head, features, masks):
            rows = native.HeadRows(features, head.weight[:, :, 0, 0], head.bias)
            return native.head(rows.rows(0, masks), softmax=True), rows.rows(masks, rows.weight.shape[0])
        return super().head_outputs(head, features, masks)

    def kernels(self, logits: Tensor | native.HeadRows) -> list[Tensor | native.TapLogits]:
        """As `FullFrames.kernels`; where the one-pass compositing applies, the logits as they are
        (`native.TapLogits`, of a tensor or of rows of the head), which it normalises as it reads them."""
        if isinstance(logits, native.HeadRows):
            taps = self.k * self.k
            return [native.TapLogits(logits.rows(j, j + taps)) for j in range(0, logits.weight.shape[0], taps)]
        if native.applies_to_logits(logits):
            return [native.TapLogits(part) for part in logits.unbind(1)]
        return super().kernels(logits)

    def pixel_kernels(self, frame: Tensor, kernels: Tensor | native.TapLogits) -> Tensor | native.Taps:
        """frame padded (Bx, C, s*s, ...), kernels (B, k*k, h, w) -> (B, C, s*s, h, w) (unpadded); or, where
        the compiled compositing applies, the two as `native.Taps`, which `composite` computes as it sums."""
        if native.applies(frame, kernels):
            return native.Taps(frame, kernels)
        return self._pixel_kernels(frame, kernels)

    def _pixel_kernels(self, frame: Tensor, kernels: Tensor | native.TapLogits) -> Tensor:
        if isinstance(kernels, native.TapLogits):
            logits = native.head(kernels.logits) if isinstance(kernels.logits, native.HeadRows) else kernels.logits
            kernels = tap_softmax(logits[:, None])[:, 0]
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

    def composite(self, candidates: list[Tensor | native.Taps], masks: Tensor) -> Tensor:
        padded = self.w + 2 * self.r
        if masks.dtype == torch.float32 and all(
                isinstance(c, native.Taps) or (c.shape[-1] == padded and native.applies(c)) for c in candidates):
            return native.composite(candidates, masks, self.shift, self.k)  # one pass, the same numbers
        candidates = [self._pixel_kernels(*c) if isinstance(c, native.Taps) else c for c in candidates]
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
