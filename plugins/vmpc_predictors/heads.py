"""The five predictors. Each differs from the others only in its heads (`head_sizes`, CDNA's whole-image
kernels) and in `composite`: dna · cdna · sna (paper eq. 2) · sna-transformed · sna-general (paper eq. 1).
"""

from __future__ import annotations

from typing import ClassVar, Literal

import torch
from pydantic import Field
from torch import Tensor, nn

from vmpc_predictors.config import Config
from vmpc_predictors.kernels import FullFrames
from vmpc_predictors.predictor import AdvectionPredictor, init_identity


class DNA(AdvectionPredictor):
    """Î_{t+1} = M_1 I_t + sum_{i=2..N} M_i DNA_i(I_t): N masks incl. the untransformed previous frame."""

    name = "dna"

    def head_sizes(self, config):
        return config.num_masks, config.num_masks - 1

    def composite(self, out, current, anchor, history, frames):
        masks, kernels = self.heads(out, frames)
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
        return frames.composite(frames.image_kernels(current, kernels), self.heads(out, frames).masks)


class SNAConfig(Config):
    runtime_fields: ClassVar[tuple[str, ...]] = (*Config.runtime_fields, "skip")

    skip: Literal["learned", "dropped"] = Field(
        "learned", description="dropped: an ablation of a trained SNA (a recipe may set it for a checkpoint): the "
                               "skip's mask is dropped and the other masks renormalised, as a softmax without "
                               "the skip's logit, so nothing is copied from I_0")


class SNA(AdvectionPredictor):
    """Paper eq. 2: Î_{t+1} = M_{N+1} I_0 + sum_i M_i Ĩ_t^(i) (Ĩ_t: DNA candidates); the skip also carries
    P_0, so a pixel that the arm occludes can come back."""

    name = "sna"
    Config = SNAConfig

    def head_sizes(self, config):
        return config.num_masks + 1, config.num_masks - 1

    def composite(self, out, current, anchor, history, frames):
        masks, kernels = self.heads(out, frames)
        candidates = transformed(current, kernels, frames)
        if self.config.skip == "dropped":
            kept = masks[:, :-1]
            return frames.composite(candidates, kept / kept.sum(1, keepdim=True).clamp_min(1e-12))
        return frames.composite(candidates + [anchor], masks)


class SNATransformed(AdvectionPredictor):
    """SNA with Ĩ_0 (I_0 moved by its own predicted per-pixel kernel) in place of I_0."""

    name = "sna-transformed"

    def head_sizes(self, config):
        return config.num_masks + 1, config.num_masks  # the last kernel moves I_0

    def composite(self, out, current, anchor, history, frames):
        masks, kernels = self.heads(out, frames)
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
        masks, kernels = self.heads(out, frames)
        per_frame = len(kernels) // len(history)
        candidates = []
        for j, frame in enumerate(history):  # oldest first
            candidates += transformed(frame, kernels[j * per_frame:(j + 1) * per_frame], frames)
        return frames.composite(candidates, masks)
