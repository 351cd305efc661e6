"""One robosuite control step of the `sawyer-push` task with robosuite's per-substep Python overhead cut.

robosuite's `env.step` runs its controller stack at every physics substep (50 per 0.2 s control step): the
composite controller, the OSC arm controller's state update (site lookups by name, three Jacobian queries),
the gripper controller, action-limit properties and every observable. Most of that work is the same at each
substep, and its Python cost was about 80 % of a candidate roll-out's time (MuJoCo's own step ~20 %).

`ControlStep` computes the same numbers with less of it. The first substep of a control step (the policy
step, which sets the controllers' goals and integrates the gripper command) goes through robosuite's own
`robot.control`; the other substeps recompute only what changes between substeps - the arm's OSC torques,
robosuite's law compiled with robosuite's own `opspace_matrices` and `orientation_error`, all 49 substeps
in one compiled call (vmpc_envs.osc) - and leave the gripper's actuator command as the policy substep wrote
it (its controller writes the same value at every substep of a step). Observables are not updated: nothing
in vmpc reads robosuite's observations.

The result is the same simulation bit for bit (tests/integration/test_control_step.py compares roll-outs
against robosuite's step). `ControlStep.supports(task)` says whether a task's controller set-up is the one
this covers (OSC_POSITION in world coordinates without interpolators, the "achieved" goal update, one
fixed-base robot with consecutive arm joints, lite physics); it is also what batched roll-outs cover;
otherwise the env keeps calling robosuite's step.
"""

from __future__ import annotations

import mujoco
from robosuite.controllers.parts.arm.osc import OperationalSpaceController

from vmpc_envs.osc import OscLaw


class ControlStep:
    """`step(goal)` does what robosuite's `task.step(goal)` does to the simulation, returning nothing."""

    def __init__(self, task):
        if not self.supports(task):
            raise ValueError("ControlStep covers one robot with an OSC_POSITION arm in world coordinates")
        self.task = task
        self.robot = robot = task.robots[0]
        self.arm = robot.part_controllers["right"]
        sim = task.sim
        self.model, self.data = sim.model._model, sim.data._data
        self.substeps = int(task.control_timestep / task.model_timestep)  # as robosuite's step loop
        self.law = OscLaw(robot, self.model, 1)
        self.law.bind([self.data])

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
                and arm._goal_update_mode == "achieved" and OscLaw.covers(arm)
                and getattr(task, "viewer", None) is None)

    def step(self, action) -> None:
        task = self.task
        if task.done:
            raise ValueError("executing action in terminated episode")
        task.timestep += 1
        model, data = self.model, self.data
        mujoco.mj_step1(model, data)  # the policy substep through robosuite: goals, gripper, its buffers
        self.robot.control(action, policy_step=True)
        mujoco.mj_step2(model, data)
        arm = self.arm  # the other substeps: the arm's law alone (the gripper's command stays as written)
        self.law.substeps(1, self.substeps - 1, arm.goal_pos[None], arm.goal_ori[None])
        task.cur_time += task.control_timestep
        task._post_action(action)
