"""sim-oracle and state save/restore on the real simulator: the oracle's predictions are what the env then
does, worker processes agree with the env in this process, and predicting leaves no trace."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from vmpc import registry
from vmpc.interfaces import Task
from vmpc.planning.pixel_maps import one_hot_pixels

pytestmark = pytest.mark.integration

SEED, ENV = 1234, {"objects": ["cube"]}


def _approach(env):
    """Reset, then walk the end-effector to 6 cm short of the cube (real steps); returns the designated
    task (a pixel on the cube) and the last observation."""
    obs = env.reset(seed=SEED)
    pixel = np.round(env.project(obs.objects["cube"]))
    task = Task("oracle", SEED, pixel[None], pixel[None] + (0.0, 10.0), ["cube"])
    for _ in range(12):
        offset = obs.objects["cube"][:2] - obs.state[:2]
        if np.linalg.norm(offset) < 0.06:
            break
        step = np.clip(offset * 0.5, -env.max_step_m, env.max_step_m)
        obs = env.step([*step, 0.0])
    return task, obs


def test_oracle_predicts_what_the_env_does_and_leaves_the_state_untouched():
    env, reference = (registry.create("env", "sawyer-push", ENV) for _ in range(2))
    oracle = registry.create("predictor", "sim-oracle", {"workers": 2, "sigma_px": 0.0})
    try:
        task, obs = _approach(env)
        _, reference_obs = _approach(reference)
        np.testing.assert_array_equal(obs.image, reference_obs.image)
        oracle.attach(env, task)
        towards = obs.objects["cube"][:2] - obs.state[:2]
        towards = towards / np.linalg.norm(towards) * env.max_step_m
        plans = np.array([[[*towards, 0.0]] * 3, [[*-towards, 0.0]] * 3])  # through the cube, away from it
        history = np.full((2, 1, 3), 0.02)  # must be skipped: the oracle starts from the env's state
        actions = torch.from_numpy(np.concatenate([history, plans], 1)).float()  # (2, 1 + 3, 3)
        images = torch.zeros(1, 2, 3, 64, 64)
        p0 = torch.from_numpy(one_hot_pixels(task.designated, (64, 64)))[None]  # (1, P, H, W)

        candidates = oracle(images, torch.zeros(1, 2, 3), actions, p0, with_images=False)  # worker processes
        assert candidates.images is None and candidates.pixel_dists.shape == (2, 3, 1, 64, 64)
        predicted = oracle.last_pixels  # (2, 3, P, 2)
        chosen = oracle(images, torch.zeros(1, 2, 3), actions[:1], p0)  # in this process, rendered
        assert chosen.images.shape == (1, 3, 3, 64, 64)
        np.testing.assert_allclose(oracle.last_pixels[0], predicted[0], atol=1e-6)  # workers = this process
        assert np.linalg.norm(predicted[0, -1, 0] - task.designated[0]) > 1.0  # the push moves the cube
        assert np.linalg.norm(predicted[1, -1, 0] - task.designated[0]) < 0.5  # moving away does not

        start = env.project(obs.objects["cube"])
        for t, action in enumerate(plans[0]):
            executed, untouched = env.step(action), reference.step(action)
            # predicting left nothing behind: the env does exactly what one that never predicted does
            np.testing.assert_array_equal(executed.image, untouched.image)
            np.testing.assert_array_equal(executed.objects["cube"], untouched.objects["cube"])
            true_pixel = task.designated[0] + env.project(executed.objects["cube"]) - start
            assert np.linalg.norm(predicted[0, t, 0] - true_pixel) < 0.5
            np.testing.assert_array_equal(chosen.images[0, t].permute(1, 2, 0).mul(255).round().byte().numpy(),
                                          executed.image)
    finally:
        oracle.close()
        env.close()
        reference.close()
