"""Closed-loop planning: vmpc.planning.loop.run_episode with CEM + expected distance pushes a pixel onto its goal.

The loop is the project's own (vmpc.planning.loop.run_episode: replan every step, execute the first action, carry the
chosen plan's 1-step prediction over as the next P_0), around the shared fake env and analytic predictor
(tests/fakes.py), which know the same physics, so this tests the planning logic only; the real simulator is
tested in tests/integration. The env has one cube that moves with the end-effector exactly by each action's
(dx, dy), converted to pixels (x to the right = +col, y forward = -row); the predictor moves a Gaussian blob
by the same displacement. The cost, samplers and optimizer are the registered built-ins.
"""

import math

import numpy as np
import pytest
from fakes import AnalyticPredictor, FakeEnv

from vmpc import registry
from vmpc.interfaces import Task
from vmpc.planning.config import MpcConfig
from vmpc.planning.loop import run_episode

SIZE = 32  # 0.035 m sampler clip -> at most 3.5 px per step; initial std 0.03 m = 3 px
TASK = Task(name="dot-to-goal", seed=0, designated=np.array([[24.0, 12.0]]), goals=np.array([[18.0, 27.0]]),
            objects=["cube"])


def dot_env():  # only the cube, carried by the end-effector; as many lift values as hybrid-lift draws
    return FakeEnv(tasks=[TASK], image_size=SIZE, still={}, lift_values=4)


def dot_predictor():
    """The cube's physics with Gaussian blobs of 1 px for maps, one context frame (so the planner passes no
    action history: actions are the plan's T actions), the context of batch 1 against n action sequences, and
    no frames for the candidates (the cost reads only the pixel maps)."""
    return AnalyticPredictor(moves=(True,), image_size=SIZE, context_frames=1, blob_std_px=1.0,
                             batch_one_context=True, can_skip_images=True)


@pytest.mark.parametrize("sampler_name", ["continuous", "hybrid-lift"])
def test_cem_expected_distance_moves_the_pixel_to_its_goal(sampler_name):
    parts = dict(sampler=registry.create("sampler", sampler_name, {}), predictor=dot_predictor(),
                 cost=registry.create("cost", "expected-distance", {}),
                 optimizer=registry.create("optimizer", "cem", {}))  # paper settings: 3 iterations, 200 samples
    episode = run_episode(dot_env(), TASK, MpcConfig(horizon=15, steps=15), seed=0, progress=False, **parts)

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
    parts = dict(sampler=registry.create("sampler", "hybrid-lift", {}), predictor=dot_predictor(),
                 cost=registry.create("cost", "expected-distance", {}), optimizer=optimizer)
    episode = run_episode(dot_env(), TASK, MpcConfig(horizon=15, steps=15, execute_steps=3), seed=0,
                          progress=False, **parts)
    assert [p.step for p in episode.plans] == [0, 3, 6, 9, 12]
    assert calls == [3] * 5  # the loop reports what each plan executed
    assert optimizer.last_info["warm_start"] is True
    distances = np.linalg.norm(episode.true_pixels[1:, 0] - TASK.goals[0], axis=-1)
    assert distances[3] < distances[0] - 5, distances  # it heads for the goal
    # committing to 3 noisy actions at a time, it hovers about the goal rather than settling on it
    assert distances.min() < 1.0, distances
    assert distances[-5:].mean() < 2.0, distances
