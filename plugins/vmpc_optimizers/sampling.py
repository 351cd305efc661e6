"""Sampling-based optimizers over the raw vectors of an ActionSampler.

Both optimizers run the same loop (sample raw vectors, turn them into executable actions, evaluate, update
the Gaussian); they differ only in the update. After `optimize`, `self.last_info` holds what the MPC loop may
log: the best and mean costs per iteration, evaluations, and seconds spent sampling (incl. rounding),
in the objective and in the refit.
"""

from __future__ import annotations

import time
from typing import Literal

import torch
from pydantic import Field, ValidationInfo, field_validator
from torch import Tensor

from vmpc.interfaces import ActionSampler, ComponentConfig, Objective, Optimizer, capability


def sync(device: torch.device) -> None:
    if device.type == "cuda":  # CUDA work is asynchronous: make the phase timings honest
        torch.cuda.synchronize(device)


def scored(objective: Objective, actions: Tensor, device) -> Tensor:  # (n,) float32 on `device`
    """The objective's costs of n action sequences, one each; a NaN (a diverged prediction) becomes inf, so
    that it is never chosen, as best or as elite."""
    costs = objective(actions).reshape(-1).to(device=device, dtype=torch.float32)
    if costs.numel() != actions.shape[0]:
        raise ValueError(f"objective returned {costs.numel()} costs for {actions.shape[0]} action sequences")
    return torch.nan_to_num(costs, nan=float("inf"))


def elites_within(elites: int, info: ValidationInfo) -> int:
    """An `elites` option's check: no more elites than the (first) population of `samples`."""
    samples = info.data.get("samples")
    if samples is not None and elites > samples:
        raise ValueError(f"must be <= samples (got {elites})")
    return elites


def weighted_covariance(x: Tensor, weights: Tensor, mean: Tensor, jitter: float) -> Tensor:  # (D, D)
    """Weighted covariance of the rows of x (n, D) around `mean`, plus `jitter` on the diagonal so that it
    stays positive definite when there are fewer (effective) samples than dimensions."""
    centred = x - mean
    cov = (centred * weights[:, None]).T @ centred
    return cov + jitter * torch.eye(x.shape[1], dtype=x.dtype, device=x.device)


class CarriesPlans(Optimizer):
    """What the sampling optimizers share: `last_info`, and the plan an optimize leaves (`_last`) that advance
    turns into what the next optimize starts from (`_warm`, through `carry`) when warm-starting."""

    def __init__(self, config):
        self.config = config
        self.last_info: dict = {}
        self._last = None
        self._warm = None

    def reset(self) -> None:
        self._last = self._warm = None

    def advance(self, executed: int) -> None:
        self._warm = None
        if self.config.warm_start and self._last is not None:
            self._warm = self.carry(self._last, executed)
        self._last = None

    def carry(self, last, executed: int):  # -> the next optimize's start, or None (it cannot be carried)
        raise NotImplementedError

    @staticmethod
    def fitted(raw: Tensor, mean: Tensor) -> Tensor | None:  # (..., D') -> (..., D), or None
        """A carried raw vector (or rows of them) for a plan of `mean`'s size: as it is, or its first distinct
        steps when this plan's horizon is shorter (`mpc.shrink_horizon`); None when it is longer."""
        size = mean.shape[-1]
        return raw[..., :size] if raw.shape[-1] >= size else None


class SamplingOptimizer(CarriesPlans):
    class Config(ComponentConfig):
        iterations: int = Field(3, ge=1, description="sample-evaluate-refit rounds per planning step")
        samples: int = Field(200, ge=2, le=1_000_000, description="action sequences evaluated per iteration "
                                                                  "(with the horizon and image size: bounded by "
                                                                  "the planning memory budget)")
        jitter: float = Field(1e-6, ge=0, description="added to the refitted covariance diagonal (raw units^2)")
        warm_start: bool = Field(False, description="start each replanning around the previous plan, shifted "
                                                    "by the actions executed since (and score that plan too); "
                                                    "false: every replanning starts from the sampler's "
                                                    "initial distribution, as in the paper")
        # read by `carried` and `result`; a subclass may change the default (MPPI: mean)
        select: Literal["best", "mean"] = Field("best", description="return the best evaluated sample seen "
                                                                    "or the last refit's mean")

    # The last returned plan (`_last`): (raw (D,), sampler, horizon, actions of its first step executed before
    # it was returned: > 0 only when it is a carried plan that won again); what the next optimize starts from
    # (`_warm`): (raw (D,), that count) as the sampler's shift returns it, or None.
    def carry(self, last, executed: int):
        raw, sampler, horizon, before = last
        return capability(sampler, "shift", raw, before + executed, horizon)  # None: it cannot shift

    def carried(self, best_raw: Tensor, mean: Tensor) -> Tensor:  # the raw vector of what `result` returns
        return best_raw if self.config.select == "best" else mean

    def update(self, raw: Tensor, costs: Tensor, mean: Tensor, cov: Tensor,
               initial_cov: Tensor) -> tuple[Tensor, Tensor]:
        raise NotImplementedError  # raw (n, D), costs (n,) -> new mean (D,), cov (D, D)

    def result(self, best_actions: Tensor, mean: Tensor, sampler: ActionSampler, steps: int) -> Tensor:
        if self.config.select == "best":
            return best_actions
        return sampler.to_actions(mean.reshape(1, steps, -1))[0]

    def optimize(self, objective: Objective, sampler: ActionSampler, horizon: int,
                 generator: torch.Generator | None = None) -> Tensor:  # (T, A) executable
        device = generator.device if generator is not None else torch.device("cpu")
        mean, cov = sampler.initial(horizon)
        mean, cov = mean.to(device), cov.to(device)
        initial_cov = cov
        (warm, warm_executed), self._warm = self._warm or (None, 0), None
        warm = None if warm is None else self.fitted(warm, mean)
        if warm is not None:
            mean = warm.to(device=device, dtype=mean.dtype)  # around the carried plan, with the initial spread
        n = self.config.samples
        best_cost, best_actions, best_raw = float("inf"), None, None
        info = {"best_cost": [], "mean_cost": [], "evaluations": 0, "warm_start": warm is not None,
                "time_sample_s": 0.0, "time_objective_s": 0.0, "time_refit_s": 0.0}
        start = time.perf_counter()
        for iteration in range(self.config.iterations):
            t0 = time.perf_counter()
            raw = sampler.sample(mean, cov, n, generator)  # (n, Td, dim)
            if iteration == 0 and warm is not None:
                raw[0] = mean.reshape(raw.shape[1:])  # the carried plan itself competes too
            actions = sampler.to_actions(raw)  # (n, T, A)
            sync(device)
            t1 = time.perf_counter()
            costs = scored(objective, actions, device)  # (n,)
            i_best = int(torch.argmin(costs))  # int() syncs, so the objective time is measured fully
            t2 = time.perf_counter()
            iteration_best = float(costs[i_best])
            if best_actions is None or iteration_best < best_cost:
                best_cost, best_actions, best_raw = iteration_best, actions[i_best].clone(), raw[i_best].clone()
            mean, cov = self.update(raw.reshape(n, -1), costs, mean, cov, initial_cov)
            sync(device)
            t3 = time.perf_counter()
            info["best_cost"].append(iteration_best)
            info["mean_cost"].append(float(costs.mean()))
            info["evaluations"] += n
            info["time_sample_s"] += t1 - t0
            info["time_objective_s"] += t2 - t1
            info["time_refit_s"] += t3 - t2
        out = self.result(best_actions, mean, sampler, raw.shape[1])
        carried = self.carried(best_raw.reshape(-1), mean)
        # a carried plan that won again goes on from where it was; any other plan starts now
        kept = warm is not None and torch.equal(carried, warm.to(carried))
        self._last = (carried, sampler, horizon, warm_executed if kept else 0)
        info["best_cost_overall"] = best_cost
        info["time_total_s"] = time.perf_counter() - start
        self.last_info = info
        return out


class CEM(SamplingOptimizer):
    """Cross-entropy method: keep the `elites` lowest-cost samples and refit mean and full covariance to
    their raw (real-valued, unrounded) vectors. `select: best` (the paper's) returns the best executable
    sequence seen in any iteration; `select: mean` the executable mean of the last refit (the elites'
    mean, not itself evaluated), which a model's single most optimistic prediction cannot pick alone."""

    name = "cem"

    class Config(SamplingOptimizer.Config):
        elites: int = Field(10, ge=2, description="lowest-cost samples the Gaussian is refitted to")

        _elites_fit = field_validator("elites")(classmethod(lambda cls, elites, info: elites_within(elites, info)))

    def update(self, raw, costs, mean, cov, initial_cov):
        elite = raw[torch.topk(costs, self.config.elites, largest=False).indices]  # (K, D)
        elite_mean = elite.mean(0)
        weights = torch.full((elite.shape[0],), 1.0 / (elite.shape[0] - 1), dtype=raw.dtype, device=raw.device)
        return elite_mean, weighted_covariance(elite, weights, elite_mean, self.config.jitter)


class MPPI(SamplingOptimizer):
    """Model-predictive path integral update: weights softmax(-(c - min c) / temperature) over all samples;
    the mean moves to the weighted mean. `covariance: refit` also refits a weighted covariance, `fixed` keeps
    the sampler's initial one (classic MPPI). `select: mean` returns the executable final weighted mean (the
    usual MPPI choice, not itself evaluated), `best` the best evaluated sample seen, like CEM."""

    name = "mppi"

    class Config(SamplingOptimizer.Config):
        temperature: float = Field(0.3, gt=0, description="softmax temperature; in cost standard deviations "
                                                          "when normalize_costs is true, else in cost units")
        normalize_costs: bool = Field(True, description="divide cost differences by the batch's cost std, so "
                                                        "the temperature does not depend on the cost's scale")
        covariance: Literal["refit", "fixed"] = Field("refit", description="refit a weighted covariance or "
                                                                           "keep the sampler's initial one")
        select: Literal["mean", "best"] = Field("mean", description="return the final weighted mean or the "
                                                                    "best evaluated sample")

    def update(self, raw, costs, mean, cov, initial_cov):
        if not torch.isfinite(costs.min()):  # every sample diverged: nothing to weight, keep the distribution
            return mean, cov
        advantage = costs - costs.min()
        if self.config.normalize_costs:
            finite = costs[torch.isfinite(costs)]
            advantage = advantage / (finite.std() if finite.numel() > 1 else costs.new_tensor(1.0)).clamp_min(1e-12)
        weights = torch.softmax(-advantage / self.config.temperature, dim=0).to(raw.dtype)  # (n,)
        new_mean = weights @ raw
        if self.config.covariance == "fixed":
            return new_mean, initial_cov
        return new_mean, weighted_covariance(raw, weights, new_mean, self.config.jitter)
