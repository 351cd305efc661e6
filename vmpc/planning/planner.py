"""A recipe's planning components, built once and used for every episode: what `vmpc run`, `vmpc bench` and
`vmpc collect` (with a planner) all plan with."""

from __future__ import annotations

import sys

from vmpc.config import ComponentConfig
from vmpc.errors import ConfigError
from vmpc.interfaces import Task
from vmpc.planning.config import MpcConfig
from vmpc.planning.episode import Episode
from vmpc.planning.loop import run_episode
from vmpc.planning.validation import prefixed, validate


def build_predictor(recipe):
    """The recipe's predictor. With `checkpoint:` it is built from the file (the stored architecture and
    the trained weights, vmpc.weights.build via registry.create); the recipe loader has already refused a
    checkpoint path that does not exist, in one line naming predictor.checkpoint. A predictor without that
    option (`sim-oracle`) has no weights to warn about."""
    predictor = recipe.build("predictor")
    has_weights = "checkpoint" in getattr(type(predictor), "Config", ComponentConfig).model_fields
    if has_weights and (recipe.data.get("predictor") or {}).get("checkpoint") is None:
        print(f"{recipe.path}: warning: predictor has no checkpoint; planning with untrained weights",
              file=sys.stderr)
    return predictor


class Planner:
    """The sampler of a recipe and, for `mpc.policy: plan`, its predictor, cost and optimizer.

    `check(env, task)` runs the pre-simulation checks once, naming the recipe's keys; `episode(env, task,
    seed)` runs one episode with these components (an `mpc` passed in replaces the recipe's)."""

    def __init__(self, recipe):
        self.recipe = recipe
        self.mpc: MpcConfig = recipe.config("mpc")
        self.parts = {"sampler": recipe.build("sampler")}
        if self.mpc.policy == "plan":
            self.parts.update(predictor=build_predictor(recipe), cost=recipe.build("cost"),
                              optimizer=recipe.build("optimizer"))

    @property
    def predictor(self):
        return self.parts.get("predictor")

    def check(self, env, task: Task) -> None:
        try:
            validate(env, task, self.mpc, **self.parts)
        except ConfigError as exc:
            raise prefixed(self.recipe, exc) from None

    def episode(self, env, task: Task, seed: int, mpc: MpcConfig | None = None, **options) -> Episode:
        """One episode (vmpc.planning.loop.run_episode's options: progress, observe, simulator_frames,
        plan_frames, ...); a disagreement found on the first observation names the recipe file."""
        try:
            return run_episode(env, task, mpc or self.mpc, seed=seed, **options, **self.parts)
        except ConfigError as exc:
            raise prefixed(self.recipe, exc) from None
