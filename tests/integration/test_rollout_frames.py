"""The simulator's frames for a chosen plan (what the run report shows beneath the predicted ones), on the real
sawyer-push env: the same positions as the unrendered roll-out, the frames that stepping really shows, and the
env left as it was."""

from __future__ import annotations

import numpy as np
import pytest

from vmpc import registry
from vmpc.planning.truth import EpisodeTrack

pytestmark = pytest.mark.integration


def test_rendered_rollout_matches_the_unrendered_one_and_what_stepping_shows():
    env = registry.create("env", "sawyer-push", {})
    try:
        task = env.tasks("push-seen")[3]
        obs = env.reset(seed=task.seed, task=task)
        track = EpisodeTrack(env, task, obs)
        towards = obs.objects[task.objects[0]][:2] - obs.state[:2]
        towards = towards / np.linalg.norm(towards) * env.max_step_m
        plan = np.array([[*towards, 0.0]] * 5 + [[0.0, 0.0, 2.0]] + [[*-towards, 0.0]] * 2, dtype=np.float32)
        qpos = np.array(env.sim_env.sim.data.qpos)

        pixels, frames = track.rollout_frames(plan)
        np.testing.assert_array_equal(pixels, track.rollout_pixels(plan))  # rendering changes no physics
        np.testing.assert_array_equal(np.array(env.sim_env.sim.data.qpos), qpos)  # the env left as it was
        assert frames.shape == (len(plan), *obs.image.shape) and frames.dtype == np.uint8
        assert np.abs(pixels[-1] - pixels[0]).max() > 1.0  # the push moved the object

        for t, action in enumerate(plan):  # then executed for real: the same frames and positions
            track.add(env.step(action), action)
            np.testing.assert_array_equal(track.frames[-1], frames[t])
            np.testing.assert_allclose(track.true_pixels[-1], pixels[t + 1], atol=1e-9)
    finally:
        env.close()
