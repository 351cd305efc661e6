"""Gaussian action samplers for CEM-style optimizers.

The optimizer works on raw real-valued vectors of `horizon // repeat` distinct steps x `dim` values (that is
what it refits); `to_actions` turns them into the (n, horizon, 3) actions the predictor and env execute:
each distinct step repeated `repeat` times, dx/dy clipped to +-clip_m, lift rounded and clipped (or 0).
The authors' Sawyer code plans 5 distinct actions x 3 repeats = 15 predicted frames, hence repeat 3.
"""

from __future__ import annotations

import torch
from pydantic import Field
from torch import Tensor

from vmpc.errors import ConfigError
from vmpc.interfaces import ActionSampler, ComponentConfig


def gaussian_samples(mean: Tensor, cov: Tensor, n: int, generator=None) -> Tensor:  # (n, D)
    """n draws of N(mean, cov) via a Cholesky factor, on the generator's device. A covariance that is only
    positive semi-definite (e.g. refitted from fewer elites than dimensions) gets a growing diagonal jitter."""
    device = generator.device if generator is not None else mean.device
    mean = mean.to(device)
    cov64 = cov.to(device=device, dtype=torch.float64)
    scale = cov64.diagonal().abs().mean().clamp_min(1e-12)
    jitter = 0.0
    for _ in range(8):
        eye = torch.eye(cov64.shape[0], dtype=torch.float64, device=device)
        chol, info = torch.linalg.cholesky_ex(cov64 + jitter * eye)
        if int(info) == 0:
            break
        jitter = scale * 1e-6 if jitter == 0.0 else jitter * 10
    else:
        raise ValueError("covariance is not positive definite even with jitter")
    noise = torch.randn(n, mean.numel(), generator=generator, device=device, dtype=torch.float64)
    return (mean.to(torch.float64) + noise @ chol.T).to(mean.dtype)


class GaussianSampler(ActionSampler):
    """Shared machinery; subclasses set `dim`, the per-step initial mean/std and the lift column."""

    class Config(ComponentConfig):
        initial_std_m: float = Field(0.03, gt=0, description="initial std of dx and dy per step (m)")
        clip_m: float = Field(0.035, gt=0, description="executed dx and dy are clipped to +-clip_m (m)")
        repeat: int = Field(3, ge=1, description="each distinct sampled action is executed this many steps; "
                                                 "the horizon must be divisible by it")

    def __init__(self, config: GaussianSampler.Config):
        self.config = config

    def distinct_steps(self, horizon: int) -> int:
        """How many distinct actions a horizon holds; a horizon the repeat does not divide is a recipe error."""
        if horizon < 1 or horizon % self.config.repeat:
            raise ConfigError("repeat", f"must divide the planning horizon (got repeat {self.config.repeat}, "
                                        f"horizon {horizon})")
        return horizon // self.config.repeat

    def step_mean_std(self) -> tuple[list[float], list[float]]:  # per distinct step, `dim` values each
        raise NotImplementedError

    def initial(self, horizon: int) -> tuple[Tensor, Tensor]:  # mean (Td*dim,), cov (Td*dim, Td*dim)
        steps = self.distinct_steps(horizon)
        step_mean, step_std = self.step_mean_std()
        mean = torch.tensor(step_mean, dtype=torch.float32).repeat(steps)
        std = torch.tensor(step_std, dtype=torch.float32).repeat(steps)
        return mean, torch.diag(std**2)

    def shift(self, raw: Tensor, executed: int, horizon: int) -> tuple[Tensor, int]:  # (Td*dim,) -> (Td*dim,), int
        """Drop the distinct steps `executed` actions have used up and append initial-mean steps; also
        returns the actions executed of the (new) first step, which a distinct step of `repeat` actions
        still holds for the rest of (1 of 3 repeats executed: nothing dropped, 1 left over). Values beyond
        what is executed are brought back to its edge (dx 0.2 m to clip_m): the same actions, but a
        distribution centred there can sample both sides of it."""
        steps = self.distinct_steps(horizon)
        k, leftover = divmod(int(executed), self.config.repeat)
        if k >= steps:
            k, leftover = steps, 0
        step_mean, _ = self.step_mean_std()
        rows = self.executable_box(raw.reshape(steps, self.dim))
        tail = torch.tensor(step_mean, dtype=raw.dtype, device=raw.device).expand(k, self.dim)
        return torch.cat([rows[k:], tail]).reshape(-1), leftover

    def sample(self, mean: Tensor, cov: Tensor, n: int, generator=None) -> Tensor:  # (n, Td, dim)
        return gaussian_samples(mean, cov, n, generator).reshape(n, -1, self.dim)

    def lift(self, raw: Tensor) -> Tensor:  # (n, T, dim) -> (n, T, 1) executable lift
        raise NotImplementedError

    def executable_box(self, raw: Tensor) -> Tensor:  # (..., dim): clamped to where to_actions is not flat
        clip = self.config.clip_m
        return torch.cat([raw[..., :2].clamp(-clip, clip), raw[..., 2:]], dim=-1)

    def to_actions(self, raw: Tensor) -> Tensor:  # (n, Td, dim) -> (n, Td*repeat, 3)
        raw = raw.repeat_interleave(self.config.repeat, dim=1)  # (n, T, dim)
        xy = raw[..., :2].clamp(-self.config.clip_m, self.config.clip_m)
        return torch.cat([xy, self.lift(raw)], dim=-1)


class Continuous(GaussianSampler):
    name = "continuous"
    dim = 2

    class Config(GaussianSampler.Config):
        pass

    def step_mean_std(self):
        return [0.0, 0.0], [self.config.initial_std_m] * 2

    def lift(self, raw: Tensor) -> Tensor:  # never lifts, so a lift-trained predictor serves both samplers
        return raw.new_zeros(*raw.shape[:-1], 1)


class HybridLift(GaussianSampler):
    name = "hybrid-lift"
    dim = 3

    class Config(GaussianSampler.Config):
        lift_values: int = Field(4, ge=2, description="valid lifts are the integers 0..lift_values-1 "
                                                      "(steps the end-effector stays lifted)")
        initial_lift_mean: float = Field(0.0, description="initial mean of the real-valued lift per step")
        initial_lift_std: float = Field(1.0, gt=0, description="initial std of the real-valued lift per step")

    def step_mean_std(self):
        cfg = self.config
        return [0.0, 0.0, cfg.initial_lift_mean], [cfg.initial_std_m, cfg.initial_std_m, cfg.initial_lift_std]

    def executable_box(self, raw: Tensor) -> Tensor:
        raw = super().executable_box(raw)
        return torch.cat([raw[..., :2], raw[..., 2:3].clamp(0, self.config.lift_values - 1)], dim=-1)

    def lift(self, raw: Tensor) -> Tensor:
        # floor(x + 0.5): nearest integer with halves rounded up (torch.round would round halves to even)
        return (raw[..., 2:3] + 0.5).floor().clamp(0, self.config.lift_values - 1)
