"""iCEM (Pinneri et al., CoRL 2020): the cross-entropy method with fewer, better candidates.

Four changes to CEM, each a small piece below:
- coloured noise: each raw dimension's deviations are correlated over the plan's distinct steps, with power
  spectrum 1/f^beta (beta 0: CEM's white noise; 2: a random walk's spectrum), so a sample keeps pushing one
  way instead of jittering;
- a shrinking population: iteration i draws `samples / population_decay**i` sequences;
- kept elites: a fraction of each iteration's elites joins the next iteration's population with its known
  cost (it is not predicted again), and at a replanning the final elites, shifted by the actions executed
  since, join the first iteration (these are scored again: the scene has changed);
- the best sequence ever scored is returned; the last iteration also scores the distribution's mean.

Unlike `cem`, the distribution is a diagonal Gaussian (mean and std per raw value, refitted to the elites with
`momentum` of the previous ones): the coloured noise supplies the correlation over time that CEM's full
covariance learns. The sampler's raw space and `to_actions` are used as they are; its `initial` gives the
first mean and (the diagonal of its covariance) std, and its `shift` carries plans to the next replanning.
"""

from __future__ import annotations

import math
import time

import torch
from pydantic import Field, ValidationInfo, field_validator
from torch import Tensor

from vmpc.interfaces import ActionSampler, ComponentConfig, Objective, capability
from vmpc_optimizers.sampling import CarriesPlans, elites_within, scored, sync


def coloured_noise(beta: float, n: int, steps: int, dim: int, generator=None,
                   device=None) -> Tensor:  # (n, steps, dim), unit variance per entry
    """Gaussian noise whose power spectrum along `steps` falls as 1/f^beta (Timmer & Koenig's method: random
    Fourier coefficients scaled by f^(-beta/2), the zero frequency given the lowest one's scale), scaled so
    that every entry has variance exactly 1 whatever beta and steps are."""
    freqs = torch.fft.rfftfreq(steps, dtype=torch.float64)  # (F,)
    freqs[0] = 1.0 / steps
    scale = freqs ** (-beta / 2.0)  # (F,)
    shape = (n, dim, freqs.numel())
    real = torch.randn(shape, generator=generator, dtype=torch.float64, device=device) * scale.to(device)
    imag = torch.randn(shape, generator=generator, dtype=torch.float64, device=device) * scale.to(device)
    # the zero (and for even steps the Nyquist) coefficient of a real signal is real: its real part carries
    # the variance of both parts
    edge = [0] + ([freqs.numel() - 1] if steps % 2 == 0 else [])
    real[..., edge] *= math.sqrt(2.0)
    imag[..., edge] = 0.0
    # var(y_t) = (sum over edges of 2 s^2 + sum over the others of 4 s^2) / steps^2
    weights = torch.full_like(scale, 4.0)
    weights[edge] = 2.0
    std = torch.sqrt((weights * scale**2).sum()) / steps
    noise = torch.fft.irfft(torch.complex(real, imag), n=steps) / std.to(device)  # (n, dim, steps)
    return noise.transpose(1, 2).to(torch.float32)


class ICEM(CarriesPlans):
    name = "icem"

    class Config(ComponentConfig):
        iterations: int = Field(3, ge=1, description="sample-evaluate-refit rounds per planning step")
        samples: int = Field(100, ge=2, le=1_000_000, description="population of the first iteration")
        elites: int = Field(10, ge=2, description="lowest-cost samples the Gaussian is refitted to")
        population_decay: float = Field(1.5, ge=1.0, le=100.0, description="iteration i draws samples / "
                                        "population_decay**i sequences (1: no shrinking)")
        noise_beta: float = Field(2.0, ge=0.0, le=6.0, description="exponent of the noise's 1/f^beta power "
                                  "spectrum over the distinct steps (0: white, CEM's)")
        keep_elites: float = Field(0.3, ge=0.0, le=1.0, description="fraction of each iteration's elites "
                                   "kept, with their costs, in the next iteration's population")
        momentum: float = Field(0.1, ge=0.0, lt=1.0, description="weight of the previous mean and std in "
                                "each refit")
        add_mean: bool = Field(True, description="the last iteration also scores the distribution's mean")
        warm_start: bool = Field(True, description="start each replanning around the previous plan, shifted "
                                 "by the actions executed since, and score the shifted final elites there too")

        _elites_fit = field_validator("elites")(classmethod(lambda cls, elites, info: elites_within(elites, info)))

        @field_validator("population_decay")
        @classmethod
        def _population_keeps_its_elites(cls, decay: float, info: ValidationInfo) -> float:
            iterations, samples, elites = (info.data.get(k) for k in ("iterations", "samples", "elites"))
            if None not in (iterations, samples, elites):
                # in logarithms: decay ** (iterations - 1) may not fit a float
                shrink = (iterations - 1) * math.log(decay)
                last = int(round(samples * math.exp(-shrink))) if shrink < 700 else 0
                if last < elites:
                    raise ValueError(f"shrinks the last iteration's population below the elites ({samples} / "
                                     f"{decay:g}^{iterations - 1} = {last} < {elites})")
            return decay

        def population(self, iteration: int) -> int:
            return int(round(self.samples / self.population_decay**iteration))

    # The last plan (`_last`): (best raw (D,), final elites raw (K, D), sampler, horizon, actions of the best's
    # first step executed before it was returned: > 0 only when it is a carried plan that won again); what the
    # next optimize starts from (`_warm`): (mean (D,), elites (K, D), that count for the mean), shifted.
    def carry(self, last, executed: int):
        best, elites, sampler, horizon, before = last
        best = capability(sampler, "shift", best, before + executed, horizon)  # None: it cannot shift
        elites = [capability(sampler, "shift", raw, executed, horizon) for raw in elites]
        if best is None or any(e is None for e in elites):
            return None
        return best[0], torch.stack([e[0] for e in elites]), best[1]

    def _kept(self) -> int:
        return int(math.ceil(self.config.keep_elites * self.config.elites))

    def optimize(self, objective: Objective, sampler: ActionSampler, horizon: int,
                 generator: torch.Generator | None = None) -> Tensor:  # (T, A) executable
        cfg = self.config
        device = generator.device if generator is not None else torch.device("cpu")
        mean, cov = sampler.initial(horizon)
        mean = mean.to(device)
        std = cov.to(device).diagonal().sqrt()
        steps, dim = mean.numel() // sampler.dim, sampler.dim
        warm, self._warm = self._warm, None
        carried = torch.empty(0, mean.numel(), device=device)  # raw vectors scored again in iteration 0
        carried_mean = None if warm is None else self.fitted(warm[0], mean)
        if carried_mean is not None:
            mean = carried_mean.to(device=device, dtype=mean.dtype)
            kept = self.fitted(warm[1][: self._kept()], mean)
            carried = torch.cat([mean[None], kept.to(device=device, dtype=mean.dtype)])
        else:
            warm = None
        kept_raw = torch.empty(0, mean.numel(), device=device)  # kept elites and their costs
        kept_costs = torch.empty(0, device=device)
        best_cost, best_raw = float("inf"), None
        info = {"best_cost": [], "mean_cost": [], "evaluations": 0, "population": [],
                "warm_start": warm is not None, "time_sample_s": 0.0, "time_objective_s": 0.0,
                "time_refit_s": 0.0}
        start = time.perf_counter()
        for iteration in range(cfg.iterations):
            t0 = time.perf_counter()
            n = cfg.population(iteration)
            noise = coloured_noise(cfg.noise_beta, n, steps, dim, generator, device)  # (n, Td, dim)
            raw = (mean.reshape(steps, dim) + std.reshape(steps, dim) * noise).reshape(n, -1)  # (n, D)
            extra = carried if iteration == 0 else mean[None] if cfg.add_mean and iteration == cfg.iterations - 1 \
                else raw[:0]
            raw = torch.cat([extra[:n], raw[: n - min(n, extra.shape[0])]])  # still n sequences
            actions = sampler.to_actions(raw.reshape(n, steps, dim))  # (n, T, A)
            sync(device)
            t1 = time.perf_counter()
            costs = scored(objective, actions, device)  # (n,)
            i_best = int(torch.argmin(costs))
            t2 = time.perf_counter()
            if best_raw is None or float(costs[i_best]) < best_cost:
                best_cost, best_raw = float(costs[i_best]), raw[i_best].clone()
            info["best_cost"].append(float(costs[i_best]))
            info["mean_cost"].append(float(costs.mean()))
            info["evaluations"] += n
            info["population"].append(n)
            # the elites of this iteration, among its samples and the elites kept from the last one
            pool_raw, pool_costs = torch.cat([raw, kept_raw]), torch.cat([costs, kept_costs])
            order = torch.topk(pool_costs, cfg.elites, largest=False).indices
            elite = pool_raw[order]  # (K, D)
            kept_raw, kept_costs = elite[: self._kept()], pool_costs[order][: self._kept()]
            a = cfg.momentum
            mean = a * mean + (1 - a) * elite.mean(0)
            std = (a * std + (1 - a) * elite.std(0)).clamp_min(1e-6)
            sync(device)
            info["time_sample_s"] += t1 - t0
            info["time_objective_s"] += t2 - t1
            info["time_refit_s"] += time.perf_counter() - t2
        # a carried plan that won again goes on from where it was; any other plan starts now
        before = warm[2] if warm is not None and torch.equal(best_raw, carried[0]) else 0
        self._last = (best_raw, elite, sampler, horizon, before)
        info["best_cost_overall"] = best_cost
        info["time_total_s"] = time.perf_counter() - start
        self.last_info = info
        return sampler.to_actions(best_raw.reshape(1, steps, dim))[0]
