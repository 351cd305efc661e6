"""The random pushing policy `vmpc collect` records training episodes with (`collect.policy` in a recipe).

An env offers it through its optional `random_policy` capability; this one needs only what `sawyer-push`
declares (`workspace_xy`, `max_step_m`, `lift_values`) and the observations' end-effector and object positions,
so any table-top env with (dx, dy, lift) actions can reuse it.
"""

from __future__ import annotations

import math

import numpy as np
from pydantic import Field

from vmpc.interfaces import ComponentConfig

POLICY_STREAM = 0x5EED  # keeps the policy's random stream apart from any stream the env derives from the seed


class PolicyConfig(ComponentConfig):
    """Random pushing policy: moves are held for a few steps like the paper's random data; part of the time
    the arm heads for (and past) a random object so that the data shows many pushes."""

    towards_object_prob: float = Field(0.5, ge=0, le=1, description="chance that a move segment heads for "
                                       "a random object instead of a random direction")
    overshoot_m: float = Field(0.06, ge=0, description="how far past the object's centre such a move aims")
    noise_frac: float = Field(0.3, ge=0, description="std of noise on moves towards an object, as a "
                              "fraction of env.max_step_m")
    random_std_frac: float = Field(0.6, ge=0, description="std of random moves, as a fraction of "
                                   "env.max_step_m")
    repeat: int = Field(3, ge=1, description="steps a random move is held (the authors' data: 3)")
    approach_steps_max: int = Field(10, ge=1, description="most steps one move towards an object lasts")
    lift_prob: float = Field(0.15, ge=0, le=1, description="chance per segment of a lift in "
                             "{1..lift_values-1} (otherwise lift 0)")
    edge_margin_m: float = Field(0.04, ge=0, description="the end-effector and its targets stay this far "
                                 "inside env.workspace_xy, so pushes rarely shove objects off the workspace")


class PushPolicy:
    """One episode's random pushing policy. Uses only Observation.state/objects and the env attributes
    workspace_xy ((x_lo, x_hi), (y_lo, y_hi)) in metres, max_step_m and lift_values."""

    def __init__(self, config: PolicyConfig, env, seed: int):
        self.config = config
        self.rng = np.random.default_rng([POLICY_STREAM, int(seed)])
        bounds = np.asarray(env.workspace_xy, dtype=np.float64).reshape(2, 2)  # rows x, y; cols lo, hi
        centre_m, half_m = bounds.mean(1), (bounds[:, 1] - bounds[:, 0]) / 2
        half_m = np.maximum(half_m - config.edge_margin_m, 0.0)
        self.low_m, self.high_m = centre_m - half_m, centre_m + half_m
        self.max_step_m = float(env.max_step_m)
        self.lift_values = int(env.lift_values)
        self.steps_left = 0
        self.target_xy = None  # set while heading for an object
        self.move_xy = np.zeros(2)

    def __call__(self, obs) -> np.ndarray:  # (3,) dx_m, dy_m, lift
        cfg, rng = self.config, self.rng
        ee_xy = np.asarray(obs.state[:2], dtype=np.float64)
        lift = 0
        if self.steps_left == 0:
            names = sorted(obs.objects)
            if names and rng.random() < cfg.towards_object_prob:
                object_xy = np.asarray(obs.objects[names[rng.integers(len(names))]][:2], dtype=np.float64)
                offset = object_xy - ee_xy
                distance_m = float(np.linalg.norm(offset))
                self.target_xy = object_xy + offset / max(distance_m, 1e-9) * cfg.overshoot_m
                steps = math.ceil((distance_m + cfg.overshoot_m) / self.max_step_m)
                self.steps_left = min(cfg.approach_steps_max, max(1, steps))
            else:
                self.target_xy = None
                self.move_xy = rng.normal(0.0, cfg.random_std_frac * self.max_step_m, 2)
                self.steps_left = cfg.repeat
            if self.lift_values > 1 and rng.random() < cfg.lift_prob:
                lift = int(rng.integers(1, self.lift_values))
        self.steps_left -= 1
        if self.target_xy is not None:
            move = np.clip(self.target_xy - ee_xy, -self.max_step_m, self.max_step_m)
            move = move + rng.normal(0.0, cfg.noise_frac * self.max_step_m, 2)
        else:
            move = self.move_xy
        move = np.clip(ee_xy + move, self.low_m, self.high_m) - ee_xy  # stay inside the workspace
        move = np.clip(move, -self.max_step_m, self.max_step_m)
        return np.array([move[0], move[1], lift], dtype=np.float32)
