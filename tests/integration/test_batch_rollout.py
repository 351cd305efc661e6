"""Batched roll-outs of `sawyer-push` (vmpc_envs/batch_rollout.py) against robosuite's own env.step on the
real simulator: every candidate's object positions bit for bit, over more candidates than one group, with
pushes, lifts and the workspace edge, and the env left exactly as it was."""

from __future__ import annotations

import numpy as np
import pytest
from vmpc_envs.batch_rollout import GROUP

from vmpc import registry

pytestmark = pytest.mark.integration

SEED, ENV = 4321, {"objects": ["cube", "cylinder"]}


def _plans(env, obs, count: int, steps: int = 10) -> np.ndarray:  # (count, steps, 3)
    rng = np.random.default_rng(7)
    towards = obs.objects["cube"][:2] - obs.state[:2]
    towards = towards / np.linalg.norm(towards) * env.max_step_m
    plans = [np.array([[*towards, 0.0]] * 7 + [[*towards, 2.0]] + [[*-towards, 0.0]] * 2),  # push, lift, back
             np.array([[0.2, 0.2, 0.0]] * steps)]  # clipped to max_step_m, then to the workspace's corner
    while len(plans) < count:
        noise = rng.normal(0.0, 0.6 * env.max_step_m, (steps, 2))
        lifts = rng.integers(0, env.lift_values, steps) * (rng.random(steps) < 0.2)
        plans.append(np.c_[towards + noise, lifts])
    return np.stack(plans).astype(float)


def test_batched_rollouts_are_robosuites_steps_bit_for_bit():
    env, reference = (registry.create("env", "sawyer-push", ENV) for _ in range(2))
    reference.lean_control = False  # every control step through robosuite's env.step, one candidate at a time
    try:
        obs = env.reset(seed=SEED)
        reference.reset(seed=SEED)
        assert env.lean_stepping and not reference.lean_stepping
        for _ in range(2):  # from a state the env has stepped into, not only from a reset
            obs = env.step([0.01, 0.0, 0.0])
            reference.step([0.01, 0.0, 0.0])
        plans = _plans(env, obs, GROUP + 3)  # two groups
        qpos = np.array(env.sim_env.sim.data.qpos)
        batched, stepped = env.rollouts(plans), reference.rollouts(plans)
        assert set(batched) == set(stepped) == {"cube", "cylinder"}
        for name in batched:
            assert batched[name].shape == (len(plans), plans.shape[1] + 1, 3)
            np.testing.assert_array_equal(batched[name], stepped[name])
        moved = np.linalg.norm(batched["cube"][:, -1, :2] - batched["cube"][:, 0, :2], axis=1)
        assert moved.max() > 0.02  # some candidates push the cube: contact is compared, not only free motion
        # the env is left as it was: the same state, and its next step is the reference's
        np.testing.assert_array_equal(env.sim_env.sim.data.qpos, qpos)
        after, ref_after = env.step([0.0, 0.01, 1.0]), reference.step([0.0, 0.01, 1.0])
        np.testing.assert_array_equal(after.image, ref_after.image)
        np.testing.assert_array_equal(env.sim_env.sim.data.qpos, reference.sim_env.sim.data.qpos)
        # the roll-outs' sensors (off while they run) are the env's again: its force-torque sensor reads
        assert env.sim_env.sim.model.opt.disableflags == reference.sim_env.sim.model.opt.disableflags
        assert np.abs(env.sim_env.sim.data.sensordata).max() > 0
        np.testing.assert_array_equal(env.sim_env.sim.data.sensordata, reference.sim_env.sim.data.sensordata)
    finally:
        env.close()
        reference.close()


def test_one_candidate_and_none():
    env = registry.create("env", "sawyer-push", ENV)
    try:
        obs = env.reset(seed=SEED)
        plan = _plans(env, obs, 2)[:1]
        one = env.rollouts(plan)
        alone = env.rollout(plan[0])
        for name in one:
            np.testing.assert_array_equal(one[name][0], alone[name])
        empty = env.rollouts(plan[:, :0])  # no actions: where everything is now
        np.testing.assert_array_equal(empty["cube"][:, 0], obs.objects["cube"][None])
    finally:
        env.close()


def test_the_law_refuses_what_its_compiled_loop_cannot_check():
    env = registry.create("env", "sawyer-push", ENV)
    try:
        obs = env.reset(seed=SEED)
        env.rollouts(_plans(env, obs, 1))
        law, datas = env._batch.law, env._batch._datas
        with pytest.raises(ValueError, match="bound to a law"):
            law.bind(datas + datas[:1])  # more MjData than its buffers hold
        with pytest.raises(ValueError, match="rows asked"):
            law.substeps(GROUP + 1, 1, np.zeros((GROUP + 1, 3)))
        with pytest.raises(ValueError, match="goal positions"):
            law.substeps(2, 1, np.zeros((3, 3)))
        with pytest.raises(ValueError, match="one per actuator"):
            law.substeps(1, 1, np.zeros((1, 3)), first=([0, 1], [0.0]))
    finally:
        env.close()
