"""`vmpc train`: window sampling, the scheduled-sampling schedule, a few real iterations on a synthetic
dataset, exact resumption, SIGTERM checkpoints, bad-input errors and a 2-process DistributedDataParallel run."""

import argparse
import json
import math
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import torch

from vmpc import checkpoint
from vmpc.cli.train import main_train
from vmpc.data.shards import open_dataset
from vmpc.data.windows import (
    ConcatEpisodes,
    EpisodeWindows,
    WindowBatches,
    batch_generator,
    fixed_windows,
    mix_count,
    sample_windows,
    split_episodes,
)
from vmpc.errors import CheckpointError, DataError, RecipeError
from vmpc.planning.pixel_maps import expected_distance_px
from vmpc.recipe import load_recipe
from vmpc.training.config import ground_truth_probability, scaled_sampling_k
from vmpc.training.loss import psnr, start_maps
from vmpc.training.state import STATE_FILE

SIZE_PX, STEPS = 16, 12
TINY_PREDICTOR = "{type: sna, widths: [4, 4, 4], kernel_size: 3, dna_kernel: 3, image_size: %d, autocast: none}"


def square_episode(seed: int, steps: int = STEPS, size: int = SIZE_PX) -> dict:
    """A 3x3 yellow square on a grey table, moved by the (dx, dy) actions: something a model can learn."""
    rng = np.random.default_rng(seed)
    actions = rng.uniform(-1, 1, (steps, 3)).astype(np.float32)
    start = np.array([size // 2, size // 2])
    pos = np.clip(start + np.cumsum(np.round(actions[:, :2]), 0), 1, size - 2).astype(int)  # after action t
    image = np.full((steps, size, size, 3), 40, np.uint8)
    for t in range(steps):
        r, c = pos[t - 1] if t else start
        image[t, r - 1:r + 2, c - 1:c + 2] = (230, 200, 60)
    state = np.c_[np.r_[[start], pos[:-1]] / size, np.zeros(steps)].astype(np.float32)
    centres = np.r_[[start], pos[:-1]].astype(np.float32)  # (T, 2) where the square is in frame t
    return {"seed": seed, "image": image, "state": state, "actions": actions,
            "objects": {"cube": np.zeros((steps, 3), np.float32)},
            "pixels": {"cube": np.c_[centres, np.ones(steps, np.float32)]}}  # row, col, visible


def make_dataset(folder, episodes: int = 8, size: int = SIZE_PX, first_seed: int = 0, env_type: str = "synthetic",
                 env_extra=None):
    from vmpc.data.folder import DatasetFolder

    env = {"type": env_type, "image_size": size, **(env_extra or {})}
    target = DatasetFolder(folder, {"env": env, "collect": {}})
    target.open()
    half = episodes // 2
    for seeds in (range(half), range(half, episodes)):  # two shards
        target.add_shard([square_episode(first_seed + s, size=size) for s in seeds], "gzip")
    target.close()
    return folder


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    return make_dataset(tmp_path_factory.mktemp("data"))


def write_recipe(path, data, predictor=None, **train):
    options = {"data": str(data), "iterations": 4, "batch_size": 4, "sequence_length": 6, "val_fraction": 0.25,
               "val_windows": 4, "num_workers": 0, "checkpoint_every": 2, "log_every": 1, "val_every": 2,
               "gif_every": 0, **train}
    path.write_text("vmpc: 1\nseed: 0\n"
                    f"predictor: {predictor or TINY_PREDICTOR % SIZE_PX}\n"
                    f"train: {json.dumps(options)}\n")
    return path


def train_once(recipe_path, out, resume=False, iterations=None, overrides=(), force=False):
    args = argparse.Namespace(data=None, iterations=iterations, resume=resume, out=str(out), force=force)
    return main_train(load_recipe(recipe_path, list(overrides)), args)


# ------------------------------------------------------------------------------------------------ windows

def test_windows_fit_their_episode_cover_every_offset_and_depend_only_on_seed_iteration_rank():
    lengths = np.array([20, 12, 30])
    draws = sample_windows(lengths, [0, 1, 2], 3000, 10, batch_generator(7, 3, 0))
    starts = {e: [s for ep, s in draws if ep == e] for e in range(3)}
    for episode, length in enumerate(lengths):
        assert min(starts[episode]) == 0 and max(starts[episode]) == length - 10  # every offset, none past
    assert abs(len(starts[1]) / 3000 - 1 / 3) < 0.05  # episodes uniformly
    again = sample_windows(lengths, [0, 1, 2], 3000, 10, batch_generator(7, 3, 0))
    other_rank = sample_windows(lengths, [0, 1, 2], 3000, 10, batch_generator(7, 3, 1))
    next_iteration = sample_windows(lengths, [0, 1, 2], 3000, 10, batch_generator(7, 4, 0))
    assert again == draws and other_rank != draws and next_iteration != draws
    assert {e for e, _ in sample_windows(lengths, [2], 50, 10, batch_generator(0, 0, 0))} == {2}
    fixed = fixed_windows(lengths, [1, 2], 5, 10)
    assert [e for e, _ in fixed] == [1, 2, 1, 2, 1] and fixed == fixed_windows(lengths, [1, 2], 5, 10)


def test_validation_split_is_by_episode_deterministic_and_independent_of_listing_order():
    keys = [f"demo_{i}" for i in range(40)]
    train, val = split_episodes(keys, 0.1)
    assert len(val) == 4 and len(train) == 36 and not set(train) & set(val)
    shuffled = keys[::-1]
    _, val_shuffled = split_episodes(shuffled, 0.1)
    assert sorted(shuffled[i] for i in val_shuffled) == sorted(keys[i] for i in val)
    assert split_episodes(keys, 0.0) == (list(range(40)), [])
    assert len(split_episodes(keys[:3], 0.01)[1]) == 1  # a non-zero fraction holds out at least one
    with pytest.raises(DataError, match="1 episode"):
        split_episodes(keys[:1], 0.5)


def test_episode_windows_return_the_stored_frames(dataset):
    ds = open_dataset(dataset)
    windows = EpisodeWindows(ds, 5)
    item = windows[(3, 4)]
    episode = ds.read_episode(3)
    assert item["image"].dtype == torch.uint8 and tuple(item["image"].shape) == (5, SIZE_PX, SIZE_PX, 3)
    assert np.array_equal(item["image"].numpy(), episode["image"][4:9])
    assert np.array_equal(item["actions"].numpy(), episode["actions"][4:9])
    assert np.array_equal(item["state"].numpy(), episode["state"][4:9])


def test_mixed_batches_take_their_share_from_the_second_dataset_and_unmixed_batches_are_unchanged(tmp_path,
                                                                                                   dataset):
    lengths = np.array([20, 12, 30, 15, 16])
    plain = list(WindowBatches(lengths, [0, 1, 2], 8, 10, seed=3, start=5, stop=9))
    assert plain == [sample_windows(lengths, [0, 1, 2], 8, 10, batch_generator(3, i, 0)) for i in range(5, 9)]
    mixed = list(WindowBatches(lengths, [0, 1, 2], 8, 10, seed=3, start=5, stop=9, mix_groups=[([3, 4], 0.25)]))
    assert mix_count(8, 0.25) == 2 and mix_count(8, 0.01) == 1 and mix_count(8, 0.99) == 7 and mix_count(1, 0.5) == 0
    for batch in mixed:
        assert len(batch) == 8 and [e >= 3 for e, _ in batch] == [False] * 6 + [True] * 2
        assert all(0 <= start <= lengths[e] - 10 for e, start in batch)
    assert mixed == list(WindowBatches(lengths, [0, 1, 2], 8, 10, seed=3, start=5, stop=9,
                                       mix_groups=[([3, 4], 0.25)]))  # a pure function of (seed, iteration, rank)
    groups = list(WindowBatches(lengths, [0, 1, 2], 8, 10, seed=3, start=5, stop=9,
                                mix_groups=[([3], 0.25), ([4], 0.4)]))  # each group its own share: 2 and 3
    for batch in groups:
        assert [e for e, _ in batch][3:] == [3, 3, 4, 4, 4] and all(e < 3 for e, _ in batch[:3])
    with pytest.raises(ValueError, match="leave none of a batch of 8"):
        WindowBatches(lengths, [0, 1, 2], 8, 10, seed=3, start=5, stop=9, mix_groups=[([3], 0.5), ([4], 0.45)])
    second = open_dataset(make_dataset(tmp_path / "mix", episodes=4, first_seed=100))
    both = ConcatEpisodes(open_dataset(dataset), second)
    assert len(both) == 12 and both.ids(1) == [8, 9, 10, 11]
    assert np.array_equal(both.read_episode(9)["image"], second.read_episode(1)["image"])
    assert np.array_equal(both.read_episode(9)["image"], square_episode(101)["image"])


def test_mix_data_trains_on_both_validates_on_the_first_refuses_another_env_not_other_objects(tmp_path, dataset):
    mix = make_dataset(tmp_path / "mix", episodes=4, first_seed=100)
    recipe = write_recipe(tmp_path / "r.yaml", dataset, mix_data=str(mix), mix_share=0.5)
    assert train_once(recipe, tmp_path / "run") == 0
    meta = checkpoint.load(tmp_path / "run" / "predictor.pt").checkpoint_metadata["training"]
    assert meta["mix_episodes"] == 4 and meta["mix_share"] == 0.5 and meta["mix_data"] == str(mix)
    assert meta["train_episodes"] == 6 and meta["val_episodes"] == 2  # the split is the first folder's alone
    other = make_dataset(tmp_path / "other", episodes=4, env_type="another-env")
    recipe = write_recipe(tmp_path / "r2.yaml", dataset, mix_data=str(other))
    with pytest.raises(DataError, match=r"other: train.mix_data: its env differs from train.data's"):
        train_once(recipe, tmp_path / "run2")
    assert not (tmp_path / "run2").exists()
    scenes = make_dataset(tmp_path / "scenes", episodes=4, env_extra={"object_set": "varied", "objects": None})
    recipe = write_recipe(tmp_path / "r4.yaml", dataset, mix_data=str(scenes))
    assert train_once(recipe, tmp_path / "run4") == 0  # other objects, the same env: mixed in
    moved = make_dataset(tmp_path / "moved", episodes=4, env_extra={"max_step_m": 0.07})
    recipe = write_recipe(tmp_path / "r5.yaml", dataset, mix_data=str(moved))
    with pytest.raises(DataError, match=r"moved: train.mix_data: its env differs"):
        train_once(recipe, tmp_path / "run5")
    recipe = write_recipe(tmp_path / "r6.yaml", dataset, mix_data=[str(mix), str(scenes)], mix_share=0.5)
    assert train_once(recipe, tmp_path / "run6") == 0  # a list of folders: all their episodes mixed in
    meta = checkpoint.load(tmp_path / "run6" / "predictor.pt").checkpoint_metadata["training"]
    assert meta["mix_episodes"] == 8 and meta["mix_data"] == [str(mix), str(scenes)]
    recipe = write_recipe(tmp_path / "r9.yaml", dataset, mix_data=[str(mix), str(scenes)], mix_share=[0.25, 0.5])
    assert train_once(recipe, tmp_path / "run9") == 0  # one share per folder
    meta = checkpoint.load(tmp_path / "run9" / "predictor.pt").checkpoint_metadata["training"]
    assert meta["mix_episodes"] == 8 and meta["mix_share"] == [0.25, 0.5]
    for share, message in (([0.25], r"a list needs one share per train.mix_data folder \(got 1 shares for 2\)"),
                           ([0.5, 0.5], r"the shares must leave part of each batch to train.data \(sum 1 >= 1\)"),
                           ([0.5, 0.0], r"must be a share between 0 and 1")):
        with pytest.raises(RecipeError, match=r"r10.yaml: train.mix_share: " + message):
            train_once(write_recipe(tmp_path / "r10.yaml", dataset, mix_data=[str(mix), str(scenes)],
                                    mix_share=share), tmp_path / "run10")
    recipe = write_recipe(tmp_path / "r7.yaml", dataset, mix_data=[str(mix), str(moved)])
    with pytest.raises(DataError, match=r"moved: train.mix_data\[1\]: its env differs"):
        train_once(recipe, tmp_path / "run7")
    for bad in ([], [str(mix), str(mix)]):
        with pytest.raises(RecipeError, match=r"r8.yaml: train.mix_data: must"):
            train_once(write_recipe(tmp_path / "r8.yaml", dataset, mix_data=bad), tmp_path / "run8")
    recipe = write_recipe(tmp_path / "r3.yaml", dataset, mix_data=str(tmp_path / "nowhere"))
    with pytest.raises(DataError, match=r"nowhere: train.mix_data: dataset folder not found"):
        train_once(recipe, tmp_path / "run3")


# ----------------------------------------------------------------------------------------------- schedule

def test_ground_truth_probability_is_an_inverse_sigmoid_halving_at_k_ln_k():
    k = 900.0
    assert ground_truth_probability(0, k) == pytest.approx(900 / 901)
    assert ground_truth_probability(round(k * math.log(k)), k) == pytest.approx(0.5, abs=1e-3)
    probs = [ground_truth_probability(i, k) for i in range(0, 20000, 500)]
    assert (np.diff(probs) < 0).all()
    assert ground_truth_probability(10**9, k) == 0.0 and ground_truth_probability(5, None) == 0.0


def test_scaled_k_keeps_the_half_point_at_the_same_fraction_of_the_run():
    assert scaled_sampling_k(900, 66000, 66000) == pytest.approx(900, rel=1e-9)
    assert scaled_sampling_k(900, 1234, None) == 900
    for iterations in (300, 6600, 200000):
        k = scaled_sampling_k(900, iterations, 66000)
        half = k * math.log(k)
        assert half / iterations == pytest.approx(900 * math.log(900) / 66000, rel=1e-6)
        assert ground_truth_probability(round(half), k) == pytest.approx(0.5, abs=0.01)


# ----------------------------------------------------------------------------------------------- training

def test_short_run_writes_checkpoint_metrics_logs_and_gif(tmp_path, dataset):
    recipe = write_recipe(tmp_path / "r.yaml", dataset, gif_every=4, output=str(tmp_path / "ckpt" / "sna-tiny.pt"))
    assert train_once(recipe, tmp_path / "run") == 0
    run = tmp_path / "run"
    model = checkpoint.load(tmp_path / "ckpt" / "sna-tiny.pt")
    meta = model.checkpoint_metadata["training"]
    assert meta["iterations"] == 4 and meta["train_episodes"] == 6 and meta["val_episodes"] == 2
    metrics = json.loads((tmp_path / "ckpt" / "sna-tiny.metrics.json").read_text())
    assert metrics == meta == json.loads((run / "metrics.json").read_text())

    # The copy-last baseline, recomputed here from the stored episodes, matches what training reported.
    ds = open_dataset(dataset)
    val_ids = split_episodes([k for _, k in ds.episodes], 0.25)[1]
    lengths = np.array([STEPS] * len(ds))
    errors = []
    for episode, start in fixed_windows(lengths, val_ids, 4, 6):
        frames = ds.read_episode(episode)["image"][start:start + 6].astype(np.float64) / 255
        errors.append(np.mean((frames[2:] - frames[1:2]) ** 2))  # 2 context frames: the 2nd is held
    assert metrics["val"]["copy_last_mse"] == pytest.approx(np.mean(errors), rel=1e-5)
    assert metrics["val"]["copy_last_psnr"] == pytest.approx(psnr(np.mean(errors)))
    assert 0 < metrics["val"]["mse"] < 1 and metrics["val"]["psnr"] == pytest.approx(psnr(metrics["val"]["mse"]))

    lines = [json.loads(line) for line in (run / "log.jsonl").read_text().splitlines()]
    train_lines = [line for line in lines if "train/mse" in line]
    assert [line["iteration"] for line in train_lines] == [1, 2, 3, 4]
    assert [line["iteration"] for line in lines if "val/psnr" in line] == [2, 4]
    assert all(0 <= line["train/ground_truth_prob"] <= 1 for line in train_lines)
    assert list((run / "tensorboard").glob("events.out.tfevents.*"))
    import imageio.v3 as iio

    gif = iio.imread(run / "prediction-0000004.gif", index=None)
    panel = 192 // SIZE_PX * SIZE_PX  # L frames of 3 labelled panels: truth | prediction | pixel map
    assert gif.shape[:3] == (6, 18 + panel, 3 * panel + 2 * 3)
    assert torch.load(run / STATE_FILE, weights_only=True)["iteration"] == 4


def test_expected_distance_and_start_maps():
    maps = torch.zeros(1, 1, 1, 8, 8)
    maps[..., 0, 0], maps[..., 0, 4] = 0.5, 0.5
    assert float(expected_distance_px(maps, torch.tensor([[[[0.0, 0.0]]]]))) == pytest.approx(2.0, abs=1e-3)
    assert float(expected_distance_px(maps, torch.tensor([[[[3.0, 2.0]]]]))) == pytest.approx(13 ** 0.5, abs=1e-3)
    labels = torch.tensor([[[2.4, 5.6, 1.0], [1.0, 1.0, 0.0]]])  # (B=1, K=2, 3)
    p0 = start_maps(labels, (8, 8))
    assert p0.shape == (1, 2, 8, 8) and float(p0[0, 0, 2, 6]) == 1.0 and float(p0[0, 0].sum()) == 1.0
    assert torch.allclose(p0[0, 1], torch.full((8, 8), 1 / 64))  # invisible: uniform, never scored


def test_episode_windows_carry_the_pixel_labels(dataset):
    ds = open_dataset(dataset)
    window = EpisodeWindows(ds, 6)[(0, 3)]
    expected = square_episode(int(ds.read_episode(0)["seed"]))["pixels"]["cube"][3:9]
    assert window["pixels"].shape == (6, 3, 3)
    np.testing.assert_allclose(window["pixels"][:, 0].numpy(), expected)
    assert not window["pixels"][:, 1:].any()  # the unused object slots are invisible


def test_pixel_loss_makes_the_moved_map_follow_the_object(tmp_path, dataset):
    """The same short run with and without the pixel-tracking loss: with it, the designated pixel's map ends
    nearer the true square centre on the validation windows."""
    results = {}
    for weight in (0.0, 0.05):
        recipe = write_recipe(tmp_path / f"r{weight}.yaml", dataset, iterations=60, val_every=60, lr=3e-3,
                              pixel_loss_weight=weight, output=str(tmp_path / f"c{weight}" / "sna-tiny.pt"))
        assert train_once(recipe, tmp_path / f"run{weight}") == 0
        results[weight] = json.loads((tmp_path / f"run{weight}" / "metrics.json").read_text())["val"]
    assert all(r["pixel_dist_px"] > 0 and r["copy_pixel_dist_px"] > 0 for r in results.values())
    assert results[0.05]["pixel_dist_px"] < 0.9 * results[0.0]["pixel_dist_px"], results


@pytest.mark.parametrize("hue_augment", [0.0, 0.5])
def test_resume_continues_at_the_saved_iteration_with_identical_optimizer_state(tmp_path, dataset, hue_augment):
    # Fixed k: the schedule of a 2-iteration run must equal the first half of the 4-iteration one.
    # With hue augmentation the resumed run must draw the same rotation angles as the uninterrupted one.
    recipe = write_recipe(tmp_path / "r.yaml", dataset, sampling_reference_iterations=None, sampling_k=3.0,
                          hue_augment=hue_augment)
    assert train_once(recipe, tmp_path / "straight") == 0
    assert train_once(recipe, tmp_path / "split", iterations=2) == 0
    halfway = torch.load(tmp_path / "split" / STATE_FILE, weights_only=True)
    assert halfway["iteration"] == 2
    # to the recipe's 4 iterations (--force: the 2-iteration run's final checkpoint is replaced)
    assert train_once(recipe, tmp_path / "split", resume=True, force=True) == 0

    straight = torch.load(tmp_path / "straight" / STATE_FILE, weights_only=True)
    resumed = torch.load(tmp_path / "split" / STATE_FILE, weights_only=True)
    assert resumed["iteration"] == straight["iteration"] == 4
    for name, weight in straight["model"].items():
        assert torch.equal(weight, resumed["model"][name]), name
    for index, moments in straight["optimizer"]["state"].items():
        assert float(moments["step"]) == 4 == float(resumed["optimizer"]["state"][index]["step"])
        assert torch.equal(moments["exp_avg"], resumed["optimizer"]["state"][index]["exp_avg"])
        assert torch.equal(moments["exp_avg_sq"], resumed["optimizer"]["state"][index]["exp_avg_sq"])
    assert any(not torch.equal(halfway["model"][name], w) for name, w in resumed["model"].items())  # it trained
    logged = [json.loads(line)["iteration"] for line in (tmp_path / "split" / "log.jsonl").read_text().splitlines()
              if "train/mse" in line]
    assert logged == [1, 2, 3, 4]  # the resumed part starts at 3, not at 1


def test_hue_augmentation_changes_what_the_model_is_trained_on(tmp_path, dataset):
    weights = {}
    for share in (0.0, 1.0):
        recipe = write_recipe(tmp_path / f"r{share}.yaml", dataset, hue_augment=share)
        assert train_once(recipe, tmp_path / f"run{share}", iterations=2) == 0
        weights[share] = torch.load(tmp_path / f"run{share}" / STATE_FILE, weights_only=True)["model"]
    assert any(not torch.equal(w, weights[1.0][name]) for name, w in weights[0.0].items())


def test_resume_applies_the_recipes_learning_rate(tmp_path, dataset):
    recipe = write_recipe(tmp_path / "r.yaml", dataset, lr=1e-3)
    assert train_once(recipe, tmp_path / "run", iterations=2) == 0
    saved = torch.load(tmp_path / "run" / STATE_FILE, weights_only=True)
    assert {group["lr"] for group in saved["optimizer"]["param_groups"]} == {1e-3}
    assert train_once(recipe, tmp_path / "run", resume=True, overrides=["train.lr=0.00025"], force=True) == 0
    resumed = torch.load(tmp_path / "run" / STATE_FILE, weights_only=True)
    assert resumed["iteration"] == 4
    assert {group["lr"] for group in resumed["optimizer"]["param_groups"]} == {0.00025}
    assert float(resumed["optimizer"]["state"][0]["step"]) == 4  # the moments carried over


def test_bad_inputs_are_one_line_user_errors(tmp_path, dataset):
    recipe = write_recipe(tmp_path / "r.yaml", dataset, predictor=TINY_PREDICTOR % 32)
    with pytest.raises(DataError, match=r"images are 16x16 px but predictor 'sna' takes 32x32"):
        train_once(recipe, tmp_path / "a")
    recipe = write_recipe(tmp_path / "r.yaml", tmp_path / "no-such-data")
    with pytest.raises(DataError, match="no-such-data: dataset folder not found"):
        train_once(recipe, tmp_path / "b")
    assert not (tmp_path / "b").exists()  # a refused run leaves no run folder behind
    recipe = write_recipe(tmp_path / "r.yaml", dataset, iterations=1)
    with pytest.raises(CheckpointError, match=f"{tmp_path / 'b' / STATE_FILE}: no training state"):
        train_once(recipe, tmp_path / "b", resume=True)
    assert train_once(recipe, tmp_path / "c") == 0
    with pytest.raises(CheckpointError, match="a training run is already here .add --resume"):
        train_once(recipe, tmp_path / "c")
    other = write_recipe(tmp_path / "dna.yaml", dataset, predictor=TINY_PREDICTOR.replace("sna", "dna") % 16)
    # (--force: "c" finished, so its predictor.pt would be replaced; these are refused before that anyway)
    with pytest.raises(CheckpointError, match="training state of predictor 'sna', but the recipe trains 'dna'"):
        train_once(other, tmp_path / "c", resume=True, force=True)
    with pytest.raises(CheckpointError, match=r"predictor.dna_kernel differ"):
        train_once(recipe, tmp_path / "c", resume=True, overrides=["predictor.dna_kernel=5"], force=True)


def test_an_existing_checkpoint_is_kept_without_force_and_the_run_folder_says_what_ran(tmp_path, dataset,
                                                                                       vmpc_cli):
    recipe = write_recipe(tmp_path / "r.yaml", dataset, iterations=8)
    res = vmpc_cli("train", recipe, "--out", tmp_path / "a", "--iterations", 2, "--set", "train.val_every=1",
                   timeout=300)
    assert res.returncode == 0, res.stderr
    final = tmp_path / "a" / "predictor.pt"  # no train.output: the run folder's predictor.pt
    meta = checkpoint.load(final).checkpoint_metadata["training"]
    assert meta["iterations"] == 2
    val = meta["val"]
    assert res.stdout.strip().splitlines()[-1] == (
        f"vmpc train: wrote {final} after 2 iterations (val PSNR {val['psnr']:.2f} dB vs copy-last "
        f"{val['copy_last_psnr']:.2f} dB, tracked pixels {val['pixel_dist_px']:.2f} px off vs "
        f"{val['copy_pixel_dist_px']:.2f} standing still)")
    saved = (tmp_path / "a" / "recipe.yaml").read_text()
    assert saved.splitlines()[0] == (f"# vmpc train {recipe} --out {tmp_path / 'a'} --iterations 2 "
                                     "--set train.val_every=1")
    import yaml

    resolved = yaml.safe_load(saved)["train"]
    assert resolved["iterations"] == 2 and resolved["val_every"] == 1  # what ran, not the file's 8

    # Another run naming that checkpoint as its output: refused before anything is written, unless --force.
    before = final.read_bytes()
    res = vmpc_cli("train", recipe, "--out", tmp_path / "b", "--iterations", 1, "--set", f"train.output={final}",
                   timeout=300)
    assert res.returncode == 2
    assert res.stderr.strip().splitlines() == [
        f"vmpc: error: {recipe}: train.output: {final} already exists (add --force to overwrite it, "
        "or choose another path)"]
    assert final.read_bytes() == before and not (tmp_path / "b").exists()
    res = vmpc_cli("train", recipe, "--out", tmp_path / "b", "--iterations", 1, "--set", f"train.output={final}",
                   "--force", timeout=300)
    assert res.returncode == 0, res.stderr
    assert checkpoint.load(final).checkpoint_metadata["training"]["iterations"] == 1
    # Resuming a finished run to train on replaces its run folder's checkpoint only with --force too.
    before = final.read_bytes()
    with pytest.raises(CheckpointError, match=f"--out: {final} already exists .add --force"):
        train_once(recipe, tmp_path / "a", resume=True, iterations=3)
    assert final.read_bytes() == before
    assert train_once(recipe, tmp_path / "a", resume=True, iterations=3, force=True) == 0
    assert checkpoint.load(final).checkpoint_metadata["training"]["iterations"] == 3


def test_cli_exits_2_with_one_line_for_a_missing_dataset(tmp_path, vmpc_cli):
    recipe = write_recipe(tmp_path / "r.yaml", tmp_path / "nothing-here")
    res = vmpc_cli("train", recipe, "--out", tmp_path / "run", timeout=120)
    assert res.returncode == 2, res.stderr
    assert res.stderr.strip().splitlines() == [
        f"vmpc: error: {tmp_path / 'nothing-here'}: dataset folder not found "
        "(collect one with `vmpc collect` or pass --data)"]


def test_sigterm_saves_a_resumable_state(tmp_path, dataset, root):
    recipe = write_recipe(tmp_path / "r.yaml", dataset, iterations=100000, checkpoint_every=100000,
                          val_every=100000, num_workers=1)
    run = tmp_path / "run"
    proc = subprocess.Popen([sys.executable, "-m", "vmpc.cli.main", "train", str(recipe), "--out", str(run)],
                            cwd=root, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)  # its own process group, like a job under a scheduler
    log = run / "log.jsonl"
    try:
        deadline = time.time() + 120
        while (len(log.read_text().splitlines()) if log.exists() else 0) < 2:
            assert proc.poll() is None, proc.communicate()
            assert time.time() < deadline, "training did not start"
            time.sleep(0.2)
        os.killpg(proc.pid, signal.SIGTERM)  # main process and its DataLoader worker alike
        stdout, stderr = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 128 + signal.SIGTERM, stderr
    logged = len(log.read_text().splitlines())
    state = torch.load(run / STATE_FILE, weights_only=True)
    assert state["iteration"] == logged  # the step in flight finishes and is logged, then it saves
    assert f"stopped by SIGTERM at iteration {logged}" in stdout
    assert train_once(recipe, run, resume=True, iterations=state["iteration"] + 1) == 0
    assert torch.load(run / STATE_FILE, weights_only=True)["iteration"] == state["iteration"] + 1


def test_torchrun_two_cpu_processes_train_with_ddp_and_only_rank_0_writes(tmp_path, dataset, root):
    recipe = write_recipe(tmp_path / "r.yaml", dataset, iterations=3, val_every=3,
                          output=str(tmp_path / "ckpt" / "sna-tiny.pt"))
    run = tmp_path / "run"
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    res = subprocess.run([sys.executable, "-m", "torch.distributed.run", "--standalone", "--nproc_per_node=2",
                          "-m", "vmpc.cli.main", "train", str(recipe), "--out", str(run)],
                         cwd=root, env=env, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr[-3000:]
    meta = json.loads((tmp_path / "ckpt" / "sna-tiny.metrics.json").read_text())
    assert meta["world_size"] == 2 and meta["iterations"] == 3
    lines = [json.loads(line) for line in (run / "log.jsonl").read_text().splitlines()]
    assert [line["iteration"] for line in lines if "train/mse" in line] == [1, 2, 3]  # one writer
    assert torch.load(run / STATE_FILE, weights_only=True)["iteration"] == 3
    assert checkpoint.load(tmp_path / "ckpt" / "sna-tiny.pt").checkpoint_metadata["training"]["world_size"] == 2


def test_init_from_copies_the_tensors_that_fit_and_is_recorded(tmp_path, dataset):
    sna = write_recipe(tmp_path / "sna.yaml", dataset, output=str(tmp_path / "sna.pt"))
    assert train_once(sna, tmp_path / "sna-run") == 0
    source = torch.load(tmp_path / "sna.pt", weights_only=True)["state_dict"]
    dna_predictor = TINY_PREDICTOR.replace("sna", "dna") % SIZE_PX
    # no training step: what the run starts from is what its first state holds
    dna = write_recipe(tmp_path / "dna.yaml", dataset, predictor=dna_predictor, iterations=1, lr=1e-12,
                       init_from=str(tmp_path / "sna.pt"), output=str(tmp_path / "dna.pt"))
    assert train_once(dna, tmp_path / "dna-run") == 0
    trained = checkpoint.load(tmp_path / "dna.pt")
    record = trained.checkpoint_metadata["training"]["init_from"]
    assert record["predictor"] == "sna" and record["fresh"] == ["head.bias", "head.weight"]
    state = trained.state_dict()
    assert set(record["copied"]) == set(state) - {"head.bias", "head.weight"}
    for name in record["copied"]:  # Adam moves each weight by about lr: nothing visible at 1e-12
        torch.testing.assert_close(state[name], source[name], atol=1e-8, rtol=0)
    assert state["head.weight"].shape != source["head.weight"].shape  # DNA: one mask fewer
    # resumed, the record stays; a checkpoint that shares nothing is refused before a run folder exists
    assert train_once(dna, tmp_path / "dna-run", resume=True, iterations=2, force=True) == 0
    assert checkpoint.load(tmp_path / "dna.pt").checkpoint_metadata["training"]["init_from"] == record
    payload = torch.load(tmp_path / "dna.pt", weights_only=True)  # the same weights under other names
    payload["state_dict"] = {f"other.{name}": t for name, t in payload["state_dict"].items()}
    torch.save(payload, tmp_path / "renamed.pt")
    other = write_recipe(tmp_path / "other.yaml", dataset, predictor=dna_predictor,
                         init_from=str(tmp_path / "renamed.pt"))
    with pytest.raises(CheckpointError, match=r"^train.init_from: .*renamed.pt: its 'dna' weights share no tensor"):
        train_once(other, tmp_path / "other-run")
    assert not (tmp_path / "other-run").exists()
