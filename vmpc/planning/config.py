"""`mpc:` of a recipe: how the loop plans and executes (horizon, steps, policy, tracking, context, patch)."""

from __future__ import annotations

from typing import Literal

from pydantic import Field, model_validator

from vmpc.config import ComponentConfig
from vmpc.planning.task import Pixel

MAX_HORIZON = 1000  # the sampler's covariance is (horizon * dim)^2; the paper plans 15 steps


class MpcConfig(ComponentConfig):
    horizon: int = Field(15, ge=1, le=MAX_HORIZON, description="predicted frames per plan (T)")
    steps: int = Field(15, ge=1, description="real env steps (executed actions) per episode")
    policy: Literal["plan", "random", "expert"] = Field(
        "plan", description="plan: optimise through the predictor; random: actions from the sampler's initial "
                            "distribution (the baseline; needs no predictor, cost or optimizer); expert: the "
                            "env's scripted pusher that reads the true state (a reference; env.expert_action)")
    execute_steps: int = Field(1, ge=1, description="actions of each plan executed before replanning")
    shrink_horizon: bool = Field(
        False, description="plan no further than the episode's last step: each plan's horizon is the steps left "
                           "(raised to the next one the sampler accepts, e.g. a multiple of its repeat), at most "
                           "`horizon`; off: every plan predicts `horizon` frames (the paper)")
    pixel_tracking: Literal["model", "appearance", "colour"] = Field(
        "model", description="how P_0 follows the designated pixels between replannings: model: the chosen "
                             "plan's predicted map (the paper); appearance: that map corrected by matching each "
                             "pixel's first-frame patch in the frame reached; colour: corrected by following "
                             "the blob of each pixel's first-frame colour (vmpc.planning.tracking)")
    context: Literal["zero-actions", "repeat"] = Field(
        "zero-actions", description="how the predictor's context frames are filled at the start")
    designated_patch: list[Pixel] = Field(
        [], description="more pixels planned with beside each designated pixel, as (row, col) offsets from it, "
                        "each with its goal moved by the same offset; the cost sums over the whole patch, so a "
                        "plan must move all of it (default none: the designated pixel alone, the paper). "
                        "Metrics, reports and the exploitation gap read the designated pixels themselves")
    exploitation_gap: bool | None = Field(
        None, description="roll every chosen plan out in the real simulator too and record where the model "
                          "was wrong (needs an env that can save its state); None: whenever the env can")

    @model_validator(mode="after")
    def _execute_within_horizon(self):
        if self.execute_steps > self.horizon:
            raise ValueError(f"execute_steps must be <= horizon (got {self.execute_steps} > {self.horizon})")
        return self
