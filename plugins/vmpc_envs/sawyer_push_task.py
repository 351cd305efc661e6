"""The robosuite task behind `sawyer-push`: a Sawyer at a table with primitive objects to push.

Imports robosuite at module level, so only `vmpc_envs.env` imports this module, and only when an env is
built. Defining the class registers it with robosuite (its EnvMeta metaclass), so
`robosuite.make("SawyerPush", ...)` works like for robosuite's own tasks once this module is imported.

Every object of the catalogue is in the model; those not in the current scene are parked on the floor out
of view. That keeps one MjModel (and one renderer) for any mix of objects, so no hard reset is needed.
"""

from __future__ import annotations

import numpy as np
from robosuite.environments.manipulation.manipulation_env import ManipulationEnv
from robosuite.models.arenas import TableArena
from robosuite.models.objects import BallObject, BoxObject, CapsuleObject, CylinderObject
from robosuite.models.tasks import ManipulationTask

from vmpc_envs.objects import ObjectSpec

_PRIMITIVES = {"box": BoxObject, "cylinder": CylinderObject, "ball": BallObject, "capsule": CapsuleObject}
PARK_XY_M = (2.0, 2.0)  # far outside any camera view; parked objects rest on the floor in a row


def look_at_quat(pos, target) -> np.ndarray:
    """(w, x, y, z) of a MuJoCo camera at `pos` looking at `target` with world +z as "up" in the picture."""
    back = np.asarray(pos, float) - np.asarray(target, float)  # MuJoCo cameras look along their -z
    back /= np.linalg.norm(back)
    right = np.cross([0.0, 0.0, 1.0], back)
    right /= np.linalg.norm(right)
    up = np.cross(back, right)
    rot = np.stack([right, up, back], axis=1)  # columns: camera x, y, z in world coordinates
    w = np.sqrt(max(1e-12, 1.0 + np.trace(rot))) / 2
    return np.array([w, (rot[2, 1] - rot[1, 2]) / (4 * w), (rot[0, 2] - rot[2, 0]) / (4 * w),
                     (rot[1, 0] - rot[0, 1]) / (4 * w)])


class SawyerPush(ManipulationEnv):
    """Push primitive objects on a table with a Sawyer; the scene (which objects, where) is set per reset.

    Args beyond ManipulationEnv's: `object_specs` (every ObjectSpec the model holds), `camera_pos` /
    `camera_target` / `camera_fovy` of the fixed "pushview" camera, `object_settle_s`: the time constant of
    viscous damping on every object's free joint (None: MuJoCo's near-zero default), `sliding_friction`: of
    the table and the objects. Set `placements` (object name ->
    (world xy, yaw)) before `reset()`; objects not in it are parked.
    """

    CAMERA = "pushview"

    def __init__(self, object_specs, camera_pos, camera_target, camera_fovy,
                 robots="Sawyer", table_full_size=(0.8, 0.8, 0.05), table_friction=(1.0, 5e-3, 1e-4),
                 object_settle_s=None, sliding_friction=1.0, **kwargs):
        self.object_specs = list(object_specs)
        self.sliding_friction = sliding_friction
        self.object_settle_s = object_settle_s
        self.camera_pos, self.camera_target, self.camera_fovy = camera_pos, camera_target, camera_fovy
        self.table_full_size = table_full_size
        self.table_friction = table_friction
        self.table_offset = np.array((0, 0, 0.8))
        self.placements: dict = {}  # name -> ((x, y), yaw): the scene of the next reset
        super().__init__(robots=robots, **kwargs)

    @property
    def table_top_z(self) -> float:
        return float(self.table_offset[2])

    def _make_object(self, spec: ObjectSpec):
        cls = _PRIMITIVES[spec.shape]
        mu = self.sliding_friction
        obj = cls(name=spec.name, size=list(spec.size_m), rgba=list(spec.rgba), density=spec.density,
                  friction=[mu, 5e-3, 1e-4] if spec.shape != "ball" else [mu, 0.05, 0.02])
        return obj

    def _load_model(self):
        super()._load_model()
        robot = self.robots[0]
        robot.robot_model.set_base_xpos(robot.robot_model.base_xpos_offset["table"](self.table_full_size[0]))
        table_friction = (self.sliding_friction, *self.table_friction[1:])
        arena = TableArena(table_full_size=self.table_full_size, table_friction=table_friction,
                           table_offset=self.table_offset)
        arena.set_origin([0, 0, 0])
        arena.set_camera(self.CAMERA, self.camera_pos, look_at_quat(self.camera_pos, self.camera_target),
                         camera_attribs={"fovy": str(self.camera_fovy)})
        self.objects = {spec.name: self._make_object(spec) for spec in self.object_specs}
        self.model = ManipulationTask(mujoco_arena=arena, mujoco_robots=[robot.robot_model],
                                      mujoco_objects=list(self.objects.values()))

    def _setup_references(self):
        super()._setup_references()
        self.object_body_ids = {name: self.sim.model.body_name2id(obj.root_body)
                                for name, obj in self.objects.items()}

    def _reset_internal(self):
        super()._reset_internal()
        self._damp_objects()
        parked = 0
        for name, obj in self.objects.items():
            rest_z = -obj.bottom_offset[2] + 0.0005  # resting on the surface, not dropped onto it
            if name in self.placements:
                (x, y), yaw = self.placements[name]
                self.set_object_pose(name, (x, y, self.table_top_z + rest_z),
                                     (np.cos(yaw / 2), 0, 0, np.sin(yaw / 2)))
            else:
                self.set_object_pose(name, (PARK_XY_M[0] + 0.3 * parked, PARK_XY_M[1], rest_z))
                parked += 1

    def _damp_objects(self) -> None:
        """Viscous damping on each object's six free-joint DOFs, scaled by its mass and inertia so that every
        object's velocity decays with the same time constant: a released object stops within a control step
        instead of sliding or rolling on, as on a real table (quasi-static pushing)."""
        if self.object_settle_s is None:
            return
        model = self.sim.model
        for name, obj in self.objects.items():
            body = self.object_body_ids[name]
            dof = model.jnt_dofadr[model.joint_name2id(obj.joints[0])]
            mass, inertia = float(model.body_mass[body]), float(np.mean(model.body_inertia[body]))
            model.dof_damping[dof:dof + 3] = mass / self.object_settle_s
            model.dof_damping[dof + 3:dof + 6] = inertia / self.object_settle_s

    def set_object_pose(self, name, pos, quat=(1, 0, 0, 0)):
        """Teleport one object (world xyz, wxyz quaternion) at rest."""
        joint = self.objects[name].joints[0]
        self.sim.data.set_joint_qpos(joint, np.concatenate([np.asarray(pos, float), np.asarray(quat, float)]))
        self.sim.data.set_joint_qvel(joint, np.zeros(6))

    def object_position(self, name) -> np.ndarray:
        return np.array(self.sim.data.body_xpos[self.object_body_ids[name]])

    def reward(self, action=None):
        return 0.0  # planning is scored in pixels by vmpc, not by a task reward

    def _check_success(self):
        return False
