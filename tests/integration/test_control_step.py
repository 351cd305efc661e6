"""The lean control step of `sawyer-push` (vmpc_envs/control_step.py) against robosuite's own env.step, on
the real simulator: the same physics bit for bit, through pushes, lifts and resets."""

from __future__ import annotations

import numpy as np
import pytest
from vmpc_envs.control_step import ControlStep

from vmpc import registry

pytestmark = pytest.mark.integration

SEED, ENV = 4321, {"objects": ["cube", "cylinder"]}


def _pair():
    lean, reference = (registry.create("env", "sawyer-push", ENV) for _ in range(2))
    reference.lean_control = False
    return lean, reference


def _qpos(env):
    return np.array(env.sim_env.sim.data.qpos)


def test_lean_steps_are_robosuites_steps_bit_for_bit():
    lean, reference = _pair()
    try:
        obs, ref_obs = lean.reset(seed=SEED), reference.reset(seed=SEED)
        assert lean.lean_stepping and not reference.lean_stepping  # else it compares robosuite with itself
        np.testing.assert_array_equal(_qpos(lean), _qpos(reference))
        # straight into the cube and through it, a lift over, then back: contact, lift and landing
        towards = obs.objects["cube"][:2] - obs.state[:2]
        towards = towards / np.linalg.norm(towards) * lean.max_step_m
        actions = [[*towards, 0.0]] * 8 + [[*towards, 2.0]] + [[*-towards, 0.0]] * 3
        for action in actions:
            obs, ref_obs = lean.step(action), reference.step(action)
            np.testing.assert_array_equal(_qpos(lean), _qpos(reference))
            np.testing.assert_array_equal(obs.image, ref_obs.image)
        start = lean.reset(seed=SEED).objects["cube"]
        assert np.linalg.norm(obs.objects["cube"][:2] - start[:2]) > 0.02  # the pushes moved the cube
        # a roll-out (what the oracle scores) and the state it leaves behind
        reference.reset(seed=SEED)
        plan = np.array([[*towards, 0.0]] * 6)
        rolled, ref_rolled = lean.rollout(plan), reference.rollout(plan)
        for name in rolled:
            np.testing.assert_array_equal(rolled[name], ref_rolled[name])
        np.testing.assert_array_equal(_qpos(lean), _qpos(reference))
    finally:
        lean.close()
        reference.close()


def test_other_controller_set_ups_fall_back_to_robosuites_step():
    env = registry.create("env", "sawyer-push", ENV)
    try:
        env.reset(seed=SEED)
        task = env.sim_env
        assert ControlStep.supports(task)
        arm = task.robots[0].part_controllers["right"]
        arm.input_ref_frame = "base"  # a set-up the lean step does not cover
        assert not ControlStep.supports(task)
        with pytest.raises(ValueError, match="OSC_POSITION"):
            ControlStep(task)
    finally:
        env.close()
