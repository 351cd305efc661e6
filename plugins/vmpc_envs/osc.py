"""robosuite's OSC_POSITION arm law (world-frame goals, fixed gains, uncoupled) for a batch of simulator states.

robosuite computes one arm's torques per call, in Python. `OscLaw` computes them for several states in
one compiled call with the same operations in the same order: robosuite's own numba-compiled
`opspace_matrices` and `orientation_error`, numba's `np.dot` (the BLAS matrix-vector product, on operands in
the memory layout robosuite's arrays have, which picks the BLAS kernel) and element-wise arithmetic without
fused multiply-adds. So a state's torques are robosuite's bit for bit (tests/integration/test_control_step.py
and test_batch_rollout.py compare whole roll-outs with robosuite's own step).

`bind(datas)` names the MjData of each row; `substeps(count, n, goal_pos, goal_ori)` advances rows
0..count-1 by n physics substeps under the law: each substep `mj_step1`, what robosuite's controller update
reads (two site Jacobians, the mass matrix, joint velocities and positions, bias forces, the reference site's
pose), the torques, the arm's actuator commands, `mj_step2` - all in one compiled call that calls MuJoCo's C
functions directly (vmpc_envs.mujoco_c), so no Python runs between substeps.
"""

from __future__ import annotations

import numba
import numpy as np
import robosuite.utils.transform_utils as T
from robosuite.utils.control_utils import opspace_matrices, orientation_error

from vmpc_envs import mujoco_c as mjc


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


# the addresses bind() records per MjData (columns of OscLaw.rows)
DATA, QM, QVEL, JOINT_POS, BIAS, REF_POS, REF_ORI, CTRL = range(8)


@numba.njit(cache=True)
def _gather(model, row, b, nv, n, ref_site, center_site, jacp, jacr, center_jacp, center_jacr, full_mass,
            qvel, joint_pos, bias, ref_pos, ref_ori):
    # robosuite's OSC update() for this set-up: what it reads from the MjData of `row` after mj_step1
    data = mjc.pointer(row[DATA])
    mjc.jac_site(model, data, mjc.doubles(jacp[b].ctypes.data), mjc.doubles(jacr[b].ctypes.data), ref_site)
    mjc.jac_site(model, data, mjc.doubles(center_jacp[b].ctypes.data), mjc.doubles(center_jacr[b].ctypes.data),
                 center_site)
    mjc.full_m(model, mjc.doubles(full_mass[b].ctypes.data), mjc.doubles(row[QM]))
    qvel[b] = numba.carray(mjc.doubles(row[QVEL]), (nv,))
    joint_pos[b] = numba.carray(mjc.doubles(row[JOINT_POS]), (n,))
    bias[b] = numba.carray(mjc.doubles(row[BIAS]), (n,))
    ref_pos[b] = numba.carray(mjc.doubles(row[REF_POS]), (3,))
    ref_ori[b] = numba.carray(mjc.doubles(row[REF_ORI]), (3, 3))


@numba.njit(cache=True)
def _substeps(model_address, rows, count, substeps, sizes, sites, achieved, no_rotation, goal_pos, goal_ori,
              actuators, first_actuators, first_ctrl, constants, buffers):
    model = mjc.pointer(model_address)
    q0, q1, nv, nu = sizes
    ref_site, center_site = sites
    kp, kd, initial_joint, low, high = constants
    jacp, jacr, center_jacp, center_jacr, full_mass, qvel, joint_pos, bias, ref_pos, ref_ori, ctrl = buffers
    n = q1 - q0
    for substep in range(substeps):
        for b in range(count):
            mjc.step1(model, mjc.pointer(rows[b, DATA]))
            _gather(model, rows[b], b, nv, n, ref_site, center_site, jacp, jacr, center_jacp, center_jacr,
                    full_mass, qvel, joint_pos, bias, ref_pos, ref_ori)
        if achieved and substep == 0:  # robosuite's "achieved" goal: the reference site's, rotated by nothing
            for b in range(count):
                goal_ori[b] = np.dot(no_rotation, np.ascontiguousarray(ref_ori[b]))
        _control(count, q0, q1, jacp, jacr, center_jacp, center_jacr, full_mass, qvel, joint_pos, bias, ref_pos,
                 ref_ori, goal_pos, goal_ori, kp, kd, initial_joint, low, high, ctrl)
        for b in range(count):
            data_ctrl = numba.carray(mjc.doubles(rows[b, CTRL]), (nu,))
            for i in range(n):
                data_ctrl[actuators[i]] = ctrl[b, i]
            if substep == 0:  # other actuators' commands the first substep sets (robosuite's policy substep)
                for i in range(len(first_actuators)):
                    data_ctrl[first_actuators[i]] = first_ctrl[i]
            mjc.step2(model, mjc.pointer(rows[b, DATA]))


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
        ref_site = model.site(arm.ref_name).id
        center_site = model.site(f"{arm.naming_prefix}{arm.part_name}_center").id
        self.ref_site, self.sites = ref_site, (np.int32(ref_site), np.int32(center_site))
        self.q0, self.q1 = q0, q1 = int(index[0]), int(index[-1]) + 1
        self.sizes = (q0, q1, model.nv, model.nu)
        self.actuators = np.asarray(robot._ref_actuators_indexes_dict["right"], dtype=np.intp)
        if len(self.actuators) != len(index):
            raise ValueError("the batched OSC law covers an arm with one actuator per joint")
        self.capacity = capacity
        self.constants = (np.array(arm.kp, dtype=float), np.array(arm.kd, dtype=float),
                          np.array(arm.initial_joint, dtype=float),
                          np.array(model.actuator_ctrlrange[self.actuators, 0], dtype=float),
                          np.array(model.actuator_ctrlrange[self.actuators, 1], dtype=float))
        nv, n, b = model.nv, len(index), capacity
        # jacp, jacr, center_jacp, center_jacr, full_mass, qvel, joint_pos, bias, ref_pos, ref_ori, ctrl
        self.buffers = (np.zeros((b, 3, nv)), np.zeros((b, 3, nv)), np.zeros((b, 3, nv)), np.zeros((b, 3, nv)),
                        np.zeros((b, nv, nv)), np.zeros((b, nv)), np.zeros((b, n)), np.zeros((b, n)),
                        np.zeros((b, 3)), np.zeros((b, 3, 3)), np.zeros((b, n)))
        self.goal_ori = np.zeros((b, 3, 3))
        # the 'achieved' goal's zero rotation
        self.no_rotation = np.ascontiguousarray(T.quat2mat(T.axisangle2quat(np.zeros(3))), dtype=float)
        self.rows = np.zeros((0, 8), dtype=np.uintp)

    def bind(self, datas) -> None:
        """The MjData of rows 0..len(datas)-1, by address (MjData's arrays do not move; the data are kept)."""
        q0, q1, ref = self.q0, self.q1, self.ref_site
        if len(datas) > self.capacity:
            raise ValueError(f"{len(datas)} MjData bound to a law for {self.capacity}")
        self._datas = list(datas)
        self.rows = np.array([[data._address, data.qM.ctypes.data, data.qvel.ctypes.data,
                               data.qpos[q0:q1].ctypes.data, data.qfrc_bias[q0:q1].ctypes.data,
                               data.site_xpos[ref].ctypes.data, data.site_xmat[ref].ctypes.data,
                               data.ctrl.ctypes.data] for data in self._datas], dtype=np.uintp).reshape(-1, 8)

    def substeps(self, count: int, substeps: int, goal_pos, goal_ori=None, first=None) -> None:
        """Rows 0..count-1 advanced by `substeps` physics substeps under the law towards `goal_pos` (count, 3)
        and `goal_ori` (count, 3, 3); goal_ori None: robosuite's "achieved" orientation goal with no rotation
        (the reference site's orientation at the first substep). `first`: (actuator indices, commands) that
        the first substep also writes, beside the arm's, in every row (the gripper's at a policy step)."""
        if not 0 <= count <= len(self.rows):
            raise ValueError(f"{count} rows asked of a law bound to {len(self.rows)}")
        goal_pos = np.ascontiguousarray(goal_pos, dtype=float)
        if goal_pos.shape != (count, 3):
            raise ValueError(f"goal positions of shape {goal_pos.shape} for {count} rows")
        achieved = goal_ori is None
        if not achieved:
            self.goal_ori[:count] = goal_ori
        actuators, commands = first if first is not None else ((), ())
        actuators, commands = np.asarray(actuators, dtype=np.intp), np.asarray(commands, dtype=float)
        if actuators.shape != commands.shape or actuators.ndim != 1:
            raise ValueError("the first substep's commands: one per actuator index")
        _substeps(self.model._address, self.rows, count, substeps, self.sizes, self.sites, achieved,
                  self.no_rotation, goal_pos, self.goal_ori, self.actuators,
                  actuators, commands, self.constants, self.buffers)
