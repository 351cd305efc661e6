"""`global-kernel`: the smallest video predictor that trains with `vmpc train`, loads from a recipe's
`checkpoint:` and plans with `vmpc run`, written against the public interface only.

Each predicted step, one k x k kernel (a softmax over its taps, so it moves probability mass without
creating any) is computed from the action and the pooled features of the current frame, and applied to the
whole frame and to every designated-pixel map. It is a one-kernel CDNA without masks: it can learn how the
picture shifts on average when the arm moves, not that one object moves apart from the rest. It shows the
interface; it is not a model to plan pushes with.

What makes it a first-class predictor:
- a `Config` with a `checkpoint` path field: `registry.create` then builds it from a trained file (the
  architecture from the file, the weights loaded) - the predictor never reads the file itself;
- `runtime_fields`: the options a recipe may change for a trained checkpoint (here only `device`);
- `forward(images, states, actions, pixel_dists, *, ground_truth, sampling_prob)` returning a `Prediction`,
  with scheduled sampling, which is all `vmpc train` calls.
"""

from __future__ import annotations

from typing import ClassVar

import torch
import torch.nn.functional as F
from pydantic import Field, field_validator
from torch import Tensor, nn

from vmpc.interfaces import ComponentConfig, Prediction, VideoPredictor, path_field


class GlobalKernel(VideoPredictor):
    name = "global-kernel"
    context_frames = 1  # the current frame is all it looks at

    class Config(ComponentConfig):
        runtime_fields: ClassVar[tuple[str, ...]] = ("device",)

        image_size: int = Field(64, ge=8, description="square frame size (px)")
        action_dim: int = Field(3, ge=1, description="action dimensions (dx, dy, lift)")
        kernel: int = Field(5, ge=1, description="odd size of the kernel applied each step (px)")
        width: int = Field(8, ge=1, description="channels of the frame encoder")
        device: str = Field("cpu", description="cpu, cuda or auto")
        checkpoint: str | None = path_field(None, description="trained weights (.pt written by vmpc train)")

        @field_validator("kernel")
        @classmethod
        def _odd(cls, value: int) -> int:
            if value % 2 == 0:
                raise ValueError(f"must be odd (got {value})")
            return value

    def __init__(self, config: GlobalKernel.Config):
        super().__init__()
        self.config = config
        self.image_size, self.action_dim = config.image_size, config.action_dim
        w, taps = config.width, config.kernel**2
        self.encoder = nn.Sequential(nn.Conv2d(3, w, 5, stride=4, padding=2), nn.ReLU(),
                                     nn.Conv2d(w, w, 3, stride=2, padding=1), nn.ReLU())
        self.kernel_head = nn.Linear(w + config.action_dim, taps)
        with torch.no_grad():  # start as the identity: every step copies the frame
            self.kernel_head.weight.mul_(0.01)
            self.kernel_head.bias.zero_()
            self.kernel_head.bias[taps // 2] = 5.0
        device = config.device
        if device == "auto":
            device = "cuda" if torch.cuda.is_available() else "cpu"
        self.to(device)

    def step_kernels(self, frame: Tensor, action: Tensor) -> Tensor:  # (B, 3, H, W), (B, A) -> (B, k, k)
        features = self.encoder(frame).mean((-2, -1))  # (B, width)
        logits = self.kernel_head(torch.cat([features, action], dim=-1))  # (B, k*k)
        k = self.config.kernel
        return torch.softmax(logits, dim=-1).view(-1, k, k)

    @staticmethod
    def apply(kernels: Tensor, x: Tensor) -> Tensor:  # (B, k, k), (B, C, H, W) -> (B, C, H, W)
        b, c, h, w = x.shape
        k = kernels.shape[-1]
        weight = kernels[:, None].expand(b, c, k, k).reshape(b * c, 1, k, k)  # one kernel per image
        out = F.conv2d(x.reshape(1, b * c, h, w), weight, padding=k // 2, groups=b * c)
        return out.view(b, c, h, w)

    def forward(self, images, states, actions, pixel_dists=None, *, ground_truth=None,
                sampling_prob=0.0) -> Prediction:
        # images (B, 1, 3, H, W), actions (B, T, A), pixel_dists (B, P, H, W) -> T predicted steps
        frame = images[:, -1]
        maps = pixel_dists if pixel_dists is not None else frame.new_zeros(frame.shape[0], 0, *frame.shape[-2:])
        frames, moved = [], []
        for t in range(actions.shape[1]):
            if ground_truth is not None and t > 0 and sampling_prob > 0:
                feed = torch.rand(frame.shape[0], 1, 1, 1, device=frame.device) < sampling_prob
                frame = torch.where(feed, ground_truth[:, t], frame)  # scheduled sampling
            kernels = self.step_kernels(frame, actions[:, t].to(frame.dtype))
            frame = self.apply(kernels, frame)
            if maps.shape[1]:  # no designated pixels (e.g. a training batch without pixel labels): no maps
                maps = self.apply(kernels, maps)
            frames.append(frame)
            moved.append(maps)
        return Prediction(torch.stack(frames, 1), torch.stack(moved, 1))
