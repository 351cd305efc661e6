"""Predictor checkpoints: weights + JSON config, written atomically, read with torch.load(weights_only=True).

File layout (a plain dict, so `weights_only=True` can read it without unpickling any class):
    {"format": "vmpc-predictor", "api_version": int, "name": str,
     "config_json": str,            # json of {"name", "config", "api_version", "metadata"}
     "state_dict": {str: Tensor}}
and a sidecar `<path>.json` with the same JSON for people and tools that do not load torch.
"""

from __future__ import annotations

import json
from pathlib import Path

import torch

import vmpc
from vmpc import registry
from vmpc.errors import CheckpointError, ConfigError, PluginError, shown
from vmpc.files import write_atomic, write_text_atomic
from vmpc.weights import FORMAT, load_weights, read, runtime_fields, with_added_fields


def sidecar_path(path) -> Path:
    path = Path(path)
    return path.with_name(path.name + ".json")


def save(predictor, path, metadata: dict | None = None) -> Path:
    """Write `predictor`'s weights and config to `path` (.pt) and `<path>.json`; returns the .pt path.

    metadata: JSON-serialisable training facts (iteration, loss, data, ...)."""
    path = Path(path)
    config = predictor.config.model_dump(mode="json")
    config.pop("checkpoint", None)  # the weights are in this file; no chain back to an older one
    info = {"name": predictor.name, "config": config, "api_version": vmpc.API_VERSION,
            "metadata": metadata or {}}
    text = json.dumps(info, indent=2, sort_keys=True)
    payload = {"format": FORMAT, "api_version": vmpc.API_VERSION, "name": predictor.name,
               "config_json": text,
               "state_dict": {k: v.detach().cpu() for k, v in predictor.state_dict().items()}}
    write_atomic(path, lambda f: torch.save(payload, f))
    write_text_atomic(sidecar_path(path), text + "\n")
    return path


def load(path, device=None, expect_name: str | None = None, overrides: dict | None = None):
    """Build the checkpoint's predictor through the registry and load its weights (eval mode).

    device: where to put it (default: the stored device, or cpu where that one is absent);
    overrides: runtime fields (the Config's `runtime_fields`, and `device`) to change."""
    ckpt = read(path, expect_name)
    try:
        config_cls = registry.get_class("predictor", ckpt["name"]).Config
    except PluginError as exc:
        raise CheckpointError(f"{path}: cannot build predictor '{ckpt['name']}': {exc}") from None
    config = with_added_fields(config_cls, ckpt["config"])
    overrides = dict(overrides or {})
    if device is not None:
        overrides["device"] = str(device)
    allowed = runtime_fields(config_cls)
    bad = sorted(set(overrides) - set(allowed))
    if bad:
        raise CheckpointError(f"{path}: cannot override {', '.join(bad)} of a trained model "
                              f"(only {', '.join(allowed)})")
    config.update(overrides)
    if "device" not in overrides and str(config.get("device", "cpu")).startswith("cuda") \
            and not torch.cuda.is_available():
        config["device"] = "cpu"
    try:
        predictor = registry.create("predictor", ckpt["name"], config)
    except (ConfigError, PluginError) as exc:
        raise CheckpointError(f"{path}: cannot build predictor '{ckpt['name']}': {exc}") from None
    load_weights(predictor, ckpt, path)
    predictor.checkpoint_metadata = ckpt["metadata"]
    return predictor.eval()


# Env settings that choose which scenes are drawn, not how the world looks or moves: a model trained on one
# object set is meant to be tried on another.
SCENE_FIELDS = ("objects", "object_set", "num_objects")


def trained_env(predictor) -> dict | None:
    """The env section a predictor's checkpoint says its training data came from (metadata `training.env`),
    or None where it says nothing."""
    return ((predictor.checkpoint_metadata or {}).get("training") or {}).get("env")


def check_env(predictor, env) -> None:
    """Refuse to plan with a checkpoint in an env that renders or moves differently from its training data.

    Compares the env section the checkpoint's dataset was collected with (training metadata `env`) to
    `env.config`, field by field, skipping SCENE_FIELDS and fields the checkpoint does not record. Raises
    ConfigError("env.<field>", ...) on the first difference; a predictor without that metadata passes."""
    trained = trained_env(predictor)
    config = getattr(env, "config", None)
    if not isinstance(trained, dict) or config is None or not hasattr(config, "model_dump"):
        return
    current = config.model_dump(mode="json")
    if trained.get("type") not in (None, getattr(env, "name", None)):
        raise ConfigError("env.type", f"the checkpoint was trained on '{trained['type']}' data, not "
                                      f"'{getattr(env, 'name', '?')}'")
    for key, value in trained.items():
        if key in ("type", *SCENE_FIELDS) or key not in current:
            continue
        if json.dumps(current[key]) != json.dumps(value):
            raise ConfigError(f"env.{key}", f"is {shown(current[key])} but the predictor's checkpoint was trained on "
                                            f"data with {shown(value)} (set env.{key}: {json.dumps(value)})")
