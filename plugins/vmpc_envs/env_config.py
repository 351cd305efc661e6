"""The `sawyer-push` env's configuration: scene, action scale, physics and camera (no simulator import)."""

from __future__ import annotations

from typing import Literal

from pydantic import Field, field_validator, model_validator

from vmpc.interfaces import ComponentConfig
from vmpc_envs.objects import CATALOGUE


def check_object_names(names) -> None:
    unknown = [n for n in names if n not in CATALOGUE]
    if unknown:
        raise ValueError(f"unknown object '{unknown[0]}'; valid objects: {', '.join(CATALOGUE)}")


class SawyerPushConfig(ComponentConfig):
    """The `env:` section of a `sawyer-push` recipe (pure pydantic: no simulator import)."""

    image_size: int = Field(64, ge=16, le=256, description="square camera image side in pixels")
    objects: list[str] | None = Field(
        None, description="fixed objects of every scene (e.g. [cube]); None: draw from object_set")
    object_set: Literal["seen", "unseen", "varied"] = Field(
        "seen", description="catalogue set scenes are drawn from when `objects` is not given (varied: more "
                            "sizes and proportions of the seen boxes and cylinders, for training data)")
    num_objects: tuple[int, int] = Field((1, 3), description="[min, max] objects per drawn scene")
    max_step_m: float = Field(0.035, gt=0, le=0.15, description="clip of |dx|, |dy| per step (metres); "
                              "0.035 m moves the arm 3-5 px at 64x64, within the predictors' kernels")
    lift_values: int = Field(4, ge=1, le=10, description="lift takes integers 0..lift_values-1")
    workspace_xy: tuple[tuple[float, float], tuple[float, float]] = Field(
        ((-0.15, 0.15), (-0.17, 0.17)), description="((xmin, xmax), (ymin, ymax)) world metres on the table")
    push_height_m: float = Field(0.03, ge=0.02, le=0.1,
                                 description="end-effector height above the table while pushing")
    lift_height_m: float = Field(0.12, ge=0.05, le=0.3,
                                 description="end-effector height above the table while lifted")
    object_settle_s: float | None = Field(
        0.05, gt=0, le=1.0, description="time constant of the objects' viscous damping: a released object "
                                        "stops within a step (quasi-static pushing); null: undamped")
    sliding_friction: float = Field(
        0.5, gt=0, le=2.0, description="sliding friction of table and objects; below the objects' half-width "
                                       "over the push height, so pushed objects slide instead of tipping")
    control_period_s: float = Field(0.2, gt=0, le=1.0, description="simulated seconds per env step")
    sim_timestep_s: float = Field(0.004, gt=0, le=0.005, description="MuJoCo integration step")
    controller_kp: float = Field(1500.0, gt=0, le=5000, description="OSC position stiffness")
    # Far and narrow: the arm's links, much nearer the camera than the table, then hide less of the scene.
    camera_pos_m: tuple[float, float, float] = Field((0.9, 0.0, 1.9), description="camera position")
    camera_target_m: tuple[float, float, float] = Field((0.0, 0.0, 0.8), description="point looked at")
    camera_fovy_deg: float = Field(22.0, gt=5, lt=120, description="vertical field of view")

    @field_validator("objects")
    @classmethod
    def _known_objects(cls, names):
        if names is not None:
            check_object_names(names)
            if not 1 <= len(names) <= 3:
                raise ValueError(f"must name 1 to 3 objects (got {len(names)})")
            if len(set(names)) != len(names):
                raise ValueError(f"must not repeat an object (got {names})")
        return names

    @field_validator("num_objects")
    @classmethod
    def _object_range(cls, rng):
        if not 1 <= rng[0] <= rng[1] <= 3:
            raise ValueError(f"must be [min, max] with 1 <= min <= max <= 3 (got {list(rng)})")
        return rng

    @field_validator("workspace_xy")
    @classmethod
    def _workspace_order(cls, ws):
        if not all(lo < hi for lo, hi in ws):
            raise ValueError(f"each range must be (min, max) with min < max (got {ws})")
        return ws

    @model_validator(mode="after")
    def _heights(self):
        if self.lift_height_m <= self.push_height_m:
            raise ValueError(f"lift_height_m must be > push_height_m (got {self.lift_height_m})")
        return self
