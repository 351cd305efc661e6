"""`task:` of a recipe: a suite task `{suite, index}` or an explicit one `{seed, objects, designated, goals}`,
and the Task it resolves to in an env."""

from __future__ import annotations

from typing import ClassVar

import numpy as np
from pydantic import Field, field_validator, model_validator

from vmpc.config import ComponentConfig, Seed
from vmpc.errors import ConfigError
from vmpc.interfaces import Task

Pixel = tuple[float, float]


class TaskConfig(ComponentConfig):
    """Either a benchmark task `{suite, index}` or an explicit one `{seed, objects, designated, goals}`."""

    # The two forms' own fields (`name` and `success_px` serve both): see on_set.
    FORMS: ClassVar[tuple[tuple[str, ...], ...]] = (("suite", "index"), ("seed", "designated", "goals", "objects"))

    suite: str | None = Field(None, description="task suite of the env, e.g. push-seen")
    index: int | None = Field(None, ge=0, description="task index within the suite (default 0)")
    seed: Seed | None = Field(None, description="scene seed of an explicit task (same layout as env.reset(seed))")
    designated: list[Pixel] | None = Field(None, description="start pixels [[row, col], ...] in the reset image")
    goals: list[Pixel] | None = Field(None, description="goal pixels; a pixel that must stay put has its start")
    objects: list[str] | None = Field(None, description="the object each designated pixel sits on")
    name: str | None = Field(None, description="a name for an explicit task")
    success_px: float | None = Field(None, gt=0, allow_inf_nan=False,
                                     description="final distance (px) that counts as success (default 4 px at "
                                                 "64 x 64, scaled with the image; with a suite task, replaces "
                                                 "the suite's)")

    @classmethod
    def on_set(cls, params: dict, key: str) -> None:
        """`--set task.KEY=VALUE` (already in `params`, the task section) with a field of one form drops the
        other form's fields, so a suite recipe takes an explicit task field by field and back: `--set
        task.seed=4 ...` replaces its suite and index, `--set task.suite=push-unseen` an explicit task's
        seed, pixels and objects. Setting a field to null switches nothing."""
        for own, other in (cls.FORMS, cls.FORMS[::-1]):
            if key in own and params.get(key) is not None:
                for field in other:
                    params.pop(field, None)

    @field_validator("goals", "objects")
    @classmethod
    def _one_per_pixel(cls, values, info):
        designated = info.data.get("designated")
        if values is not None and designated is not None and len(values) != len(designated):
            what = info.field_name.rstrip("s")
            raise ValueError(f"needs one {what} per designated pixel (got {len(values)} {info.field_name} for "
                             f"{len(designated)} designated pixels)")
        return values

    @model_validator(mode="after")
    def _one_kind_of_task(self):
        explicit = {k: getattr(self, k) for k in ("seed", "designated", "goals", "objects")}
        given = [k for k, v in explicit.items() if v is not None]
        if self.suite is not None:
            if given:
                raise ValueError(f"give either suite/index or seed/designated/goals/objects, not both "
                                 f"(got suite and {', '.join(given)})")
        elif self.index is not None:
            raise ValueError("index needs a suite (set task.suite too)")
        elif len(given) < len(explicit):
            missing = [k for k in explicit if explicit[k] is None]
            hint = (f"; `vmpc scene RECIPE --seed {self.seed}` prints a task line with all four"
                    if self.seed is not None else "")
            raise ValueError(f"needs suite (+ index) or all of seed, designated, goals, objects "
                             f"(missing {', '.join(missing)}{hint})")
        elif not self.designated:
            raise ValueError("needs at least one designated pixel")
        return self


def check_index(suite: str, index: int, count: int) -> None:
    if index >= count:
        raise ConfigError("task.index", f"{index} is out of range: suite '{suite}' has {count} tasks "
                                        f"(0..{count - 1})")


def resolve_task(config: TaskConfig, env) -> Task:
    """The Task a TaskConfig names; raises ConfigError("task.index", ...) for an index out of range."""
    if config.suite is None:
        return Task(name=config.name or f"seed{config.seed}", seed=int(config.seed),
                    designated=np.asarray(config.designated, dtype=np.float64),
                    goals=np.asarray(config.goals, dtype=np.float64), objects=list(config.objects),
                    success_px=config.success_px)
    tasks = env.tasks(config.suite)
    index = config.index or 0
    check_index(config.suite, index, len(tasks))
    task = tasks[index]
    return task if config.success_px is None else task._replace(success_px=config.success_px)
