"""A third-party predictor end to end, on a tiny budget: the example plugin's `global-kernel` collects
nothing itself, but `vmpc collect` records a few real episodes, `vmpc train` trains it for a few iterations,
and `vmpc run` plans with the checkpoint named in a recipe - the same commands and files as the built-ins."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest
import torch
import yaml

from vmpc import registry
from vmpc import weights as weights_file
from vmpc.cli.main import main

pytestmark = pytest.mark.integration


@pytest.fixture(autouse=True)
def _offscreen_gl(monkeypatch):
    monkeypatch.setenv("MUJOCO_GL", os.environ.get("MUJOCO_GL", "egl"))


def write(path: Path, recipe: dict) -> Path:
    path.write_text(yaml.safe_dump(recipe))
    return path


def test_collect_train_and_plan_with_the_example_predictor(tmp_path, capsys):
    env = {"type": "sawyer-push", "image_size": 64}
    data, run, weights = tmp_path / "data", tmp_path / "train", tmp_path / "global-kernel.pt"
    collect = write(tmp_path / "collect.yaml", {
        "vmpc": 1, "env": env,
        "collect": {"episodes": 3, "steps": 8, "workers": 1, "out": str(data), "episodes_per_shard": 3}})
    assert main(["collect", str(collect)]) == 0

    train = write(tmp_path / "train.yaml", {
        "vmpc": 1, "seed": 0, "predictor": {"type": "global-kernel"},
        "train": {"data": str(data), "iterations": 4, "batch_size": 2, "sequence_length": 6, "val_fraction": 0.0,
                  "num_workers": 0, "checkpoint_every": 2, "gif_every": 0, "log_every": 2,
                  "pixel_loss_weight": 0.01, "output": str(weights)}})
    assert main(["train", str(train), "--out", str(run)]) == 0
    trained = weights_file.read(weights, expect_name="global-kernel")
    assert trained["metadata"]["training"]["iterations"] == 4
    untrained = registry.create("predictor", "global-kernel", {}).state_dict()
    assert any(not torch.equal(trained["state_dict"][k], untrained[k]) for k in untrained)  # it learnt

    # a recipe's `checkpoint:` builds it with the trained weights, as for the built-ins
    from_recipe = registry.create("predictor", "global-kernel", {"checkpoint": str(weights)})
    for key, value in from_recipe.state_dict().items():
        assert torch.equal(value, trained["state_dict"][key]), key
    assert from_recipe.checkpoint_metadata["training"]["env"]["type"] == "sawyer-push"

    plan = write(tmp_path / "plan.yaml", {
        "vmpc": 1, "seed": 0, "env": env,
        "predictor": {"type": "global-kernel", "checkpoint": str(weights)},
        "cost": {"type": "expected-distance"}, "sampler": {"type": "continuous"},
        "optimizer": {"type": "cem", "iterations": 2, "samples": 16, "elites": 4},
        "mpc": {"horizon": 3, "steps": 2, "exploitation_gap": False},
        "task": {"suite": "push-seen", "index": 0}})
    out = tmp_path / "planned"
    capsys.readouterr()
    assert main(["run", str(plan), "--out", str(out)]) == 0
    assert "push-seen/00: initial_distance_px" in capsys.readouterr().out
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["task"] == "push-seen/00" and metrics["steps"] == 2
    # the distance reported is that of the pixels the simulator ended with, from their goals
    moving = [pixel for pixel in metrics["pixels"] if not pixel["stationary"]]
    assert moving and metrics["final_distance_px"] == pytest.approx(
        np.mean([np.hypot(*np.subtract(p["final"], p["goal"])) for p in moving]))
    assert (out / "index.html").is_file()
