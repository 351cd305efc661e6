"""The torch-free part of the component contract, so that listing and validating stay light."""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict

KINDS = ("predictor", "cost", "sampler", "optimizer", "env")


class ComponentConfig(BaseModel):
    """Base for every component's `Config`: unknown keys are errors."""

    model_config = ConfigDict(extra="forbid")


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
