"""Closed-loop planning: vmpc.planning.loop.run_episode with CEM + expected distance pushes a pixel onto its goal.

The loop is the project's own (vmpc.planning.loop.run_episode: replan every step, execute the first action, carry the
chosen plan's 1-step prediction over as the next P_0), around an analytic env and an analytic predictor that
know the same physics, so this tests the planning logic only; the real simulator is tested in
tests/integration. The env has one "dot" that moves with the end-effector exactly by each action's (dx, dy),
converted to pixels (x to the right = +col, y forward = -row); the predictor shifts a Gaussian blob by the
same displacement. The cost, samplers and optimizer are the registered built-ins.
"""

import math

import numpy as np
import pytest
import torch

from vmpc import registry
from vmpc.interfaces import Env, Observation, Prediction, Task, VideoPredictor
from vmpc.planning.config import MpcConfig
from vmpc.planning.loop import run_episode
from vmpc.planning.pixel_maps import expected_positions

SIZE = 32
PX_PER_M = 100.0  # 0.035 m clip -> at most 3.5 px per step; initial std 0.03 m = 3 px
BLOB_STD_PX = 1.0
TASK = Task(name="dot-to-goal", seed=0, designated=np.array([[24.0, 12.0]]), goals=np.array([[18.0, 27.0]]),
            objects=["dot"])


def to_pixel(xyz):  # world (x, y, z) in m -> (row, col); the world origin is the image centre
    return np.array([SIZE / 2 - PX_PER_M * xyz[1], SIZE / 2 + PX_PER_M * xyz[0]])


class DotEnv(Env):
    """A dot carried by the end-effector: each step moves both by the action's (dx, dy); lift does nothing."""

    name = "dot"
    image_size = SIZE
    action_dim = 3
    lift_values = 4  # as many as the hybrid-lift sampler draws

    def reset(self, seed=None, task=None):
        row, col = task.designated[0]  # the dot starts under the task's designated pixel
        self.ee = np.array([(col - SIZE / 2) / PX_PER_M, (SIZE / 2 - row) / PX_PER_M, 0.0])
        return self._observe()

    def step(self, action):
        self.ee[:2] += np.asarray(action, dtype=np.float64)[:2]
        return self._observe()

    def project(self, world_xyz):
        return to_pixel(world_xyz)

    def tasks(self, suite):
        return [TASK]

    def _observe(self):
        image = np.zeros((SIZE, SIZE, 3), np.uint8)
        row, col = np.clip(np.round(to_pixel(self.ee)).astype(int), 0, SIZE - 1)
        image[row, col] = 255
        return Observation(image, self.ee.copy(), {"dot": self.ee.copy()})


def blob_maps(centres):  # (..., 2) (row, col) -> (..., H, W) Gaussian blobs that sum to 1
    rows = torch.arange(SIZE, dtype=torch.float32)[:, None]
    cols = torch.arange(SIZE, dtype=torch.float32)[None, :]
    sq = (rows - centres[..., 0, None, None]) ** 2 + (cols - centres[..., 1, None, None]) ** 2
    # softmax, not exp / sum: a blob pushed off the picture keeps its mass at the border (as a learned
    # predictor's renormalised maps do) instead of underflowing to an all-zero, zero-cost map
    return torch.softmax((-sq / (2 * BLOB_STD_PX**2)).flatten(-2), dim=-1).reshape(sq.shape)


class DotPredictor(VideoPredictor):
    """The dot's physics: each designated pixel's map moves from its expected position in the last context
    map by the cumulative action displacement. Frames are not predicted: the last context frame is repeated
    (the cost reads only the pixel maps)."""

    name = "analytic-dot"
    context_frames = 1  # so the planner passes no action history: actions are the plan's T actions
    image_size = SIZE
    action_dim = 3
    state_dim = 3
    batch_one_context = True  # context and pixel maps of batch 1 against n action sequences
    can_skip_images = True

    def forward(self, images, states, actions, pixel_dists=None, *, with_images=True, ground_truth=None,
                sampling_prob=0.0):
        # images (b, 1, 3, H, W), pixel_dists (b, P, H, W) with b = 1 or n; actions (n, T, A)
        step_px = torch.stack([-actions[..., 1], actions[..., 0]], dim=-1) * PX_PER_M  # (n, T, 2)
        start = expected_positions(pixel_dists)  # (b, P, 2)
        centres = start[:, None] + step_px.cumsum(dim=1)[:, :, None]  # (n, T, P, 2)
        maps = blob_maps(centres)  # (n, T, P, H, W)
        frames = images[:, -1:].expand(len(actions), actions.shape[1], -1, -1, -1) if with_images else None
        return Prediction(frames, maps)


@pytest.mark.parametrize("sampler_name", ["continuous", "hybrid-lift"])
def test_cem_expected_distance_moves_the_pixel_to_its_goal(sampler_name):
    parts = dict(sampler=registry.create("sampler", sampler_name, {}), predictor=DotPredictor(),
                 cost=registry.create("cost", "expected-distance", {}),
                 optimizer=registry.create("optimizer", "cem", {}))  # paper settings: 3 iterations, 200 samples
    episode = run_episode(DotEnv(), TASK, MpcConfig(horizon=15, steps=15), seed=0, progress=False, **parts)

    # the loop planned: one plan of 15 actions per executed step, whose first action was executed
    assert episode.first_step == 0  # one context frame: planning starts at the reset frame
    assert len(episode.plans) == 15 and [p.step for p in episode.plans] == list(range(15))
    for plan in episode.plans:
        assert plan.actions.shape == (15, 3)
    np.testing.assert_array_equal(episode.actions, np.stack([p.actions[0] for p in episode.plans]))
    assert "exploitation" not in episode.metrics  # the env cannot save its state: no exploitation gap

    goal = TASK.goals[0]
    start_distance = np.linalg.norm(episode.true_pixels[0, 0] - goal)
    distances = np.linalg.norm(episode.true_pixels[1:, 0] - goal, axis=-1)  # after each executed step
    assert start_distance == pytest.approx(math.hypot(6, 15))
    assert distances[3] < start_distance - 10, distances  # it heads for the goal at nearly the 3.5 px/step limit
    # it arrives and stays: within 1 px on average over the last 5 steps; sampling noise (3 iterations
    # with 1.75 px exploration) makes single steps wobble by a few tenths of a pixel
    assert distances.min() < 1.0, distances  # it gets within 1 px of the goal
    assert distances[-5:].mean() < 1.0, distances
    assert distances[-5:].max() < 2.0, distances

    m = episode.metrics
    assert m["initial_distance_px"] == pytest.approx(start_distance)
    assert m["final_distance_px"] == pytest.approx(distances[-1])
    assert m["improvement_px"] == pytest.approx(start_distance - distances[-1])


def test_warm_started_cem_executing_three_actions_per_plan_reaches_the_goal():
    optimizer = registry.create("optimizer", "cem", {"warm_start": True})
    calls = []
    advance = optimizer.advance
    optimizer.advance = lambda executed: (calls.append(executed), advance(executed))[-1]
    parts = dict(sampler=registry.create("sampler", "hybrid-lift", {}), predictor=DotPredictor(),
                 cost=registry.create("cost", "expected-distance", {}), optimizer=optimizer)
    episode = run_episode(DotEnv(), TASK, MpcConfig(horizon=15, steps=15, execute_steps=3), seed=0,
                          progress=False, **parts)
    assert [p.step for p in episode.plans] == [0, 3, 6, 9, 12]
    assert calls == [3] * 5  # the loop reports what each plan executed
    assert optimizer.last_info["warm_start"] is True
    distances = np.linalg.norm(episode.true_pixels[1:, 0] - TASK.goals[0], axis=-1)
    assert distances[3] < distances[0] - 5, distances  # it heads for the goal
    # committing to 3 noisy actions at a time, it hovers about the goal rather than settling on it
    assert distances.min() < 1.0, distances
    assert distances[-5:].mean() < 2.0, distances
