"""`vmpc bench` orchestration: jobs, per-episode resume, fingerprints, result tables. The episodes themselves are
replaced by a fake runner (the MPC loop has its own tests); the worker pool is exercised in
tests/integration/test_bench.py."""

import json
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from vmpc.cli.bench import main_bench
from vmpc.errors import RecipeError, VmpcError
from vmpc.evaluation import bench
from vmpc.evaluation import results as bench_results
from vmpc.planning.episode import TIMING_KEYS, episode_metrics
from vmpc.recipe import load_recipe

ROOT = Path(__file__).parents[2]


class FakeRunner:
    """Episode i of the method whose recipe file is `random.yaml` ends 10 - i px from its goal (start 10 px
    away), the other method's 2 px away, with a stationary pixel pushed 1 px."""

    runs = []

    def __init__(self, recipe_path, overrides):
        self.random = Path(recipe_path).name == "random.yaml"
        self.overrides = overrides

    def run(self, suite, index, media_dir=None):
        FakeRunner.runs.append((self.random, index))
        final = 10.0 - index if self.random else 2.0
        metrics = episode_metrics([[0, 0], [30, 30]], [[0, 10], [30, 30]], [[0, 10 - final], [31, 30]])
        return {"task": f"{suite}/{index:02d}", "index": index, "metrics": metrics, "steps": 2,
                "timing": dict.fromkeys(TIMING_KEYS, 0.25)}


@pytest.fixture
def fake_episodes(monkeypatch):
    FakeRunner.runs = []
    monkeypatch.setattr(bench, "MethodRunner", FakeRunner)
    monkeypatch.setattr(bench, "_RUNNERS", {})
    monkeypatch.setattr(bench, "_task_count", lambda method_recipe, suite: 3)


def bench_recipe(tmp_path, extra_overrides=()):
    stand_in = tmp_path / "weights.pt"
    stand_in.write_bytes(b"")
    path = tmp_path / "suite.yaml"
    path.write_text(json.dumps({
        "vmpc": 1, "name": "suite",
        "bench": {"suite": "push-seen", "out": str(tmp_path / "out"), "overrides": ["mpc.steps=2", *extra_overrides],
                  "methods": {"random": str(ROOT / "recipes" / "random.yaml"),
                              "sna": {"recipe": str(ROOT / "recipes" / "sna_expdist.yaml"),
                                      "overrides": [f"predictor.checkpoint={stand_in}"]}}}}))
    return load_recipe(path)


def test_bench_runs_every_method_on_every_task_and_resumes(tmp_path, fake_episodes, capsys):
    args = SimpleNamespace(out=None, episodes=None, workers=None)
    assert main_bench(bench_recipe(tmp_path), args) == 0
    out = tmp_path / "out"
    assert sorted(FakeRunner.runs) == [(False, 0), (False, 1), (False, 2), (True, 0), (True, 1), (True, 2)]
    results = json.loads((out / "results.json").read_text())
    assert results["suite"] == "push-seen"
    random, sna = results["methods"]["random"], results["methods"]["sna"]
    assert random["episodes"] == sna["episodes"] == 3
    assert random["final_distance_px"] == pytest.approx({"mean": 9.0, "std": np.std([10, 9, 8])})
    assert random["improvement_px"]["mean"] == pytest.approx(1.0)
    assert sna["final_distance_px"] == {"mean": 2.0, "std": 0.0}
    assert sna["stationary_improvement_px"] == {"mean": -1.0, "std": 0.0}
    record = json.loads(bench.episode_path(out, "sna", 1).read_text())
    assert record["method"] == "sna" and record["task"] == "push-seen/01" and len(record["recipe_sha256"]) == 64
    table = (out / "results.md").read_text()
    assert "| random | 0 % [0, 56] (0/3) | 9.00 ± 0.82 | 1.00 ± 0.82 | -1.00 ± 0.00 | 3 | 0.50 |" in table
    assert "| sna | 100 % [44, 100] (3/3) | 2.00 ± 0.00 |" in table  # 2 px away, the other pushed 1 px
    assert (out / "results.png").stat().st_size > 0 and (out / "recipe.yaml").is_file()

    # Resume: only the missing episode runs again.
    bench.episode_path(out, "random", 2).unlink()
    FakeRunner.runs = []
    assert main_bench(bench_recipe(tmp_path), args) == 0
    assert FakeRunner.runs == [(True, 2)]
    assert json.loads((out / "results.json").read_text()) == results
    assert "(5 done, 1 to run" in capsys.readouterr().err


def test_episodes_limit_and_its_bounds(tmp_path, fake_episodes):
    main_bench(bench_recipe(tmp_path), SimpleNamespace(out=None, episodes=2, workers=1))
    results = json.loads((tmp_path / "out" / "results.json").read_text())
    assert results["methods"]["sna"]["episodes"] == 2 and len(FakeRunner.runs) == 4
    with pytest.raises(RecipeError, match=r"suite\.yaml: bench\.episodes: 4 is more than the 3 tasks"):
        main_bench(bench_recipe(tmp_path), SimpleNamespace(out=None, episodes=4, workers=1))


def test_one_worker_runs_on_the_free_cores_and_leaves_the_count_as_it_was(tmp_path, fake_episodes, monkeypatch):
    import torch

    seen = []
    monkeypatch.setattr(FakeRunner, "run", lambda self, suite, index, media_dir=None: seen.append(
        torch.get_num_threads()) or {"task": f"{suite}/{index:02d}", "index": index, "steps": 2,
                                     "metrics": episode_metrics([[0, 0]], [[0, 10]], [[0, 5]]),
                                     "timing": dict.fromkeys(TIMING_KEYS, 0.25)})
    monkeypatch.setattr(bench, "cores_per_worker", lambda workers: 1)  # one core left free
    before = torch.get_num_threads()
    torch.set_num_threads(2)
    try:
        main_bench(bench_recipe(tmp_path), SimpleNamespace(out=None, episodes=2, workers=1))
        assert seen == [1, 1, 1, 1] and torch.get_num_threads() == 2
    finally:
        torch.set_num_threads(before)


def test_resuming_with_another_setup_is_refused(tmp_path, fake_episodes):
    main_bench(bench_recipe(tmp_path), SimpleNamespace(out=None, episodes=1, workers=1))
    with pytest.raises(VmpcError, match=r"random/000\.json: was run with another 'random' recipe"):
        main_bench(bench_recipe(tmp_path, ["mpc.steps=3"]), SimpleNamespace(out=None, episodes=1, workers=1))


def test_a_broken_method_recipe_fails_before_any_episode(tmp_path, fake_episodes):
    path = tmp_path / "suite.yaml"
    path.write_text(json.dumps({"vmpc": 1, "bench": {"suite": "push-seen", "methods": {
        "random": str(ROOT / "recipes" / "random.yaml")}, "overrides": ["mpc.execute_steps=16"]}}))
    with pytest.raises(RecipeError, match=r"random\.yaml: mpc: execute_steps must be <= horizon"):
        main_bench(load_recipe(path), SimpleNamespace(out=str(tmp_path / "o"), episodes=None, workers=None))
    assert FakeRunner.runs == []


def test_bench_config_checks_method_names():
    with pytest.raises(ValueError, match="method names"):
        bench.BenchConfig(suite="push-seen", methods={"a b": "x.yaml"})
    config = bench.BenchConfig(suite="push-seen", methods={"a": "x.yaml"})
    assert config.methods["a"].recipe == "x.yaml" and config.methods["a"].overrides == []


def test_the_exploitation_gap_gets_its_own_column_for_the_methods_that_measured_it():
    def record(final, gap=None):
        metrics = episode_metrics([[0, 0]], [[0, 10]], [[0, 10 - final]])
        if gap is not None:
            metrics["exploitation"] = {"mean_final_pixel_gap_px": gap, "per_plan": []}
        return {"metrics": metrics, "steps": 2, "timing": dict.fromkeys(TIMING_KEYS, 0.25)}

    records = {"random": [record(9.0), record(8.0)], "sna": [record(2.0, 1.5), record(4.0, 2.5)]}
    results = bench_results.summarize("push-seen", records)
    assert results["methods"]["sna"][bench_results.GAP] == {"mean": 2.0, "std": 0.5}
    assert bench_results.GAP not in results["methods"]["random"]
    table = bench_results.results_markdown(results, records)
    assert ("| method | success [95 %] | final distance (px) | improvement (px) | plan gap (px) | episodes | "
            "s / step |") in table
    assert "| sna | 100 % [34, 100] (2/2) | 3.00 ± 1.00 | 7.00 ± 1.00 | 2.00 ± 0.50 | 2 | 0.50 |" in table
    assert "| random | 0 % [0, 66] (0/2) | 8.50 ± 0.50 | 1.50 ± 0.50 | – | 2 | 0.50 |" in table
    assert "within the task's threshold of their goals (4 px in these episodes)" in table  # what they recorded
    records["sna"][0]["metrics"]["success_px"] = 6.0  # an episode run at 96 x 96
    assert "(4/6 px in these episodes)" in bench_results.results_markdown(
        bench_results.summarize("push-seen", records), records)
    only_random = {"random": records["random"]}
    summary = bench_results.summarize("push-seen", only_random)
    assert "plan gap" not in bench_results.results_markdown(summary, only_random)


def test_replay_command_loads_the_episodes_recipe(monkeypatch):
    """A record's `replay` line, read by the real parser: the method's recipe and overrides, then the task
    (the whole section) and the planner seed, and this process's torch threads."""
    import shlex

    import torch

    from vmpc.cli.main import build_parser

    monkeypatch.chdir(ROOT)
    monkeypatch.setattr(torch, "get_num_threads", lambda: 3)
    line = bench.replay_command(str(ROOT / "recipes" / "sna_expdist.yaml"), ["optimizer.samples=100", "seed=100",
                                                                            "task.name=mine"],
                                "push-unseen", 12, 112)
    words = shlex.split(line)
    assert words[:3] == ["vmpc", "run", "recipes/sna_expdist.yaml"]  # relative to the current folder
    assert words.count("seed=112") == 1 and "seed=100" not in words  # each key set once: the one that counts
    assert not any(word.startswith("task.") for word in words)
    args = build_parser().parse_args(words[1:])
    assert args.threads == 3
    recipe = load_recipe(args.recipe, args.overrides)
    assert recipe.seed == 112 and recipe.config("optimizer").samples == 100
    task = recipe.config("task")
    assert (task.suite, task.index) == ("push-unseen", 12)
    assert task.name is None  # the bench runs the suite's task: the recipe's own task keys are replaced


def test_success_rate_has_a_wilson_interval():
    # 11 of 20: the Wilson score interval is 0.342-0.742 (centre (11 + 1.96²/2) / (20 + 1.96²) = 0.542)
    low, high = bench_results.wilson_interval(11, 20)
    assert (round(low, 3), round(high, 3)) == (0.342, 0.742)
    assert bench_results.wilson_interval(0, 20)[0] == 0.0 and bench_results.wilson_interval(20, 20)[1] == 1.0
    assert np.isnan(bench_results.wilson_interval(0, 0)).all()


def test_an_episode_succeeds_within_its_threshold_and_without_moving_what_must_stay():
    start, goal = [[0, 0], [30, 30]], [[0, 10], [30, 30]]  # pixel 1 must stay put
    assert episode_metrics(start, goal, [[0, 6.5], [30, 30]], success_px=4.0)["success"] is True
    assert episode_metrics(start, goal, [[0, 5.5], [30, 30]], success_px=4.0)["success"] is False
    assert episode_metrics(start, goal, [[0, 10], [34.5, 30]], success_px=4.0)["success"] is False
    assert episode_metrics(start, goal, [[0, 10], [30, 30]], success_px=4.0)["success_px"] == 4.0
    assert "success" not in episode_metrics(start, goal, [[0, 10], [30, 30]])


def test_bench_results_count_successes_also_in_records_made_before_runs_recorded_them():
    old = {"metrics": {"final_distance_px": 3.0, "improvement_px": 7.0, "initial_distance_px": 10.0}}
    far = {"metrics": {"final_distance_px": 5.0, "improvement_px": 5.0, "initial_distance_px": 10.0}}
    new = {"metrics": episode_metrics([[0, 0]], [[0, 10]], [[0, 4]], success_px=8.0)}  # 6 px: its own 8 px rule
    summary = bench_results.summarize("push-seen", {"m": [old, far, new]})["methods"]["m"]["success"]
    assert (summary["successes"], summary["episodes"]) == (2, 3)
    assert summary["rate"] == pytest.approx(2 / 3)
    assert summary["threshold_px"] == [4.0, 8.0]
    assert summary["ci95"] == pytest.approx(bench_results.wilson_interval(2, 3))
    assert bench_results.success_cell(summary) == "67 % [21, 94] (2/3)"


def test_a_later_range_of_the_suite_runs_into_its_own_folder(tmp_path, fake_episodes):
    path = bench_recipe(tmp_path).path
    out = tmp_path / "later"
    args = SimpleNamespace(out=str(out), episodes=None, workers=1)
    assert main_bench(load_recipe(path, ["bench.first=1"]), args) == 0
    assert sorted(FakeRunner.runs) == [(False, 1), (False, 2), (True, 1), (True, 2)]
    assert sorted(p.name for p in (out / "episodes" / "random").iterdir()) == ["001.json", "002.json"]
    with pytest.raises(RecipeError, match=r"bench\.episodes: 3 is more than the 2 tasks of suite 'push-seen' from "
                                          r"task 1"):
        main_bench(load_recipe(path, ["bench.first=1"]), SimpleNamespace(out=None, episodes=3, workers=1))
    with pytest.raises(RecipeError, match=r"bench\.first: 3 is past the last of the 3 tasks"):
        main_bench(load_recipe(path, ["bench.first=3"]), SimpleNamespace(out=None, episodes=None, workers=1))
