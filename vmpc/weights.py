"""Reading a predictor checkpoint (torch.load with weights_only=True) and building the predictor it holds.

`registry.create` builds a predictor whose config names a `checkpoint` with `build`; `vmpc.checkpoint.load`
builds one from the file alone. The file layout is in vmpc.checkpoint.
"""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import torch

import vmpc
from vmpc.config import validate_config
from vmpc.errors import CheckpointError, ConfigError, clipped, shown

FORMAT = "vmpc-predictor"


def runtime_fields(config_cls) -> tuple[str, ...]:
    """The fields of a predictor Config that say how to run the model, not what it is (its `runtime_fields`,
    plus `device`): a recipe may set them for a checkpoint, and a resumed training run may change them."""
    return tuple(dict.fromkeys(("device", *getattr(config_cls, "runtime_fields", ()))))


def read(path, expect_name: str | None = None) -> dict:
    """The checked contents of a checkpoint: {"name", "config", "api_version", "metadata", "state_dict"}."""
    path = Path(path)
    try:
        is_file, is_dir = path.is_file(), path.is_dir()
    except OSError as exc:  # a name longer than the file system takes, ...
        raise CheckpointError(f"{clipped(str(path))}: cannot be a checkpoint path ({exc.strerror})") from None
    if not is_file:
        what = "is a folder, not a checkpoint file" if is_dir else "checkpoint file not found"
        raise CheckpointError(f"{path}: {what}")
    # torch warns about what it finds in a foreign file (a plain pickle's protocol, ...) before refusing it:
    # held back, so a file that is no checkpoint gives the one line below; a checkpoint passes them on.
    with warnings.catch_warnings(record=True) as held:
        warnings.simplefilter("always")
        try:
            payload = torch.load(path, map_location="cpu", weights_only=True)
        except Exception as exc:  # truncated zip, random bytes, pickled objects weights_only refuses
            text = str(exc).strip()
            reason = text.splitlines()[0].split(". ")[0][:160] if text else type(exc).__name__
            raise CheckpointError(f"{path}: not a readable vmpc checkpoint (truncated or corrupt?): {reason}") \
                from None
    if not isinstance(payload, dict) or payload.get("format") != FORMAT:
        raise CheckpointError(f"{path}: not a vmpc predictor checkpoint (no '{FORMAT}' format marker)")
    if payload.get("api_version") != vmpc.API_VERSION:
        raise CheckpointError(f"{path}: written by vmpc API version {payload.get('api_version')}, "
                              f"this vmpc reads version {vmpc.API_VERSION}")
    for warning in held:
        warnings.warn_explicit(warning.message, warning.category, warning.filename, warning.lineno)
    try:
        info = json.loads(payload["config_json"])
        state_dict = payload["state_dict"]
        name, config = info["name"], info["config"]
    except (KeyError, TypeError, ValueError) as exc:
        raise CheckpointError(f"{path}: damaged checkpoint header ({type(exc).__name__}: {exc})") from None
    if expect_name is not None and name != expect_name:
        raise CheckpointError(f"{path}: holds a '{name}' predictor, expected '{expect_name}'")
    return {**info, "state_dict": state_dict, "config": config}


def build(predictor_cls, config):
    """A predictor whose config names a `checkpoint` (as a recipe's `checkpoint:` does): built with the
    checkpoint's architecture and the config's runtime fields (resolve_config), then given the trained
    weights and `checkpoint_metadata`. `registry.create` calls it for every predictor, built-in or not, so a
    predictor only declares a `checkpoint` path field in its Config and never reads the file itself."""
    path = config.checkpoint
    ckpt = read(path, expect_name=predictor_cls.name)
    predictor = predictor_cls(resolve_config(predictor_cls.Config, config, ckpt, path))
    load_weights(predictor, ckpt, path)
    predictor.checkpoint_metadata = ckpt["metadata"]
    return predictor


def load_weights(predictor, ckpt: dict, path) -> None:
    try:
        predictor.load_state_dict(ckpt["state_dict"], strict=True)
    except RuntimeError as exc:
        first = str(exc).strip().splitlines()
        raise CheckpointError(f"{path}: weights do not fit the '{ckpt['name']}' config "
                              f"({' '.join(first[:2])[:200]})") from None


def with_added_fields(config_cls, stored: dict) -> dict:
    """A stored config completed with the fields its Config gained since (`added_fields`: name -> the value
    that reproduces the behaviour from before the field existed), so old files keep meaning what they meant."""
    return {**getattr(config_cls, "added_fields", {}), **stored}


def resolve_config(config_cls, config, ckpt: dict, path):
    """The config a predictor built from a recipe `checkpoint:` runs with: the checkpoint's architecture,
    the recipe's runtime fields. A recipe that sets an architecture field differently is an error."""
    stored = with_added_fields(config_cls, ckpt["config"])
    given = config.model_dump(mode="json")
    runtime = runtime_fields(config_cls)
    for key in sorted(config.model_fields_set - {"checkpoint", *runtime}):
        if key in stored and given[key] != stored[key]:
            raise CheckpointError(f"{path}: checkpoint has {key}={shown(stored[key])}, "
                                  f"but the predictor config sets {shown(given[key])}")
    for key in runtime:
        if key in config.model_fields_set and key in given:
            stored[key] = given[key]
        elif key in given and config_cls.model_fields[key].default is None:  # decided where it runs (compile:
            stored[key] = None  # by the command), not by the value the checkpoint was trained with
    stored["checkpoint"] = given["checkpoint"]
    try:
        return validate_config(config_cls, stored)
    except ConfigError as exc:  # the field, as a recipe's error names it
        raise CheckpointError(f"{path}: stored config does not validate: {exc}") from None
