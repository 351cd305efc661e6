"""Built-in vmpc envs: robosuite Sawyer pushing (robosuite is imported only when an env is built)."""

from vmpc.hookspecs import ComponentSpec, hookimpl


@hookimpl
def vmpc_components():
    return [ComponentSpec("env", "sawyer-push", "vmpc_envs.env:SawyerPushEnv",
                          "robosuite Sawyer pushing 1-3 primitive objects, 64x64 camera, (dx, dy, lift) actions")]
