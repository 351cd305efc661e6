"""Many action sequences of `sawyer-push` rolled out together from the env's current state.

`SawyerPushEnv.rollout` steps the env's own simulator one candidate at a time. Here every candidate gets its
own MjData, copied from the env's, and each control step's 50 physics substeps (4 ms each) run for all of them
in one compiled call (`vmpc_envs.osc.OscLaw.substeps`: `mj_step1`, robosuite's arm law, `mj_step2`, MuJoCo's
C functions called directly): no Python between substeps. Sensors are switched off while the candidates run
(they are outputs only, nothing here reads them, and the force-torque sensor costs a pass over every body at
each substep) and switched back on after.

What each control step does is `SawyerPushEnv.advance` followed by robosuite's control step for the lean
set-up (`vmpc_envs.control_step`): the (dx, dy) clip, the lift countdown, the target clipped to the
workspace from the end-effector's position, the goal (position from the target, orientation from the
reference site as robosuite's "achieved" goal update computes it), the gripper's command (the same in every
candidate: it depends on its own past commands only, so robosuite's gripper controller computes it once),
the arm torques clipped to the actuators' range. The result is the env's own roll-out bit for bit
(tests/integration/test_batch_rollout.py); the env's simulator and controllers are left as they were.
"""

from __future__ import annotations

import mujoco
import numpy as np

from vmpc_envs.osc import OscLaw
from vmpc_envs.sim_state import load_physics

# candidates simulated side by side: enough to share each control step's Python, few enough that their
# MjData stay in the CPU's caches (MuJoCo's step slows by a third at 30)
GROUP = 8


class BatchRollout:
    """`run(plans)` for an env whose `lean_stepping` holds (the controller set-up `ControlStep` covers)."""

    def __init__(self, env, grip: float):
        if not env.lean_stepping:
            raise ValueError("batched roll-outs cover the lean control step's controller set-up only")
        self.env, self.grip = env, grip
        task = env.sim_env
        self.task = task
        self.robot = robot = task.robots[0]
        self.model = task.sim.model._model
        self.substeps = int(task.control_timestep / task.model_timestep)
        gripper = robot.get_gripper_name("right")
        self.gripper_controller = robot.part_controllers[gripper]
        self.gripper = robot.gripper["right"]
        self.gripper_actuators = np.asarray(robot._ref_actuators_indexes_dict[gripper], dtype=np.intp)
        self.gripper_slice = slice(*robot.composite_controller._action_split_indexes[gripper])
        self.eef_site = robot.eef_site_id["right"]
        self.law = OscLaw(robot, self.model, GROUP)
        self._datas = [mujoco.MjData(self.model) for _ in range(GROUP)]
        self.law.bind(self._datas)  # row b is always candidate data b of a group

    def run(self, plans, bodies) -> np.ndarray:  # (B, T, A), body ids (K,) -> (B, T+1, K, 3) world positions
        plans = np.asarray(plans, dtype=float)
        count, steps = plans.shape[:2]
        env = self.env
        positions = np.empty((count, steps + 1, len(bodies), 3))
        state = env.save_state()  # also what the gripper's controller (run on the env's own) changes
        flags = self.model.opt.disableflags
        try:
            # sensors are outputs only (nothing of the dynamics reads them) and the candidates' are never
            # read; the force-torque sensor costs a pass over all bodies and contacts at every substep
            self.model.opt.disableflags = flags | mujoco.mjtDisableBit.mjDSBL_SENSOR
            grippers = [self._gripper_command() for _ in range(steps)]
            for start in range(0, count, GROUP):
                group = slice(start, min(count, start + GROUP))
                positions[group] = self._group(plans[group], bodies, state, grippers)
        finally:
            self.model.opt.disableflags = flags
            env.restore_state(state)
        return positions

    def _group(self, plans, bodies, state, grippers) -> np.ndarray:  # (G, T, A) -> (G, T+1, K, 3)
        env, model = self.env, self.model
        count, steps = plans.shape[:2]
        datas = self._datas[:count]
        for data in datas:  # each step's mj_step1 recomputes what a forward would
            load_physics(model, data, state)
        positions = np.empty((count, steps + 1, len(bodies), 3))
        positions[:, 0] = datas[0].xpos[bodies]
        lift_left = np.full(count, state["lift_steps_left"])
        (x0, x1), (y0, y1) = env.workspace_xy
        heights = (env.ee_height(False), env.ee_height(True))
        for t in range(steps):  # SawyerPushEnv.advance for each candidate
            action = plans[:, t]
            delta_xy = np.clip(action[:, :2], -env.max_step_m, env.max_step_m)
            lift = np.clip(np.rint(action[:, 2]), 0, env.lift_values - 1).astype(int)
            lift_left = np.maximum(lift_left, lift)
            lifted = lift_left > 0
            lift_left = np.maximum(0, lift_left - 1)
            ee_xy = np.stack([data.site_xpos[self.eef_site][:2] for data in datas])
            target = np.clip(ee_xy + delta_xy, (x0, y0), (x1, y1))
            goal_pos = np.concatenate([target, np.where(lifted, heights[1], heights[0])[:, None]], axis=1)
            self._control_step(datas, goal_pos, grippers[t])
            for b, data in enumerate(datas):
                positions[b, t + 1] = data.xpos[bodies]
        return positions

    def _gripper_command(self) -> np.ndarray:
        # what robosuite's composite controller writes to the gripper's actuators at a policy step
        goal = np.array([0.0, 0.0, 0.0, self.grip])[self.gripper_slice]
        self.gripper_controller.set_goal(self.gripper.format_action(goal))
        ctrl = self.gripper_controller.run_controller()
        return np.clip(ctrl, self.model.actuator_ctrlrange[self.gripper_actuators, 0],
                       self.model.actuator_ctrlrange[self.gripper_actuators, 1])

    def _control_step(self, datas, goal_pos, gripper_ctrl) -> None:
        # the goal orientation: robosuite's "achieved"; the policy substep also writes the gripper's command
        self.law.substeps(len(datas), self.substeps, goal_pos, first=(self.gripper_actuators, gripper_ctrl))
