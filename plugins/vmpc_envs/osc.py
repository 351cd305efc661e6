"""robosuite's OSC_POSITION arm law (world-frame goals, fixed gains, uncoupled) for a batch of simulator states.

robosuite computes one arm's torques per call, in Python. `OscLaw.control` computes them for several states
in one compiled call with the same operations in the same order: robosuite's own numba-compiled
`opspace_matrices` and `orientation_error`, numba's `np.dot` (the BLAS matrix-vector product, on operands in
the memory layout robosuite's arrays have, which picks the BLAS kernel) and element-wise arithmetic without
fused multiply-adds. So a state's torques are robosuite's bit for bit (tests/integration/test_control_step.py
and test_batch_rollout.py compare whole roll-outs with robosuite's own step).

`bind(datas)` names the MjData of each row; `gather(b)` reads what the law needs from row b's (after
`mj_step1`).
"""

from __future__ import annotations

import mujoco
import numba
import numpy as np
from robosuite.utils.control_utils import opspace_matrices, orientation_error


@numba.njit(cache=True)
def _control(count, q0, q1, jacp, jacr, center_jacp, center_jacr, full_mass, qvel, joint_pos, bias, ref_pos,
             ref_ori, goal_pos, goal_ori, kp, kd, initial_joint, low, high, ctrl):
    joint_kp = 10  # robosuite's nullspace_torques: critically damped
    joint_kv = np.sqrt(joint_kp) * 2
    for b in range(count):
        ref_pos_vel = np.dot(jacp[b], qvel[b])
        ref_ori_vel = np.dot(jacr[b], qvel[b])
        J_pos = np.ascontiguousarray(jacp[b][:, q0:q1])
        J_ori = np.ascontiguousarray(jacr[b][:, q0:q1])
        J_full = np.concatenate((J_pos, J_ori))
        joint_vel = np.ascontiguousarray(qvel[b][q0:q1])
        mass = np.asfortranarray(full_mass[b][q0:q1, q0:q1])  # robosuite's M[index, :][:, index] is Fortran-ordered
        ori_error = orientation_error(goal_ori[b], ref_ori[b])
        position_error = goal_pos[b] - ref_pos[b]
        vel_pos_error = -(ref_pos_vel - np.dot(center_jacp[b], qvel[b]))
        desired_force = position_error * kp[0:3] + vel_pos_error * kd[0:3]
        vel_ori_error = -(ref_ori_vel - np.dot(center_jacr[b], qvel[b]))
        desired_torque = ori_error * kp[3:6] + vel_ori_error * kd[3:6]
        _, lambda_pos, lambda_ori, nullspace = opspace_matrices(mass, J_full, J_pos, J_ori)
        wrench = np.concatenate((np.dot(lambda_pos, desired_force), np.dot(lambda_ori, desired_torque)))
        torques = np.dot(J_full.T, wrench) + bias[b]
        pose = np.dot(mass, joint_kp * (initial_joint - joint_pos[b]) - joint_kv * joint_vel)
        torques += np.dot(nullspace.T, pose)
        ctrl[b] = np.minimum(np.maximum(torques, low), high)


class OscLaw:
    """The arm law of a robosuite robot's right OperationalSpaceController, for up to `capacity` states at a
    time; `actuators` are the arm's actuator indices the commands go to."""

    @staticmethod
    def covers(arm) -> bool:
        """Whether the arm's joints are consecutive and at the same indices in qpos and qvel."""
        index = np.asarray(arm.qvel_index)
        return (len(index) > 0 and np.array_equal(index, np.arange(index[0], index[0] + len(index)))
                and np.array_equal(np.asarray(arm.qpos_index), index))

    def __init__(self, robot, model, capacity: int):
        arm = robot.part_controllers["right"]
        if not self.covers(arm):
            raise ValueError("the batched OSC law covers an arm whose joints are consecutive in qpos and qvel")
        index = np.asarray(arm.qvel_index, dtype=np.intp)
        self.model = model
        self.ref_site = model.site(arm.ref_name).id
        self.center_site = model.site(f"{arm.naming_prefix}{arm.part_name}_center").id
        self.q0, self.q1 = int(index[0]), int(index[-1]) + 1
        self.kp, self.kd = np.array(arm.kp, dtype=float), np.array(arm.kd, dtype=float)
        self.initial_joint = np.array(arm.initial_joint, dtype=float)
        self.actuators = np.asarray(robot._ref_actuators_indexes_dict["right"], dtype=np.intp)
        self.low = np.array(model.actuator_ctrlrange[self.actuators, 0], dtype=float)
        self.high = np.array(model.actuator_ctrlrange[self.actuators, 1], dtype=float)
        nv, n, b = model.nv, len(index), capacity
        self.jacp, self.jacr = np.zeros((b, 3, nv)), np.zeros((b, 3, nv))
        self.center_jacp, self.center_jacr = np.zeros((b, 3, nv)), np.zeros((b, 3, nv))
        self.full_mass = np.zeros((b, nv, nv))
        self.qvel, self.joint_pos, self.bias = np.zeros((b, nv)), np.zeros((b, n)), np.zeros((b, n))
        self.ref_pos, self.ref_ori = np.zeros((b, 3)), np.zeros((b, 3, 3))
        self.ctrl = np.zeros((b, n))

    def bind(self, datas) -> None:
        """The MjData of rows 0..len(datas)-1 (views into each are made once: MjData's arrays do not move)."""
        q0, q1, ref = self.q0, self.q1, self.ref_site
        self._rows = [(data, data.qM, data.qvel, data.qpos[q0:q1], data.qfrc_bias[q0:q1], data.site_xpos[ref],
                       data.site_xmat[ref].reshape(3, 3)) for data in datas]

    def gather(self, b: int) -> None:
        """Row b of the batch: what robosuite's controller update reads from its MjData at this substep."""
        data, qM, qvel, joint_pos, bias, ref_pos, ref_ori = self._rows[b]
        model = self.model
        mujoco.mj_jacSite(model, data, self.jacp[b], self.jacr[b], self.ref_site)
        mujoco.mj_jacSite(model, data, self.center_jacp[b], self.center_jacr[b], self.center_site)
        mujoco.mj_fullM(model, self.full_mass[b], qM)
        self.qvel[b] = qvel
        self.joint_pos[b] = joint_pos
        self.bias[b] = bias
        self.ref_pos[b] = ref_pos
        self.ref_ori[b] = ref_ori

    def control(self, count: int, goal_pos, goal_ori) -> np.ndarray:  # (count, 3), (count, 3, 3) -> (count, n)
        """The arm's actuator commands (torques clipped to the actuators' range) of rows 0..count-1."""
        _control(count, self.q0, self.q1, self.jacp, self.jacr, self.center_jacp, self.center_jacr,
                 self.full_mass, self.qvel, self.joint_pos, self.bias, self.ref_pos, self.ref_ori,
                 np.ascontiguousarray(goal_pos, dtype=float), np.ascontiguousarray(goal_ori, dtype=float),
                 self.kp, self.kd, self.initial_joint, self.low, self.high, self.ctrl)
        return self.ctrl[:count]
