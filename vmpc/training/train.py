"""Predictor training: `vmpc train RECIPE [--data DIR] [--iterations N] [--resume] [--out DIR]`.

One code path for one process and for `torchrun --nproc_per_node=K` (DistributedDataParallel; gloo on CPU,
NCCL on GPU, detected from RANK/WORLD_SIZE). Batches are 15-step windows randomly shifted within the dataset's
episodes (paper: 30-step trajectories, batch 32, Adam lr 1e-3), with scheduled sampling after Finn et al. 2016.
Only rank 0 writes: the run folder (TensorBoard scalars, log.jsonl, prediction GIFs, train_state.pt, metrics.json)
and, at the end, the predictor checkpoint through vmpc.checkpoint.save plus a metrics JSON beside it.
"""

from __future__ import annotations

import json
import signal
import time
from pathlib import Path

import numpy as np
import torch

from vmpc.data.augment import random_hue
from vmpc.data.windows import (
    ConcatEpisodes,
    EpisodeWindows,
    WindowBatches,
    batch_generator,
    episode_lengths,
    fixed_windows,
    mixed_seed,
    sample_windows,
    split_episodes,
    to_model_batch,
)
from vmpc.errors import CheckpointError, DataError, RecipeError, VmpcError
from vmpc.files import write_json_atomic
from vmpc.interfaces import attr_of
from vmpc.reporting.drawing import write_gif
from vmpc.reporting.report import prediction_frames
from vmpc.runtime.log import show_progress
from vmpc.training.config import TrainConfig, ground_truth_probability, scaled_sampling_k
from vmpc.training.loss import RunningMeans, WindowLoss, evaluate
from vmpc.training.state import (
    STATE_FILE,
    STATE_FORMAT,
    Distributed,
    atomic_torch_save,
    ignore_signals_in_worker,
    load_train_state,
    rng_states,
    set_rng_states,
    stop_on_signals,
)

FINAL_FILE = "predictor.pt"  # the final checkpoint in the run folder when train.output is not set


class ScalarLog:
    """TensorBoard scalars plus the same numbers as JSON lines (readable without TensorBoard)."""

    def __init__(self, run_dir: Path):
        from torch.utils.tensorboard import SummaryWriter

        self.writer = SummaryWriter(str(run_dir / "tensorboard"))
        self.lines = open(run_dir / "log.jsonl", "a")

    def log(self, iteration: int, scalars: dict) -> None:
        for key, value in scalars.items():
            self.writer.add_scalar(key, value, iteration)
        self.lines.write(json.dumps({"iteration": iteration, **scalars}) + "\n")
        self.lines.flush()

    def close(self) -> None:
        self.writer.close()
        self.lines.close()


# ------------------------------------------------------------------------------------------------ the command


def check_train_recipe(recipe) -> None:
    """`vmpc validate` of a training recipe: a predictor section, and a dataset folder that is there."""
    if "predictor" not in recipe.data:
        raise RecipeError(f"{recipe.path}: predictor: section missing (e.g. `predictor: {{type: sna}}`)")
    train = recipe.config("train")
    folders = [("train.data", train.data)] + [(train.mix_key(i), folder)
                                              for i, folder in enumerate(train.mix_folders)]
    for key, data in folders:
        data = Path(data)
        if not (data / "manifest.json").is_file():
            what = "dataset folder not found" if not data.exists() else "not a dataset folder (no manifest.json)"
            raise RecipeError(f"{recipe.path}: {key}: {what}: {data} (collect one with `vmpc collect`)")


def _open_data(cfg: TrainConfig, verify: bool):
    from vmpc.data.shards import open_dataset  # lazy: h5py

    if not Path(cfg.data).is_dir():
        raise DataError(f"{cfg.data}: dataset folder not found (collect one with `vmpc collect` or pass --data)")
    return open_dataset(cfg.data, verify=verify)


def _open_mix(cfg: TrainConfig, ds, verify: bool) -> list:
    """train.mix_data's folders, opened: datasets of the same env (and image size) as train.data. Only the
    scenes may differ (which objects: SCENE_FIELDS and the catalogue entries they draw from), not how the env
    renders or moves."""
    from vmpc.data.shards import open_dataset  # lazy: h5py

    mixes = []
    for i, folder in enumerate(cfg.mix_folders):
        key = cfg.mix_key(i)
        if not Path(folder).is_dir():
            raise DataError(f"{folder}: {key}: dataset folder not found")
        mix = open_dataset(folder, verify=verify)
        for part in ("env", "env_details", "image_size"):
            if _without_scene(mix.manifest.get(part)) != _without_scene(ds.manifest.get(part)):
                raise DataError(f"{folder}: {key}: its {part} differs from train.data's ({cfg.data}); both "
                                "folders must come from the same env (only its objects may differ)")
        mixes.append(mix)
    return mixes


def _without_scene(section):
    """A manifest's env section (or env_details) without what only chooses the scene's objects."""
    from vmpc.checkpoint import SCENE_FIELDS  # lazy: torch

    if not isinstance(section, dict):
        return section
    section = {key: value for key, value in section.items() if key not in SCENE_FIELDS}
    if isinstance(section.get("config"), dict):  # env_details: {"env", "config", "objects"}
        section["config"] = _without_scene(section["config"])
    return section


def _model_image_size(model) -> int | None:
    size = attr_of(model, "image_size")
    return None if size is None else int(size)


class _Run:
    """One training run once its inputs are checked: the model, objective and optimizer (restored on
    resumption), the batch loader from the start iteration on, and rank 0's validation and GIF windows."""

    def __init__(self, cfg: TrainConfig, build_model, predictor_type: str, predictor_params: dict, run_dir,
                 seed: int, resume: bool, dist: Distributed):
        self.cfg, self.dist, self.seed = cfg, dist, seed
        self.predictor_type, self.predictor_params = predictor_type, predictor_params
        self.ds = _open_data(cfg, verify=dist.is_main)  # one verification is enough
        torch.manual_seed(seed)  # the same initial weights on every rank (DDP also broadcasts rank 0's)
        self.model = build_model().to(dist.device)
        self.init_from = None  # what `train.init_from` gave this run (recorded in the final checkpoint)
        if cfg.init_from and not resume:  # before the run folder exists: a bad file leaves nothing behind
            self.init_from = initialise_from(self.model, cfg.init_from, verbose=dist.is_main)
        self.lengths = self._check_inputs()
        self.train_ids, self.val_ids = split_episodes([key for _, key in self.ds.episodes], cfg.val_fraction)
        self.mix_groups, source = [], self.ds
        if cfg.mix_folders:  # every episode of the mixed-in folders trains; validation stays on `data`'s
            mixes = _open_mix(cfg, self.ds, verify=dist.is_main)
            source = ConcatEpisodes(self.ds, *mixes)
            parts = [source.ids(part) for part in range(1, len(mixes) + 1)]
            # one group of episodes per share: every folder pooled under one mix_share, or one folder each
            self.mix_groups = [sum(parts, [])] if len(cfg.mix_shares) == 1 else parts
            self.lengths = np.concatenate([self.lengths] + [
                self._check_lengths(mix, folder) for mix, folder in zip(mixes, cfg.mix_folders, strict=True)])
        self.run_dir = Path(run_dir() if callable(run_dir) else run_dir)
        self.objective = WindowLoss(self.model, cfg.state_loss_weight, cfg.bf16, cfg.pixel_loss_weight)
        self.optimizer = torch.optim.Adam(self.model.parameters(), lr=cfg.lr)
        self.start, self.val_metrics = 0, None
        if resume:
            self._restore()
        else:  # scheduled-sampling draws differ across ranks and across resumptions
            torch.manual_seed(mixed_seed("train", seed, dist.rank, 0))
        self.step_objective = self.objective
        if dist.enabled:
            device = dist.device
            self.step_objective = torch.nn.parallel.DistributedDataParallel(
                self.objective, device_ids=[device] if device.type == "cuda" else None)
        self.windows = EpisodeWindows(source, cfg.sequence_length)
        self.loader = self._loader(seed)
        self.val_set = self.gif_window = None
        if dist.is_main:
            self._fixed_windows(seed)
        self.k = None if cfg.sampling_k is None else scaled_sampling_k(cfg.sampling_k, cfg.iterations,
                                                                       cfg.sampling_reference_iterations)

    def _check_inputs(self) -> np.ndarray:
        cfg, model, ds = self.cfg, self.model, self.ds
        model_size = _model_image_size(model)
        if model_size is not None and ds.image_size != model_size:
            raise DataError(f"{cfg.data}: images are {ds.image_size}x{ds.image_size} px but predictor "
                            f"'{self.predictor_type}' takes {model_size}x{model_size} (set predictor.image_size)")
        length = cfg.sequence_length
        if length <= model.context_frames:
            raise VmpcError(f"train.sequence_length: must exceed the predictor's {model.context_frames} "
                            f"context frames (got {length})")
        return self._check_lengths(ds, cfg.data)

    def _check_lengths(self, ds, folder) -> np.ndarray:
        lengths, length = episode_lengths(ds.episodes), self.cfg.sequence_length
        if int(lengths.min()) < length:
            raise DataError(f"{folder}: an episode has {int(lengths.min())} frames, fewer than "
                            f"train.sequence_length {length}")
        return lengths

    def _restore(self) -> None:
        state = load_train_state(self.run_dir / STATE_FILE, self.predictor_type, self.predictor_params)
        self.model.load_state_dict(state["model"])
        self.optimizer.load_state_dict(state["optimizer"])
        for group in self.optimizer.param_groups:  # the recipe's rate applies from here on (lower it to anneal)
            group["lr"] = self.cfg.lr
        self.start, self.val_metrics = int(state["iteration"]), state.get("val")
        self.init_from = state.get("init_from")
        if self.dist.is_main:
            set_rng_states(state["rng"])
        else:
            torch.manual_seed(mixed_seed("train", self.seed, self.dist.rank, self.start))

    def _loader(self, seed: int):
        cfg, dist = self.cfg, self.dist
        return torch.utils.data.DataLoader(
            self.windows, num_workers=cfg.num_workers, pin_memory=dist.device.type == "cuda",
            batch_sampler=WindowBatches(self.lengths, self.train_ids, cfg.batch_size // dist.world_size,
                                        cfg.sequence_length, seed, self.start, cfg.iterations, dist.rank,
                                        mix_groups=list(zip(self.mix_groups, cfg.mix_shares, strict=True))
                                        if self.mix_groups else []),
            worker_init_fn=ignore_signals_in_worker if cfg.num_workers else None,
            # Its own generator: starting an iterator must not draw from the global RNG that scheduled
            # sampling uses, or a resumed run would diverge from an uninterrupted one.
            generator=torch.Generator().manual_seed(mixed_seed("loader", seed, dist.rank, self.start)))

    def _fixed_windows(self, seed: int) -> None:
        lengths, length, val_ids = self.lengths, self.cfg.sequence_length, self.val_ids
        if val_ids:
            self.val_set = self.windows.collate(fixed_windows(lengths, val_ids, self.cfg.val_windows, length))
        # The GIF shows the first validation window (a training one when nothing is held out).
        self.gif_window = self.windows.collate(
            fixed_windows(lengths, val_ids, 1, length) if val_ids else
            sample_windows(lengths, self.train_ids, 1, length, batch_generator(seed, -1, 0)))

    def validate(self) -> dict:
        self.val_metrics = evaluate(self.objective, self.val_set, self.cfg.batch_size, self.dist.device)
        return self.val_metrics

    def save_state(self, iteration: int) -> None:
        atomic_torch_save({"format": STATE_FORMAT, "iteration": iteration, "model": self.model.state_dict(),
                           "optimizer": self.optimizer.state_dict(), "rng": rng_states(), "val": self.val_metrics,
                           "predictor": {"type": self.predictor_type, "params": self.predictor_params},
                           "init_from": self.init_from},
                          self.run_dir / STATE_FILE)

    def save_gif(self, iteration: int) -> None:
        write_gif(self.run_dir / f"prediction-{iteration:07d}.gif",
                  prediction_frames(self.model, self.gif_window, self.dist.device), 0.25)

    def step(self, batch: dict, iteration: int) -> tuple[dict, float]:
        batch = to_model_batch(batch, self.dist.device)
        batch["image"] = random_hue(batch["image"], self.cfg.hue_augment)
        sampling_prob = ground_truth_probability(iteration, self.k)
        out = self.step_objective(batch["image"], batch["state"], batch["actions"], sampling_prob,
                                  batch.get("pixels"))
        self.optimizer.zero_grad(set_to_none=True)
        out["loss"].backward()
        self.optimizer.step()
        return out, sampling_prob


def train(cfg: TrainConfig, build_model, predictor_type: str, predictor_params: dict, run_dir, *,
          seed: int = 0, resume: bool = False, dist: Distributed | None = None) -> int:
    """The training loop (see the module docstring). `build_model()` returns a fresh predictor; `run_dir`
    is a folder or a function making it (called once the inputs are checked, so a bad input leaves nothing).
    Returns 0 when done, 128 + the signal number when stopped by SIGTERM/SIGINT (state saved)."""
    dist = dist or Distributed("auto")
    started = time.time()
    if cfg.batch_size % dist.world_size:
        raise VmpcError(f"train.batch_size: {cfg.batch_size} does not split over {dist.world_size} processes")
    if cfg.threads is not None:
        torch.set_num_threads(cfg.threads)
    run = _Run(cfg, build_model, predictor_type, predictor_params, run_dir, seed, resume, dist)
    iteration, stopped_by = _loop(run)
    if dist.is_main:
        _finish(run, iteration, stopped_by, seed, started)
    dist.barrier()
    return 0 if stopped_by is None else 128 + int(stopped_by)


def _loop(run: _Run) -> tuple[int, int | None]:
    """Steps until the recipe's iterations or a stop signal; rank 0 logs, validates and checkpoints."""
    from tqdm import tqdm

    cfg, dist = run.cfg, run.dist
    log = ScalarLog(run.run_dir) if dist.is_main else None
    progress = tqdm(total=cfg.iterations, initial=run.start, desc=f"train {run.predictor_type}", unit="it",
                    disable=not (dist.is_main and show_progress()), dynamic_ncols=True)
    means = RunningMeans()
    iteration, stopped_by = run.start, None
    try:
        with stop_on_signals() as received:
            batches = iter(run.loader)
            while iteration < cfg.iterations:
                if dist.any(bool(received)):  # every rank stops after the same step
                    stopped_by = received[0] if received else signal.SIGTERM
                    break
                out, sampling_prob = run.step(next(batches), iteration)
                iteration += 1
                if not dist.is_main:
                    continue
                means.add(out)
                progress.update(1)
                if iteration % cfg.log_every == 0 or iteration == cfg.iterations:
                    scalars = means.scalars("train") | {"train/ground_truth_prob": sampling_prob}
                    log.log(iteration, scalars)
                    progress.set_postfix(mse=f"{scalars['train/mse']:.5f}", psnr=f"{scalars['train/psnr']:.1f}",
                                         p_gt=f"{sampling_prob:.2f}")
                if run.val_set is not None and (iteration % cfg.val_every == 0 or iteration == cfg.iterations):
                    log.log(iteration, {f"val/{key}": value for key, value in run.validate().items()})
                if iteration % cfg.checkpoint_every == 0:
                    run.save_state(iteration)
                if cfg.gif_every and iteration % cfg.gif_every == 0:
                    run.save_gif(iteration)
            del batches  # shut the DataLoader workers down before the final writes
    finally:
        progress.close()
        if log is not None:
            log.close()
    return iteration, stopped_by


def _finish(run: _Run, iteration: int, stopped_by: int | None, seed: int, started: float) -> None:
    """Rank 0's last writes: the state, then (unless stopped) the final GIF, checkpoint and metrics."""
    run.save_state(iteration)
    if stopped_by is not None:
        print(f"vmpc train: stopped by {signal.Signals(stopped_by).name} at iteration {iteration}; "
              f"state saved to {run.run_dir / STATE_FILE} (continue with --resume --out {run.run_dir})", flush=True)
        return
    if run.val_set is not None and run.val_metrics is None:  # resumed a finished run: nothing validated yet
        run.validate()
    run.save_gif(iteration)
    cfg, dist = run.cfg, run.dist
    _save_final(run.model, cfg, run.run_dir, {
        "predictor": run.predictor_type, "iterations": iteration, "dataset": str(cfg.data),
        "dataset_episodes": len(run.ds), "train_episodes": len(run.train_ids), "val_episodes": len(run.val_ids),
        **({"mix_data": cfg.mix_data, "mix_episodes": sum(map(len, run.mix_groups)), "mix_share": cfg.mix_share}
           if cfg.mix_folders else {}),
        "env": run.ds.manifest.get("env"),  # what `vmpc run` checks a recipe's env against
        "batch_size": cfg.batch_size, "sequence_length": cfg.sequence_length, "lr": cfg.lr, "sampling_k": run.k,
        "seed": seed, "world_size": dist.world_size, "device": str(dist.device),
        "wall_s": round(time.time() - started, 1), "val": run.val_metrics,
        **({"init_from": run.init_from} if run.init_from else {})})


def initialise_from(model, path, verbose: bool = True) -> dict:
    """Copy into `model` every tensor of the checkpoint at `path` whose name and shape match its own; the
    rest keep their fresh initialisation. -> {"checkpoint", "predictor", "copied", "fresh"} (tensor names).
    A checkpoint that shares no tensor with the model is a CheckpointError naming `train.init_from`."""
    from vmpc.weights import read  # lazy: torch

    ckpt = read(path)
    own = model.state_dict()
    copied = {name: tensor for name, tensor in ckpt["state_dict"].items()
              if name in own and tuple(own[name].shape) == tuple(tensor.shape)}
    if not copied:
        raise CheckpointError(f"train.init_from: {path}: its '{ckpt['name']}' weights share no tensor (name "
                              "and shape) with this predictor")
    model.load_state_dict(copied, strict=False)
    fresh = sorted(set(own) - set(copied))
    if verbose:
        share = sum(own[name].numel() for name in copied) / max(1, sum(t.numel() for t in own.values()))
        print(f"vmpc train: started from {path} ({ckpt['name']}): {len(copied)} of {len(own)} tensors, "
              f"{share:.1%} of the weights; fresh: {', '.join(fresh) or 'none'}", flush=True)
    return {"checkpoint": str(path), "predictor": ckpt["name"], "copied": sorted(copied), "fresh": fresh}


def _save_final(model, cfg: TrainConfig, run_dir: Path, training: dict) -> None:
    """The predictor checkpoint (vmpc.checkpoint.save) and the metrics JSON beside it and in the run folder,
    then one line saying where it went and how it scored against copying the last frame."""
    from vmpc.checkpoint import save  # lazy: torch

    output = Path(cfg.output) if cfg.output else run_dir / FINAL_FILE
    save(model, output, {"training": training})
    for path in (output.with_suffix(".metrics.json"), run_dir / "metrics.json"):
        write_json_atomic(path, training, indent=2)
    val = training.get("val") or {}
    score = (f"val PSNR {val['psnr']:.2f} dB vs copy-last {val['copy_last_psnr']:.2f} dB"
             if "psnr" in val and "copy_last_psnr" in val else "no validation episodes")
    if "pixel_dist_px" in val:
        score += f", tracked pixels {val['pixel_dist_px']:.2f} px off vs {val['copy_pixel_dist_px']:.2f} standing still"
    n = training["iterations"]
    print(f"vmpc train: wrote {output} after {n} iteration{'' if n == 1 else 's'} ({score})", flush=True)
