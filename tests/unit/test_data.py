"""Dataset writer/reader and resumable collection, against a small fake env (no simulator)."""

from __future__ import annotations

import json
import multiprocessing
import os
import pickle
import signal
import subprocess
import sys
import time
from pathlib import Path
from types import SimpleNamespace

import h5py
import numpy as np
import pytest
from fakes import FakeEnv
from pydantic import Field
from vmpc_envs.random_policy import PolicyConfig, PushPolicy

from vmpc import registry
from vmpc.cli.collect import main_collect, main_data_check
from vmpc.data import check as data_check
from vmpc.data import shards as data
from vmpc.data.collect import CollectConfig, collect, random_policy_config
from vmpc.errors import ConfigError, DataError, RecipeError, WorkerLost
from vmpc.interfaces import ComponentConfig
from vmpc.recipe import load_recipe


class FakePushEnv(FakeEnv):
    """The shared fake env as a flat 0.4 m square table filling the picture, built from a Config like a real
    env: objects start at random places and slide with the end-effector when it touches them on the table
    (lift 0)."""

    name = "fake-push"
    workspace_xy = ((-0.2, 0.2), (-0.2, 0.2))
    max_step_m = 0.05
    touch_m = 0.04
    catalogue = {"cube": {"size_m": 0.04}}

    class Config(ComponentConfig):
        image_size: int = 16
        objects: list[str] = ["cube"]
        unstable_seeds: list[int] = Field(default_factory=list, description="seeds that blow up at step 2")
        step_delay_s: float = 0.0
        crash_seed: int | None = Field(None, description="a worker process dies on this seed, once: when "
                                                         "crash_marker does not exist yet (it then makes it)")
        crash_marker: str | None = None

    def __init__(self, config):
        super().__init__(tasks=[], image_size=config.image_size, carried=(), still={}, lift_values=4)
        self.config = config
        self.px_per_m = config.image_size / 0.4

    def reset(self, seed=None, task=None):
        marker = self.config.crash_marker
        if seed == self.config.crash_seed and not os.path.exists(marker):
            Path(marker).touch()
            os._exit(1)  # as a worker killed by the kernel would: no exception, no cleanup
        rng = np.random.default_rng(seed)
        self.seed, self.t, self.lifted = seed, 0, 0
        self.ee = np.array([*rng.uniform(-0.15, 0.15, 2), 0.1])
        self.objects = {name: np.array([*rng.uniform(-0.15, 0.15, 2), 0.02]) for name in self.config.objects}
        return self.observe()

    def step(self, action):
        time.sleep(self.config.step_delay_s)
        self.lifted = max(self.lifted - 1, int(action[2]))
        self.t += 1
        return super().step(action)

    def push_objects(self, move):
        for pos in self.objects.values():
            if not self.lifted and np.linalg.norm(pos[:2] - self.ee[:2]) < self.touch_m:
                pos[:2] += move

    random_policy_config = PolicyConfig  # sawyer-push's random pusher needs only workspace_xy, max_step_m, lifts

    def random_policy(self, config, seed):
        return PushPolicy(config, self, seed)

    def config_fingerprint(self):  # like sawyer-push: what beyond the Config shapes the data
        return {"catalogue": self.catalogue}

    def unstable(self):
        if self.seed in self.config.unstable_seeds and self.t >= 2:
            return f"object left the table (step {self.t})"
        return None


def register_fake_env():
    reg = registry.registry()
    reg.entries[("env", "fake-push")] = registry.Entry("env", "fake-push", FakePushEnv, "test", "tests", "0")


@pytest.fixture(autouse=True)
def fake_env(monkeypatch):
    reg = registry.registry()
    monkeypatch.setitem(reg.entries, ("env", "fake-push"),
                        registry.Entry("env", "fake-push", FakePushEnv, "test", "tests", "0"))


ENV = {"type": "fake-push", "image_size": 16}


def config(out, **kw) -> CollectConfig:
    return CollectConfig(**{"episodes": 6, "steps": 5, "workers": 1, "out": str(out), "episodes_per_shard": 2,
                            "base_seed": 10, **kw})


def run_fake_collection(out, episodes, step_delay_s, workers=2):
    """Entry point of the subprocess that the kill test kills."""
    register_fake_env()
    env = {**ENV, "step_delay_s": step_delay_s}
    return collect(env, config(out, episodes=episodes, workers=workers), progress=False)


def synthetic_episode(seed, steps=5, size=16):
    rng = np.random.default_rng(seed)
    return {"seed": seed,
            "image": rng.integers(0, 256, (steps, size, size, 3), dtype=np.uint8),
            "state": rng.normal(size=(steps, 3)).astype(np.float32),
            "actions": rng.normal(size=(steps, 3)).astype(np.float32),
            "objects": {"cube": rng.normal(size=(steps, 3)).astype(np.float32),
                        "ball": rng.normal(size=(steps, 3)).astype(np.float32)}}


def write_dataset(folder, seed_groups, identity=None):
    """A dataset made of synthetic episodes, one shard per group of seeds, through the collector's folder."""
    from vmpc.data.folder import DatasetFolder

    target = DatasetFolder(folder, identity or {"env": {"type": "synthetic"}, "collect": {}})
    target.open()
    for seeds in seed_groups:
        target.add_shard([synthetic_episode(s) for s in seeds], "gzip")
    target.close()
    return target


def flip_image_byte(path, key):
    """Corrupt one byte inside the stored (compressed) image chunk of one episode."""
    with h5py.File(path, "r") as f:
        offset = f["data"][key]["obs/image"].id.get_chunk_info(0).byte_offset
    with open(path, "r+b") as f:
        f.seek(offset + 40)
        byte = f.read(1)
        f.seek(offset + 40)
        f.write(bytes([byte[0] ^ 0xFF]))


def descendants(pid) -> list[int]:
    """Every live descendant of a process (Linux /proc)."""
    children: dict[int, list[int]] = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        children.setdefault(int(fields[1]), []).append(int(stat.parent.name))
    found, todo = [], [pid]
    while todo:
        kids = children.get(todo.pop(), [])
        found += kids
        todo += kids
    return found


def snapshot(folder):
    return {p.name: (p.stat().st_mtime_ns, p.read_bytes()) for p in sorted(Path(folder).iterdir())}


# ------------------------------------------------------------------------------------------- format


def test_round_trip_returns_the_written_arrays(tmp_path):
    write_dataset(tmp_path, [[3, 1], [2]])
    ds = data.open_dataset(tmp_path)
    assert len(ds) == 3 and ds.image_size == 16
    assert [key for _, key in ds.episodes] == ["demo_1", "demo_2", "demo_3"]  # ordered by seed
    assert ds.manifest["episodes"] == 3 and sorted(ds.manifest["shards"]) == ["shard-00000.h5", "shard-00001.h5"]
    for index, seed in enumerate([1, 2, 3]):
        got, want = ds.read_episode(index), synthetic_episode(seed)
        assert got["seed"] == seed
        assert got["image"].dtype == np.uint8 and got["image"].shape == (5, 16, 16, 3)
        assert got["state"].dtype == np.float32 and got["actions"].dtype == np.float32
        np.testing.assert_array_equal(got["image"], want["image"])
        np.testing.assert_array_equal(got["actions"], want["actions"])
        assert sorted(got["objects"]) == ["ball", "cube"]
        np.testing.assert_array_equal(got["objects"]["ball"], want["objects"]["ball"])
    with h5py.File(tmp_path / "shard-00000.h5") as f:  # the robomimic-style layout, seed as attribute
        image = f["data/demo_3/obs/image"]
        assert f["data/demo_3"].attrs["seed"] == 3 and image.compression == "gzip" and image.fletcher32
        assert f["data/demo_3/objects/cube"].shape == (5, 3)


@pytest.mark.parametrize("compression", ["gzip", "lzf", "none"])
def test_every_compression_round_trips(tmp_path, compression):
    entry = data.write_shard(tmp_path / "shard-00000.h5", [synthetic_episode(7)], {"x": 1}, compression)
    assert entry["seeds"] == [7] and entry["frames"] == 5
    assert entry["sha256"] == data.sha256_file(tmp_path / "shard-00000.h5")
    info = data.inspect_shard(tmp_path / "shard-00000.h5")
    assert info["seeds"] == [7] and info["identity"] == {"x": 1} and info["image_size"] == 16


def test_failed_write_leaves_neither_shard_nor_temp(tmp_path, monkeypatch):
    calls = []

    def failing_replace(src, dst):
        calls.append((Path(src).name, Path(dst).name))
        raise OSError("disk full")

    monkeypatch.setattr(data.os, "replace", failing_replace)
    with pytest.raises(OSError, match="disk full"):
        data.write_shard(tmp_path / "shard-00000.h5", [synthetic_episode(1)], {})
    assert calls == [(f"shard-00000.h5.{os.getpid()}.tmp", "shard-00000.h5")]  # written under a temp name
    assert list(tmp_path.iterdir()) == []


def test_missing_or_corrupt_data_raise_one_line_errors_naming_the_file(tmp_path):
    with pytest.raises(DataError, match="no such dataset folder"):
        data.open_dataset(tmp_path / "nope")
    with pytest.raises(DataError, match=f"{tmp_path / 'manifest.json'}: missing manifest"):
        data.open_dataset(tmp_path)
    write_dataset(tmp_path, [[1, 2], [3]])
    shard = tmp_path / "shard-00000.h5"
    flip_image_byte(shard, "demo_2")
    with pytest.raises(DataError) as err:
        data.open_dataset(tmp_path)
    assert str(err.value) == f"{shard}: corrupt shard (sha256 differs from manifest.json)"
    # without the sha check the per-chunk checksum still refuses the damaged episode, but not the others
    ds = data.open_dataset(tmp_path, verify=False)
    assert ds.read_episode(0)["seed"] == 1
    with pytest.raises(DataError, match=rf"^{shard}: cannot read demo_2 \(.*\)$"):
        ds.read_episode(1)
    with pytest.raises(DataError, match=f"^{shard}: corrupt shard"):
        data.inspect_shard(shard)
    other = tmp_path / "shard-00001.h5"
    other.write_bytes(other.read_bytes()[:-100])
    with pytest.raises(DataError, match=f"^{other}: shard listed in the manifest is missing or truncated$"):
        data.open_dataset(tmp_path, verify=False)


def test_check_dataset_statistics_and_cli_exit_path(tmp_path, capsys):
    write_dataset(tmp_path, [[1, 2], [3]])
    stats = data_check.check_dataset(tmp_path)
    actions = np.concatenate([synthetic_episode(s)["actions"] for s in (1, 2, 3)])
    assert (stats["episodes"], stats["shards"], stats["frames"], stats["image_size"]) == (3, 2, 15, 16)
    np.testing.assert_allclose(stats["action_mean"], actions.mean(0), atol=1e-5)
    np.testing.assert_allclose(stats["action_std"], actions.std(0), atol=1e-5)
    assert stats["bytes_on_disk"] == sum(p.stat().st_size for p in tmp_path.glob("shard-*.h5"))
    assert main_data_check(SimpleNamespace(dir=str(tmp_path))) == 0
    assert "3 in 2 shards" in capsys.readouterr().out
    flip_image_byte(tmp_path / "shard-00001.h5", "demo_3")
    with pytest.raises(DataError) as err:
        main_data_check(SimpleNamespace(dir=str(tmp_path)))
    assert str(tmp_path / "shard-00001.h5") in str(err.value) and "\n" not in str(err.value)


def edit_manifest(folder, **values):
    manifest = json.loads((folder / "manifest.json").read_text())
    (folder / "manifest.json").write_text(json.dumps({**manifest, **values}))


@pytest.mark.parametrize(("key", "said", "real"), [("image_size", 32, "shard-00000.h5 holds 16 px images"),
                                                   ("image_size", "16", "shard-00000.h5 holds 16 px images"),
                                                   ("episodes", 7, "its shards hold 3"),
                                                   ("episodes", True, "its shards hold 3")])
def test_data_check_refuses_a_manifest_that_misstates_what_the_shards_hold(tmp_path, key, said, real):
    write_dataset(tmp_path, [[1, 2], [3]])
    edit_manifest(tmp_path, **{key: said})
    with pytest.raises(DataError) as err:
        main_data_check(SimpleNamespace(dir=str(tmp_path)))
    assert str(err.value) == (f"{tmp_path / 'manifest.json'}: {key} is {said!r}, but "
                              f"{real.replace('shard-', str(tmp_path / 'shard-'))} (a damaged or edited manifest)")


def test_data_check_names_a_shard_on_disk_the_manifest_does_not_list_and_the_cli_exits_2(tmp_path, capsys):
    from vmpc.cli.main import main

    write_dataset(tmp_path, [[1, 2], [3]])
    orphan = tmp_path / "shard-00007.h5"
    data.write_shard(orphan, [synthetic_episode(9)], {"env": {"type": "synthetic"}, "collect": {}})
    (tmp_path / "shard-00001.h5.rejected").write_bytes(b"set aside")  # not a shard: collection's doing
    assert main(["data", "check", str(tmp_path)]) == 2
    assert capsys.readouterr().err == (f"vmpc: error: {orphan}: shard not listed in {tmp_path / 'manifest.json'} "
                                       f"(rerun the same `vmpc collect` to adopt it, or move it out of the "
                                       f"folder)\n")
    orphan.unlink()
    assert main(["data", "check", str(tmp_path)]) == 0
    assert "3 in 2 shards" in capsys.readouterr().out


_FORKED: dict = {}  # what a forked child inherits as it is (a Pool's task arguments would be pickled)


def open_shard_ids(folder) -> set:
    """The HDF5 file ids this process holds open on the shards in `folder` (h5py's own account)."""
    return {fid.id for fid in h5py.h5f.get_obj_ids(types=h5py.h5f.OBJ_FILE)
            if Path(fid.name.decode()).parent == Path(folder)}


def test_dataset_reopens_files_in_a_forked_process_and_pickles_without_handles(tmp_path):
    write_dataset(tmp_path, [[1, 2]])
    ds = data.open_dataset(tmp_path)
    parent_seed = ds.read_episode(0)["seed"]  # the parent now holds an open h5py handle
    assert len(open_shard_ids(tmp_path)) == 1
    _FORKED["ds"] = ds
    try:
        with multiprocessing.get_context("fork").Pool(1) as pool:
            child = pool.apply(_read_in_child, (str(tmp_path),))
    finally:
        _FORKED.clear()
    assert child == (parent_seed, 2, 1, 1)
    assert ds.read_episode(1)["seed"] == 2  # the parent's own handle still works
    clone = pickle.loads(pickle.dumps(ds))  # h5py handles cannot be pickled: the clone has none
    assert clone.read_episode(1)["seed"] == 2 and len(open_shard_ids(tmp_path)) == 2  # it opened its own


def _read_in_child(folder):
    ds = _FORKED["ds"]
    inherited = open_shard_ids(folder)  # the parent's handle, inherited with the fork
    seeds = ds.read_episode(0)["seed"], ds.read_episode(1)["seed"]
    return (*seeds, len(inherited), len(open_shard_ids(folder) - inherited))  # one handle of its own


# --------------------------------------------------------------------------------------------- policy


def test_policy_respects_step_workspace_and_lift_limits_and_is_deterministic():
    env = FakePushEnv(FakePushEnv.Config(objects=["a", "b"]))
    runs = []
    for _ in range(2):
        obs, policy, actions = env.reset(seed=5), PushPolicy(PolicyConfig(), env, 5), []
        for _ in range(200):
            actions.append(policy(obs))
            obs = env.step(actions[-1])
            assert np.all(np.abs(obs.state[:2]) <= 0.2 - PolicyConfig().edge_margin_m + 1e-9)
        runs.append(np.array(actions))
    np.testing.assert_array_equal(runs[0], runs[1])
    assert np.abs(runs[0][:, :2]).max() <= 0.05 + 1e-7
    lifts = runs[0][:, 2]
    assert set(np.unique(lifts)) <= {0, 1, 2, 3} and 0.02 < np.mean(lifts > 0) < 0.2


def test_heading_for_objects_pushes_them_far_more_often_than_random_moves():
    def moved_fraction(towards_object_prob):
        env = FakePushEnv(FakePushEnv.Config())
        cfg = PolicyConfig(towards_object_prob=towards_object_prob)
        moved = 0
        for seed in range(40):
            obs = env.reset(seed=seed)
            start, policy = obs.objects["cube"].copy(), PushPolicy(cfg, env, seed)
            for _ in range(30):
                obs = env.step(policy(obs))
            moved += np.linalg.norm(obs.objects["cube"][:2] - start[:2]) > data_check.OBJECT_MOVED_M
        return moved / 40

    biased, unbiased = moved_fraction(0.5), moved_fraction(0.0)
    assert biased >= 0.6 and biased > unbiased + 0.3, (biased, unbiased)


# ----------------------------------------------------------------------------------------- collection


def test_collection_with_two_workers_keeps_every_stable_seed_once(tmp_path):
    env = {**ENV, "unstable_seeds": [12]}
    summary = collect(env, config(tmp_path / "two", workers=2), progress=False)
    assert summary["collected_seeds"] == [10, 11, 13, 14, 15] and summary["dropped"] == 1
    assert 0 < summary["worker_cpu_s_per_episode"] < 1 and summary["episodes_per_s"] > 0
    ds = data.open_dataset(tmp_path / "two")
    assert ds.seeds == [10, 11, 13, 14, 15] and len(ds.manifest["shards"]) == 3
    assert ds.manifest["dropped"] == {"count": 1, "reasons": {"object left the table": 1},
                                      "seeds": {"12": "object left the table (step 2)"}}
    assert ds.manifest["env"] == {"type": "fake-push", "image_size": 16, "objects": ["cube"],
                                  "unstable_seeds": [12], "step_delay_s": 0.0, "crash_seed": None,
                                  "crash_marker": None}
    assert ds.manifest["env_details"] == {"catalogue": {"cube": {"size_m": 0.04}}}
    # an episode is a function of its seed: one in-process worker gives the same arrays
    collect(env, config(tmp_path / "one", workers=1, episodes_per_shard=5), progress=False)
    single = data.open_dataset(tmp_path / "one")
    assert single.seeds == ds.seeds
    for index in range(len(ds)):
        a, b = ds.read_episode(index), single.read_episode(index)
        for key in ("image", "state", "actions"):
            np.testing.assert_array_equal(a[key], b[key])
    first = ds.read_episode(0)
    assert first["image"].shape == (5, 16, 16, 3) and first["actions"].shape == (5, 3)
    np.testing.assert_allclose(first["state"][1:, :2] - first["state"][:-1, :2], first["actions"][:-1, :2],
                               atol=1e-6)  # frame t+1 shows the outcome of action t


def test_a_worker_that_dies_ends_the_collection_with_an_error_and_a_rerun_finishes_it(tmp_path):
    env = {**ENV, "crash_seed": 13, "crash_marker": str(tmp_path / "crashed")}
    cfg = config(tmp_path / "out", workers=2, episodes_per_shard=1)
    with pytest.raises(WorkerLost, match=r"out: a collection worker died .* run the same command again"):
        collect(env, cfg, progress=False)
    assert (tmp_path / "crashed").exists()
    before = data.open_dataset(tmp_path / "out").seeds  # what finished before the crash is in shards
    assert 13 not in before and set(before) < set(range(10, 16))
    again = collect(env, cfg, progress=False)  # the marker now exists: the same command finishes
    assert again["skipped"] == len(before) and again["collected"] == 6 - len(before)
    assert data.open_dataset(tmp_path / "out").seeds == list(range(10, 16))


def test_rerun_skips_done_and_dropped_seeds_and_extends(tmp_path):
    env = {**ENV, "unstable_seeds": [11]}
    collect(env, config(tmp_path, episodes=4), progress=False)
    again = collect(env, config(tmp_path, episodes=4), progress=False)
    assert (again["collected"], again["dropped"], again["skipped"]) == (0, 0, 4)
    more = collect(env, config(tmp_path, episodes=7, workers=2), progress=False)
    assert more["collected_seeds"] == [14, 15, 16] and more["episodes"] == 6
    assert data.open_dataset(tmp_path).seeds == [10, 12, 13, 14, 15, 16]


def test_orphan_shard_is_adopted_and_damaged_ones_are_recollected(tmp_path):
    collect(ENV, config(tmp_path, episodes=6), progress=False)
    manifest = json.loads((tmp_path / "manifest.json").read_text())
    orphan = manifest["shards"].pop("shard-00002.h5")  # killed after the rename, before the manifest
    data.write_manifest(tmp_path / "manifest.json", manifest)
    (tmp_path / "shard-00007.h5.999.tmp").write_bytes(b"half a shard")  # killed while writing
    flip_image_byte(tmp_path / "shard-00001.h5", "demo_12")  # bit rot in a listed shard
    summary = collect(ENV, config(tmp_path, episodes=6), progress=False)
    assert summary["adopted"] == ["shard-00002.h5"] and summary["rejected"] == ["shard-00001.h5"]
    assert summary["removed_temp"] == ["shard-00007.h5.999.tmp"]
    assert summary["collected_seeds"] == [12, 13]  # only the damaged shard's episodes ran again
    ds = data.open_dataset(tmp_path)
    assert ds.seeds == [10, 11, 12, 13, 14, 15] and ds.manifest["shards"]["shard-00002.h5"] == orphan
    assert sorted(ds.manifest["shards"]) == ["shard-00000.h5", "shard-00002.h5", "shard-00003.h5"]
    assert (tmp_path / "shard-00001.h5.rejected").exists()
    assert ds.manifest["rejected"][0]["file"] == "shard-00001.h5"
    assert data_check.check_dataset(tmp_path)["episodes"] == 6


def test_a_lost_manifest_is_rebuilt_from_the_shards(tmp_path):
    collect(ENV, config(tmp_path, episodes=4), progress=False)
    before = json.loads((tmp_path / "manifest.json").read_text())["shards"]
    (tmp_path / "manifest.json").unlink()
    summary = collect(ENV, config(tmp_path, episodes=4), progress=False)
    assert summary["adopted"] == ["shard-00000.h5", "shard-00001.h5"] and summary["collected"] == 0
    assert data.open_dataset(tmp_path).manifest["shards"] == before


def test_folder_of_another_env_config_is_refused_untouched(tmp_path, monkeypatch):
    collect(ENV, config(tmp_path, episodes=2), progress=False)
    (tmp_path / "shard-00009.h5.1.tmp").write_bytes(b"x")  # would be cleaned by a matching run
    before = snapshot(tmp_path)
    with pytest.raises(DataError) as err:
        collect({**ENV, "image_size": 24}, config(tmp_path, episodes=2), progress=False)
    assert str(err.value) == (f"{tmp_path / 'manifest.json'}: dataset was collected with another "
                              "configuration: env.image_size is 16 there, 24 here (choose another output folder)")
    with pytest.raises(DataError, match="collect.steps is 5 there, 6 here"):
        collect(ENV, config(tmp_path, episodes=2, steps=6), progress=False)
    monkeypatch.setattr(FakePushEnv, "catalogue", {"cube": {"size_m": 0.05}})
    with pytest.raises(DataError, match="env_details.catalogue.cube.size_m is 0.04 there, 0.05 here"):
        collect(ENV, config(tmp_path, episodes=2), progress=False)
    assert snapshot(tmp_path) == before


def test_a_second_collection_into_a_locked_folder_fails(tmp_path, monkeypatch):
    import fcntl

    from vmpc.data import folder as dataset_folder

    collect(ENV, config(tmp_path, episodes=2), progress=False)
    monkeypatch.setattr(dataset_folder, "LOCK_WAIT_S", 0.3)
    with open(tmp_path / ".lock") as held:
        fcntl.flock(held, fcntl.LOCK_EX)  # as a running collection holds it
        with pytest.raises(DataError, match=f"^{tmp_path}: another `vmpc collect` is writing"):
            collect(ENV, config(tmp_path, episodes=4), progress=False)
    assert collect(ENV, config(tmp_path, episodes=4), progress=False)["collected_seeds"] == [12, 13]


def test_ray_executor_without_ray_is_a_clear_error(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)  # as if the optional extra were not installed
    with pytest.raises(ConfigError, match=r"collect.executor: 'ray' needs .*pip install 'vmpc\[ray\]'"):
        collect(ENV, config(tmp_path / "ray", executor="ray"), progress=False)
    assert not (tmp_path / "ray").exists()


def test_main_collect_applies_cli_overrides(tmp_path, capsys):
    path = tmp_path / "r.yaml"
    path.write_text(json.dumps({"vmpc": 1, "env": ENV, "collect": config(tmp_path / "recipe-out").model_dump()}))
    recipe = load_recipe(path)
    args = SimpleNamespace(episodes=3, workers=None, out=str(tmp_path / "cli-out"))
    assert main_collect(recipe, args) == 0
    assert data.open_dataset(tmp_path / "cli-out").seeds == [10, 11, 12]
    assert not (tmp_path / "recipe-out").exists()
    assert "3 episodes in 2 shards (this run: 3 collected" in capsys.readouterr().out
    with pytest.raises(RecipeError, match=r"r\.yaml: collect\.workers: "):
        main_collect(recipe, SimpleNamespace(episodes=None, workers=0, out=None))


def test_the_policy_options_are_the_envs_and_checked_before_anything_runs(tmp_path):
    path = tmp_path / "r.yaml"
    path.write_text(json.dumps({"vmpc": 1, "env": ENV,
                                "collect": config(tmp_path / "out", policy={"lift_prob": 2}).model_dump()}))
    bad = load_recipe(path)
    with pytest.raises(RecipeError, match=r"^.*r\.yaml: collect\.policy\.lift_prob: .*less than or equal to 1"):
        main_collect(bad, SimpleNamespace(episodes=None, workers=None, out=None))
    assert not (tmp_path / "out").exists()  # refused before a folder was made

    class NoPolicyEnv(FakePushEnv):
        name = "no-policy"
        random_policy_config = None

    with pytest.raises(ConfigError, match=r"^collect\.policy: env 'no-policy' has no random policy"):
        random_policy_config(NoPolicyEnv, {})
    # the defaults are filled in by the env's own policy config: what the manifest records
    assert random_policy_config(FakePushEnv, {}).model_dump() == PolicyConfig().model_dump()


def test_sigkill_mid_collection_then_rerun_loses_and_duplicates_nothing(tmp_path):
    out = tmp_path / "killed"
    here = Path(__file__).parent
    script = (f"import sys; sys.path[:0] = [{str(here)!r}, {str(here.parent)!r}]; import test_data; "
              f"test_data.run_fake_collection({str(out)!r}, 12, 0.03)")
    proc = subprocess.Popen([sys.executable, "-c", script])
    deadline = time.monotonic() + 60
    while not (out / "shard-00001.h5").exists():  # kill once some shards exist and others are in flight
        assert proc.poll() is None and time.monotonic() < deadline
        time.sleep(0.02)
    workers = descendants(proc.pid)
    assert len(workers) >= 2  # the fork server, its pool workers (and the resource tracker)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    deadline = time.monotonic() + 10
    while any(Path(f"/proc/{pid}").exists() for pid in workers):  # orphans must not write on
        assert time.monotonic() < deadline, f"processes outlived the killed collection: {workers}"
        time.sleep(0.1)
    partial = data.open_dataset(out)
    assert 2 <= len(partial) < 12
    summary = run_fake_collection(out, 12, 0.03)  # the same command again
    ds = data.open_dataset(out)
    assert ds.seeds == list(range(10, 22))
    adopted = [seed for name in summary["adopted"] for seed in ds.manifest["shards"][name]["seeds"]]
    assert sorted(summary["collected_seeds"] + partial.seeds + adopted) == list(range(10, 22))
    assert data_check.check_dataset(out)["episodes"] == 12
