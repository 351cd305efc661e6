"""Closed-loop planning with an analytic predictor: CEM + expected distance push a pixel onto its goal.

The "predictor" is the known physics of a pixel that moves with the end-effector: each step shifts a
Gaussian blob by the action's (dx, dy) converted to pixels (x to the right = +col, y forward = -row).
The MPC loop (replan every step, execute the first action) is written out here, not imported.
"""

import math

import pytest
import torch

from vmpc import registry

SIZE = 32
PX_PER_M = 100.0  # 0.035 m clip -> at most 3.5 px per step; initial std 0.03 m = 3 px
BLOB_STD_PX = 1.0


def predict_maps(start_px, actions):  # start (2,) (row, col), actions (n, T, 3) -> (n, T, 1, H, W)
    step_px = torch.stack([-actions[..., 1], actions[..., 0]], dim=-1) * PX_PER_M  # (n, T, 2)
    centres = start_px + step_px.cumsum(dim=1)  # (n, T, 2)
    rows = torch.arange(SIZE, dtype=torch.float32).reshape(1, 1, SIZE, 1)
    cols = torch.arange(SIZE, dtype=torch.float32).reshape(1, 1, 1, SIZE)
    sq = (rows - centres[..., 0, None, None]) ** 2 + (cols - centres[..., 1, None, None]) ** 2  # (n, T, H, W)
    # softmax, not exp / sum: a blob pushed off the picture keeps its mass at the border (as a learned
    # predictor's renormalised maps do) instead of underflowing to an all-zero, zero-cost map
    blob = torch.softmax((-sq / (2 * BLOB_STD_PX**2)).flatten(2), dim=-1)
    return blob.reshape(sq.shape)[:, :, None]


@pytest.mark.parametrize("sampler_name", ["continuous", "hybrid-lift"])
def test_cem_expected_distance_moves_the_pixel_to_its_goal(sampler_name):
    cost = registry.create("cost", "expected-distance", {})
    sampler = registry.create("sampler", sampler_name, {})
    cem = registry.create("optimizer", "cem", {})  # paper settings: 3 iterations, 200 samples, 10 elites
    generator = torch.Generator().manual_seed(0)
    pixel = torch.tensor([24.0, 12.0])
    goal = torch.tensor([[18.0, 27.0]])
    start_distance = (pixel - goal[0]).norm().item()
    distances = []
    for _ in range(15):  # MPC: plan 15 steps, execute one action, replan from where the pixel really is
        plan = cem.optimize(lambda actions, p=pixel: cost(predict_maps(p, actions), goal), sampler, 15, generator)
        assert plan.shape == (15, 3)
        pixel = pixel + torch.stack([-plan[0, 1], plan[0, 0]]) * PX_PER_M
        distances.append((pixel - goal[0]).norm().item())
    assert start_distance == pytest.approx(math.hypot(6, 15))
    assert distances[3] < start_distance - 10  # it heads for the goal at nearly the 3.5 px/step limit
    # it arrives and stays: within 1 px on average over the last 5 steps; sampling noise (3 iterations
    # with 1.75 px exploration) makes single steps wobble by a few tenths of a pixel
    assert min(distances) < 1.0, distances  # it gets within 1 px of the goal
    assert sum(distances[-5:]) / 5 < 1.0, distances
    assert max(distances[-5:]) < 2.0, distances
