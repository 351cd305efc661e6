"""The simulator state of the robosuite task behind `sawyer-push`: what `SawyerPushEnv.save_state` captures.

MuJoCo's integration state (`mjSTATE_INTEGRATION`: positions, velocities, controls, warm start, time) with
the poses the env and renderer read between steps, the controllers' goals, the grippers' integrated
commands and robosuite's step counters. Restored into the same simulator, or another built from the same
config, the next step is the one the saved simulator would have taken, bit for bit.
"""

from __future__ import annotations

import mujoco
import numpy as np

# mjData poses that the env (ee_position, object positions) and the renderer read between steps
KINEMATICS = ("xpos", "xquat", "xmat", "xipos", "ximat", "geom_xpos", "geom_xmat", "site_xpos", "site_xmat",
              "cam_xpos", "cam_xmat", "light_xpos", "light_xdir")


def save(task) -> dict:
    model, data = task.sim.model._model, task.sim.data._data
    physics = np.empty(mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_INTEGRATION))
    mujoco.mj_getState(model, data, physics, mujoco.mjtState.mjSTATE_INTEGRATION)
    goals = [{k: (None if v is None else np.array(v)) for k, v in vars(controller).items() if k.startswith("goal_")}
             for robot in task.robots for controller in robot.part_controllers.values()]
    # robosuite grippers integrate their command (current_action moves by `speed` per step towards it)
    grippers = [np.array(gripper.current_action) for robot in task.robots for gripper in robot.gripper.values()]
    kinematics = {name: np.array(getattr(data, name)) for name in KINEMATICS}
    return {"physics": physics, "kinematics": kinematics, "goals": goals, "grippers": grippers,
            "timestep": task.timestep, "cur_time": task.cur_time}


def restore(task, state: dict) -> None:
    sim = task.sim
    controllers = [c for robot in task.robots for c in robot.part_controllers.values()]
    for controller, goals in zip(controllers, state["goals"], strict=True):
        for key, value in goals.items():
            setattr(controller, key, None if value is None else np.array(value))
    grippers = [gripper for robot in task.robots for gripper in robot.gripper.values()]
    for gripper, action in zip(grippers, state["grippers"], strict=True):
        gripper.current_action = np.array(action)
    task.timestep, task.cur_time = state["timestep"], state["cur_time"]
    load_physics(sim.model._model, sim.data._data, state, forward=sim.forward)


def load_physics(model, data, state: dict, forward=None) -> None:
    """The saved physics into `data`; `forward` (robosuite's sim.forward) recomputes the derived quantities
    first. After a step, MuJoCo's poses are those of the last substep's start (mj_step computes them before
    it integrates); what step() and observe() read before the next substep's forward must be those too."""
    mujoco.mj_setState(model, data, state["physics"], mujoco.mjtState.mjSTATE_INTEGRATION)
    if forward is not None:
        forward()
    for name, value in state["kinematics"].items():
        getattr(data, name)[:] = value
