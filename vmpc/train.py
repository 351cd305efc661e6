"""Predictor training: `vmpc train RECIPE [--data DIR] [--iterations N] [--resume] [--out DIR]`.

One code path for one process and for `torchrun --nproc_per_node=K` (DistributedDataParallel; gloo on CPU,
NCCL on GPU, detected from RANK/WORLD_SIZE). Batches are 15-step windows randomly shifted within the dataset's
episodes (paper: 30-step trajectories, batch 32, Adam lr 1e-3), with scheduled sampling after Finn et al. 2016.
Only rank 0 writes: the run folder (TensorBoard scalars, log.jsonl, prediction GIFs, train_state.pt, metrics.json)
and, at the end, the predictor checkpoint through vmpc.checkpoint.save plus a metrics JSON beside it.
"""

from __future__ import annotations

import json
import math
import os
import random
import signal
import time
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import torch
from pydantic import Field, field_validator

from vmpc.errors import CheckpointError, DataError, RecipeError, VmpcError
from vmpc.interfaces import ComponentConfig, path_field

STATE_FILE = "train_state.pt"
FINAL_FILE = "predictor.pt"  # the final checkpoint in the run folder when train.output is not set
STATE_FORMAT = "vmpc-train-state-1"


class TrainConfig(ComponentConfig):
    """The `train:` section of a recipe."""

    # Not an "input" path: `vmpc validate` must pass before the data is collected; train checks it exists.
    data: str = path_field("data/push-seen", kind="dataset", description="dataset folder (HDF5 shards)")
    iterations: int = Field(66000, ge=1, description="optimizer steps (paper: 66k)")
    batch_size: int = Field(32, ge=1, description="windows per step, summed over all processes")
    lr: float = Field(1e-3, gt=0, description="Adam learning rate")
    sequence_length: int = Field(15, ge=2, description="frames per training window (context + predicted)")
    sampling_k: float | None = Field(
        900.0, gt=1, description="scheduled sampling: P(ground truth) = k / (k + exp(i / k)) (Finn 2016); "
                                 "null feeds the model its own predictions from the start")
    sampling_reference_iterations: int | None = Field(
        66000, ge=1, description="rescale k so the ground-truth probability halves at the same fraction of "
                                 "the run as k does over this many iterations; null uses k as given")
    state_loss_weight: float = Field(1e-4, ge=0, description="weight of the end-effector state MSE")
    pixel_loss_weight: float = Field(
        0.0, ge=0, description="weight of the pixel-tracking loss: the expected distance (px) of each object's "
                               "moved one-hot map to its true pixel (labels from the data's pixels/); 0: the "
                               "paper's image loss only")
    val_fraction: float = Field(0.05, ge=0, lt=1, description="episodes held out for validation")
    val_windows: int = Field(256, ge=1, description="fixed validation windows evaluated each time")
    val_every: int = Field(1000, ge=1, description="validate every N iterations (and at the end)")
    num_workers: int = Field(1, ge=0, description="DataLoader worker processes per training process")
    threads: int | None = Field(None, ge=1, description="torch CPU threads per process (default: torch's, one "
                                                        "per core); 1 avoids stalls on a CPU shared with others")
    checkpoint_every: int = Field(500, ge=1, description="write the resumable train_state.pt every N iterations")
    log_every: int = Field(50, ge=1, description="TensorBoard / log.jsonl scalars every N iterations")
    gif_every: int = Field(2000, ge=0, description="prediction GIF with the pixel overlay every N (0: only at end)")
    bf16: bool = Field(False, description="autocast the forward pass to bfloat16")
    output: str | None = path_field(
        None, kind="output", description="final predictor checkpoint, a .metrics.json beside it (default: "
                                         "predictor.pt in the run folder); an existing file needs --force")

    @field_validator("output")
    @classmethod
    def _output_is_a_file(cls, value: str | None) -> str | None:
        if value is not None and not value.endswith(".pt"):
            raise ValueError(f"must be a .pt file path (got {value})")
        return value


# --------------------------------------------------------------------------------------------------- schedule

def scaled_sampling_k(k: float, iterations: int, reference_iterations: int | None) -> float:
    """k' such that P(ground truth) halves at the same fraction of an `iterations` run as k over the reference.

    P = k / (k + exp(i / k)) is 1/2 at i = k ln k, so solve k' ln k' = (iterations / reference) * k ln k."""
    if reference_iterations is None:
        return float(k)
    target = iterations / reference_iterations * k * math.log(k)
    lo, hi = 1.0, max(float(k), 2.0)
    while hi * math.log(hi) < target:
        hi *= 2
    for _ in range(100):  # bisection: k ln k is increasing for k >= 1
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if mid * math.log(mid) < target else (lo, mid)
    return (lo + hi) / 2


def ground_truth_probability(iteration: int, k: float | None) -> float:
    """Inverse-sigmoid decay of the probability of feeding a true frame instead of the model's own."""
    if k is None:
        return 0.0
    exponent = iteration / k
    return 0.0 if exponent > 700 else k / (k + math.exp(exponent))  # exp overflows past ~709


# ---------------------------------------------------------------------------------------------------- metrics

def psnr(mse: float) -> float:
    """Peak signal-to-noise ratio (dB) of images in [0, 1] from their mean squared error."""
    return 10.0 * math.log10(1.0 / max(mse, 1e-10))


class WindowLoss(torch.nn.Module):
    """The training objective as one module, so that DistributedDataParallel wraps a single forward().

    Predicts each window from the predictor's context frames; returns the loss, the image MSE, the state
    MSE (for predictors that also predict the end-effector state) and the copy-last-frame baseline."""

    def __init__(self, predictor, state_loss_weight: float = 0.0, bf16: bool = False,
                 pixel_loss_weight: float = 0.0):
        super().__init__()
        self.predictor = predictor
        self.state_loss_weight = state_loss_weight
        self.pixel_loss_weight = pixel_loss_weight
        self.bf16 = bf16

    def forward(self, image, state, actions, sampling_prob: float = 0.0, pixels=None) -> dict:
        # image (B, L, 3, H, W), state (B, L, S), actions (B, L, A); pixels (B, L, K, 3) row, col, visible
        c0 = self.predictor.context_frames
        target = image[:, c0:]  # (B, T, 3, H, W), T = L - C0
        track = pixels is not None and bool(pixels[:, c0 - 1, :, 2].any())
        p0 = start_maps(pixels[:, c0 - 1], image.shape[-2:]) if track else None  # (B, K, H, W)
        # The action at the last frame moves the arm past the window: L frames need L - 1 actions.
        inputs = (image[:, :c0], state[:, :c0], actions[:, :-1], p0)
        with torch.autocast(image.device.type, dtype=torch.bfloat16, enabled=self.bf16):
            if hasattr(self.predictor, "forward_with_states"):
                pred = self.predictor.forward_with_states(*inputs, ground_truth=image, ground_truth_states=state,
                                                          sampling_prob=sampling_prob)
            else:
                pred = self.predictor(*inputs, ground_truth=image, sampling_prob=sampling_prob)
        image_mse = torch.mean((pred.images.float() - target) ** 2)
        out = {"loss": image_mse, "mse": image_mse.detach()}
        pred_states = getattr(pred, "states", None)
        if pred_states is not None:
            state_mse = torch.mean((pred_states.float() - state[:, c0:]) ** 2)
            out["loss"] = image_mse + self.state_loss_weight * state_mse
            out["state_mse"] = state_mse.detach()
        if track:
            start = pixels[:, c0 - 1]  # (B, K, 3)
            dist_px = expected_distance_px(pred.pixel_dists.float(), pixels[:, c0:, :, :2])  # (B, T, K)
            valid = start[:, None, :, 2].expand_as(dist_px) > 0  # tracked from a visible start pixel
            pixel_dist = dist_px[valid].mean()
            out["pixel_dist_px"] = pixel_dist.detach()
            # stays put: the start pixel itself, to read the loss against
            out["copy_pixel_dist_px"] = torch.linalg.vector_norm(
                pixels[:, c0:, :, :2] - start[:, None, :, :2], dim=-1)[valid].mean()
            if self.pixel_loss_weight > 0:
                out["loss"] = out["loss"] + self.pixel_loss_weight * pixel_dist
        out["copy_last_mse"] = torch.mean((image[:, c0 - 1:c0] - target) ** 2)  # last context frame held still
        return out


def start_maps(labels, size_hw) -> torch.Tensor:
    """(B, K, 3) row, col, visible -> (B, K, H, W) one-hot maps at the visible pixels; an invisible label
    gets a uniform map (carried along, never scored)."""
    from vmpc.mpc import point_maps

    h, w = size_hw
    one_hot = point_maps(labels[..., :2].round(), size_hw)  # (B, K, H, W): an integer pixel gets all the mass
    visible = labels[..., 2, None, None] > 0
    return torch.where(visible, one_hot, torch.full_like(one_hot, 1.0 / (h * w)))


def expected_distance_px(maps, targets) -> torch.Tensor:
    """Expected Euclidean distance (px) of each map's mass to its target: maps (B, T, K, H, W),
    targets (B, T, K, 2) row, col -> (B, T, K). The planning cost `expected-distance`, against the truth."""
    h, w = maps.shape[-2:]
    rows = torch.arange(h, device=maps.device, dtype=maps.dtype).view(h, 1)
    cols = torch.arange(w, device=maps.device, dtype=maps.dtype).view(1, w)
    d = torch.sqrt((rows - targets[..., 0, None, None]) ** 2 + (cols - targets[..., 1, None, None]) ** 2 + 1e-6)
    return (maps * d).sum((-2, -1)) / maps.sum((-2, -1)).clamp_min(1e-12)


@torch.no_grad()
def evaluate(objective: WindowLoss, windows: dict, batch_size: int, device) -> dict:
    """Validation MSE/PSNR of free-running prediction (no ground truth fed) and of the copy-last baseline."""
    from vmpc.windows import to_model_batch

    was_training = objective.training
    objective.eval()
    n = windows["image"].shape[0]
    sums = {"mse": 0.0, "copy_last_mse": 0.0}
    tracked, tracked_n = {}, {}
    for start in range(0, n, batch_size):
        chunk = to_model_batch({k: v[start:start + batch_size] for k, v in windows.items()}, device)
        out = objective(chunk["image"], chunk["state"], chunk["actions"], 0.0, chunk.get("pixels"))
        for key in sums:
            sums[key] += float(out[key]) * chunk["image"].shape[0]
        for key in ("pixel_dist_px", "copy_pixel_dist_px"):  # (chunks without a visible label add nothing)
            if key in out:
                tracked[key] = tracked.get(key, 0.0) + float(out[key]) * chunk["image"].shape[0]
                tracked_n[key] = tracked_n.get(key, 0) + chunk["image"].shape[0]
    objective.train(was_training)
    mse, copy_mse = sums["mse"] / n, sums["copy_last_mse"] / n
    metrics = {"mse": mse, "psnr": psnr(mse), "copy_last_mse": copy_mse, "copy_last_psnr": psnr(copy_mse)}
    metrics.update({key: value / tracked_n[key] for key, value in tracked.items()})
    return metrics


# ------------------------------------------------------------------------------------------------ checkpoints

def atomic_torch_save(obj, path: Path) -> None:
    """torch.save through vmpc.files.write_atomic: a crash leaves the previous file, never half a file."""
    from vmpc.files import write_atomic

    write_atomic(Path(path), lambda f: torch.save(obj, f))


def rng_states() -> dict:
    np_state = np.random.get_state()
    return {
        "torch": torch.get_rng_state(),
        "cuda": torch.cuda.get_rng_state_all() if torch.cuda.is_available() else [],
        "numpy": {"keys": torch.from_numpy(np_state[1].astype(np.int64)), "pos": int(np_state[2]),
                  "has_gauss": int(np_state[3]), "cached_gaussian": float(np_state[4])},
        "python": random.getstate(),
    }


def set_rng_states(states: dict) -> None:
    torch.set_rng_state(states["torch"])
    if states["cuda"] and torch.cuda.is_available():
        torch.cuda.set_rng_state_all(states["cuda"])
    n = states["numpy"]
    np.random.set_state(("MT19937", n["keys"].numpy().astype(np.uint32), n["pos"], n["has_gauss"],
                         n["cached_gaussian"]))
    version, internal, gauss = states["python"]
    random.setstate((version, tuple(internal), gauss))


def load_train_state(path: Path, predictor_type: str, predictor_params: dict) -> dict:
    """Read a resumable training state, refusing one of another predictor or configuration."""
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
    except FileNotFoundError:
        raise CheckpointError(f"{path}: no training state to resume (train without --resume first)") from None
    except Exception as exc:  # truncated or foreign file: the user's to fix
        raise CheckpointError(f"{path}: not a readable training state ({type(exc).__name__}: {exc})") from None
    if not isinstance(state, dict) or state.get("format") != STATE_FORMAT:
        raise CheckpointError(f"{path}: not a vmpc training state (format {state.get('format')!r})"
                              if isinstance(state, dict) else f"{path}: not a vmpc training state")
    saved = state.get("predictor")
    if not isinstance(saved, dict) or not {"type", "params"} <= set(saved):
        raise CheckpointError(f"{path}: predictor: missing from the training state (a damaged file)")
    if saved["type"] != predictor_type:
        raise CheckpointError(f"{path}: is a training state of predictor '{saved['type']}', "
                              f"but the recipe trains '{predictor_type}'")
    from vmpc import registry
    from vmpc.checkpoint import runtime_fields

    # options that may change between a run and its resumption: they do not shape the weights
    runtime = {*runtime_fields(registry.get_class("predictor", predictor_type).Config), "checkpoint"}
    changed = sorted(k for k in set(saved["params"]) | set(predictor_params)
                     if k not in runtime and saved["params"].get(k) != predictor_params.get(k))
    if changed:
        raise CheckpointError(f"{path}: predictor '{predictor_type}' was trained with other options "
                              f"({', '.join(f'predictor.{k}' for k in changed)} differ)")
    return state


# -------------------------------------------------------------------------------------------- distributed

class Distributed:
    """Rank/world size from torchrun's environment; a 1-process 'world' when not launched by it."""

    def __init__(self, device_pref: str):
        self.world_size = int(os.environ.get("WORLD_SIZE", "1"))
        self.rank = int(os.environ.get("RANK", "0"))
        self.local_rank = int(os.environ.get("LOCAL_RANK", "0"))
        cuda = torch.cuda.is_available() if device_pref == "auto" else device_pref.startswith("cuda")
        if cuda and not torch.cuda.is_available():
            raise VmpcError(f"device: {device_pref} requested but CUDA is not available")
        if cuda:
            self.device = torch.device("cuda", self.local_rank) if device_pref in ("auto", "cuda") \
                else torch.device(device_pref)
            torch.cuda.set_device(self.device)
        else:
            self.device = torch.device("cpu")
        self.enabled = self.world_size > 1
        if self.enabled and not torch.distributed.is_initialized():
            torch.distributed.init_process_group(backend="nccl" if cuda else "gloo")

    @property
    def is_main(self) -> bool:
        return self.rank == 0

    def any(self, flag: bool) -> bool:
        """True on every rank if `flag` is true on any: all ranks must stop at the same iteration."""
        if not self.enabled:
            return flag
        t = torch.tensor([1.0 if flag else 0.0], device=self.device)
        torch.distributed.all_reduce(t, op=torch.distributed.ReduceOp.MAX)
        return bool(t.item() > 0)

    def barrier(self) -> None:
        if self.enabled:
            torch.distributed.barrier()

    def close(self) -> None:
        if self.enabled and torch.distributed.is_initialized():
            torch.distributed.destroy_process_group()


@contextmanager
def stop_on_signals():
    """SIGTERM/SIGINT set a flag the loop checks after each step (so the checkpoint is consistent); a second
    SIGINT interrupts at once."""
    received: list[int] = []

    def handler(signum, frame):
        if received and signum == signal.SIGINT:
            raise KeyboardInterrupt
        received.append(signum)

    previous = {s: signal.signal(s, handler) for s in (signal.SIGTERM, signal.SIGINT)}
    try:
        yield received
    finally:
        for s, h in previous.items():
            signal.signal(s, h)


def _ignore_signals_in_worker(worker_id: int) -> None:
    # A Ctrl-C or `kill -TERM -<pgid>` reaches the DataLoader workers too; let the main process decide when
    # to stop (it checkpoints first) instead of letting a dead worker abort the step.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)


# ---------------------------------------------------------------------------------------------------- media

def designated_pixel(image) -> tuple[int, int]:
    """(row, col) of the most salient pixel of one frame (3, H, W): the largest colour distance from the
    frame's median colour after a 5x5 blur, which lands on the object or the arm rather than on the table."""
    import torch.nn.functional as F

    blurred = F.avg_pool2d(image[None].float(), 5, stride=1, padding=2, count_include_pad=False)[0]
    median = blurred.flatten(1).median(dim=1).values[:, None, None]  # (3, 1, 1)
    contrast = (blurred - median).abs().sum(0)  # (H, W)
    index = int(contrast.argmax())
    return index // image.shape[-1], index % image.shape[-1]


@torch.no_grad()
def prediction_frames(model, window: dict, device, panel_px: int = 192) -> list[np.ndarray]:
    """Frames of a GIF for one window, labelled panels: truth | prediction | the designated pixel's map
    (see episode_panels). Context frames show the truth."""
    from vmpc.windows import to_model_batch

    batch = to_model_batch({k: v[:1] for k, v in window.items()}, device)
    images, c0 = batch["image"], model.context_frames
    _, length, _, height, width = images.shape
    row, col = designated_pixel(images[0, c0 - 1])
    start = torch.zeros(1, 1, height, width, device=device)  # (B, P, H, W) one-hot at the last context frame
    start[0, 0, row, col] = 1.0
    was_training = model.training
    model.eval()
    pred = model(images[:, :c0], batch["state"][:, :c0], batch["actions"][:, :-1], start)
    model.train(was_training)
    predicted = torch.cat([images[:, :c0], pred.images.float().clamp(0, 1)], dim=1)[0]  # (L, 3, H, W)
    dists = torch.cat([start[:, None].expand(1, c0, 1, height, width), pred.pixel_dists.float()], dim=1)
    truth = (images[0].permute(0, 2, 3, 1).cpu().numpy() * 255).round().astype(np.uint8)  # (L, H, W, 3)
    guess = (predicted.permute(0, 2, 3, 1).cpu().numpy() * 255).round().astype(np.uint8)
    maps = dists[0].cpu().numpy()  # (L, 1, H, W)
    return episode_panels(truth, guess, maps, c0, max(1, panel_px // height))[:length]


def episode_panels(truth, predicted, maps, context: int, scale: int) -> list[np.ndarray]:
    """GIF frames of labelled panels: the true frame, the predicted one, and the designated pixel's predicted
    map on the grey prediction (report.overlay_pixel_dists: its own colour, scaled to its maximum, a ring at
    its expected position), for frames (L, H, W, 3) uint8 and maps (L, P, H, W)."""
    from vmpc import report

    frames = []
    for t in range(len(truth)):
        step = f"t={t}" + (" (context)" if t < context else "")
        panels = [report.caption(report.upscale(truth[t], scale), f"truth {step}"),
                  report.caption(report.upscale(predicted[t], scale), "prediction"),
                  report.caption(report.overlay_pixel_dists(predicted[t], maps[t], scale), "designated pixel map")]
        frames.append(report.grid([panels]))
    return frames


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

def main_train(recipe, args) -> int:
    """`vmpc train`: returns 0 when training completed, 128 + signal number when stopped by SIGTERM/SIGINT
    (after writing a resumable state)."""
    from vmpc.recipe import section_params
    if "predictor" not in recipe.data:
        raise RecipeError(f"{recipe.path}: predictor: section missing (e.g. `predictor: {{type: sna}}`)")
    overrides = []  # --data and --iterations go into the recipe, so the run folder's recipe.yaml is what ran
    if getattr(args, "data", None):
        overrides.append(f"train.data={Path(args.data).resolve()}")
    if getattr(args, "iterations", None) is not None:
        overrides.append(f"train.iterations={args.iterations}")
    if overrides:
        recipe = recipe.with_overrides(overrides)
    cfg = recipe.config("train")
    out = getattr(args, "out", None)
    resume = bool(getattr(args, "resume", False))
    # A resumed run may rewrite its own run folder's checkpoint (training on for longer), nothing else.
    fresh_out = out and not resume and not (Path(out) / STATE_FILE).exists()  # else _run_dir says what is there
    target = Path(cfg.output) if cfg.output else (Path(out) / FINAL_FILE if fresh_out else None)
    if target is not None and target.exists() and not getattr(args, "force", False):
        key = "train.output" if cfg.output else "--out"
        raise CheckpointError(f"{recipe.path}: {key}: {target} already exists (add --force to overwrite it, "
                              "or choose another path)")
    predictor_type = recipe.data["predictor"]["type"]
    try:
        dist = Distributed(str(recipe.data.get("device", "auto")))
    except VmpcError as exc:
        raise RecipeError(f"{recipe.path}: {exc}") from None
    try:
        return train(cfg, lambda: recipe.build("predictor"), predictor_type, section_params(recipe, "predictor"),
                     lambda: _run_dir(recipe, getattr(args, "out", None), resume, dist), seed=recipe.seed,
                     resume=resume, dist=dist)
    finally:
        dist.close()


def check_train_recipe(recipe) -> None:
    """`vmpc validate` of a training recipe: a predictor section, and a dataset folder that is there."""
    if "predictor" not in recipe.data:
        raise RecipeError(f"{recipe.path}: predictor: section missing (e.g. `predictor: {{type: sna}}`)")
    data = Path(recipe.config("train").data)
    if not (data / "manifest.json").is_file():
        what = "dataset folder not found" if not data.exists() else "not a dataset folder (no manifest.json)"
        raise RecipeError(f"{recipe.path}: train.data: {what}: {data} (collect one with `vmpc collect`)")


def _run_dir(recipe, out, resume: bool, dist: Distributed) -> Path:
    if resume and out is None:  # the newest run of this recipe that left a training state
        states = sorted(Path("runs").glob(f"{recipe.name}-*/{STATE_FILE}"), key=lambda p: p.stat().st_mtime)
        if not states:
            raise CheckpointError(f"runs/{recipe.name}-*/{STATE_FILE}: no training state to resume "
                                  "(pass --out RUN_DIR)")
        out = states[-1].parent
    if resume and not (Path(out) / STATE_FILE).exists():
        raise CheckpointError(f"{Path(out) / STATE_FILE}: no training state to resume")
    if not resume and out is not None and (Path(out) / STATE_FILE).exists():  # never overwrite progress
        raise CheckpointError(f"{Path(out) / STATE_FILE}: a training run is already here "
                              "(add --resume to continue it, or choose another --out)")
    if dist.is_main:
        return recipe.run_dir(out)
    return Path(out or ".")  # other ranks never write; they read the state on resume, when `out` is known


def _open_data(cfg: TrainConfig, verify: bool):
    from vmpc.data import open_dataset

    if not Path(cfg.data).is_dir():
        raise DataError(f"{cfg.data}: dataset folder not found (collect one with `vmpc collect` or pass --data)")
    return open_dataset(cfg.data, verify=verify)


def _model_image_size(model) -> int | None:
    size = getattr(model, "image_size", None)
    if size is None:
        size = getattr(getattr(model, "config", None), "image_size", None)
    return None if size is None else int(size)


def train(cfg: TrainConfig, build_model, predictor_type: str, predictor_params: dict, run_dir, *,
          seed: int = 0, resume: bool = False, dist: Distributed | None = None) -> int:
    """The training loop (see the module docstring). `build_model()` returns a fresh predictor; `run_dir`
    is a folder or a function making it (called once the inputs are checked, so a bad input leaves nothing).
    Returns 0 when done, 128 + the signal number when stopped by SIGTERM/SIGINT (state saved)."""
    from tqdm import tqdm

    from vmpc.windows import (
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

    dist = dist or Distributed("auto")
    device, started = dist.device, time.time()
    if cfg.batch_size % dist.world_size:
        raise VmpcError(f"train.batch_size: {cfg.batch_size} does not split over {dist.world_size} processes")

    if cfg.threads is not None:
        torch.set_num_threads(cfg.threads)
    ds = _open_data(cfg, verify=dist.is_main)  # one verification is enough
    torch.manual_seed(seed)  # the same initial weights on every rank (DDP also broadcasts rank 0's)
    model = build_model().to(device)
    model_size = _model_image_size(model)
    if model_size is not None and ds.image_size != model_size:
        raise DataError(f"{cfg.data}: images are {ds.image_size}x{ds.image_size} px but predictor "
                        f"'{predictor_type}' takes {model_size}x{model_size} (set predictor.image_size)")
    length = cfg.sequence_length
    if length <= model.context_frames:
        raise VmpcError(f"train.sequence_length: must exceed the predictor's {model.context_frames} "
                        f"context frames (got {length})")
    lengths = episode_lengths(ds.episodes)
    if int(lengths.min()) < length:
        raise DataError(f"{cfg.data}: an episode has {int(lengths.min())} frames, fewer than "
                        f"train.sequence_length {length}")
    train_ids, val_ids = split_episodes([key for _, key in ds.episodes], cfg.val_fraction)
    run_dir = Path(run_dir() if callable(run_dir) else run_dir)

    objective = WindowLoss(model, cfg.state_loss_weight, cfg.bf16, cfg.pixel_loss_weight)
    optimizer = torch.optim.Adam(model.parameters(), lr=cfg.lr)
    start, val_metrics = 0, None
    if resume:
        state = load_train_state(run_dir / STATE_FILE, predictor_type, predictor_params)
        model.load_state_dict(state["model"])
        optimizer.load_state_dict(state["optimizer"])
        for group in optimizer.param_groups:  # the recipe's rate applies from here on (lower it to anneal)
            group["lr"] = cfg.lr
        start, val_metrics = int(state["iteration"]), state.get("val")
    if resume and dist.is_main:
        set_rng_states(state["rng"])
    else:  # scheduled-sampling draws differ across ranks and across resumptions
        torch.manual_seed(mixed_seed("train", seed, dist.rank, start))
    step_objective = objective
    if dist.enabled:
        step_objective = torch.nn.parallel.DistributedDataParallel(
            objective, device_ids=[device] if device.type == "cuda" else None)

    windows = EpisodeWindows(ds, length)
    loader = torch.utils.data.DataLoader(
        windows, num_workers=cfg.num_workers, pin_memory=device.type == "cuda",
        batch_sampler=WindowBatches(lengths, train_ids, cfg.batch_size // dist.world_size, length, seed,
                                    start, cfg.iterations, dist.rank),
        worker_init_fn=_ignore_signals_in_worker if cfg.num_workers else None,
        # Its own generator: starting an iterator must not draw from the global RNG that scheduled
        # sampling uses, or a resumed run would diverge from an uninterrupted one.
        generator=torch.Generator().manual_seed(mixed_seed("loader", seed, dist.rank, start)))
    val_set = gif_window = None
    if dist.is_main:
        if val_ids:
            val_set = windows.collate(fixed_windows(lengths, val_ids, cfg.val_windows, length))
        # The GIF shows the first validation window (a training one when nothing is held out).
        gif_window = windows.collate(fixed_windows(lengths, val_ids, 1, length) if val_ids else
                                     sample_windows(lengths, train_ids, 1, length, batch_generator(seed, -1, 0)))
    k = None if cfg.sampling_k is None else scaled_sampling_k(cfg.sampling_k, cfg.iterations,
                                                              cfg.sampling_reference_iterations)

    def save_state(iteration: int) -> None:
        atomic_torch_save({"format": STATE_FORMAT, "iteration": iteration, "model": model.state_dict(),
                           "optimizer": optimizer.state_dict(), "rng": rng_states(), "val": val_metrics,
                           "predictor": {"type": predictor_type, "params": predictor_params}},
                          run_dir / STATE_FILE)

    def save_gif(iteration: int) -> None:
        from vmpc.report import write_gif

        write_gif(run_dir / f"prediction-{iteration:07d}.gif", prediction_frames(model, gif_window, device), 0.25)

    log = ScalarLog(run_dir) if dist.is_main else None
    progress = tqdm(total=cfg.iterations, initial=start, desc=f"train {predictor_type}", unit="it",
                    disable=not dist.is_main, dynamic_ncols=True)
    means = RunningMeans()
    iteration, stopped_by = start, None
    with stop_on_signals() as received:
        batches = iter(loader)
        while iteration < cfg.iterations:
            if dist.any(bool(received)):  # every rank stops after the same step
                stopped_by = received[0] if received else signal.SIGTERM
                break
            batch = to_model_batch(next(batches), device)
            sampling_prob = ground_truth_probability(iteration, k)
            out = step_objective(batch["image"], batch["state"], batch["actions"], sampling_prob, batch.get("pixels"))
            optimizer.zero_grad(set_to_none=True)
            out["loss"].backward()
            optimizer.step()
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
            if val_set is not None and (iteration % cfg.val_every == 0 or iteration == cfg.iterations):
                val_metrics = evaluate(objective, val_set, cfg.batch_size, device)
                log.log(iteration, {f"val/{key}": value for key, value in val_metrics.items()})
            if iteration % cfg.checkpoint_every == 0:
                save_state(iteration)
            if cfg.gif_every and iteration % cfg.gif_every == 0:
                save_gif(iteration)
        del batches  # shut the DataLoader workers down before the final writes
    progress.close()
    if dist.is_main:
        save_state(iteration)
        if stopped_by is not None:
            print(f"vmpc train: stopped by {signal.Signals(stopped_by).name} at iteration {iteration}; "
                  f"state saved to {run_dir / STATE_FILE} (continue with --resume --out {run_dir})", flush=True)
        else:
            if val_set is not None and val_metrics is None:  # resumed a finished run: nothing validated yet
                val_metrics = evaluate(objective, val_set, cfg.batch_size, device)
            save_gif(iteration)
            _save_final(model, cfg, run_dir, {
                "predictor": predictor_type, "iterations": iteration, "dataset": str(cfg.data),
                "dataset_episodes": len(ds), "train_episodes": len(train_ids), "val_episodes": len(val_ids),
                "env": ds.manifest.get("env"),  # what `vmpc run` checks a recipe's env against
                "batch_size": cfg.batch_size, "sequence_length": length, "lr": cfg.lr, "sampling_k": k,
                "seed": seed, "world_size": dist.world_size, "device": str(device),
                "wall_s": round(time.time() - started, 1), "val": val_metrics})
        log.close()
    dist.barrier()
    return 0 if stopped_by is None else 128 + int(stopped_by)


class RunningMeans:
    """Means of the step metrics since the last report, and the iterations per second over that span."""

    def __init__(self):
        self.reset()

    def reset(self) -> None:
        self.sums, self.steps, self.since = {}, 0, time.time()

    def add(self, out: dict) -> None:
        for key in ("mse", "state_mse", "copy_last_mse", "pixel_dist_px", "copy_pixel_dist_px"):
            if key in out:  # summed as tensors: no device sync per step
                self.sums[key] = self.sums.get(key, 0.0) + out[key].detach().float()
        self.steps += 1

    def scalars(self, prefix: str) -> dict:
        means = {key: float(value) / self.steps for key, value in self.sums.items()}
        scalars = {f"{prefix}/{key}": value for key, value in means.items()}
        scalars[f"{prefix}/psnr"] = psnr(means["mse"])
        scalars[f"{prefix}/copy_last_psnr"] = psnr(means["copy_last_mse"])
        scalars[f"{prefix}/it_per_s"] = self.steps / max(time.time() - self.since, 1e-9)
        self.reset()
        return scalars


def _save_final(model, cfg: TrainConfig, run_dir: Path, training: dict) -> None:
    """The predictor checkpoint (vmpc.checkpoint.save) and the metrics JSON beside it and in the run folder,
    then one line saying where it went and how it scored against copying the last frame."""
    from vmpc.checkpoint import save
    from vmpc.files import write_json_atomic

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
