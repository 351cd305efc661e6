"""Built-in costs against hand-computed answers."""

import math

import pytest
import torch

from vmpc import registry
from vmpc.errors import ConfigError


def one_hot_maps(positions, size=5):
    """positions: nested list (B, T, P) of (row, col) -> (B, T, P, size, size) one-hot maps."""
    pos = torch.tensor(positions)  # (B, T, P, 2)
    maps = torch.zeros(*pos.shape[:3], size, size)
    b, t, p = torch.meshgrid(*[torch.arange(n) for n in pos.shape[:3]], indexing="ij")
    maps[b, t, p, pos[..., 0], pos[..., 1]] = 1.0
    return maps


def test_expected_distance_one_hot_and_split_mass():
    cost = registry.create("cost", "expected-distance", {})
    goals = torch.tensor([[2.0, 2.0]])
    maps = one_hot_maps([[[(2, 2)], [(0, 0)]], [[(2, 4)], [(4, 3)]]])  # (2, 2, 1, 5, 5)
    # sample 1, step 1: half the mass 2 px left of the goal, half 2 px right: expected distance 2
    maps[1, 0, 0] = 0
    maps[1, 0, 0, 2, 0] = maps[1, 0, 0, 2, 4] = 0.5
    out = cost(maps, goals)
    assert out.shape == (2,)
    assert out[0].item() == pytest.approx(0 + math.sqrt(8), abs=1e-5)
    assert out[1].item() == pytest.approx(2 + math.sqrt(4 + 1), abs=1e-5)


def test_expected_distance_final_step_weight_and_fractional_goal():
    cost = registry.create("cost", "expected-distance", {"final_step_weight": 2.0})
    maps = one_hot_maps([[[(1, 1)], [(1, 1)], [(3, 1)]]])
    goals = torch.tensor([[1.0, 1.5]])  # fractional goals are exact: the grid is a real distance
    d_early, d_last = 0.5, math.sqrt(4 + 0.25)
    assert cost(maps, goals).item() == pytest.approx(2 * d_early + 3 * d_last, abs=1e-5)


def test_expected_distance_weights_and_stationary_pixel():
    cost = registry.create("cost", "expected-distance", {})
    start_obstacle = (4, 0)
    goals = torch.tensor([[0.0, 4.0], [float(start_obstacle[0]), float(start_obstacle[1])]])
    # sample 0: the pushed pixel reaches its goal, the obstacle stays (its goal is its start): cost 3 + 0
    # sample 1: the pushed pixel stays 4 px away, the obstacle is knocked 3 px up
    maps = one_hot_maps([[[(0, 1), start_obstacle], [(0, 4), start_obstacle]],
                         [[(0, 0), (1, 0)], [(0, 0), (1, 0)]]])
    equal = cost(maps, goals)
    assert equal.tolist() == pytest.approx([3.0, 4 + 4 + 3 + 3], abs=1e-5)
    weighted = cost(maps, goals, weights=torch.tensor([1.0, 0.5]))
    assert weighted.tolist() == pytest.approx([3.0, 8 + 0.5 * 6], abs=1e-5)
    with pytest.raises(ValueError, match="3 pixel weights for 2"):
        cost(maps, goals, weights=[1.0, 1.0, 1.0])


def test_expected_distance_matches_direct_product_on_random_maps():
    cost = registry.create("cost", "expected-distance", {"final_step_weight": 1.5})
    gen = torch.Generator().manual_seed(0)
    maps = torch.softmax(torch.randn(7, 4, 3, 16 * 12, generator=gen), -1).reshape(7, 4, 3, 16, 12)
    goals = torch.tensor([[3.0, 4.0], [15.0, 0.0], [7.5, 11.0]])
    weights = torch.tensor([1.0, 2.0, 0.25])
    rows, cols = torch.meshgrid(torch.arange(16.0), torch.arange(12.0), indexing="ij")
    grid = ((rows - goals[:, 0, None, None]) ** 2 + (cols - goals[:, 1, None, None]) ** 2).sqrt()  # (P, H, W)
    per_step = (maps * grid).sum((-1, -2))  # (B, T, P)
    per_step[:, -1] *= 2.5
    expected = (per_step * weights).sum((1, 2))
    torch.testing.assert_close(cost(maps, goals, weights), expected, rtol=1e-5, atol=1e-4)
    # a non-contiguous view and float64 give the same answer
    wide = torch.stack([maps, torch.zeros_like(maps)], dim=1).reshape(14, 4, 3, 16, 12)[::2].double()
    torch.testing.assert_close(cost(wide, goals, weights), expected.double(), rtol=1e-5, atol=1e-4)


def test_distance_grid_is_built_once_per_goals():
    cost = registry.create("cost", "expected-distance", {})
    built, goal_kernel = [], cost.goal_kernel
    cost.goal_kernel = lambda goals, height, width: (built.append(goals.tolist()), goal_kernel(goals, height, width))[1]
    maps = one_hot_maps([[[(0, 0)]]])
    assert cost(maps, torch.tensor([[0.0, 3.0]])).item() == pytest.approx(3.0)
    assert cost(maps, [[0.0, 3.0]]).item() == pytest.approx(3.0)
    assert built == [[[0.0, 3.0]]]  # same goals (as a list this time): no rebuild
    assert cost(maps, [[4.0, 0.0]]).item() == pytest.approx(4.0)
    assert built == [[[0.0, 3.0]], [[4.0, 0.0]]]


def test_neg_log_prob_eps_and_weights():
    cost = registry.create("cost", "neg-log-prob", {"eps": 1e-3})
    goals = torch.tensor([[1.0, 1.0], [0.0, 0.0]])
    maps = one_hot_maps([[[(1, 1), (2, 2)], [(0, 0), (0, 0)]]], size=3)  # (1, 2, 2, 3, 3)
    maps[0, 1, 0] = 0.25  # pixel 0, step 1: a uniform-ish 0.25 everywhere (not normalised; fine for the test)
    expected_p0 = -math.log(1 + 1e-3) - math.log(0.25 + 1e-3)
    expected_p1 = -math.log(0 + 1e-3) - math.log(1 + 1e-3)
    assert cost(maps, goals).item() == pytest.approx(expected_p0 + expected_p1, rel=1e-5)
    assert cost(maps, goals, weights=[2.0, 0.0]).item() == pytest.approx(2 * expected_p0, rel=1e-5)


def test_neg_log_prob_bilinear_fractional_goal_and_final_step():
    cost = registry.create("cost", "neg-log-prob", {"eps": 1e-6, "final_step_weight": 1.0})
    values = torch.arange(16.0).reshape(4, 4) / 120.0
    maps = values.expand(1, 2, 1, 4, 4)
    goal = torch.tensor([[1.5, 2.25]])
    # bilinear between rows 1, 2 and columns 2, 3
    prob = (0.5 * 0.75 * values[1, 2] + 0.5 * 0.25 * values[1, 3]
            + 0.5 * 0.75 * values[2, 2] + 0.5 * 0.25 * values[2, 3]).item()
    assert prob == pytest.approx((1.5 * 4 + 2.25) / 120.0)
    assert cost(maps, goal).item() == pytest.approx(-3 * math.log(prob + 1e-6), rel=1e-5)
    # a goal beyond the image border reads the border pixel
    assert cost(maps, [[9.0, -3.0]]).item() == pytest.approx(-3 * math.log(values[3, 0].item() + 1e-6), rel=1e-5)


def test_neg_log_prob_prefers_mass_on_goal():
    cost = registry.create("cost", "neg-log-prob", {})
    goals = torch.tensor([[2.0, 2.0]])
    on_goal = one_hot_maps([[[(2, 2)]]])
    off_goal = one_hot_maps([[[(2, 3)]]])
    out = cost(torch.cat([on_goal, off_goal]), goals)
    assert out[0].item() == pytest.approx(0.0, abs=1e-5)
    assert out[1].item() == pytest.approx(-math.log(1e-6), rel=1e-6)


@pytest.mark.parametrize("params, key", [({"final_step_weight": -1}, "final_step_weight"),
                                         ({"eps": 0}, "eps"), ({"epsilon": 1e-3}, "epsilon")])
def test_cost_config_errors_name_the_key(params, key):
    with pytest.raises(ConfigError) as err:
        registry.create("cost", "neg-log-prob", params)
    assert err.value.key == key
