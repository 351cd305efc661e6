"""`vmpc run` end to end on the real simulator: a short episode with a small CEM budget and a shipped
checkpoint, and the random baseline (which needs no checkpoint)."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest

from vmpc.cli.main import main

pytestmark = pytest.mark.integration

ROOT = Path(__file__).parents[2]
SMALL_CEM = ["--set", "optimizer.iterations=2", "--set", "optimizer.samples=24", "--set", "optimizer.elites=4"]


@pytest.fixture(autouse=True)
def _offscreen_gl(monkeypatch):
    monkeypatch.setenv("MUJOCO_GL", os.environ.get("MUJOCO_GL", "egl"))


def _run(tmp_path, recipe, *overrides) -> dict:
    out = tmp_path / "run"
    assert main(["run", str(ROOT / "recipes" / recipe), "--out", str(out), "--set", "mpc.steps=3",
                 *overrides]) == 0
    for name in ("recipe.yaml", "metrics.json", "timing.json", "episode.gif", "distance.png", "index.html"):
        assert (out / name).stat().st_size > 0, name
    log = (out / "log.txt").read_text().splitlines()  # what it printed: the bar's last state, the result
    assert log[0].startswith("# vmpc run ") and log[-1] == f"report: {out / 'index.html'}"
    assert sum(" 3/3 [" in line for line in log) == 1, log
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["steps"] == 3 and "scene_seed" in metrics
    for key in ("initial_distance_px", "final_distance_px", "improvement_px"):
        assert np.isfinite(metrics[key]), key
    assert metrics["improvement_px"] == pytest.approx(metrics["initial_distance_px"] - metrics["final_distance_px"])
    timing = json.loads((out / "timing.json").read_text())
    assert len(timing["steps"]) == 3 and timing["total"]["env_s"] > 0
    return {"out": out, "metrics": metrics, "timing": timing, "episode": np.load(out / "episode.npz")}


def test_sna_expected_distance_episode_with_the_shipped_checkpoint(tmp_path):
    checkpoint = ROOT / "checkpoints" / "sna-push64.pt"
    assert checkpoint.is_file(), f"{checkpoint} is missing: the training run (`vmpc train`) produces it"
    run = _run(tmp_path, "sna_expdist.yaml", *SMALL_CEM, "--set", "mpc.execute_steps=1",  # a plan per step
               "--set", "mpc.pixel_tracking=model")  # the paper's carry-over (the recipe tracks by appearance)
    episode = run["episode"]
    assert episode["frames"].shape == (1 + 1 + 3, 64, 64, 3)  # reset, one zero-action context step, 3 steps
    assert episode["plan_images"].shape == (3, 15, 64, 64, 3)
    # Every P_0 is a distribution, and after the first step it is the previous plan's 1-step prediction.
    np.testing.assert_allclose(episode["plan_p0"].astype(np.float32).sum(axis=(-2, -1)), 1.0, atol=2e-3)
    np.testing.assert_array_equal(episode["plan_p0"][1:], episode["plan_pixel_dists"][:-1, 0])
    assert run["timing"]["total"]["predictor_s"] > 0
    assert (run["out"] / "plans" / "plan-02.png").is_file()


def test_random_baseline_episode(tmp_path):
    run = _run(tmp_path, "random.yaml")
    episode = run["episode"]
    assert episode["frames"].shape[0] == 1 + 3  # no context step without a predictor
    assert np.abs(episode["actions"][:, :2]).max() <= 0.07 + 1e-6
    assert not np.array_equal(episode["frames"][0], episode["frames"][-1])  # the arm moved
    assert run["timing"]["total"]["predictor_s"] == 0


def test_scripted_expert_pushes_the_object_to_its_goal(tmp_path):
    """The true-state pusher on push-seen/02: it must get the object most of the way."""
    out = tmp_path / "expert"
    assert main(["run", str(ROOT / "recipes" / "expert.yaml"), "--out", str(out), "--set", "task.index=2"]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["policy"] == "expert" and metrics["steps"] == 15
    assert metrics["final_distance_px"] < 0.5 * metrics["initial_distance_px"], metrics


def make_run_arguments() -> list[str]:
    """The `vmpc` arguments of the Makefile's `run` target."""
    lines = (ROOT / "Makefile").read_text().splitlines()
    command = lines[lines.index("run: $(STAMP)") + 1].split()
    assert command[0] == "$(VENV)/bin/vmpc", command
    return command[1:]


def test_the_demo_recipe_pushes_the_object_most_of_the_way(tmp_path, monkeypatch):
    """`make run` as shipped (its arguments: the recipe's task, planner seed and budget, the shipped SNA): a
    push that gets the object well over half way to its goal, as the README says."""
    out = tmp_path / "demo"
    monkeypatch.chdir(ROOT)  # the Makefile's paths are the repository's
    arguments = make_run_arguments()
    assert arguments[:2] == ["run", "recipes/sna_expdist.yaml"]
    assert main([*arguments, "--out", str(out)]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["steps"] == 15
    assert metrics["final_distance_px"] < 0.5 * metrics["initial_distance_px"], metrics
