"""The torch-free part of the component contract, so that listing and validating stay light."""

from __future__ import annotations

import types
import typing
from typing import Annotated

from pydantic import AfterValidator, BaseModel, ConfigDict, ValidationError, ValidationInfo, field_validator

from vmpc.errors import ConfigError, clipped, did_you_mean, shown

KINDS = ("predictor", "cost", "sampler", "optimizer", "env")


def _admits(annotation, kinds: tuple[type, ...]) -> bool:
    """Whether a field annotation takes a plain value of one of `kinds` (through Optional, unions, Annotated;
    not inside a list)."""
    if typing.get_origin(annotation) in (typing.Union, types.UnionType, Annotated):
        return any(_admits(arg, kinds) for arg in typing.get_args(annotation))
    return annotation in kinds


class ComponentConfig(BaseModel):
    """Base for every component's `Config`: unknown keys are errors, and so, for every field of every Config
    (plugins' included), are two values pydantic would take silently: a non-finite float (`.nan`, `.inf`: a
    NaN std or an infinite learning rate only fails later, deep in a run) and `true`/`false` for a number
    (`iterations: true` would be 1). A field that really means infinity says so with
    `Annotated[float, pydantic.AllowInfNan(True)]`."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)

    @field_validator("*", mode="before")
    @classmethod
    def _no_bool_for_a_number(cls, value, info: ValidationInfo):
        if isinstance(value, bool):
            annotation = cls.model_fields[info.field_name].annotation
            if _admits(annotation, (int, float)) and not _admits(annotation, (bool,)):
                raise ValueError(f"must be a number, not {str(value).lower()}")
        return value


SEED_LIMIT = 2**63  # torch.Generator.manual_seed takes < 2**64 (a bench adds the task index); numpy: >= 0


def check_seed(value: int) -> int:
    """A seed every generator of the project takes: 0 <= seed < 2**63 (the one rule for every seed option)."""
    if not 0 <= value < SEED_LIMIT:
        raise ValueError(f"must be >= 0 and < 2**63 (got {shown(value)})")
    return value


Seed = Annotated[int, AfterValidator(check_seed)]


def path_field(default=None, kind: str = "input", **kwargs):
    """A config field holding a file or folder path. The recipe loader resolves a relative path against the
    recipe's folder, then the repository root; `kind="input"` paths must exist (checked at validation)."""
    from pydantic import Field

    return Field(default, json_schema_extra={"vmpc_path": kind}, **kwargs)


def resolve_target(target: str):
    """The object a "module:attribute" string names (a component class, a core section's Config, a command),
    imported on first use. Raises ImportError or AttributeError."""
    import importlib

    module_name, _, attr = target.partition(":")
    return getattr(importlib.import_module(module_name), attr)


def validate_config(config_cls, params: dict):
    """A component's validated Config; raises ConfigError naming the key path."""
    if not isinstance(params, dict):
        raise ConfigError("", f"must be a mapping of options (got {type(params).__name__})")
    try:
        return config_cls.model_validate(params)
    except ValidationError as exc:
        err = exc.errors()[0]
        raise ConfigError(".".join(clipped(str(p)) for p in err["loc"]), _pydantic_message(err, config_cls)) \
            from None


def _pydantic_message(err: dict, config_cls) -> str:
    kind = err.get("type", "")
    loc = err.get("loc", ())
    if kind == "extra_forbidden":
        fields = list(config_cls.model_fields) if len(loc) == 1 else []
        hint = did_you_mean(loc[-1], fields, otherwise="")
        return f"unknown key{hint}; valid keys: {', '.join(fields)}" if fields else "unknown key"
    msg = err.get("msg", "invalid value")
    for prefix in ("Value error, ", "Assertion failed, "):
        if msg.startswith(prefix):
            msg = msg[len(prefix):]
    msg = msg[:1].lower() + msg[1:]
    if kind != "value_error" and "input" in err and not isinstance(err["input"], dict):
        msg += f" (got {shown(err['input'])})"
    return msg
