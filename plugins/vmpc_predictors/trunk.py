"""The conv-LSTM trunk every predictor shares: layer-normalised conv-LSTM cells in a U-Net encoder-decoder,
with action and state tiled in at the bottleneck."""

from __future__ import annotations

from typing import NamedTuple

import torch
import torch.nn.functional as F
from torch import Tensor, nn

from vmpc_predictors.config import Config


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
    float32 for the (200, 16, 32, 32) planning batch. Eager, the bias is added in place after the matmul: the
    same numbers as baddbmm, which with a channels-last input (the trunk's features) spends longer copying
    than multiplying. Same parameters (and state-dict keys) as nn.Conv2d."""

    def __init__(self, in_channels: int, out_channels: int):
        super().__init__(in_channels, out_channels, 1)

    def forward(self, x: Tensor) -> Tensor:
        batch, channels, height, width = x.shape
        weight = self.weight[None, :, :, 0, 0].to(x.dtype).expand(batch, -1, -1)
        bias = self.bias[None, :, None].to(x.dtype)
        x = x.reshape(batch, channels, height * width)
        if torch.compiler.is_compiling():  # the compiler adds the bias in the consumer's pass (the softmax)
            return (torch.bmm(weight, x) + bias).view(batch, -1, height, width)
        return torch.bmm(weight, x).add_(bias).view(batch, -1, height, width)


def full_batch(t: Tensor, batch: int) -> Tensor:
    """`t` as a contiguous tensor of `batch` rows (a batch-1 tensor copied out)."""
    return t.expand(batch, *t.shape[1:]).contiguous()


def broadcast_batch(*tensors: Tensor) -> list[Tensor]:
    """Expand batch-1 tensors to the largest batch (planning runs the shared context once, at B=1)."""
    batch = max(t.shape[0] for t in tensors)
    return [t if t.shape[0] == batch else t.expand(batch, *t.shape[1:]) for t in tensors]


class TrunkOutput(NamedTuple):
    features: Tensor  # (B, widths[-1], H/head_stride, W/head_stride) for the per-pixel heads
    bottleneck: Tensor  # (B, widths[L//2], h, w) bottleneck output, for whole-image heads and the state


class Trunk(nn.Module):
    """Conv-LSTM encoder-decoder with U-Net skips; action and state are tiled in at the bottleneck.

    image (H) as lstm_stride x lstm_stride patches (space-to-depth) -> conv -> H/lstm_stride -> conv-LSTMs
    widths[0..n-1], each level halving the resolution -> bottleneck conv-LSTM widths[n] (+ tiled action and
    state) -> decoder conv-LSTMs widths[n+1..2n], each doubling it and seeing the encoder layer of its
    resolution -> transposed convs up to H/head_stride.
    """

    def __init__(self, config: Config):
        super().__init__()
        widths, k, ln = config.widths, config.kernel_size, config.layer_norm
        self.levels = len(widths) // 2
        # Patchify stem: one conv over the image's space-to-depth patches (the frame layout makes them,
        # `FullFrames.patches`). Much cheaper on CPU than strided convs over a 3-channel 64x64 image, for the
        # same receptive field. (The Identity keeps the conv's state-dict key `stem.1`.)
        stride = config.lstm_stride
        self.stem = nn.Sequential(nn.Identity(), nn.Conv2d(3 * stride * stride, widths[0], k, padding=k // 2),
                                  nn.ReLU())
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

    def forward(self, patches: Tensor, state: Tensor, action: Tensor, memory: list | None):
        # patches (B, 3*L*L, H/L, W/L): the image space-to-depth, L = lstm_stride (F.pixel_unshuffle(image, L));
        # state (B, S); action (B, A); memory: per-layer (h, c) or None
        memory = memory or [None] * len(self.cells)
        new_memory, skips = [], []
        x = self.stem(patches)  # (B, w0, H/lstm_stride, W/lstm_stride)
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
        if len(self.up) and not torch.compiler.is_compiling():
            # oneDNN's transposed convolution takes a channels-last input without reordering it, for the same
            # numbers in two-thirds of the time on CPU; the 1x1 head reads its channels-last output as it is
            x = x.contiguous(memory_format=torch.channels_last)
        features = self.up(x)  # (B, w_last, H/head_stride, W/head_stride)
        return TrunkOutput(features, bottleneck), new_memory
