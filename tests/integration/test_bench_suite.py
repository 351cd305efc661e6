"""`vmpc bench` on the real simulator with two spawned workers: the random baseline on two push-seen tasks,
then a resume that has nothing left to do."""

from __future__ import annotations

import json
import os
import shlex
from pathlib import Path

import pytest
from conftest import run_vmpc

from vmpc.cli.main import main

pytestmark = pytest.mark.integration

ROOT = Path(__file__).parents[2]


def test_random_baseline_bench_in_two_workers(tmp_path, monkeypatch):
    monkeypatch.setenv("MUJOCO_GL", os.environ.get("MUJOCO_GL", "egl"))
    suite = tmp_path / "suite.yaml"
    suite.write_text(json.dumps({"vmpc": 1, "bench": {
        "suite": "push-seen", "workers": 2, "overrides": ["mpc.steps=2"],
        "methods": {"random": str(ROOT / "recipes" / "random.yaml")}}}))
    out = tmp_path / "out"
    assert main(["bench", str(suite), "--out", str(out), "--episodes", "2"]) == 0
    records = [json.loads((out / "episodes" / "random" / f"{i:03d}.json").read_text()) for i in range(2)]
    assert [r["task"] for r in records] == ["push-seen/00", "push-seen/01"]
    assert all(r["steps"] == 2 and r["planner_seed"] == r["index"] for r in records)
    results = json.loads((out / "results.json").read_text())
    assert results["methods"]["random"]["episodes"] == 2
    mean = sum(r["metrics"]["final_distance_px"] for r in records) / 2
    assert results["methods"]["random"]["final_distance_px"]["mean"] == pytest.approx(mean)
    before = (out / "episodes" / "random" / "000.json").stat().st_mtime_ns
    assert main(["bench", str(suite), "--out", str(out), "--episodes", "2"]) == 0  # resume: nothing to run
    assert (out / "episodes" / "random" / "000.json").stat().st_mtime_ns == before
    # the record's replay command plays the same episode again with `vmpc run`
    words = shlex.split(records[1]["replay"])
    assert words[:2] == ["vmpc", "run"] and "task={suite: push-seen, index: 1}" in words and "seed=1" in words
    assert main([*words[1:], "--out", str(tmp_path / "replay")]) == 0
    replayed = json.loads((tmp_path / "replay" / "metrics.json").read_text())
    for key in ("initial_distance_px", "final_distance_px", "improvement_px"):
        assert replayed[key] == records[1]["metrics"][key]


def test_ray_executor_gives_the_same_episodes(tmp_path):
    """`executor: ray` on a local Ray instance: the same records as a run in one process (episodes are pure
    functions of the recipes and the task index). Both run as the real command in a fresh interpreter, so
    this test process never holds Ray's threads (which outlive ray.shutdown()) when later tests fork."""
    outs = {}
    for executor, workers in (("multiprocessing", 1), ("ray", 2)):
        suite = tmp_path / f"{executor}.yaml"
        suite.write_text(json.dumps({"vmpc": 1, "bench": {
            "suite": "push-seen", "workers": workers, "executor": executor, "overrides": ["mpc.steps=2"],
            "methods": {"random": str(ROOT / "recipes" / "random.yaml")}}}))
        outs[executor] = tmp_path / executor
        done = run_vmpc("bench", suite, "--out", outs[executor], "--episodes", "2")
        assert done.returncode == 0, done.stderr[-2000:]
    for i in range(2):
        a, b = (json.loads((outs[e] / "episodes" / "random" / f"{i:03d}.json").read_text()) for e in outs)
        assert a["task"] == b["task"] and a["metrics"] == b["metrics"]
