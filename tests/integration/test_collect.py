"""`vmpc collect` and `vmpc data check` on the real sawyer-push env: a few short episodes each."""

from __future__ import annotations

import shutil
import signal
import subprocess
import sys
import time

import h5py
import numpy as np
import pytest
from conftest import ROOT, run_vmpc

from vmpc import registry
from vmpc.data import check as data_check
from vmpc.data import shards as data
from vmpc.data.collect import CollectConfig, EpisodeRunner, env_identity

pytestmark = pytest.mark.integration

RECIPE = "recipes/collect_push.yaml"
BASE_SEED = 1_000_000  # the recipe's
SEEN = {"cube", "block", "cylinder", "small-cube"}


def collect_args(out, episodes, steps, per_shard):
    return ["collect", RECIPE, "--episodes", episodes, "--workers", 2, "--out", out,
            "--set", f"collect.steps={steps}", "--set", f"collect.episodes_per_shard={per_shard}"]


def expected_seeds(ds, episodes):
    """Every requested seed except those the manifest records as dropped (unstable)."""
    dropped = {int(seed) for seed in ds.manifest["dropped"]["seeds"]}
    assert len(dropped) <= episodes // 4, ds.manifest["dropped"]
    return sorted(set(range(BASE_SEED, BASE_SEED + episodes)) - dropped)


@pytest.fixture(scope="module")
def small_dataset(tmp_path_factory):
    out = tmp_path_factory.mktemp("collect") / "push"
    done = run_vmpc(*collect_args(out, 4, 6, 2))
    assert done.returncode == 0, done.stderr[-2000:]
    return out, done


def test_two_workers_write_verified_deterministic_episodes(small_dataset):
    out, done = small_dataset
    ds = data.open_dataset(out)
    assert ds.seeds == expected_seeds(ds, 4) and len(ds) >= 3
    assert ds.image_size == 64 and ds.manifest["env"]["type"] == "sawyer-push"
    assert f"{len(ds)} episodes in" in done.stdout
    for index in range(len(ds)):
        ep = ds.read_episode(index)
        assert ep["image"].shape == (6, 64, 64, 3) and ep["image"].dtype == np.uint8
        assert ep["state"].shape == (6, 3) and ep["actions"].shape == (6, 3)
        assert 1 <= len(ep["objects"]) <= 3 and set(ep["objects"]) <= SEEN
        assert np.abs(ep["actions"][:, :2]).max() <= 0.035 + 1e-6
        assert set(ep["pixels"]) == set(ep["objects"])  # the pixel labels of the tracking loss
        for label in ep["pixels"].values():
            assert label.shape == (6, 3) and set(np.unique(label[:, 2])) <= {0.0, 1.0}
            assert np.all((-1 < label[:, :2]) & (label[:, :2] < 64))  # objects on the picture
        assert set(np.unique(ep["actions"][:, 2])) <= {0, 1, 2, 3}
    # the seed alone fixes an episode: rerunning one here, in this process, gives identical arrays
    recipe_env = {"type": "sawyer-push", "object_set": "seen", "num_objects": [1, 3], "image_size": 64}
    env_cls, env_config, _ = env_identity(recipe_env)
    runner = EpisodeRunner(env_cls, env_config, CollectConfig(steps=6))
    try:
        again = runner.run(ds.seeds[0])
    finally:
        runner.close()
    first = ds.read_episode(0)
    for key in ("image", "state", "actions"):
        np.testing.assert_array_equal(again[key], first[key])


def test_data_check_passes_then_refuses_a_corrupted_shard_with_exit_2(small_dataset, tmp_path):
    out, _ = small_dataset
    ok = run_vmpc("data", "check", out)
    assert ok.returncode == 0, ok.stderr[-2000:]
    assert "episodes" in ok.stdout and "64x64 px" in ok.stdout
    broken = tmp_path / "broken"
    shutil.copytree(out, broken)
    shard = broken / "shard-00000.h5"
    with h5py.File(shard) as f:
        key = next(iter(f["data"]))
        offset = f["data"][key]["obs/image"].id.get_chunk_info(0).byte_offset
    raw = bytearray(shard.read_bytes())
    raw[offset + 100] ^= 0xFF
    shard.write_bytes(bytes(raw))
    bad = run_vmpc("data", "check", broken)
    assert bad.returncode == 2
    lines = bad.stderr.strip().splitlines()
    assert len(lines) == 1 and str(shard) in lines[0] and "corrupt shard" in lines[0], bad.stderr


def test_folder_of_another_env_config_is_refused_with_the_key(small_dataset):
    out, _ = small_dataset
    before = sorted((p.name, p.stat().st_mtime_ns) for p in out.iterdir())
    refused = run_vmpc(*collect_args(out, 4, 6, 2), "--set", "env.image_size=48")
    assert refused.returncode == 2
    assert "env.image_size is 64 there, 48 here" in refused.stderr, refused.stderr
    assert sorted((p.name, p.stat().st_mtime_ns) for p in out.iterdir()) == before


def test_sigkill_mid_collection_then_the_same_command_finishes_exactly(tmp_path):
    out, episodes = tmp_path / "killed", 10
    args = [str(a) for a in collect_args(out, episodes, 5, 1)]
    proc = subprocess.Popen([sys.executable, "-m", "vmpc.cli.main", *args], cwd=ROOT, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 300
    while not (out / "shard-00001.h5").exists():
        assert proc.poll() is None and time.monotonic() < deadline
        time.sleep(0.02)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    partial = data.open_dataset(out)
    assert len(partial) < episodes  # killed while episodes were still in flight
    rerun = run_vmpc(*args)
    assert rerun.returncode == 0, rerun.stderr[-2000:]
    ds = data.open_dataset(out)
    assert ds.seeds == expected_seeds(ds, episodes)  # sorted and each seed once
    assert len(ds.seeds) == len(set(ds.seeds))
    assert set(partial.seeds) <= set(ds.seeds)
    assert data_check.check_dataset(out)["episodes"] == len(ds)  # every shard verifies and decodes
    assert not list(out.glob("*.tmp"))


def test_ray_executor_writes_the_same_episodes(small_dataset, tmp_path):
    """`collect.executor: ray` (a local Ray instance started by the command): the same seeds give the same
    arrays as the process-pool collection."""
    out, _ = small_dataset
    ray_out = tmp_path / "ray"
    done = run_vmpc(*collect_args(ray_out, 2, 6, 2), "--set", "collect.executor=ray")
    assert done.returncode == 0, done.stderr[-2000:]
    pool, by_ray = data.open_dataset(out), data.open_dataset(ray_out)
    assert by_ray.seeds and set(by_ray.seeds) <= set(pool.seeds)
    for index, seed in enumerate(by_ray.seeds):
        first, again = pool.read_episode(pool.seeds.index(seed)), by_ray.read_episode(index)
        for key in ("image", "state", "actions"):
            np.testing.assert_array_equal(again[key], first[key])


FAST_PLANNER = ("optimizer.samples=8", "optimizer.elites=2", "optimizer.iterations=1")


def practice_recipe(tmp_path, planner="recipes/sna_expdist.yaml", overrides=FAST_PLANNER):
    path = tmp_path / "practice.yaml"
    path.write_text("vmpc: 1\nseed: 0\n"
                    "env: {type: sawyer-push, object_set: seen, num_objects: [1, 3], image_size: 64}\n"
                    f"collect: {{episodes: 2, steps: 5, workers: 1, out: {tmp_path / 'practice'}, "
                    f"episodes_per_shard: 1, base_seed: 3000000, planner: {ROOT / planner}, "
                    f"planner_overrides: [{', '.join(overrides)}]}}\n")
    return path


def test_a_planner_collects_its_own_pushes_on_practice_tasks_and_resumes(tmp_path):
    recipe = practice_recipe(tmp_path)
    done = run_vmpc("collect", recipe)
    assert done.returncode == 0, done.stderr[-2000:]
    ds = data.open_dataset(tmp_path / "practice")
    assert ds.seeds == [3_000_000, 3_000_001]
    planner = ds.manifest["collect"]["planner"]
    assert planner["optimizer"]["samples"] == 8 and planner["predictor"]["type"] == "sna"
    assert len(planner["checkpoint_sha256"]) == 64
    for index in range(2):
        ep = ds.read_episode(index)
        assert ep["image"].shape == (5, 64, 64, 3) and ep["actions"].shape == (5, 3)
        (name,) = ep["objects"]  # a practice task pushes one seen object
        assert name in SEEN and set(ep["pixels"]) == {name}
        assert ep["pixels"][name].shape == (5, 3) and ep["pixels"][name][0, 2] == 1.0  # visible at the start
        assert np.all(ep["actions"][0] == 0) and np.all(ep["actions"][-1] == 0)  # context step; unused last
        assert np.abs(ep["actions"][1:4, :2]).max() <= 0.035 + 1e-6  # the planned (feasible) moves
        assert np.any(ep["actions"][1:4, :2] != 0)
    assert run_vmpc("data", "check", tmp_path / "practice").returncode == 0
    again = run_vmpc("collect", recipe)  # finished: nothing to do
    assert again.returncode == 0 and "0 collected" in again.stdout and "2 already done" in again.stdout
    other = run_vmpc("collect", recipe, "--set", "collect.planner_overrides=[optimizer.samples=9, optimizer.elites=2]")
    assert other.returncode == 2 and "collect.planner" in other.stderr, other.stderr
    assert "practice" not in ds.manifest["collect"]  # the env's default kind: the identity folders had before
    far = run_vmpc("collect", recipe, "--set", "collect.practice=push-far")  # another kind: another folder
    assert far.returncode == 2 and "collect.practice" in far.stderr, far.stderr


def test_a_planner_collects_far_practice_pushes_where_told(tmp_path):
    from vmpc_envs.tasks import FAR_GOAL_PX

    recipe = practice_recipe(tmp_path)
    done = run_vmpc("collect", recipe, "--set", "collect.practice=push-far", "--set", "collect.episodes=1",
                    "--set", "collect.steps=3")
    assert done.returncode == 0, done.stderr[-2000:]
    ds = data.open_dataset(tmp_path / "practice")
    assert ds.manifest["collect"]["practice"] == "push-far"
    env = registry.create("env", "sawyer-push", {"object_set": "seen"})
    try:
        task = env.practice_task(3_000_000, "push-far")
    finally:
        env.close()
    ep = ds.read_episode(0)
    (name,) = ep["objects"]
    assert [name] == task.objects
    np.testing.assert_allclose(ep["pixels"][name][0, :2], task.designated[0], atol=1.0)  # its layout
    assert FAR_GOAL_PX[0] <= np.linalg.norm(task.goals[0] - task.designated[0]) <= FAR_GOAL_PX[1]


def test_a_planner_that_does_not_plan_or_has_no_step_to_plan_is_refused_before_anything_runs(tmp_path):
    recipe = practice_recipe(tmp_path, planner="recipes/random.yaml", overrides=())
    refused = run_vmpc("collect", recipe)
    assert refused.returncode == 2 and len(refused.stderr.strip().splitlines()) == 1
    assert "collect.planner: " in refused.stderr and "does not plan" in refused.stderr, refused.stderr
    assert not (tmp_path / "practice").exists()
    too_short = run_vmpc("collect", practice_recipe(tmp_path), "--set", "collect.steps=2")
    assert too_short.returncode == 2 and len(too_short.stderr.strip().splitlines()) == 1
    assert "practice.yaml: collect.steps: 2 frames leave no planned step" in too_short.stderr, too_short.stderr
    assert not (tmp_path / "practice").exists()
    unplanned = run_vmpc("collect", practice_recipe(tmp_path), "--set", "collect.planner=null", "--set",
                         "collect.practice=push-far")
    assert unplanned.returncode == 2 and len(unplanned.stderr.strip().splitlines()) == 1
    assert "practice.yaml: collect.practice: only with collect.planner" in unplanned.stderr, unplanned.stderr
    unknown = run_vmpc("collect", practice_recipe(tmp_path), "--set", "collect.practice=push-sideways")
    assert unknown.returncode == 2 and len(unknown.stderr.strip().splitlines()) == 1
    assert ("practice.yaml: collect.practice: env 'sawyer-push' draws no 'push-sideways' practice tasks; its "
            "kinds: push, push-far") in unknown.stderr, unknown.stderr
    assert not (tmp_path / "practice").exists()
