"""One robosuite control step of the `sawyer-push` task with robosuite's per-substep Python overhead cut.

robosuite's `env.step` runs its controller stack at every physics substep (50 per 0.2 s control step): the
composite controller, the OSC arm controller's state update (site lookups by name, three Jacobian queries),
the gripper controller, action-limit properties and every observable. Most of that work is the same at each
substep, and its Python cost was about 80 % of a candidate roll-out's time (MuJoCo's own step ~20 %).

`ControlStep` computes the same numbers with less of it. The first substep of a control step (the policy
step, which sets the controllers' goals and integrates the gripper command) goes through robosuite's own
`robot.control`; the other substeps recompute only what changes between substeps - the arm's OSC torques,
with robosuite's own `opspace_matrices`, `nullspace_torques` and `orientation_error` applied to the same
inputs in the same order - and leave the gripper's actuator command as the policy substep wrote it (its
controller writes the same value at every substep of a step). Observables are not updated: nothing in vmpc
reads robosuite's observations.

The result is the same simulation bit for bit (tests/integration/test_control_step.py compares roll-outs
against robosuite's step). `ControlStep.supports(task)` says whether a task's controller set-up is the one
this covers (OSC_POSITION in world coordinates without interpolators, one fixed-base robot, lite physics);
otherwise the env keeps calling robosuite's step.
"""

from __future__ import annotations

import mujoco
import numpy as np
from robosuite.controllers.parts.arm.osc import OperationalSpaceController
from robosuite.utils.control_utils import nullspace_torques, opspace_matrices, orientation_error


class ControlStep:
    """`step(goal)` does what robosuite's `task.step(goal)` does to the simulation, returning nothing."""

    def __init__(self, task):
        if not self.supports(task):
            raise ValueError("ControlStep covers one robot with an OSC_POSITION arm in world coordinates")
        self.task = task
        self.robot = robot = task.robots[0]
        self.arm = arm = robot.part_controllers["right"]
        sim = task.sim
        self.model, self.data = sim.model._model, sim.data._data
        self.substeps = int(task.control_timestep / task.model_timestep)  # as robosuite's step loop
        self.ref_site = sim.model.site_name2id(arm.ref_name)
        self.center_site = sim.model.site_name2id(f"{arm.naming_prefix}{arm.part_name}_center")
        # index arrays, not lists: numpy converts a list at every use (the selected values are the same)
        self.qpos_index = np.asarray(arm.qpos_index, dtype=np.intp)
        self.qvel_index = np.asarray(arm.qvel_index, dtype=np.intp)
        actuators = np.asarray(robot._ref_actuators_indexes_dict["right"], dtype=np.intp)
        self.arm_actuators = actuators
        self.arm_low = sim.model.actuator_ctrlrange[actuators, 0]
        self.arm_high = sim.model.actuator_ctrlrange[actuators, 1]
        nv = self.model.nv
        self._jacp, self._jacr = np.zeros((3, nv)), np.zeros((3, nv))
        self._center_jacp, self._center_jacr = np.zeros((3, nv)), np.zeros((3, nv))
        self._mass = np.ndarray(shape=(nv, nv), dtype=np.float64, order="C")

    @staticmethod
    def supports(task) -> bool:
        if len(getattr(task, "robots", ())) != 1 or not getattr(task, "lite_physics", False):
            return False
        robot = task.robots[0]
        arm = robot.part_controllers.get("right")
        # the parts robosuite's composite controller runs: the arm and its gripper, nothing else
        parts = {name for name in robot.part_controllers if robot._enabled_parts.get(name, False)}
        return (type(arm) is OperationalSpaceController and arm.input_ref_frame == "world"
                and arm.input_type == "absolute" and not arm.use_ori and arm.impedance_mode == "fixed"
                and arm.interpolator_pos is None and arm.interpolator_ori is None and arm.uncoupling
                and arm.num_ref_sites == 1 and parts <= {"right", robot.get_gripper_name("right")}
                and getattr(task, "viewer", None) is None)

    def step(self, action) -> None:
        task = self.task
        if task.done:
            raise ValueError("executing action in terminated episode")
        task.timestep += 1
        model, data = self.model, self.data
        for substep in range(self.substeps):
            mujoco.mj_step1(model, data)
            if substep == 0:
                self.robot.control(action, policy_step=True)  # goals, gripper command, robosuite's buffers
            else:
                self._arm_control()
            mujoco.mj_step2(model, data)
        task.cur_time += task.control_timestep
        task._post_action(action)

    def _arm_control(self) -> None:
        # robosuite's OSC update() and run_controller() for this set-up, on the current substep's state
        arm, model, data = self.arm, self.model, self.data
        jacp, jacr, center_jacp, center_jacr = self._jacp, self._jacr, self._center_jacp, self._center_jacr
        mujoco.mj_jacSite(model, data, jacp, jacr, self.ref_site)
        mujoco.mj_jacSite(model, data, center_jacp, center_jacr, self.center_site)
        qvel = data.qvel
        ref_pos = np.array(data.site_xpos[self.ref_site])
        ref_ori_mat = np.array(data.site_xmat[self.ref_site].reshape([3, 3]))
        ref_pos_vel = np.dot(jacp, qvel)
        ref_ori_vel = np.dot(jacr, qvel)
        # C-ordered like robosuite's preallocated arrays: the memory order picks BLAS's summation order
        J_pos = np.ascontiguousarray(jacp[:, self.qvel_index])
        J_ori = np.ascontiguousarray(jacr[:, self.qvel_index])
        J_full = np.concatenate([J_pos, J_ori])
        joint_pos = np.array(data.qpos[self.qpos_index])
        joint_vel = np.array(qvel[self.qvel_index])
        mujoco.mj_fullM(model, self._mass, data.qM)
        mass_matrix = self._mass[self.qvel_index, :][:, self.qvel_index]

        ori_error = orientation_error(arm.goal_ori, ref_ori_mat)
        position_error = arm.goal_pos - ref_pos
        vel_pos_error = -(ref_pos_vel - np.dot(center_jacp, qvel))
        desired_force = (np.multiply(np.array(position_error), np.array(arm.kp[0:3]))
                         + np.multiply(vel_pos_error, arm.kd[0:3]))
        vel_ori_error = -(ref_ori_vel - np.dot(center_jacr, qvel))
        desired_torque = (np.multiply(np.array(ori_error), np.array(arm.kp[3:6]))
                          + np.multiply(vel_ori_error, arm.kd[3:6]))
        _, lambda_pos, lambda_ori, nullspace_matrix = opspace_matrices(mass_matrix, J_full, J_pos, J_ori)
        wrench = np.concatenate([np.dot(lambda_pos, desired_force), np.dot(lambda_ori, desired_torque)])
        torques = np.dot(J_full.T, wrench) + data.qfrc_bias[self.qvel_index]
        torques += nullspace_torques(mass_matrix, nullspace_matrix, arm.initial_joint, joint_pos, joint_vel)
        data.ctrl[self.arm_actuators] = np.minimum(np.maximum(torques, self.arm_low), self.arm_high)  # np.clip
