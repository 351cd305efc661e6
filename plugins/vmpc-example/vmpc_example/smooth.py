"""`smooth-expected-distance`: the paper's expected distance (eq. 3) plus two penalties read off the first
and second moments of each predicted pixel map.

- smoothness: sum over the horizon of |mu_{t+1} - 2 mu_t + mu_{t-1}| (px), the acceleration of the expected
  pixel position. Expected distance alone is indifferent to *how* the object gets near its goal; plans whose
  predicted object path zig-zags (push, pull back, push again) or whose probability mass jumps (a typical
  video-model artefact the optimizer can exploit) get a higher cost, steady pushes a lower one.
- spread: sum over the horizon of sqrt(Var[row] + Var[col]) (px), how smeared the map is. A smeared map means
  the model does not know where the object goes; this makes the planner prefer predictable outcomes.

Both are in pixels like the distance term and use the same per-pixel weights. The cost only sees the
predicted maps, so arm motion that moves no designated pixel is not penalised (the action sequence itself
is outside the PlanningCost interface). The default weights are a starting point, not tuned on a benchmark.
"""

from __future__ import annotations

import torch
from pydantic import Field
from torch import Tensor
from vmpc_costs.expected_distance import ExpectedDistance
from vmpc_costs.goal_grid import pixel_grid, pixel_weights


class SmoothExpectedDistance(ExpectedDistance):
    name = "smooth-expected-distance"

    class Config(ExpectedDistance.Config):
        smoothness_weight: float = Field(0.5, ge=0, description="weight of the summed acceleration (px) of "
                                                                "the expected pixel position")
        spread_weight: float = Field(0.1, ge=0, description="weight of the summed spread "
                                                            "sqrt(Var row + Var col) (px) of each map")

    def __init__(self, config: SmoothExpectedDistance.Config):
        super().__init__(config)
        self._moment_key = None
        self._moment_kernel = None  # (H*W, 3)

    def moment_kernel(self, height: int, width: int, device, dtype) -> Tensor:  # (H*W, 3)
        key = (height, width, str(device), dtype)
        if key != self._moment_key:
            rows, cols = pixel_grid(height, width)
            # centred coordinates keep E[r^2 + c^2] - |mu|^2 from cancelling badly in float32
            rows, cols = (rows - (height - 1) / 2).expand(height, width), (cols - (width - 1) / 2).expand(height, width)
            kernel = torch.stack([rows, cols, rows**2 + cols**2], dim=-1).reshape(height * width, 3)
            self._moment_kernel = kernel.to(device=device, dtype=dtype)
            self._moment_key = key
        return self._moment_kernel

    def __call__(self, pixel_dists: Tensor, goals, weights=None) -> Tensor:  # (B,)
        cost = super().__call__(pixel_dists, goals, weights)
        b, t, p, h, w = pixel_dists.shape
        moments = pixel_dists.reshape(b, t, p, h * w) @ self.moment_kernel(h, w, pixel_dists.device,
                                                                          pixel_dists.dtype)  # (B, T, P, 3)
        mean_px = moments[..., :2]  # (B, T, P, 2) centred (row, col)
        spread_px = (moments[..., 2] - (mean_px**2).sum(-1)).clamp_min(0).sqrt()  # (B, T, P)
        penalty = self.config.spread_weight * spread_px.sum(1)  # (B, P)
        if t >= 3:
            accel_px = mean_px[:, 2:] - 2 * mean_px[:, 1:-1] + mean_px[:, :-2]  # (B, T-2, P, 2)
            penalty = penalty + self.config.smoothness_weight * accel_px.norm(dim=-1).sum(1)
        return cost + penalty @ pixel_weights(weights, penalty)
