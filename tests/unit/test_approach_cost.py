"""The approach term and the weighted sum of costs, on a pinhole camera whose projection is known exactly."""

import numpy as np
import pytest
import torch
from fakes import FakeEnv
from vmpc_costs.approach import camera_matrix, project_points

from vmpc import registry
from vmpc.errors import ConfigError
from vmpc.interfaces import Env, Task, plan_cost
from vmpc.planning.pixel_maps import one_hot_pixels

FOCAL_PX, HEIGHT_M = 60.0, 1.0  # a camera 1 m above the table's origin, looking straight down


def look_down(xyz):  # (..., 3) -> (..., 2) (row, col): x to the right, y up the picture
    xyz = np.asarray(xyz, dtype=float)
    depth = HEIGHT_M - xyz[..., 2]
    return np.stack([32 - FOCAL_PX * xyz[..., 1] / depth, 32 + FOCAL_PX * xyz[..., 0] / depth], -1)


class Camera(FakeEnv):  # the shared fake env seen through a perspective camera
    name = "camera"

    def project(self, world_xyz):
        return look_down(world_xyz)


class Blind(Env):  # the interface's own project(): it cannot say where a point is
    name = "blind"


def test_the_camera_matrix_reproduces_a_perspective_projection():
    matrix = camera_matrix(look_down, [0.0, 0.0, 0.1])
    points = np.random.default_rng(0).uniform([-0.4, -0.4, 0.0], [0.4, 0.4, 0.3], (40, 3))
    got = project_points(torch.from_numpy(matrix), torch.from_numpy(points)).numpy()
    np.testing.assert_allclose(got, look_down(points), atol=1e-9)


def still_maps(pixel, steps, n):  # (n, T, 1, 64, 64): the designated pixel predicted where it is
    return torch.from_numpy(one_hot_pixels(np.array([pixel]), (64, 64))).expand(n, steps, 1, 64, 64)


def approach(task, **options):
    cost = registry.create("cost", "approach", options)
    cost.attach(Camera(), task)
    return cost


def test_the_plan_that_reaches_the_pushing_point_costs_nothing_and_others_their_closest_distance():
    # the object at (32, 32) must go 10 px right: its pushing point is 4 px to its left, at (32, 28)
    task = Task("t", 0, np.array([[32.0, 32.0]]), np.array([[32.0, 42.0]]), ["cube"])
    cost = approach(task, behind_px=4.0)
    state = torch.tensor([-0.2, 0.0, 0.0], dtype=torch.float64)  # the arm at (32, 20)
    step = 4 / FOCAL_PX  # 4 px per step
    actions = torch.zeros(3, 3, 3)
    actions[0, :, 0] = step  # 20 -> 24 -> 28 -> 32: passes the pushing point at its 2nd step
    actions[1, :, 0] = -step  # away: 16, 12, 8; the closest it gets is 12 px
    actions[2, :, 1] = step  # up the picture: rows 28, 24, 20 at col 20
    got = cost(still_maps([32, 32], 3, 3), torch.tensor([[32.0, 42.0]]), actions=actions, state=state)
    np.testing.assert_allclose(got.numpy(), [0.0, 12.0, np.hypot(4.0, 8.0)], atol=1e-6)


def test_a_pixel_that_must_stay_put_or_is_at_its_goal_draws_nothing():
    task = Task("t", 0, np.array([[32.0, 32.0], [10.0, 10.0]]), np.array([[32.0, 42.0], [10.0, 10.0]]),
                ["cube", "post"])
    cost = approach(task)
    state = torch.tensor([0.3, 0.3, 0.0], dtype=torch.float64)
    actions = torch.zeros(1, 2, 3)
    maps = torch.cat([still_maps([32, 42], 2, 1), still_maps([12, 10], 2, 1)], dim=2)  # at its goal; moved 2 px
    assert cost(maps, torch.tensor([[32.0, 42.0], [10.0, 10.0]]), actions=actions, state=state).item() == 0.0


def test_the_weighted_sum_adds_its_terms_and_passes_the_plan_only_to_those_that_read_it():
    task = Task("t", 0, np.array([[32.0, 32.0]]), np.array([[32.0, 42.0]]), ["cube"])
    total = registry.create("cost", "weighted-sum", {"terms": [
        {"type": "expected-distance", "final_step_weight": 1.0}, {"type": "approach", "weight": 2.5}]})
    assert total.reads_plan
    total.attach(Camera(), task)
    maps, goals = still_maps([32, 32], 3, 2), torch.tensor([[32.0, 42.0]])
    state, actions = torch.tensor([-0.2, 0.0, 0.0]), torch.zeros(2, 3, 3)
    actions[1, :, 0] = 4 / FOCAL_PX
    paper = registry.create("cost", "expected-distance", {"final_step_weight": 1.0})(maps, goals)
    np.testing.assert_allclose(paper.numpy(), [40.0, 40.0])  # 10 px on 3 steps, the last counted twice
    term = approach(task)(maps, goals, actions=actions, state=state)
    got = plan_cost(total, maps, goals, actions, state)
    np.testing.assert_allclose(got.numpy(), (paper + 2.5 * term).numpy(), rtol=1e-6)
    plain = registry.create("cost", "weighted-sum", {"terms": [{"type": "expected-distance"}]})
    assert not plain.reads_plan
    np.testing.assert_allclose(plan_cost(plain, maps, goals, actions, state).numpy(), [30.0, 30.0])


@pytest.mark.parametrize("terms, key", [
    ([], "terms"),
    ([{"type": "expected-distance", "weight": -1}], "terms.0.weight"),
    ([{"type": "expected-distance"}, {"type": "approach", "weight": float("inf")}], "terms.1.weight"),
    ([{"type": "approach", "behind_px": -2}], "terms.0.behind_px"),
    ([{"weight": 1}], "terms.0.type"),
    (["expected-distance"], "terms.0"),
])
def test_terms_that_cannot_work_are_refused_naming_the_key(terms, key):
    with pytest.raises(ConfigError) as err:
        registry.create("cost", "weighted-sum", {"terms": terms})
    assert err.value.key == key
    assert "\n" not in str(err.value)


def test_an_env_without_a_camera_is_refused_before_planning():
    task = Task("t", 0, np.array([[32.0, 32.0]]), np.array([[32.0, 42.0]]), ["cube"])
    with pytest.raises(ConfigError) as err:
        registry.create("cost", "approach", {}).attach(Blind(), task)
    assert err.value.key == "cost"
