"""Built-in vmpc envs: robosuite Sawyer pushing (robosuite is imported only when an env is built), and the
`sim-oracle` predictor that plans through that simulator."""

import os

from vmpc.hookspecs import ComponentSpec, hookimpl

# mujoco picks its GL backend when first imported; on a headless machine only EGL works, so choose it
# before anything imports mujoco (a user's MUJOCO_GL wins).
os.environ.setdefault("MUJOCO_GL", "egl")


@hookimpl
def vmpc_components():
    return [ComponentSpec("env", "sawyer-push", "vmpc_envs.env:SawyerPushEnv",
                          "robosuite Sawyer pushing 1-3 primitive objects, 64x64 camera, (dx, dy, lift) actions"),
            ComponentSpec("predictor", "sim-oracle", "vmpc_envs.oracle:SimOracle",
                          "privileged ground truth, needs the simulator: rolls every plan out in the env's own "
                          "simulator (an env that can save its state) instead of predicting")]
