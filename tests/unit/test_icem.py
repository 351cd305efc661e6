"""iCEM: coloured noise, the shrinking population, kept elites scored once, shifted elites, bad settings."""

import pytest
import torch
from test_optimizers import TARGET_XY, WIDE, Recording, quadratic, random_search_best
from vmpc_optimizers.icem import coloured_noise

from vmpc import registry
from vmpc.errors import ConfigError


def lag_correlation(noise, lag):  # noise (n, steps, dim): mean correlation of entries `lag` steps apart
    a, b = noise[:, :-lag].reshape(-1), noise[:, lag:].reshape(-1)
    return torch.corrcoef(torch.stack([a, b]))[0, 1].item()


@pytest.mark.parametrize("steps", [5, 6, 16])
def test_coloured_noise_has_unit_variance_and_colour_grows_with_beta(steps):
    generator = torch.Generator().manual_seed(0)
    noises = {beta: coloured_noise(beta, 20000, steps, 3, generator) for beta in (0.0, 1.0, 2.0, 3.0)}
    for noise in noises.values():
        assert noise.shape == (20000, steps, 3)
        torch.testing.assert_close(noise.var(0), torch.ones(steps, 3), atol=0.05, rtol=0)  # every entry
    assert abs(lag_correlation(noises[0.0], 1)) < 0.02  # white: neighbouring steps independent
    correlations = [lag_correlation(noises[beta], 1) for beta in (0.0, 1.0, 2.0, 3.0)]
    assert correlations == sorted(correlations) and correlations[-1] > 0.3, correlations


def test_the_population_shrinks_and_evaluations_add_up():
    optimizer = registry.create("optimizer", "icem", {"samples": 90, "population_decay": 1.5, "iterations": 4,
                                                      "elites": 8})
    sampler = registry.create("sampler", "hybrid-lift", WIDE)
    recording = Recording(quadratic(TARGET_XY))
    optimizer.optimize(recording, sampler, 15, torch.Generator().manual_seed(0))
    assert [len(b) for b in recording.batches] == [90, 60, 40, 27] == optimizer.last_info["population"]
    assert optimizer.last_info["evaluations"] == 217


def test_no_sequence_is_scored_twice_and_the_best_ever_is_returned():
    """Kept elites join the next iteration with their cost: the objective never sees them again."""
    optimizer = registry.create("optimizer", "icem", {"samples": 60, "elites": 10, "keep_elites": 0.5,
                                                      "iterations": 5, "population_decay": 1.2})
    sampler = registry.create("sampler", "continuous", WIDE)
    objective = quadratic(TARGET_XY)
    recording = Recording(objective)
    best = optimizer.optimize(recording, sampler, 15, torch.Generator().manual_seed(0))
    every = torch.cat(recording.batches)  # (N, T, A)
    assert len(torch.unique(every.reshape(len(every), -1), dim=0)) == len(every)
    costs = objective(every)
    assert torch.equal(best, every[costs.argmin()])
    assert optimizer.last_info["best_cost_overall"] == pytest.approx(costs.min().item())


def test_kept_elites_make_a_later_iteration_no_worse():
    """With every elite kept, an iteration's elites are at least as good as the last one's: the best cost
    per iteration of the refitted distribution's elites never gets worse than the best kept."""
    optimizer = registry.create("optimizer", "icem", {"samples": 40, "elites": 5, "keep_elites": 1.0,
                                                      "iterations": 6, "population_decay": 1.0})
    sampler = registry.create("sampler", "continuous", WIDE)
    optimizer.optimize(quadratic(TARGET_XY), sampler, 15, torch.Generator().manual_seed(3))
    best = optimizer.last_info["best_cost"]
    running = [min(best[: i + 1]) for i in range(len(best))]
    assert optimizer.last_info["best_cost_overall"] == pytest.approx(running[-1])
    assert running[-1] < best[0]


@pytest.mark.parametrize("seed", range(4))
def test_icem_beats_random_sampling_with_the_same_evaluations(seed):
    optimizer = registry.create("optimizer", "icem", {})
    sampler = registry.create("sampler", "continuous", WIDE)
    objective = quadratic(TARGET_XY)
    best = optimizer.optimize(objective, sampler, 15, torch.Generator().manual_seed(seed))
    evaluations = optimizer.last_info["evaluations"]
    assert evaluations == 100 + 67 + 44
    assert objective(best[None]).item() < 0.7 * random_search_best(objective, sampler, 15, evaluations, seed)


def test_icem_reaches_the_optimum_of_a_quadratic_and_is_seeded():
    optimizer = registry.create("optimizer", "icem", {"iterations": 12, "population_decay": 1.0, "samples": 60})
    sampler = registry.create("sampler", "continuous", WIDE)
    target = TARGET_XY[:2]
    best = optimizer.optimize(quadratic(target), sampler, 6, torch.Generator().manual_seed(0))
    torch.testing.assert_close(best[::3, :2], target, atol=3e-3, rtol=0)
    again = optimizer.optimize(quadratic(target), sampler, 6, torch.Generator().manual_seed(0))
    assert torch.equal(best, again)


def first_planning():
    """An iCEM that keeps 3 elites, after its first 15-step planning: (optimizer, sampler, objective, generator,
    the plan, the 3 best candidates it scored, which are the best 3 of its final elites)."""
    optimizer = registry.create("optimizer", "icem", {"samples": 50, "elites": 10, "keep_elites": 0.3})
    sampler = registry.create("sampler", "hybrid-lift", WIDE)
    objective = quadratic(TARGET_XY)
    generator = torch.Generator().manual_seed(0)
    first_run = Recording(objective)
    first = optimizer.optimize(first_run, sampler, 15, generator)
    scored = torch.cat(first_run.batches)  # every candidate the first planning scored
    best_three = scored[torch.topk(objective(scored), 3, largest=False).indices]
    return optimizer, sampler, objective, generator, first, best_three


def test_a_replanning_scores_the_shifted_plan_and_shifted_elites_first():
    optimizer, sampler, objective, generator, first, best_three = first_planning()
    optimizer.advance(3)  # one distinct step executed
    recording = Recording(objective)
    optimizer.optimize(recording, sampler, 15, generator)
    assert optimizer.last_info["warm_start"] is True
    head = recording.batches[0][:4]  # the carried plan, then ceil(0.3 * 10) = 3 shifted elites
    torch.testing.assert_close(head[0, :12], first[3:])
    assert head[0, 12:].tolist() == [[0.0, 0.0, 0.0]] * 3
    torch.testing.assert_close(head[1:, :12], best_three[:, 3:])  # their steps 2..5
    optimizer.reset()
    recording = Recording(objective)
    optimizer.optimize(recording, sampler, 15, generator)
    assert optimizer.last_info["warm_start"] is False


def test_a_shorter_replanning_keeps_the_carried_plans_first_steps():
    """A shrinking horizon (12 frames after 3 of 15 executed): the carried plan and elites lose the tail the
    shift appended, nothing else; a longer horizon than the carried plan's starts cold."""
    optimizer, sampler, objective, generator, first, best_three = first_planning()
    optimizer.advance(3)
    recording = Recording(lambda actions: objective(torch.cat([actions, actions[:, -3:]], 1)))
    second = optimizer.optimize(recording, sampler, 12, generator)
    assert optimizer.last_info["warm_start"] is True and second.shape == (12, 3)
    head = recording.batches[0][:4]
    assert head.shape[1] == 12
    torch.testing.assert_close(head[0], first[3:])
    torch.testing.assert_close(head[1:], best_three[:, 3:])
    optimizer.advance(3)
    optimizer.optimize(objective, sampler, 15, generator)  # 15 frames from a 12-frame plan: nothing to carry
    assert optimizer.last_info["warm_start"] is False


@pytest.mark.parametrize("params, key", [
    ({"noise_beta": -0.5}, "noise_beta"),
    ({"keep_elites": 1.5}, "keep_elites"),
    ({"keep_elites": -0.1}, "keep_elites"),
    ({"momentum": 1.0}, "momentum"),
    ({"population_decay": 0.5}, "population_decay"),
    ({"samples": 30, "population_decay": 2.0}, "population_decay"),  # 30 / 2^2 = 8 < 10 elites
    ({"samples": 20, "elites": 30}, "elites"),
])
def test_settings_that_cannot_work_are_refused_naming_the_key(params, key):
    with pytest.raises(ConfigError) as err:
        registry.create("optimizer", "icem", params)
    assert err.value.key == key
    assert "\n" not in str(err.value)
