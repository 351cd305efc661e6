"""What both built-in costs share: contract each predicted pixel map with a per-goal (H, W) kernel, then sum
the per-step values over the horizon and the designated pixels with time and pixel weights.

The contraction is one matrix-vector product per designated pixel on a strided view, so the (B, T, P, H, W)
maps are read once and never permuted or copied (an einsum or a block-diagonal GEMM was 2.4x slower for
P = 3); the kernel is cached for the last goals seen (the goals are fixed for a whole episode, while the
cost is called once per CEM iteration).
"""

from __future__ import annotations

import torch
from pydantic import Field
from torch import Tensor

from vmpc.interfaces import ComponentConfig, PlanningCost


class GoalKernelCost(PlanningCost):
    """Base class: subclasses define `goal_kernel` (one map per goal) and optionally `per_step`."""

    class Config(ComponentConfig):
        final_step_weight: float = Field(
            0.0, ge=0, description="extra weight on the last predicted step (the step's weight is 1 + this)")

    def __init__(self, config: GoalKernelCost.Config):
        self.config = config
        self._cache_key = None
        self._cache_kernel = None  # (P, H*W)

    def goal_kernel(self, goals: Tensor, height: int, width: int) -> Tensor:  # (P, H, W)
        raise NotImplementedError

    def per_step(self, contracted: Tensor) -> Tensor:  # (B, T, P) -> (B, T, P)
        return contracted

    def kernel(self, goals, height: int, width: int, device, dtype) -> Tensor:  # (P, H*W), cached
        goals = torch.as_tensor(goals, dtype=torch.float64).reshape(-1, 2).cpu()
        key = (tuple(goals.flatten().tolist()), height, width, str(device), dtype)
        if key != self._cache_key:
            kernel = self.goal_kernel(goals, height, width)  # (P, H, W) float64 on the CPU
            self._cache_kernel = kernel.reshape(kernel.shape[0], -1).to(device=device, dtype=dtype)
            self._cache_key = key
        return self._cache_kernel

    def contract(self, pixel_dists: Tensor, goals) -> Tensor:  # (B, T, P, H, W) -> (B, T, P)
        b, t, p, h, w = pixel_dists.shape
        kernel = self.kernel(goals, h, w, pixel_dists.device, pixel_dists.dtype)
        if kernel.shape[0] != p:
            raise ValueError(f"{p} pixel maps but {kernel.shape[0]} goals")
        flat = pixel_dists.reshape(b * t, p, h * w)
        return torch.stack([flat[:, i] @ kernel[i] for i in range(p)], dim=-1).reshape(b, t, p)

    def __call__(self, pixel_dists: Tensor, goals, weights=None) -> Tensor:  # (B,)
        values = self.per_step(self.contract(pixel_dists, goals))  # (B, T, P)
        _, t, p = values.shape
        time_weights = torch.ones(t, dtype=values.dtype, device=values.device)
        time_weights[-1] += self.config.final_step_weight
        return torch.einsum("btp,t,p->b", values, time_weights, pixel_weights(weights, values))


def pixel_weights(weights, values: Tensor) -> Tensor:  # (P,) on values' device; values (..., P)
    """The per-designated-pixel weights: ones by default, else `weights` checked against P."""
    p = values.shape[-1]
    if weights is None:
        return torch.ones(p, dtype=values.dtype, device=values.device)
    out = torch.as_tensor(weights, dtype=values.dtype, device=values.device).reshape(-1)
    if out.numel() != p:
        raise ValueError(f"{out.numel()} pixel weights for {p} designated pixels")
    return out


def pixel_grid(height: int, width: int) -> tuple[Tensor, Tensor]:  # rows (H, 1), cols (1, W), float64
    rows = torch.arange(height, dtype=torch.float64).reshape(-1, 1)
    cols = torch.arange(width, dtype=torch.float64).reshape(1, -1)
    return rows, cols
