"""Whether a predictor's roll-outs without autograd run through torch.compile when the recipe leaves that to
the command (`predictor.compile: null`, the default): compiling costs tens of seconds once per shape and pays
back only over many plans, so `vmpc run` (one episode) plans eager, and `vmpc bench` and `vmpc collect` (many
episodes) and `vmpc train` (its validation passes) compile. An explicit true or false
in a recipe always wins.

The command's choice is an environment variable, so the worker processes it spawns (a process pool, a local
Ray instance) plan the same way.
"""

from __future__ import annotations

import contextlib
import os

ENV_VAR = "VMPC_COMPILE_BY_DEFAULT"


def compiles(configured: bool | None) -> bool:
    """A predictor config's `compile`: as set, or (None) as the running command chose; eager outside one."""
    if configured is not None:
        return bool(configured)
    return os.environ.get(ENV_VAR) == "1"


@contextlib.contextmanager
def compile_by_default(value: bool):
    """Within: predictors whose recipe leaves `compile` unset compile (`value` True) or run eager."""
    before = os.environ.get(ENV_VAR)
    os.environ[ENV_VAR] = "1" if value else "0"
    try:
        yield
    finally:
        if before is None:
            os.environ.pop(ENV_VAR, None)
        else:
            os.environ[ENV_VAR] = before
