"""The visual MPC loop against the shared analytic predictor and fake env (tests/fakes.py), whose geometry the
predictor knows exactly: the "cube" moves with every action (dx, dy), the "post" never moves, and the predictor
shifts frames and the maps of the pixels on the cube by the action converted to pixels (bilinear).
"""

import json
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pydantic
import pytest
import torch
from fakes import PX_PER_M, SIZE, AnalyticPredictor, FakeEnv, SavingFakeEnv, to_pixel

from vmpc import registry
from vmpc.cli.run import main_run
from vmpc.errors import ConfigError, RecipeError, VmpcError
from vmpc.interfaces import ComponentConfig, Task
from vmpc.planning.config import MpcConfig
from vmpc.planning.episode import episode_metrics
from vmpc.planning.loop import run_episode
from vmpc.planning.pixel_maps import one_hot_pixels
from vmpc.planning.task import TaskConfig, resolve_task
from vmpc.planning.validation import validate
from vmpc.recipe import load_recipe, read_recipe


def components(samples=100, **kw):
    """The shipped cost, sampler and optimizer around the analytic predictor (a small CEM budget)."""
    return dict(predictor=AnalyticPredictor(), cost=registry.create("cost", "expected-distance", {}),
                sampler=registry.create("sampler", "continuous", {"repeat": 1}),
                optimizer=registry.create("optimizer", "cem", {"iterations": 2, "samples": samples}), **kw)


def test_loop_reaches_goal_and_keeps_the_post():
    env = FakeEnv()
    task = env.tasks("push-seen")[1]
    episode = run_episode(env, task, MpcConfig(horizon=4, steps=8), seed=1, progress=False, **components())
    m = episode.metrics
    assert m["initial_distance_px"] == pytest.approx(np.hypot(8, 16))
    assert m["final_distance_px"] < 2.5
    assert m["improvement_px"] == pytest.approx(m["initial_distance_px"] - m["final_distance_px"])
    assert m["stationary_improvement_px"] == 0.0  # the post never moves
    # The metrics use the simulator's truth: the cube's final projected position.
    np.testing.assert_allclose(m["pixels"][0]["final"], to_pixel(env.objects["cube"]), atol=1e-9)
    assert len(episode.plans) == 8 and len(episode.timing) == 8
    assert episode.frames.shape == (1 + 1 + 8, SIZE, SIZE, 3)  # reset, one zero-action context step, 8 steps
    for entry in episode.timing:
        assert set(entry) == {"predictor_s", "cost_s", "optimizer_s", "env_s"}
        assert entry["predictor_s"] > 0 and min(entry.values()) >= 0


def test_p0_is_the_previous_one_step_prediction_exactly():
    env, parts = FakeEnv(), components()
    task = env.tasks("push-seen")[1]
    episode = run_episode(env, task, MpcConfig(horizon=3, steps=4), seed=0, progress=False, **parts)
    np.testing.assert_array_equal(episode.plans[0].p0, one_hot_pixels(task.designated, (SIZE, SIZE)))
    for prev, plan in zip(episode.plans, episode.plans[1:], strict=False):
        np.testing.assert_array_equal(plan.p0, prev.pixel_dists[0])
        assert not np.array_equal(plan.p0, prev.p0)  # the cube moved, so the map did too
    # ... and the predictor was given exactly that P_0 in every call of every replanning
    calls_per_plan = len(parts["predictor"].calls) // len(episode.plans)
    for k, plan in enumerate(episode.plans):
        for _, _, _, p0 in parts["predictor"].calls[k * calls_per_plan:(k + 1) * calls_per_plan]:
            np.testing.assert_array_equal(p0.numpy(), plan.p0)


def test_executing_a_block_carries_over_the_prediction_of_the_frame_reached():
    env = FakeEnv()
    episode = run_episode(env, env.tasks("push-seen")[0], MpcConfig(horizon=4, steps=5, execute_steps=2),
                          seed=0, progress=False, **components())
    assert [p.step for p in episode.plans] == [0, 2, 4]
    np.testing.assert_array_equal(episode.plans[1].p0, episode.plans[0].pixel_dists[1])
    np.testing.assert_array_equal(episode.plans[2].p0, episode.plans[1].pixel_dists[1])
    np.testing.assert_array_equal(episode.actions[1:3], episode.plans[0].actions[:2])
    assert len(episode.actions) == 1 + 5 and len(episode.timing) == 5


def test_a_shrinking_horizon_plans_no_further_than_the_episodes_end(tmp_path):
    from PIL import Image

    from vmpc.planning.episode import save_episode
    from vmpc.reporting.report import build_run_report

    env = FakeEnv()
    task = env.tasks("push-seen")[0]
    mpc = MpcConfig(horizon=4, steps=5, execute_steps=2, shrink_horizon=True)
    episode = run_episode(env, task, mpc, seed=0, progress=False, **components())
    assert [p.step for p in episode.plans] == [0, 2, 4]
    assert [len(p.actions) for p in episode.plans] == [4, 3, 1]  # 5, 3 and 1 steps left, at most 4
    assert [len(p.pixel_dists) for p in episode.plans] == [4, 3, 1]
    assert len(episode.actions) == 1 + 5 and episode.metrics["improvement_px"] > 10
    # a repeat of 2: each horizon raised to one the sampler accepts
    parts = components()
    parts["sampler"] = registry.create("sampler", "continuous", {"repeat": 2})
    repeated = run_episode(FakeEnv(), task, mpc, seed=0, progress=False, **parts)
    assert [len(p.actions) for p in repeated.plans] == [4, 4, 2]
    # the record pads the shorter plans and says how long each was; the report draws each at its length
    save_episode(episode, tmp_path)
    with np.load(tmp_path / "episode.npz") as data:
        assert data["plan_lengths"].tolist() == [4, 3, 1]
        assert data["plan_actions"].shape == (3, 4, 3) and np.isnan(data["plan_actions"][1, 3:]).all()
        np.testing.assert_array_equal(data["plan_actions"][1, :3], episode.plans[1].actions)
        assert data["plan_images"].shape[:2] == (3, 4)
    build_run_report(tmp_path)
    widths = [np.asarray(Image.open(tmp_path / "plans" / f"plan-0{k}.png")).shape for k in range(3)]
    assert widths[2][1] < widths[0][1]  # the one-frame plan's strip is narrower
    plain = run_episode(FakeEnv(), task, MpcConfig(horizon=4, steps=5, execute_steps=2), seed=0, progress=False,
                        **components())
    assert [len(p.actions) for p in plain.plans] == [4, 4, 4]


def test_context_frames_and_action_history():
    env, parts = FakeEnv(), components()
    episode = run_episode(env, env.tasks("push-seen")[0], MpcConfig(horizon=3, steps=2), seed=0,
                          progress=False, **parts)
    np.testing.assert_array_equal(env.actions[0], np.zeros(3))  # the zero-action context step
    first, later = parts["predictor"].calls[0], parts["predictor"].calls[-1]
    assert first[0].shape == (2, 3, SIZE, SIZE) and first[1][1:] == (2, 3)
    assert first[2].shape[1:] == (2 + 3 - 1, 3)
    torch.testing.assert_close(first[2][0, 0], torch.zeros(3))  # history: the zero action
    # In the second replanning the history is the action executed in the first.
    torch.testing.assert_close(later[2][0, 0], torch.from_numpy(episode.plans[0].actions[0]))
    torch.testing.assert_close(later[0][-1], torch.from_numpy(episode.frames[-2]).permute(2, 0, 1).float() / 255)


def test_repeat_context_does_not_step_the_env():
    env, parts = FakeEnv(), components()
    run_episode(env, env.tasks("push-seen")[0], MpcConfig(horizon=3, steps=2, context="repeat"), seed=0,
                progress=False, **parts)
    assert len(env.actions) == 2
    images = parts["predictor"].calls[0][0]
    torch.testing.assert_close(images[0], images[1])


def test_random_policy_needs_no_model_and_does_worse_than_planning():
    env = FakeEnv()
    task = env.tasks("push-seen")[0]
    mpc = MpcConfig(horizon=4, steps=8, policy="random")
    sampler = registry.create("sampler", "continuous", {"repeat": 1})
    random_episode = run_episode(env, task, mpc, sampler=sampler, seed=3, progress=False)
    assert len(env.actions) == 8  # no context step without a predictor
    assert all(p.images is None for p in random_episode.plans)
    assert np.abs(random_episode.actions[:, :2]).max() <= 0.07
    np.testing.assert_array_equal(random_episode.actions, np.stack([p.actions[0] for p in random_episode.plans]))
    planned = run_episode(FakeEnv(), task, MpcConfig(horizon=4, steps=8), seed=3, progress=False, **components())
    assert planned.metrics["improvement_px"] > random_episode.metrics["improvement_px"] + 10


def test_metrics_on_a_hand_made_case():
    m = episode_metrics(designated=[[10, 10], [40, 40], [5, 5]], goals=[[10, 20], [40, 40], [5, 25]],
                        final_pixels=[[10, 17], [43, 44], [5, 15]])
    assert set(m) == {"initial_distance_px", "final_distance_px", "improvement_px", "stationary_improvement_px",
                      "pixels"}
    assert m["initial_distance_px"] == pytest.approx(15.0)  # mean of 10 and 20
    assert m["final_distance_px"] == pytest.approx(6.5)  # mean of 3 and 10
    assert m["improvement_px"] == pytest.approx(8.5)
    assert m["stationary_improvement_px"] == pytest.approx(-5.0)  # pushed 5 px away from where it was
    assert m["pixels"][1] == {"start": [40.0, 40.0], "goal": [40.0, 40.0], "final": [43.0, 44.0],
                              "stationary": True, "initial_distance_px": 0.0, "final_distance_px": 5.0,
                              "improvement_px": -5.0}
    assert "stationary_improvement_px" not in episode_metrics([[1, 1]], [[1, 3]], [[1, 2]])


def test_task_config_forms():
    assert resolve_task(TaskConfig(suite="push-seen", index=1), FakeEnv()).name == "push-keep-post"
    task = resolve_task(TaskConfig(seed=5, objects=["cube"], designated=[[30, 22]], goals=[[30, 40]]), FakeEnv())
    assert task.seed == 5 and task.goals.tolist() == [[30.0, 40.0]] and task.objects == ["cube"]
    bad = [dict(seed=1, objects=["cube"], designated=[[1, 2]], goals=[[1, 2], [3, 4]]),  # one goal per pixel
           dict(seed=1, objects=["cube", "post"], designated=[[1, 2]], goals=[[1, 3]]),
           dict(suite="push-seen", seed=3),
           dict(seed=1, designated=[[1, 2]], goals=[[1, 3]]),
           dict(index=2),
           dict(suite="push-seen", index=-1)]
    for params in bad:
        with pytest.raises(pydantic.ValidationError):
            TaskConfig.model_validate(params)
    with pytest.raises(pydantic.ValidationError, match="execute_steps must be <= horizon"):
        MpcConfig(horizon=3, execute_steps=4)
    assert issubclass(TaskConfig, ComponentConfig) and issubclass(MpcConfig, ComponentConfig)


def test_task_index_out_of_range_is_a_one_line_error():
    with pytest.raises(ConfigError, match=r"^task\.index: 2 is out of range: suite 'push-seen' has 2 tasks"):
        resolve_task(TaskConfig(suite="push-seen", index=2), FakeEnv())


@pytest.mark.parametrize("change, key", [
    (dict(task=Task("t", 1, np.array([[3.0, 3.0]]), np.array([[3.0, 9.0], [4.0, 4.0]]), ["cube"])), "task.goals"),
    (dict(task=Task("t", 1, np.array([[3.0, 3.0]]), np.array([[3.0, 3.0]]), ["cube"])), "task.goals"),
    (dict(task=Task("t", 1, np.array([[3.0, 3.0]]), np.array([[3.0, 70.0]]), ["cube"])), "task.goals"),
    (dict(image_size=32), "env.image_size"),
    (dict(action_dim=2), "sampler"),
    (dict(predictor=None), "predictor"),
])
def test_mismatches_fail_before_any_simulation(change, key):
    env = FakeEnv()
    parts = components()
    task = change.pop("task", env.tasks("push-seen")[0])
    if "predictor" in change:
        parts["predictor"] = change.pop("predictor")
    for name, value in change.items():
        setattr(env, name, value)
    with pytest.raises(ConfigError) as info:
        run_episode(env, task, MpcConfig(horizon=3, steps=2), progress=False, **parts)
    assert info.value.key == key and "\n" not in str(info.value)
    assert env.resets == 0


def test_predictor_image_size_is_checked_against_the_rendered_frame():
    env = FakeEnv()
    env.image_size = None  # an env that does not say: the first observation decides
    parts = components()
    parts["predictor"].image_size = 48
    with pytest.raises(ConfigError, match="renders 64x64 images but the predictor works on 48x48"):
        run_episode(env, env.tasks("push-seen")[0], MpcConfig(horizon=3, steps=2), progress=False, **parts)
    assert env.actions == []


def test_an_object_the_scene_lacks_is_refused_before_the_first_step():
    env = FakeEnv()
    task = Task("t", 1, np.array([[32.0, 20.0]]), np.array([[32.0, 30.0]]), ["ball"])
    with pytest.raises(ConfigError, match=r"'ball' is not in the scene \(objects: cube, post\)"):
        run_episode(env, task, MpcConfig(horizon=3, steps=2, policy="random"), progress=False,
                    sampler=components()["sampler"])
    assert env.actions == []


class FakeRecipe:
    """What main_run uses of vmpc.recipe.Recipe."""

    def __init__(self, tmp_path, sections, data=None):
        self.path = tmp_path / "fake.yaml"
        self.seed = 0
        self.sections = sections
        self.data = data or {"predictor": {"type": "analytic"}}
        self.tmp_path = tmp_path

    def config(self, section):
        return self.sections[section]

    def build(self, section):
        return self.sections[section]

    def run_dir(self, out=None, name=None, **claim):
        out = self.tmp_path / (out or "run")
        out.mkdir(parents=True, exist_ok=True)
        return out


def test_main_run_writes_a_run_folder(tmp_path, capsys):
    env = FakeEnv()
    recipe = FakeRecipe(tmp_path, dict(components(), env=env, mpc=MpcConfig(horizon=3, steps=3),
                                       task=TaskConfig(suite="push-seen", index=1)))
    assert main_run(recipe, SimpleNamespace(out="out")) == 0
    run = tmp_path / "out"
    metrics = json.loads((run / "metrics.json").read_text())
    assert metrics["task"] == "push-keep-post" and metrics["steps"] == 3
    assert metrics["improvement_px"] > 0 and len(metrics["pixels"]) == 2
    timing = json.loads((run / "timing.json").read_text())
    assert len(timing["steps"]) == 3 and timing["total"]["predictor_s"] > 0
    for name in ("index.html", "episode.gif", "distance.png", "plans/plan-00.png", "plans/plan-02.png"):
        assert (run / name).stat().st_size > 0, name
    assert "report:" in capsys.readouterr().out


def test_main_run_threads_option(tmp_path):
    import torch

    from vmpc.cli.main import build_parser

    assert build_parser().parse_args(["run", "r.yaml", "--threads", "1"]).threads == 1
    before = torch.get_num_threads()
    env = FakeEnv()
    recipe = FakeRecipe(tmp_path, dict(components(), env=env, mpc=MpcConfig(horizon=3, steps=1),
                                       task=TaskConfig(suite="push-seen", index=1)))
    try:
        with pytest.raises(ConfigError, match=r"^--threads: must be >= 1"):
            main_run(recipe, SimpleNamespace(out="out", threads=0))
        assert env.resets == 0 and torch.get_num_threads() == before
        assert main_run(recipe, SimpleNamespace(out="out", threads=1)) == 0
        assert torch.get_num_threads() == 1
        assert json.loads((tmp_path / "out" / "timing.json").read_text())["threads"] == [1]  # per plan
        assert "on 1 torch CPU thread (" in (tmp_path / "out" / "index.html").read_text()
    finally:
        torch.set_num_threads(before)


def test_horizon_the_sampler_repeat_does_not_divide_is_a_sampler_error():
    env, parts = FakeEnv(), components()
    parts["sampler"] = registry.create("sampler", "continuous", {"repeat": 2})
    with pytest.raises(ConfigError, match=r"^sampler\.repeat: must divide the planning horizon"):
        run_episode(env, env.tasks("push-seen")[0], MpcConfig(horizon=5, steps=2), progress=False, **parts)
    assert env.resets == 0


def test_main_run_index_error_names_the_recipe(tmp_path):
    recipe = FakeRecipe(tmp_path, dict(components(), env=FakeEnv(), mpc=MpcConfig(horizon=3, steps=3),
                                       task=TaskConfig(suite="push-seen", index=5)))
    with pytest.raises(VmpcError, match=r"fake\.yaml: task\.index: 5 is out of range"):
        main_run(recipe, SimpleNamespace(out=None))
    assert not (tmp_path / "run").exists()


# every top-level recipe; read in the test, so a broken one fails its own case rather than the collection
RECIPES = sorted((Path(__file__).parents[2] / "recipes").glob("*.yaml"))


@pytest.mark.parametrize("path", RECIPES, ids=[p.name for p in RECIPES])
def test_shipped_recipes_validate(path, tmp_path):
    # Checkpoints are produced by training later; point at a stand-in file so the rest is validated now.
    stand_in = tmp_path / "weights.pt"
    stand_in.write_bytes(b"")
    data = read_recipe(path)  # with its `extends:` base merged in
    if "task" not in data:  # not a `vmpc run` recipe: collection and training recipes have no task
        assert {"collect", "train"} & set(data), f"{path.name}: neither a run, a collection nor a training recipe"
        return
    has_predictor = "predictor" in data
    trained = "checkpoint" in data.get("predictor", {})  # a predictor with weights (not the simulator oracle)
    recipe = load_recipe(path, [f"predictor.checkpoint={stand_in}"] if trained else [])
    mpc, task = recipe.config("mpc"), recipe.config("task")
    assert isinstance(mpc, MpcConfig) and isinstance(task, TaskConfig)
    assert (mpc.horizon, mpc.steps, task.suite) == (15, 15, "push-seen")
    assert (mpc.policy == "plan") == has_predictor
    if trained:
        name = recipe.data["predictor"]["type"]
        assert Path(data["predictor"]["checkpoint"]).name == f"{name}-push64.pt"


def test_missing_checkpoint_is_a_one_line_recipe_error(tmp_path):
    text = (Path(__file__).parents[2] / "recipes" / "sna_expdist.yaml").read_text()
    path = tmp_path / "sna.yaml"
    path.write_text(text.replace("checkpoints/sna-push64.pt", "missing/sna-push64.pt"))
    with pytest.raises(RecipeError, match=r"sna\.yaml: predictor\.checkpoint: file not found: "
                                          r"missing/sna-push64\.pt") as info:
        load_recipe(path)
    assert "\n" not in str(info.value)


def test_validate_accepts_a_consistent_setup_without_simulating_and_refuses_a_changed_one():
    env, parts = FakeEnv(), components()
    task = env.tasks("push-seen")[1]
    assert validate(env, task, MpcConfig(), **parts) is None
    assert env.resets == 0 and env.actions == []
    parts["predictor"].image_size = 48  # the one thing changed: the predictor's image size
    with pytest.raises(ConfigError, match="env.image_size: is 64 but the predictor works on 48x48"):
        validate(env, task, MpcConfig(), **parts)


def test_timing_summary_has_the_median_step_beside_the_mean():
    """The first step also pays for set-up (and compiling): the median says what a step costs."""
    from vmpc.planning.episode import TIMING_KEYS, timing_summary

    steps = [{k: 1.0 for k in TIMING_KEYS} for _ in range(3)]
    steps[0]["predictor_s"] = 31.0
    summary = timing_summary(steps)
    assert summary["mean_per_step"]["predictor_s"] == pytest.approx(11.0)
    assert summary["median_per_step"]["predictor_s"] == pytest.approx(1.0)
    assert summary["total"]["predictor_s"] == pytest.approx(33.0)
    assert "threads" not in summary and timing_summary(steps, threads=[2, 1])["threads"] == [2, 1]


def test_before_plan_runs_before_every_plan_and_each_plan_records_its_threads():
    import torch

    env, parts, calls = FakeEnv(), components(), []
    task = env.tasks("push-seen")[1]
    episode = run_episode(env, task, MpcConfig(horizon=3, steps=4, execute_steps=1), seed=0, progress=False,
                          before_plan=lambda: calls.append(len(calls)), **parts)
    assert len(episode.plans) == 4 and calls == [0, 1, 2, 3]
    assert episode.threads == [torch.get_num_threads()] * 4


def test_candidates_are_predicted_without_images_and_the_chosen_plan_with_them():
    env, parts = FakeEnv(), {**components(), "predictor": AnalyticPredictor(can_skip_images=True)}
    task = env.tasks("push-seen")[1]
    episode = run_episode(env, task, MpcConfig(horizon=3, steps=2), seed=0, progress=False, **parts)
    calls = parts["predictor"].with_images
    assert calls == [False, False, True] * 2  # per step: 2 CEM iterations, then the chosen plan once more
    assert all(plan.images is not None and plan.images.shape == (3, SIZE, SIZE, 3) for plan in episode.plans)
    assert episode.metrics["final_distance_px"] < episode.metrics["initial_distance_px"]
    # without plan frames (a bench without media) the chosen plan, CEM's best candidate, keeps the maps and
    # cost it was scored with: not predicted again, and the episode is the same
    parts["predictor"] = AnalyticPredictor(can_skip_images=True)
    lean = run_episode(env, task, MpcConfig(horizon=3, steps=2), seed=0, progress=False, plan_frames=False,
                       **parts)
    assert parts["predictor"].with_images == [False] * 4
    assert all(plan.images is None for plan in lean.plans)
    for a, b in zip(episode.plans, lean.plans, strict=True):
        np.testing.assert_array_equal(a.actions, b.actions)
        np.testing.assert_array_equal(a.pixel_dists, b.pixel_dists)
        assert a.cost == b.cost
    assert lean.metrics == episode.metrics
    # a plan that was never scored (CEM's mean) is predicted once more, pixel maps only
    parts = {**components(), "predictor": AnalyticPredictor(can_skip_images=True),
             "optimizer": registry.create("optimizer", "cem", {"iterations": 2, "samples": 100, "select": "mean"})}
    mean = run_episode(env, task, MpcConfig(horizon=3, steps=2), seed=0, progress=False, plan_frames=False,
                       **parts)
    assert parts["predictor"].with_images == [False] * 6
    assert [call.actions.shape[0] for call in parts["predictor"].calls] == [100, 100, 1] * 2
    assert all(plan.pixel_dists is not None for plan in mean.plans)


# --- action projection, the exploitation gap, privileged predictors --------------------------------------


WALL_X_M = 0.05  # column 37


def walled_env():  # the cube's x stops at WALL_X_M, and the env can save its state
    return SavingFakeEnv(wall_x_m=WALL_X_M)


def wall_task():  # the goal lies beyond the wall, so unprojected plans would push into it
    return Task("wall", 7, np.array([[32.0, 30.0]]), np.array([[32.0, 50.0]]), ["cube"])


def test_planner_scores_and_executes_only_projected_actions():
    env, parts = walled_env(), components(samples=50)
    mpc = MpcConfig(horizon=4, steps=4, exploitation_gap=False)
    episode = run_episode(env, wall_task(), mpc, seed=0, progress=False, **parts)
    calls = parts["predictor"].calls
    per_plan = len(calls) // len(episode.plans)  # CEM iterations, then the chosen plan
    crossing = 0
    for i, (_, _, actions, _) in enumerate(calls):
        plan = episode.plans[i // per_plan]
        start = episode.states[episode.first_step + plan.step]
        seen = actions[:, 1:]  # after the one history action
        # every sequence the predictor saw is already feasible from where its plan started ...
        torch.testing.assert_close(env.feasible_actions(seen, start), seen, atol=1e-7, rtol=0)
        crossing += int((start[0] + seen[..., 0].cumsum(1) >= WALL_X_M - 1e-6).any())
    assert crossing > 0  # ... and some ran up against the wall, so the projection did something
    for k, plan in enumerate(episode.plans):  # what ran is what was predicted: step() had nothing to clip
        np.testing.assert_array_equal(plan.actions, calls[(k + 1) * per_plan - 1][2][0, 1:])
    np.testing.assert_allclose(episode.actions[episode.first_step:], np.stack([p.actions[0] for p in episode.plans]))

    # the same planner without the projection: the predictor is asked about pushes through the wall
    class Unprojected(SavingFakeEnv):
        def feasible_actions(self, actions, state):
            return actions

    parts = components(samples=50)
    run_episode(Unprojected(wall_x_m=WALL_X_M), wall_task(), mpc, seed=0, progress=False, **parts)
    start_x = (30.0 - 32.0) / PX_PER_M
    assert max(float((start_x + a[:, 1:, 0].cumsum(1)).max()) for _, _, a, _ in parts["predictor"].calls) \
        > WALL_X_M + 0.01


def test_exploitation_gap_is_zero_for_an_exact_model_and_large_for_a_wrong_one(tmp_path):
    from vmpc.planning.episode import save_episode
    from vmpc.reporting.report import build_run_report

    env = walled_env()
    task = env.tasks("push-seen")[0]
    exact = run_episode(env, task, MpcConfig(horizon=3, steps=3), seed=0, progress=False, simulator_frames=True,
                        **components())
    gap = exact.metrics["exploitation"]
    assert gap["plans"] == 3 and len(gap["per_plan"]) == 3
    assert gap["mean_final_pixel_gap_px"] < 0.2  # bilinear shifts of a one-hot map: its mean moves exactly
    for entry, plan in zip(gap["per_plan"], exact.plans, strict=True):
        # true pixels: the simulator's, for the same actions, from the same state
        assert entry["step"] == plan.step and entry["predicted_cost"] == plan.cost
        np.testing.assert_allclose(entry["true_executed_px"], exact.true_pixels[exact.first_step + plan.step + 1],
                                   atol=1e-9)
    # the roll-outs left no trace: the same episode without measuring the gap is identical
    plain = run_episode(walled_env(), task, MpcConfig(horizon=3, steps=3, exploitation_gap=False), seed=0,
                        progress=False, **components())
    assert "exploitation" not in plain.metrics
    np.testing.assert_array_equal(plain.frames, exact.frames)
    np.testing.assert_array_equal(plain.actions, exact.actions)

    wrong = components()
    wrong["predictor"].moves = torch.tensor([False, False])  # predicts that nothing ever moves
    episode = run_episode(walled_env(), task, MpcConfig(horizon=3, steps=3), seed=0, progress=False, **wrong)
    per_plan = episode.metrics["exploitation"]["per_plan"]
    np.testing.assert_allclose(per_plan[0]["predicted_final_px"], task.designated, atol=1e-5)  # never moves
    for entry in per_plan:
        moved = np.linalg.norm(np.subtract(entry["true_final_px"], entry["predicted_final_px"]))
        assert entry["final_pixel_gap_px"] == pytest.approx(moved)
    assert episode.metrics["exploitation"]["mean_final_pixel_gap_px"] > 2.0

    # the simulator's frames for each chosen plan: those the episode then really showed for what it executed
    for plan, entry in zip(exact.plans, gap["per_plan"], strict=True):
        assert plan.true_images.shape == (3, SIZE, SIZE, 3) and plan.true_images.dtype == np.uint8
        reached, executed = exact.first_step + plan.step + 1, entry["executed_step"]
        np.testing.assert_array_equal(plan.true_images[:executed], exact.frames[reached:reached + executed])
    assert not np.array_equal(exact.plans[0].true_images[-1], exact.frames[exact.first_step])  # the cube moved
    assert all(plan.true_images is None for plan in plain.plans + episode.plans)  # rendered only when asked

    save_episode(exact, tmp_path)
    with np.load(tmp_path / "episode.npz") as data:
        assert data["plan_true_pixels"].shape == (3, 3, 1, 2) and data["plan_true_costs"].shape == (3,)
        assert data["plan_true_images"].shape == (3, 3, SIZE, SIZE, 3)
    assert json.loads((tmp_path / "metrics.json").read_text())["exploitation"]["plans"] == 3
    page = build_run_report(tmp_path).read_text()
    assert "Exploitation gap" in page and (tmp_path / "exploitation.png").stat().st_size > 0
    assert "Bottom: what the simulator shows for the same actions" in page
    from PIL import Image
    strip = np.asarray(Image.open(tmp_path / "plans" / "plan-00.png"))
    plain_dir = tmp_path / "plain"
    save_episode(plain, plain_dir)
    build_run_report(plain_dir)
    plain_strip = np.asarray(Image.open(plain_dir / "plans" / "plan-00.png"))
    assert "Bottom: the designated-pixel distributions" in (plain_dir / "index.html").read_text()
    assert strip.shape[1] == plain_strip.shape[1] and strip.shape[0] > 1.4 * plain_strip.shape[0]  # a third row


def test_camera_tracking_puts_p0_back_on_the_object_a_wrong_model_lost():
    from vmpc.planning.pixel_maps import expected_positions

    task = FakeEnv().tasks("push-seen")[0]
    starts = {}
    for tracking in ("model", "appearance", "colour"):
        wrong = components()
        wrong["predictor"].moves = torch.tensor([False, False])  # predicts that the cube never moves
        mpc = MpcConfig(horizon=3, steps=4, pixel_tracking=tracking)
        episode = run_episode(FakeEnv(), task, mpc, seed=0, progress=False, **wrong)
        truth = [episode.true_pixels[episode.first_step + plan.step] for plan in episode.plans]
        starts[tracking] = [np.abs(expected_positions(torch.from_numpy(plan.p0)).numpy() - t).max()
                            for plan, t in zip(episode.plans, truth, strict=True)]
        tracked = episode.metrics.get("tracking")
        assert tracked == (None if tracking == "model" else {"method": tracking, "matched_fraction": 1.0})
    assert max(starts["model"]) > 3.0  # the cube moved away from the map the model kept still
    assert max(starts["appearance"]) < 0.5  # every plan started from where the cube was
    assert max(starts["colour"]) < 0.5


class EnvReadingPredictor(AnalyticPredictor):
    name = "env-reader"
    needs_env = True

    def attach(self, env, task):
        self.attached = (env, task)


def test_a_predictor_that_needs_the_simulator_is_refused_for_an_env_without_state():
    env, parts = FakeEnv(), {**components(), "predictor": EnvReadingPredictor()}
    with pytest.raises(ConfigError, match=r"^env\.type: env 'fake' cannot save and restore its simulator "
                                          r"state, which predictor 'env-reader' needs") as info:
        run_episode(env, env.tasks("push-seen")[0], MpcConfig(horizon=3, steps=2), progress=False, **parts)
    assert "\n" not in str(info.value) and env.resets == 0
    with pytest.raises(ConfigError, match=r"^mpc\.exploitation_gap: needs an env that can save"):
        run_episode(env, env.tasks("push-seen")[0], MpcConfig(horizon=3, steps=2, exploitation_gap=True),
                    progress=False, **components())
    assert env.resets == 0
    # with an env that can, the loop attaches it after reset
    sim = walled_env()
    run_episode(sim, sim.tasks("push-seen")[0], MpcConfig(horizon=3, steps=1), progress=False, **parts)
    assert parts["predictor"].attached == (sim, sim.tasks("push-seen")[0])


def test_sim_oracle_predicts_the_simulator_from_the_executed_history_on():
    """The oracle through the registry, in process, on the fake simulator: it skips the history actions (they
    already ran), so its maps sit exactly where the env then puts the pixels, at every replanning."""
    env = walled_env()
    oracle = registry.create("predictor", "sim-oracle", {"workers": 0, "sigma_px": 0.0})
    assert oracle.needs_env and registry.registry().get("predictor", "sim-oracle").dist == "vmpc"
    assert "privileged" in registry.registry().get("predictor", "sim-oracle").description
    task = env.tasks("push-seen")[1]
    episode = run_episode(env, task, MpcConfig(horizon=3, steps=4), seed=0, progress=False,
                          **{**components(), "predictor": oracle})
    assert episode.metrics["exploitation"]["mean_final_pixel_gap_px"] < 1e-4
    assert episode.metrics["final_distance_px"] < episode.metrics["initial_distance_px"] - 10
    for plan in episode.plans:
        assert plan.pixel_dists.shape == (3, 2, SIZE, SIZE)
        np.testing.assert_allclose(plan.pixel_dists.sum(axis=(-2, -1)), 1.0, atol=1e-5)
        assert plan.images.shape == (3, SIZE, SIZE, 3)  # the chosen plan's frames are real renders
        np.testing.assert_allclose(plan.true_pixels[0], episode.true_pixels[episode.first_step + plan.step + 1],
                                   atol=1e-9)
    # and the carry-over P_0 it started each plan from is the previous plan's map of the frame reached
    for prev, plan in zip(episode.plans, episode.plans[1:], strict=False):
        np.testing.assert_array_equal(plan.p0, prev.pixel_dists[0])


def test_sim_oracle_rollouts_setting_is_checked_against_the_env():
    from vmpc.errors import ConfigError

    env = walled_env()  # SavingFakeEnv: rollout() only, no batched roll-outs of its own
    env.reset(seed=0, task=wall_task())
    batched = registry.create("predictor", "sim-oracle", {"workers": 0, "rollouts": "batched"})
    with pytest.raises(ConfigError) as caught:  # the planner's validation, before anything runs
        validate(env, wall_task(), MpcConfig(horizon=3, steps=3), **{**components(), "predictor": batched})
    assert caught.value.key == "predictor.rollouts" and "Env.rollouts" in str(caught.value)
    with pytest.raises(ConfigError, match="Env.rollouts"):
        batched.attach(env, wall_task())
    for how in ("auto", "each"):  # the interface's rollout per candidate, as `each` asks
        registry.create("predictor", "sim-oracle", {"workers": 0, "rollouts": how}).attach(env, wall_task())
    with pytest.raises(ConfigError, match="'auto', 'batched' or 'each'"):
        registry.create("predictor", "sim-oracle", {"rollouts": "sometimes"})


def test_point_maps_sum_to_one_with_their_mean_at_the_pixel():
    from vmpc.planning.pixel_maps import expected_positions, point_maps

    pixels = torch.tensor([[10.3, 20.75], [0.0, 63.0], [31.5, 31.5]])
    for sigma in (0.0, 1.0):
        maps = point_maps(pixels, (SIZE, SIZE), sigma)
        assert maps.shape == (3, SIZE, SIZE)
        torch.testing.assert_close(maps.sum(dim=(-2, -1)), torch.ones(3))
        torch.testing.assert_close(expected_positions(maps)[0], pixels[0], atol=1e-4, rtol=0)
    bilinear = point_maps(pixels, (SIZE, SIZE), 0.0)
    assert int((bilinear[0] > 0).sum()) == 4 and float(bilinear[1, 0, 63]) == 1.0
    torch.testing.assert_close(expected_positions(bilinear), pixels, atol=1e-5, rtol=0)


# ------------------------------------------------------------------------------------- designated pixels

class _MaskedEnv(FakeEnv):
    """Object masks and pixels as an env reports them after a reset (the optional Env capability)."""

    def __init__(self, masks, pixels=None):
        super().__init__()
        self.masks, self.pixels = masks, pixels or {}

    def object_mask(self):
        return self.masks

    def object_pixels(self):
        return self.pixels


def test_a_designated_pixel_must_show_its_object():
    from vmpc.errors import ConfigError
    from vmpc.interfaces import Env, Task
    from vmpc.planning.validation import check_designated

    mask = np.zeros((8, 8), bool)
    mask[2:4, 5:7] = True
    env = _MaskedEnv({"cube": mask}, {"cube": np.array([2.5, 5.5, 1.0])})
    on = Task("t", 0, np.array([[3.2, 5.6]]), np.array([[6.0, 1.0]]), ["cube"])
    check_designated(env, on)  # rounds to (3, 6): on the cube
    off = on._replace(designated=np.array([[5.0, 5.0]]))
    with pytest.raises(ConfigError, match=r"^task.designated: pixel 0 \(5, 5\) is not on 'cube' in the first "
                                          r"image; its top centre is at \(2, 6\) \(see it with `vmpc scene"):
        check_designated(env, off)
    outside = on._replace(designated=np.array([[9.0, 2.0]]))
    env.pixels["cube"] = np.array([2.5, 5.5, 0.0])
    with pytest.raises(ConfigError, match="pixel 0 .9, 2. is not on 'cube' in the first image; it is hidden"):
        check_designated(env, outside)
    check_designated(Env(), off)  # an env without object masks is not checked


# --- a designated patch -------------------------------------------------------------------------------------


def test_patch_pixels_keeps_each_designated_pixel_first_and_moves_its_goal_with_it():
    from vmpc.planning.loop import patch_pixels

    starts, goals, own = patch_pixels([[10, 10], [0, 63]], [[20, 30], [0, 63]], [[2, 0], [0, -2]], (64, 64))
    np.testing.assert_array_equal(starts, [[10, 10], [12, 10], [10, 8], [0, 63], [2, 63], [0, 61]])
    np.testing.assert_array_equal(goals, [[20, 30], [22, 30], [20, 28], [0, 63], [2, 63], [0, 61]])
    np.testing.assert_array_equal(own, [0, 3])
    starts, goals, _ = patch_pixels([[63, 1]], [[5, 5]], [[2, -2]], (64, 64))  # clamped into the image
    np.testing.assert_array_equal(starts, [[63, 1], [63, 0]])
    np.testing.assert_array_equal(goals, [[5, 5], [7, 3]])
    assert patch_pixels([[4, 5]], [[6, 7]], [], (64, 64))[0].shape == (1, 2)


def test_a_designated_patch_is_planned_with_and_the_record_keeps_the_designated_pixel():
    env = walled_env()
    task = env.tasks("push-seen")[0]
    patch = [[1.0, 0.0], [0.0, -2.0]]
    parts = components()
    parts["predictor"].moves = torch.tensor([True, True, True])  # the patch sits on the cube too
    mpc = MpcConfig(horizon=3, steps=6, designated_patch=patch, pixel_tracking="appearance")
    episode = run_episode(env, task, mpc, seed=0, progress=False, **parts)
    # the predictor moved all three maps, starting from one-hot maps at the patch's pixels
    first_p0 = parts["predictor"].calls[0][3]  # (P*K, H, W)
    np.testing.assert_array_equal(first_p0.numpy(), one_hot_pixels(task.designated[0] + np.array(
        [[0.0, 0.0], *patch]), (SIZE, SIZE)))
    for plan in episode.plans:  # ... and the record holds the designated pixel's own maps, cost and gap
        assert plan.p0.shape == (1, SIZE, SIZE) and plan.pixel_dists.shape == (3, 1, SIZE, SIZE)
        own = torch.from_numpy(plan.pixel_dists)[None]
        assert plan.cost == pytest.approx(float(parts["cost"](own, torch.tensor(task.goals).float())[0]))
        assert plan.tracked.shape == (1,)
    np.testing.assert_array_equal(episode.plans[0].p0, one_hot_pixels(task.designated, (SIZE, SIZE)))
    # the wall at column 37 leaves the cube 7 px short of its goal at best (from 24 px)
    assert episode.metrics["final_distance_px"] < 7.5 and episode.metrics["initial_distance_px"] == 24.0
    assert len(episode.metrics["exploitation"]["per_plan"][0]["true_final_px"]) == 1


def test_a_patch_offset_must_be_a_pixel_pair():
    with pytest.raises(pydantic.ValidationError):
        MpcConfig(designated_patch=[[1.0, 2.0, 3.0]])


def nan_checkpoint_predictor(tmp_path):
    """A small SNA whose weights are all NaN, built from its checkpoint as a recipe's `checkpoint:` builds it."""
    from vmpc import checkpoint

    model = registry.create("predictor", "sna", {"widths": [4, 8, 4], "image_size": SIZE, "lstm_stride": 2,
                                                 "head_stride": 1, "dna_kernel": 3, "autocast": "none",
                                                 "compile": False})
    with torch.no_grad():
        for parameter in model.parameters():
            parameter.fill_(float("nan"))
    path = checkpoint.save(model, tmp_path / "nan.pt", {})
    return path, registry.create("predictor", "sna", {"checkpoint": str(path), "compile": False})


def test_a_checkpoint_predicting_nan_stops_with_one_line_and_the_run_folder_shows_what_ran(tmp_path):  # F6
    from vmpc.errors import PredictionError

    path, predictor = nan_checkpoint_predictor(tmp_path)
    parts = {**components(samples=12), "predictor": predictor}
    recipe = FakeRecipe(tmp_path, dict(parts, env=FakeEnv(), mpc=MpcConfig(horizon=2, steps=3),
                                       task=TaskConfig(suite="push-seen", index=1)),
                        data={"predictor": {"type": "sna", "checkpoint": str(path)}})
    with pytest.raises(PredictionError) as err:
        main_run(recipe, SimpleNamespace(out="out"))
    run = tmp_path / "out"
    message = str(err.value)
    assert message.startswith(f"{path}: predictor.checkpoint predicts NaN or inf pixel maps")
    assert "the plan of step 0 " in message and message.endswith(f"(report of what ran: {run / 'index.html'})")
    assert "\n" not in message
    metrics = json.loads((run / "metrics.json").read_text())
    assert metrics["steps"] == 0 and metrics["improvement_px"] == 0 and metrics["error"] in message
    for name in ("episode.gif", "distance.png", "plans/plan-00.png"):
        assert (run / name).stat().st_size > 0, name
    assert "Stopped: " + str(path) in (run / "index.html").read_text()
    with np.load(run / "episode.npz") as episode:  # the unusable plan is kept, nothing of it executed
        assert np.isnan(episode["plan_pixel_dists"]).all() and episode["actions"].shape == (1, 3)


def test_a_nan_pixel_map_is_drawn_as_no_map():
    from vmpc.reporting.drawing import overlay_pixel_dists

    frame = np.full((4, 4, 3), 100, np.uint8)
    empty, nan = np.zeros((1, 4, 4), np.float32), np.full((1, 4, 4), np.nan, np.float32)
    peaked = empty.copy()
    peaked[0, 1, 2] = 1.0
    drawn = overlay_pixel_dists(frame, np.concatenate([peaked, nan]), 4)  # neither paint nor ring of map 1
    np.testing.assert_array_equal(drawn, overlay_pixel_dists(frame, peaked, 4))
    assert not np.array_equal(drawn, overlay_pixel_dists(frame, nan, 4))  # the finite map is drawn


def test_env_rollouts_default_is_rollout_per_sequence_from_the_same_state():
    env = walled_env()
    env.reset(seed=0, task=wall_task())
    before = env.save_state()
    plans = np.array([[[0.02, 0.0, 0.0]] * 3, [[-0.02, 0.01, 0.0]] * 3, [[0.0, 0.0, 0.0]] * 3])
    batch = env.rollouts(plans)  # the interface's default: SavingFakeEnv has rollout() only
    assert set(batch) == set(env.objects)
    for name, positions in batch.items():
        assert positions.shape == (3, 4, 3)
        for b, plan in enumerate(plans):
            np.testing.assert_array_equal(positions[b], env.rollout(plan)[name])
    assert not np.array_equal(batch["cube"][0, -1], batch["cube"][1, -1])  # the sequences differ in effect
    np.testing.assert_array_equal(env.save_state()["ee"], before["ee"])  # the env is left as it was


class CandidatesNaNPredictor(AnalyticPredictor):
    """Predicts every batch of candidates as NaN, the chosen plan alone (one sequence) as the physics."""

    def forward(self, images, states, actions, pixel_dists=None, **kwargs):
        prediction = super().forward(images, states, actions, pixel_dists, **kwargs)
        if actions.shape[0] > 1:
            prediction = prediction._replace(pixel_dists=torch.full_like(prediction.pixel_dists, float("nan")))
        return prediction


def test_a_plan_none_of_whose_candidates_got_a_finite_cost_is_warned_of():
    env = FakeEnv()
    parts = {**components(samples=12), "predictor": CandidatesNaNPredictor()}
    with pytest.warns(UserWarning, match=r"^predictor 'analytic': no candidate of the plan of step \d+ got a finite "
                                         r"cost .* the plan executed is arbitrary$"):
        episode = run_episode(env, env.tasks("push-seen")[1], MpcConfig(horizon=3, steps=2), seed=0,
                              progress=False, **parts)
    assert [plan.scored for plan in episode.plans] == [False, False]
    episode = run_episode(env, env.tasks("push-seen")[1], MpcConfig(horizon=3, steps=2), seed=0, progress=False,
                          **components(samples=12))
    assert [plan.scored for plan in episode.plans] == [True, True]
