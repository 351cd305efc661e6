"""`sawyer-push`: the vmpc Env around the robosuite SawyerPush task.

Importing this module (and validating its Config) imports neither robosuite nor mujoco; the simulator is
built on first use of an env instance.

Actions are (dx, dy, lift) as in the paper: (dx, dy) moves the end-effector horizontally in metres (clipped
to +-max_step_m), at pushing height; an integer lift n > 0 raises it (clear of every object) for this and
the next n - 1 steps, after which it comes back down. One env step is one robosuite control step of
`control_period_s`, long enough for the OSC position controller to reach the commanded point.
"""

from __future__ import annotations

import json

import numpy as np

from vmpc.errors import VmpcError
from vmpc.interfaces import Env, Observation, Task
from vmpc_envs.env_config import SawyerPushConfig, check_object_names
from vmpc_envs.layout import sample_layout, stream
from vmpc_envs.objects import CATALOGUE, OBJECT_SETS, model_objects
from vmpc_envs.random_policy import PolicyConfig, PushPolicy
from vmpc_envs.robosuite_build import make_robosuite_task, sim_timestep

_GRIP_CLOSED = 1.0  # closed fingers make a compact pusher


class SawyerPushEnv(Env):
    name = "sawyer-push"
    can_save_state = True  # save_state / restore_state / rollout (sim-oracle, the exploitation gap)

    Config = SawyerPushConfig

    def __init__(self, config: SawyerPushConfig):
        self.config = config
        self.workspace_xy = config.workspace_xy
        self.max_step_m = config.max_step_m
        self.lift_values = config.lift_values
        self.image_size = config.image_size
        self._sim = None  # robosuite SawyerPush, built lazily
        self._renderer = None
        self._lift_steps_left = 0
        self._last_warning_count = 0
        self._scene: list[str] = []
        self._suites: dict = {}  # suite -> list[Task], built once per env
        self._control_step = None  # ControlStep of the current controllers, or None: robosuite's own step
        self._batch = None  # BatchRollout of the current controllers (built on first rollouts())
        self.lean_control = True  # False: every control step through robosuite's env.step

    # -- construction ---------------------------------------------------------------------------------

    @property
    def sim_env(self):
        """The robosuite task (built on first use)."""
        if self._sim is None:
            self._build()
        return self._sim

    def _build(self) -> None:
        from vmpc_envs.render import FixedCameraRenderer

        self._sim = make_robosuite_task(self.config)
        sim = self._sim.sim
        self._renderer = FixedCameraRenderer(sim.model._model, sim.data._data, self._sim.CAMERA,
                                             self.config.image_size)
        self._eef_site = self._sim.robots[0].eef_site_id["right"]

    # -- Env interface --------------------------------------------------------------------------------

    def scene_objects(self, seed: int | None) -> list[str]:
        """The objects of the scene `reset(seed)` builds (without a task), in the order that sets their layout."""
        if self.config.objects is not None:
            return list(self.config.objects)
        rng = stream(seed, "objects")
        pool = [spec.name for spec in OBJECT_SETS[self.config.object_set]]
        lo, hi = self.config.num_objects
        count = int(rng.integers(lo, hi + 1))
        return [pool[i] for i in sorted(rng.choice(len(pool), size=count, replace=False))]

    def reset(self, seed=None, task=None) -> Observation:
        if seed is None:
            seed = task.seed if task is not None else int(np.random.SeedSequence().generate_state(1)[0])
        env = self.sim_env
        scene = list(dict.fromkeys(task.objects)) if task is not None else self.scene_objects(seed)
        _check_scene(scene, self.object_names())
        self._scene = scene
        layout = sample_layout(seed, scene, self.workspace_xy)
        env.placements = {name: (layout.xy[name], layout.yaw[name]) for name in scene}
        import robosuite.macros as macros

        with sim_timestep(macros, self.config.sim_timestep_s):  # the reset rebuilds the controllers
            env.reset()
        self._control_step = self._batch = None
        if self.lean_control:
            from vmpc_envs.control_step import ControlStep

            if ControlStep.supports(env):
                self._control_step = ControlStep(env)  # bound to the controllers this reset built
        self._lift_steps_left = 0
        self._move_to_start(layout.ee_xy)
        self._last_warning_count = self._warning_count()
        return self.observe()

    def step(self, action) -> Observation:
        self.advance(action)
        return self.observe()

    def advance(self, action) -> None:
        """step() without the observation (nothing is rendered): what roll-outs of candidate plans run."""
        if not self._scene:
            raise RuntimeError("call reset() before step()")
        action = np.asarray(action, dtype=float).reshape(-1)
        if action.shape != (3,):
            raise ValueError(f"action must be (dx, dy, lift), got shape {action.shape}")
        delta_xy = np.clip(action[:2], -self.max_step_m, self.max_step_m)
        lift = int(np.clip(np.rint(action[2]), 0, self.lift_values - 1))
        self._lift_steps_left = max(self._lift_steps_left, lift)
        lifted = self._lift_steps_left > 0
        self._lift_steps_left = max(0, self._lift_steps_left - 1)
        (x0, x1), (y0, y1) = self.workspace_xy
        # Relative to where the end-effector is (like robosuite's delta input), so a blocked push does not
        # wind up a distant target.
        target_xy = np.clip(self.ee_position()[:2] + delta_xy, (x0, y0), (x1, y1))
        self._command(target_xy, lifted)

    # the scripted episodes of `vmpc probe`, and the scene variants it runs them in
    def probe_episode(self, script: str, seed: int, steps: int, context_frames: int):
        from vmpc_envs.probe_scripts import SCRIPTS

        if script not in SCRIPTS:
            raise ValueError(f"unknown probe script '{script}' (known: {', '.join(SCRIPTS)})")
        return SCRIPTS[script](self, seed, steps, context_frames)

    @staticmethod
    def probe_params(params: dict, object_set: str | None = None, single: bool = False) -> dict:
        from vmpc_envs.probe_scripts import probe_params

        return probe_params(params, object_set=object_set, single=single)

    # the random pushing policy of `vmpc collect` (collect.policy holds its options)
    random_policy_config = PolicyConfig

    def random_policy(self, config: PolicyConfig, seed: int) -> PushPolicy:
        return PushPolicy(config, self, seed)

    def expert_action(self, task) -> np.ndarray:  # (A,)
        """The scripted true-state pusher's next action for `task` (`mpc.policy: expert`; vmpc_envs.expert)."""
        from vmpc_envs.expert import expert_action

        return expert_action(self, task)

    def feasible_actions(self, actions, state):  # (n, T, A) -> (n, T, A), tensor or array like `actions`
        """The (dx, dy) step() would really command from end-effector position `state` (S,): each clipped to
        +-max_step_m, then cut where the path p_t+1 = clip(p_t + d_t, workspace) meets the workspace edge, so
        projected d_t = p_t+1 - p_t. Actions already in range come back unchanged; lift passes through."""
        import torch

        out = torch.as_tensor(actions).clone()  # (n, T, A)
        (x0, x1), (y0, y1) = self.workspace_xy
        lo = out.new_tensor([x0, y0])
        hi = out.new_tensor([x1, y1])
        position = torch.as_tensor(np.asarray(state)[:2], dtype=out.dtype).expand(out.shape[0], 2).clone()
        for t in range(out.shape[1]):
            step = out[:, t, :2].clamp(-self.max_step_m, self.max_step_m)  # (n, 2)
            step = torch.minimum(torch.maximum(step, lo - position), hi - position)  # stays in the workspace
            out[:, t, :2] = step
            position = position + step
        return out if isinstance(actions, torch.Tensor) else out.numpy()

    def save_state(self) -> dict:
        """Physics (MuJoCo's full integration state and the poses between steps), the controllers' goals, the
        robosuite step counters, the lift countdown and the scene (vmpc_envs.sim_state): restored in this env,
        or in another built from the same config."""
        from vmpc_envs.sim_state import save

        return {**save(self.sim_env), "lift_steps_left": self._lift_steps_left, "scene": list(self._scene)}

    def restore_state(self, state: dict) -> None:
        from vmpc_envs.sim_state import restore

        restore(self.sim_env, state)
        self._lift_steps_left = state["lift_steps_left"]
        self._scene = list(state["scene"])

    def rollout(self, actions) -> dict:  # (T, A) -> object name -> (T+1, 3), row 0 = now
        """Object positions now and after each action of `actions` from the current state, nothing rendered;
        the env is left as it was."""
        state = self.save_state()
        try:
            steps = [[self._sim.object_position(name) for name in self._scene]]
            for action in np.asarray(actions, dtype=float):
                self.advance(action)
                steps.append([self._sim.object_position(name) for name in self._scene])
        finally:
            self.restore_state(state)
        positions = np.asarray(steps, dtype=np.float64).reshape(len(steps), len(self._scene), 3)
        return {name: positions[:, i] for i, name in enumerate(self._scene)}

    def rollouts(self, actions) -> dict:  # (B, T, A) -> object name -> (B, T+1, 3), row 0 = now
        """rollout() of every sequence of `actions`, all from the current state and simulated together
        (vmpc_envs.batch_rollout) where the lean control step holds; the env is left as it was."""
        actions = np.asarray(actions, dtype=float)
        if not self.lean_stepping:
            return super().rollouts(actions)
        if self._batch is None:
            from vmpc_envs.batch_rollout import BatchRollout

            self._batch = BatchRollout(self, _GRIP_CLOSED)  # bound to this reset's controllers
        bodies = [self._sim.object_body_ids[name] for name in self._scene]
        positions = self._batch.run(actions, bodies)  # (B, T+1, K, 3)
        return {name: positions[:, :, i] for i, name in enumerate(self._scene)}

    def observe(self) -> Observation:
        return Observation(image=self.render(), state=self.ee_position(),
                           objects={name: self._sim.object_position(name) for name in self._scene})

    @property
    def renderer(self):
        """The fixed-camera renderer (built on first use) that render(), project() and the masks read; its
        `cull` (default True) switches frustum culling, which must leave every picture as it is."""
        if self._renderer is None:
            self._build()
        return self._renderer

    @property
    def lean_stepping(self) -> bool:
        """Whether step() runs this reset's controllers through the lean control loop (`lean_control`, where
        the controllers support it); False: every control step goes through robosuite's own env.step."""
        return self._control_step is not None

    def render(self) -> np.ndarray:  # (H, W, 3) uint8, row 0 = top
        return self.renderer.render()

    def project(self, world_xyz) -> np.ndarray:  # (..., 2) float (row, col)
        if self._renderer is None:
            self._build()
        return self._renderer.project(world_xyz)

    def tasks(self, suite) -> list[Task]:
        """The benchmark configurations of `suite` (deterministic; building them resets the env)."""
        from vmpc_envs.tasks import build_suite

        if suite not in self._suites:
            self._suites[suite] = build_suite(self, suite)
        return list(self._suites[suite])

    practice_kinds = ("push", "push-far")  # the push-* and the push-*-far suites' arrangements

    def practice_task(self, seed: int, kind: str | None = None) -> Task:
        """A push task of `kind` drawn from `seed`, apart from the suites' (vmpc_envs.tasks.practice_task): what a
        planner collects its own training data on (`vmpc collect` with `collect.planner`). Resets the env."""
        from vmpc_envs.tasks import practice_task

        return practice_task(self, seed, kind or self.practice_kinds[0])

    def suites(self) -> dict:  # suite -> number of tasks, without building them
        from vmpc_envs.tasks import SUITES

        return {name: spec[2] for name, spec in SUITES.items()}

    def object_names(self) -> list:
        """The objects this env's simulator holds (what a task may name)."""
        return [spec.name for spec in model_objects(self.config.object_set, self.config.objects)]

    def object_mask(self) -> dict:
        """Object name -> (H, W) bool: where the object is visible in the current frame."""
        if self._renderer is None:
            self._build()
        geom_ids = self._renderer.segment()
        geom_body = self._sim.sim.model.geom_bodyid
        body_of_pixel = np.where(geom_ids >= 0, geom_body[np.maximum(geom_ids, 0)], -1)
        return {name: body_of_pixel == self._sim.object_body_ids[name] for name in self._scene}

    def workspace_pixels(self, name: str) -> np.ndarray:  # (4, 2) float (row, col)
        """The image of the workspace (where the end-effector goes, so where it can push an object's centre
        to) at the height of object `name`'s top face, which is where its designated pixel is."""
        (x0, x1), (y0, y1) = self.workspace_xy
        top_z = self.sim_env.table_top_z + 2 * CATALOGUE[name].half_height_m
        corners = [(x0, y0, top_z), (x1, y0, top_z), (x1, y1, top_z), (x0, y1, top_z)]
        return np.asarray(self.project(corners), dtype=np.float64)

    def object_pixels(self) -> dict:
        """Object name -> (row, col, visible): the projection of the object's top centre (where a task puts
        its designated pixel) and 1.0 if that pixel shows the object in the current frame, else 0.0.
        Training labels for the pixel-tracking loss, recorded by `vmpc collect`."""
        import mujoco

        if self._renderer is None:
            self._build()
        model, data = self._sim.sim.model._model, self._sim.sim.data._data
        camera = data.cam_xpos[self._renderer.camera_id]
        size = self.config.image_size
        labels = {}
        for name in self._scene:
            top = self._sim.object_position(name) + (0.0, 0.0, CATALOGUE[name].half_height_m)
            row, col = (float(v) for v in self.project(top))
            # Visible if the camera's ray to the point first hits the object (a ray cast costs far less than
            # a segmentation render); the ray stops just short of the point, on the object's top face.
            hit = np.array([-1], dtype=np.int32)
            mujoco.mj_ray(model, data, camera, top - camera, None, 1, -1, hit)
            inside = 0 <= round(row) < size and 0 <= round(col) < size
            visible = inside and hit[0] >= 0 and model.geom_bodyid[hit[0]] == self._sim.object_body_ids[name]
            labels[name] = np.array([row, col, float(visible)], dtype=np.float32)
        return labels

    def unstable(self) -> str | None:
        """Why the last step is not fit for training data, or None."""
        state = np.concatenate([self._sim.sim.data.qpos, self._sim.sim.data.qvel])
        if not np.all(np.isfinite(state)):
            return "NaN or inf in the simulator state"
        warnings = self._warning_count()
        if warnings > self._last_warning_count:
            self._last_warning_count = warnings
            return f"MuJoCo warning ({warnings} so far)"
        (x0, x1), (y0, y1) = self.workspace_xy
        margin_m = 0.1
        for name in self._scene:
            x, y, z = self._sim.object_position(name)
            if z < self._sim.table_top_z - 0.01:
                return f"object '{name}' fell off the table"
            if not (x0 - margin_m <= x <= x1 + margin_m and y0 - margin_m <= y <= y1 + margin_m):
                return f"object '{name}' left the workspace"
        return None

    def config_fingerprint(self) -> dict:
        """What defines the data distribution: the config plus the catalogue entries it can draw from."""
        used = self.config.objects or [spec.name for spec in OBJECT_SETS[self.config.object_set]]
        fingerprint = {"env": self.name, "config": self.config.model_dump(mode="json"),
                       "objects": {n: CATALOGUE[n]._asdict() for n in used}}
        return json.loads(json.dumps(fingerprint))  # plain lists, as it reads back from a manifest

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        if self._sim is not None:
            self._sim.close()
            self._sim = None
        self._scene = []

    # -- helpers ----------------------------------------------------------------------------------------

    @property
    def scene(self) -> list[str]:
        """Object names of the current scene."""
        return list(self._scene)

    def ee_position(self) -> np.ndarray:  # (3,) world xyz of the gripper site
        return np.array(self._sim.sim.data.site_xpos[self._eef_site])

    def ee_height(self, lifted: bool) -> float:
        cfg = self.config
        return self.sim_env.table_top_z + (cfg.lift_height_m if lifted else cfg.push_height_m)

    def _command(self, target_xy, lifted: bool, steps: int = 1) -> None:
        goal = np.array([target_xy[0], target_xy[1], self.ee_height(lifted), _GRIP_CLOSED])
        for _ in range(steps):
            if self._control_step is not None:
                self._control_step.step(goal)
            else:
                self._sim.step(goal)

    def _move_to_start(self, start_xy) -> None:
        # Over the start point at lift height first, so the arm does not sweep through objects, then down.
        self._command(start_xy, lifted=True, steps=2)
        self._command(start_xy, lifted=False, steps=2)

    def _warning_count(self) -> int:
        return int(sum(w.number for w in self._sim.sim.data._data.warning))


def _check_scene(names, held) -> None:
    """Scene objects that the catalogue knows and this env's simulator holds (`held`)."""
    try:
        check_object_names(names)
    except ValueError as exc:
        raise VmpcError(f"task objects: {exc}") from None
    missing = [n for n in names if n not in held]
    if missing:
        raise VmpcError(f"task objects: '{missing[0]}' is a training-only object of the varied set; this env "
                        "holds it only with env.object_set: varied")
