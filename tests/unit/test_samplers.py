"""Samplers: shapes, repeat semantics, rounding and clipping, Cholesky sampling, seeded determinism."""

import pytest
import torch

from vmpc import registry
from vmpc.errors import ConfigError


def test_continuous_defaults_repeat_and_clip():
    sampler = registry.create("sampler", "continuous", {})
    assert sampler.dim == 2 and sampler.config.repeat == 3
    mean, cov = sampler.initial(15)  # 5 distinct actions x 3 repeats
    assert mean.shape == (10,) and cov.shape == (10, 10)
    torch.testing.assert_close(cov, torch.eye(10) * 0.03**2)
    raw = sampler.sample(mean, cov, 7, torch.Generator().manual_seed(0))
    assert raw.shape == (7, 5, 2)
    raw[0, 0] = torch.tensor([0.5, -0.2])  # beyond the clip
    actions = sampler.to_actions(raw)
    assert actions.shape == (7, 15, 3)
    assert torch.equal(actions[..., 2], torch.zeros(7, 15))  # the continuous sampler never lifts
    torch.testing.assert_close(actions[0, :3, :2], torch.tensor([[0.035, -0.035]] * 3))
    # each distinct action is executed `repeat` times in a row
    for k in range(5):
        for j in range(3):
            torch.testing.assert_close(actions[:, 3 * k + j, :2], raw[:, k].clamp(-0.035, 0.035))


def test_repeat_must_divide_the_horizon():
    sampler = registry.create("sampler", "hybrid-lift", {"repeat": 3})
    with pytest.raises(ConfigError, match=r"repeat: must divide the planning horizon \(got repeat 3, horizon 16\)"):
        sampler.initial(16)
    assert registry.create("sampler", "continuous", {"repeat": 1}).initial(16)[0].shape == (32,)
    with pytest.raises(ConfigError) as err:
        registry.create("sampler", "continuous", {"repeat": 0})
    assert err.value.key == "repeat"


def test_hybrid_lift_rounding_and_clipping():
    sampler = registry.create("sampler", "hybrid-lift", {"repeat": 1, "lift_values": 4, "clip_m": 0.05})
    lifts = torch.tensor([-0.7, 0.49, 0.5, 1.49, 1.5, 2.6, 3.4, 7.0])
    raw = torch.stack([torch.full_like(lifts, 0.06), torch.full_like(lifts, -0.01), lifts], dim=-1)[None]
    actions = sampler.to_actions(raw)  # (1, 8, 3)
    assert actions[0, :, 2].tolist() == [0, 0, 1, 1, 2, 3, 3, 3]
    assert actions[0, :, 0].tolist() == pytest.approx([0.05] * 8)
    assert actions[0, :, 1].tolist() == pytest.approx([-0.01] * 8)
    # raw vectors stay real-valued: the optimizer refits those, not the rounded lifts
    assert raw[0, 1, 2].item() == pytest.approx(0.49)


def test_hybrid_lift_initial_distribution():
    sampler = registry.create("sampler", "hybrid-lift",
                              {"initial_lift_mean": 1.0, "initial_lift_std": 0.5, "initial_std_m": 0.02})
    mean, cov = sampler.initial(6)  # 2 distinct steps x (dx, dy, lift)
    assert mean.tolist() == [0, 0, 1.0, 0, 0, 1.0]
    assert cov.diagonal().tolist() == pytest.approx([0.02**2, 0.02**2, 0.25] * 2)
    actions = sampler.to_actions(sampler.sample(mean, cov, 4000, torch.Generator().manual_seed(3)))
    lifts = actions[..., 2]
    assert set(lifts.unique().tolist()) <= {0.0, 1.0, 2.0, 3.0}
    # N(1, 0.5) rounds to 1 with probability P(0.5 <= x < 1.5) = 0.683
    assert (lifts == 1).float().mean().item() == pytest.approx(0.683, abs=0.03)


def test_sampling_follows_a_full_covariance_and_is_seeded():
    sampler = registry.create("sampler", "continuous", {"repeat": 1})
    mean = torch.tensor([0.01, -0.02, 0.0, 0.03])
    a = torch.tensor([[1.0, 0.8, 0.0, 0.0], [0.0, 0.6, 0.0, 0.0], [0.0, 0.0, 0.5, 0.2], [0.0, 0.0, 0.0, 1.0]])
    cov = (a @ a.T) * 1e-3
    draws = sampler.sample(mean, cov, 50000, torch.Generator().manual_seed(1)).reshape(50000, 4)
    torch.testing.assert_close(draws.mean(0), mean, atol=1e-3, rtol=0)
    torch.testing.assert_close(torch.cov(draws.T), cov, atol=5e-5, rtol=0)
    again = sampler.sample(mean, cov, 50000, torch.Generator().manual_seed(1)).reshape(50000, 4)
    other = sampler.sample(mean, cov, 50000, torch.Generator().manual_seed(2)).reshape(50000, 4)
    assert torch.equal(draws, again)
    assert not torch.equal(draws, other)


def test_singular_covariance_is_jittered_not_refused():
    sampler = registry.create("sampler", "continuous", {"repeat": 1})
    direction = torch.tensor([1.0, 1.0, 0.0, 0.0])
    cov = torch.outer(direction, direction) * 1e-3  # rank 1: plain Cholesky fails
    with pytest.raises(torch.linalg.LinAlgError):
        torch.linalg.cholesky(cov)
    draws = sampler.sample(torch.zeros(4), cov, 1000, torch.Generator().manual_seed(0)).reshape(1000, 4)
    assert draws[:, 0].std().item() == pytest.approx(1e-3**0.5, rel=0.1)
    assert (draws[:, 0] - draws[:, 1]).abs().max().item() < 1e-3  # the samples stay on the line


@pytest.mark.parametrize("executed, dropped, leftover",
                         [(0, 0, 0), (1, 0, 1), (2, 0, 2), (3, 1, 0), (4, 1, 1), (6, 2, 0), (15, 5, 0), (30, 5, 0)])
def test_shift_drops_executed_distinct_steps_and_fills_from_the_initial_mean(executed, dropped, leftover):
    sampler = registry.create("sampler", "hybrid-lift", {"initial_lift_mean": 0.25})  # repeat 3
    steps = torch.arange(5, dtype=torch.float32)[:, None]
    raw = torch.cat([steps * 0.005 - 0.01, steps * -0.004, steps * 0.6], 1).reshape(-1)  # 5 steps x (dx, dy, lift)
    before = raw.clone()
    shifted, left = sampler.shift(raw, executed, 15)
    assert left == leftover  # actions of the new first step already executed (each step lasts 3)
    assert shifted.shape == raw.shape
    rows = shifted.reshape(5, 3)
    torch.testing.assert_close(rows[:5 - dropped], raw.reshape(5, 3)[dropped:])
    assert rows[5 - dropped:].tolist() == [[0.0, 0.0, 0.25]] * dropped
    torch.testing.assert_close(raw, before, rtol=0, atol=0)  # the carried plan itself is left alone


def test_shift_brings_values_beyond_the_executed_range_to_its_edge():
    sampler = registry.create("sampler", "hybrid-lift", {"clip_m": 0.035, "lift_values": 4, "repeat": 1})
    raw = torch.tensor([0.2, -0.5, 7.0, 0.01, 0.02, -2.0])  # 2 distinct steps
    shifted, _ = sampler.shift(raw, 0, 2)
    assert shifted.tolist() == pytest.approx([0.035, -0.035, 3.0, 0.01, 0.02, 0.0])
    # the same executable actions: only the raw vector the next search is centred on changes
    torch.testing.assert_close(sampler.to_actions(shifted.reshape(1, 2, 3)), sampler.to_actions(raw.reshape(1, 2, 3)))
