"""Building the robosuite SawyerPush task of a `sawyer-push` config. robosuite is imported on the first call,
not with this module."""

from __future__ import annotations

import contextlib
import logging
import os

from vmpc_envs.env_config import SawyerPushConfig
from vmpc_envs.objects import model_objects


def make_robosuite_task(config: SawyerPushConfig, **overrides):
    """The robosuite SawyerPush task for `config` (`robosuite.make`, like robosuite's own tasks).

    `overrides` go to robosuite (the benchmark turns robosuite's own camera observation on with them).
    """
    os.environ.setdefault("MUJOCO_GL", "egl")
    with _quiet_robosuite():
        import robosuite
        import robosuite.macros as macros
        from robosuite.controllers import load_composite_controller_config

        import vmpc_envs.sawyer_push_task  # noqa: F401  (defining the class registers it with robosuite)

        controller = load_composite_controller_config(robot="Sawyer")
        # Absolute world-frame goals: the env computes each step's target itself (dx, dy, lift height).
        controller["body_parts"]["right"].update(
            type="OSC_POSITION", input_type="absolute", input_ref_frame="world",
            kp=[config.controller_kp] * 3 + [150.0] * 3, kp_limits=[0, max(300.0, config.controller_kp)])
        kwargs = dict(
            object_specs=list(model_objects(config.object_set, config.objects)), camera_pos=config.camera_pos_m,
            camera_target=config.camera_target_m, camera_fovy=config.camera_fovy_deg,
            object_settle_s=config.object_settle_s, sliding_friction=config.sliding_friction,
            controller_configs=controller, control_freq=1.0 / config.control_period_s,
            initialization_noise=None, use_camera_obs=False, has_renderer=False, has_offscreen_renderer=False,
            hard_reset=False,  # one model holds every object, so a soft reset suffices (and is much faster)
            ignore_done=True, horizon=10**9)
        kwargs.update(overrides)
        with sim_timestep(macros, config.sim_timestep_s):
            return robosuite.make("SawyerPush", **kwargs)


@contextlib.contextmanager
def _quiet_robosuite():
    # robosuite's import and controller loading log set-up nags (private macro file, optional robot
    # packages, "loading controller configuration") on every build; keep its errors only.
    logger = logging.getLogger("robosuite_logs")

    def errors_only(record):
        return record.levelno >= logging.ERROR

    logger.addFilter(errors_only)
    try:
        yield
    finally:
        logger.removeFilter(errors_only)


@contextlib.contextmanager
def sim_timestep(macros, timestep_s: float):
    # robosuite reads its global SIMULATION_TIMESTEP while building the model and controllers; restore it
    # so other robosuite envs in the process keep their default.
    saved = macros.SIMULATION_TIMESTEP
    macros.SIMULATION_TIMESTEP = timestep_s
    try:
        yield
    finally:
        macros.SIMULATION_TIMESTEP = saved
