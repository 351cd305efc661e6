"""CEM and MPPI on objectives with known optima: accuracy, beating random search, determinism, stats."""

import pytest
import torch

from vmpc import registry
from vmpc.errors import ConfigError

# Targets up to 5 cm per step: samplers with the authors' 7 cm clip (the optimizers, not the defaults, are tested)
WIDE = {"clip_m": 0.07, "initial_std_m": 0.035}
# one target per distinct action of a horizon-15, repeat-3 plan, so that the optimum (cost 0) is reachable
TARGET_XY = torch.tensor([[0.02, -0.01], [0.04, 0.0], [-0.03, 0.05], [0.0, 0.01], [0.01, -0.04]])


def quadratic(target_xy, target_lift=None):
    """(n, T, 3) actions -> (n,) squared distance to the target sequence (targets repeated like actions)."""
    xy = target_xy.repeat_interleave(3, dim=0)  # (T, 2)

    def objective(actions):
        cost = ((actions[..., :2] - xy) ** 2).sum((1, 2))
        if target_lift is not None:
            cost = cost + 1e-3 * ((actions[..., 2] - target_lift) ** 2).sum(1)
        return cost

    return objective


def random_search_best(objective, sampler, horizon, evaluations, seed):
    mean, cov = sampler.initial(horizon)
    raw = sampler.sample(mean, cov, evaluations, torch.Generator().manual_seed(seed))
    return objective(sampler.to_actions(raw)).min().item()


def test_elites_must_not_exceed_samples():
    with pytest.raises(ConfigError, match=r"^elites: must be <= samples \(got 300\)$"):
        registry.create("optimizer", "cem", {"samples": 200, "elites": 300})
    assert registry.create("optimizer", "cem", {"samples": 300, "elites": 300}).config.elites == 300


@pytest.mark.parametrize("name, params", [("cem", {"iterations": 10}), ("mppi", {"iterations": 10})])
def test_reaches_the_optimum_of_a_quadratic(name, params):
    optimizer = registry.create("optimizer", name, params)
    sampler = registry.create("sampler", "continuous", WIDE)
    target = TARGET_XY[:2]  # horizon 6: 2 distinct actions, 4 dimensions
    best = optimizer.optimize(quadratic(target), sampler, 6, torch.Generator().manual_seed(0))
    assert best.shape == (6, 3)
    torch.testing.assert_close(best[::3, :2], target, atol=3e-3, rtol=0)


@pytest.mark.parametrize("name", ["cem", "mppi"])
def test_beats_random_sampling_with_the_same_evaluations(name):
    optimizer = registry.create("optimizer", name, {})  # paper defaults: 3 iterations x 200 samples
    sampler = registry.create("sampler", "continuous", WIDE)
    objective = quadratic(TARGET_XY)
    evaluations = optimizer.config.iterations * optimizer.config.samples
    ours, random = [], []
    for seed in range(4):
        best = optimizer.optimize(objective, sampler, 15, torch.Generator().manual_seed(seed))
        ours.append(objective(best[None]).item())
        random.append(random_search_best(objective, sampler, 15, evaluations, seed))
        assert optimizer.last_info["evaluations"] == evaluations
    assert all(o < r for o, r in zip(ours, random, strict=True)), (ours, random)
    assert sum(ours) < 0.7 * sum(random), (ours, random)


def test_cem_finds_the_integer_lift():
    optimizer = registry.create("optimizer", "cem", {"iterations": 8})
    sampler = registry.create("sampler", "hybrid-lift", WIDE)
    best = optimizer.optimize(quadratic(TARGET_XY[:2], target_lift=2.0), sampler, 6,
                              torch.Generator().manual_seed(0))
    assert best[:, 2].tolist() == [2.0] * 6
    torch.testing.assert_close(best[::3, :2], TARGET_XY[:2], atol=5e-3, rtol=0)


@pytest.mark.parametrize("name", ["cem", "mppi"])
def test_seeded_determinism(name):
    optimizer = registry.create("optimizer", name, {"samples": 50, "elites": 5} if name == "cem" else {"samples": 50})
    sampler = registry.create("sampler", "hybrid-lift", WIDE)
    objective = quadratic(TARGET_XY, target_lift=1.0)
    first = optimizer.optimize(objective, sampler, 15, torch.Generator().manual_seed(7))
    costs = list(optimizer.last_info["best_cost"])
    second = optimizer.optimize(objective, sampler, 15, torch.Generator().manual_seed(7))
    third = optimizer.optimize(objective, sampler, 15, torch.Generator().manual_seed(8))
    assert torch.equal(first, second)
    assert optimizer.last_info["best_cost"] != costs or not torch.equal(first, third)
    assert not torch.equal(first, third)


def test_cem_returns_the_best_sequence_seen_and_records_stats():
    optimizer = registry.create("optimizer", "cem", {"iterations": 4, "samples": 64, "elites": 8})
    sampler = registry.create("sampler", "hybrid-lift", WIDE)
    seen = []

    def objective(actions):
        assert actions.shape == (64, 15, 3)
        seen.append(actions.clone())
        return quadratic(TARGET_XY, target_lift=0.0)(actions)

    best = optimizer.optimize(objective, sampler, 15, torch.Generator().manual_seed(0))
    info = optimizer.last_info
    every = torch.cat(seen)  # (4 * 64, 15, 3)
    costs = quadratic(TARGET_XY, target_lift=0.0)(every)
    assert torch.equal(best, every[costs.argmin()])
    assert info["best_cost_overall"] == pytest.approx(costs.min().item())
    assert info["best_cost_overall"] == pytest.approx(min(info["best_cost"]))
    assert len(info["best_cost"]) == len(info["mean_cost"]) == 4
    assert info["mean_cost"][-1] < info["mean_cost"][0]  # the distribution moved towards the optimum
    assert info["evaluations"] == 256
    phases = info["time_sample_s"] + info["time_objective_s"] + info["time_refit_s"]
    assert 0 < phases <= info["time_total_s"]


def test_mppi_options():
    sampler = registry.create("sampler", "continuous", WIDE)
    objective = quadratic(TARGET_XY)
    fixed = registry.create("optimizer", "mppi", {"covariance": "fixed", "select": "best"})
    best = fixed.optimize(objective, sampler, 15, torch.Generator().manual_seed(0))
    assert objective(best[None]).item() == pytest.approx(fixed.last_info["best_cost_overall"], rel=1e-6)
    with pytest.raises(ConfigError) as err:
        registry.create("optimizer", "mppi", {"covariance": "diagonal"})
    assert err.value.key == "covariance"


def test_cem_select_mean_returns_the_last_elites_mean():
    sampler = registry.create("sampler", "hybrid-lift", WIDE)
    objective = Recording(quadratic(TARGET_XY, target_lift=0.0))
    optimizer = registry.create("optimizer", "cem", {"select": "mean", "samples": 64, "elites": 8})
    plan = optimizer.optimize(objective, sampler, 15, torch.Generator().manual_seed(0))
    # the elites of the last batch, by cost, in raw space: the sampler's actions invert to raw exactly for
    # the continuous dimensions; the returned plan is their mean, made executable
    last = objective.batches[-1]
    elites = last[torch.topk(objective.objective(last), 8, largest=False).indices]
    assert elites[..., :2].abs().max() < WIDE["clip_m"]  # unclipped, so their raw mean is their actions' mean
    torch.testing.assert_close(plan[:, :2], elites[:, :, :2].mean(0), atol=1e-6, rtol=0)
    assert set(plan[:, 2].tolist()) <= set(sampler_lifts(sampler))  # the lift is rounded to an executable one
    best = registry.create("optimizer", "cem", {"samples": 64, "elites": 8})
    chosen = best.optimize(objective, sampler, 15, torch.Generator().manual_seed(0))
    assert objective.objective(chosen[None]).item() == pytest.approx(best.last_info["best_cost_overall"])
    with pytest.raises(ConfigError) as err:
        registry.create("optimizer", "cem", {"select": "median"})
    assert err.value.key == "select"


def sampler_lifts(sampler):
    mean, cov = sampler.initial(15)
    raw = sampler.sample(mean, cov * 100, 256, torch.Generator().manual_seed(1))
    return sorted(set(sampler.to_actions(raw)[..., 2].reshape(-1).tolist()))


@pytest.mark.parametrize("name, params", [("cem", {}), ("mppi", {"select": "best"})])
def test_nan_costs_are_never_chosen(name, params):
    optimizer = registry.create("optimizer", name, params)
    sampler = registry.create("sampler", "continuous", WIDE)
    quad = quadratic(TARGET_XY)  # its optimum (first dx 0.02) lies where this objective diverges

    def objective(actions):
        return torch.where(actions[:, 0, 0] > 0.01, torch.nan, quad(actions))

    best = optimizer.optimize(objective, sampler, 15, torch.Generator().manual_seed(0))
    assert best[0, 0].item() <= 0.01
    assert all(c < 1 for c in optimizer.last_info["best_cost"])  # finite, and found every iteration


class Recording:
    """An objective that remembers every batch it scored."""

    def __init__(self, objective):
        self.objective, self.batches = objective, []

    def __call__(self, actions):
        self.batches.append(actions.clone())
        return self.objective(actions)


def warm_starting(name):
    """A warm-starting `name` optimizer, the wide hybrid-lift sampler, the quadratic objective, a generator."""
    params = {"warm_start": True, "samples": 50} | ({"select": "best"} if name == "mppi" else {})
    return (registry.create("optimizer", name, params), registry.create("sampler", "hybrid-lift", WIDE),
            quadratic(TARGET_XY), torch.Generator().manual_seed(0))


@pytest.mark.parametrize("name", ["cem", "mppi"])
def test_warm_start_scores_the_shifted_plan_first_and_reset_forgets_it(name):
    optimizer, sampler, objective, generator = warm_starting(name)
    first = optimizer.optimize(objective, sampler, 15, generator)
    assert optimizer.last_info["warm_start"] is False
    optimizer.advance(3)  # one distinct step executed
    recording = Recording(objective)
    second = optimizer.optimize(recording, sampler, 15, generator)
    assert optimizer.last_info["warm_start"] is True
    carried = recording.batches[0][0]  # the first candidate scored is the plan carried over
    torch.testing.assert_close(carried[:12], first[3:])
    assert carried[12:].tolist() == [[0.0, 0.0, 0.0]] * 3  # its new tail: the initial mean
    assert objective(second[None]).item() <= objective(carried[None]).item()
    # a new episode starts cold: the first batch holds no carried plan
    optimizer.advance(3)
    optimizer.reset()
    recording = Recording(objective)
    optimizer.optimize(recording, sampler, 15, generator)
    assert optimizer.last_info["warm_start"] is False
    assert not any(torch.equal(row[:12], second[3:]) for row in recording.batches[0])


@pytest.mark.parametrize("name", ["cem", "mppi"])
def test_a_shorter_replanning_starts_from_the_carried_plans_first_steps(name):
    optimizer, sampler, objective, generator = warm_starting(name)
    first = optimizer.optimize(objective, sampler, 15, generator)
    optimizer.advance(3)
    recording = Recording(lambda actions: objective(torch.cat([actions, actions[:, -3:]], 1)))
    second = optimizer.optimize(recording, sampler, 12, generator)  # the episode's last 12 steps
    assert optimizer.last_info["warm_start"] is True and second.shape == (12, 3)
    torch.testing.assert_close(recording.batches[0][0], first[3:])  # the carried plan without its new tail
    optimizer.advance(3)
    optimizer.optimize(objective, sampler, 15, generator)  # longer than what it carries: a cold start
    assert optimizer.last_info["warm_start"] is False


def test_a_carried_plan_moves_on_one_distinct_step_per_repeat_executed_actions():
    """Replanning after every action (repeat 3): while the carried plan keeps winning, its first step is
    executed three times in all, then its second step comes first - it never repeats one step for ever."""
    optimizer = registry.create("optimizer", "cem", {"warm_start": True, "samples": 20, "iterations": 1})
    sampler = registry.create("sampler", "continuous", WIDE)
    generator = torch.Generator().manual_seed(0)
    plan = optimizer.optimize(quadratic(TARGET_XY), sampler, 15, generator)
    firsts = []
    for _ in range(4):
        optimizer.advance(1)
        recording = Recording(lambda actions: torch.arange(len(actions), dtype=torch.float32))  # row 0 wins
        chosen = optimizer.optimize(recording, sampler, 15, generator)
        torch.testing.assert_close(chosen, recording.batches[0][0])  # the carried plan won
        firsts.append(chosen[0, :2])
    for first in firsts[:2]:  # 1 and 2 of its first step's 3 actions executed: that step still comes first
        torch.testing.assert_close(first, plan[0, :2])
    torch.testing.assert_close(firsts[2], plan[3, :2])  # 3 executed: the second step comes first
    torch.testing.assert_close(firsts[3], plan[3, :2])
    # a plan that is not the carried one starts now: its first step is kept for 3 actions again
    optimizer.advance(1)
    fresh = optimizer.optimize(lambda actions: -torch.arange(len(actions), dtype=torch.float32), sampler, 15,
                               generator)  # the last candidate wins: a newly sampled plan
    assert not torch.equal(fresh[0, :2], plan[3, :2])
    for executed in (1, 2, 3):
        optimizer.advance(1)
        recording = Recording(lambda actions: torch.arange(len(actions), dtype=torch.float32))  # row 0 wins
        chosen = optimizer.optimize(recording, sampler, 15, generator)
        torch.testing.assert_close(chosen[0, :2], fresh[0 if executed < 3 else 3, :2])


def test_without_warm_start_advance_changes_nothing():
    sampler = registry.create("sampler", "continuous", WIDE)
    plans = []
    for advance in (False, True):
        optimizer = registry.create("optimizer", "cem", {"samples": 50})
        generator = torch.Generator().manual_seed(0)
        optimizer.optimize(quadratic(TARGET_XY), sampler, 15, generator)
        if advance:
            optimizer.advance(3)
        plans.append(optimizer.optimize(quadratic(TARGET_XY), sampler, 15, generator))
    torch.testing.assert_close(plans[0], plans[1], rtol=0, atol=0)


def test_warm_start_with_a_sampler_that_cannot_shift_starts_cold():
    from vmpc_samplers.gaussian import Continuous

    class NoShift(Continuous):
        def shift(self, raw, executed, horizon):
            raise NotImplementedError

    sampler = NoShift(Continuous.Config(**WIDE))
    optimizer = registry.create("optimizer", "cem", {"warm_start": True, "samples": 50})
    generator = torch.Generator().manual_seed(0)
    optimizer.optimize(quadratic(TARGET_XY), sampler, 15, generator)
    optimizer.advance(3)
    optimizer.optimize(quadratic(TARGET_XY), sampler, 15, generator)
    assert optimizer.last_info["warm_start"] is False
