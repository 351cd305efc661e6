"""The `train:` section of a training recipe, and the scheduled-sampling schedule it sets."""

from __future__ import annotations

import math

from pydantic import Field, field_validator

from vmpc.interfaces import ComponentConfig, path_field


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
    hue_augment: float = Field(
        0.0, ge=0, le=1, description="share of training windows whose colours are turned by a random hue "
                                     "rotation (vmpc.data.augment; greys kept), so that unseen colours move like "
                                     "seen ones; 0: none (the paper)")
    mix_data: str | list[str] | None = path_field(
        None, kind="dataset", description="another dataset folder of the same env, or a list of them (a planner's "
                                          "practice episodes, recipes/collect_practice.yaml; the varied objects, "
                                          "recipes/collect_varied.yaml) that every batch mixes in; all their "
                                          "episodes train, validation stays on `data`'s")
    mix_share: float | list[float] = Field(
        0.25, description="share of each batch's windows drawn from mix_data: one number (from all its folders' "
                          "episodes alike), or one per folder of a mix_data list (each folder its own share)")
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
    init_from: str | None = path_field(
        None, description="a predictor checkpoint whose weights start a new run wherever a tensor's name and "
                          "shape match (another predictor type's trunk, say); the rest start fresh. Ignored "
                          "with --resume")
    output: str | None = path_field(
        None, kind="output", description="final predictor checkpoint, a .metrics.json beside it (default: "
                                         "predictor.pt in the run folder); an existing file needs --force")

    @property
    def mix_folders(self) -> list[str]:
        """mix_data as a list (empty: nothing mixed in)."""
        if self.mix_data is None:
            return []
        return [self.mix_data] if isinstance(self.mix_data, str) else list(self.mix_data)

    @field_validator("mix_data")
    @classmethod
    def _mix_folders(cls, value):
        if isinstance(value, list):
            if not value:
                raise ValueError("must name at least one dataset folder (or be null)")
            if len(set(value)) != len(value):
                raise ValueError(f"must not name a folder twice (got {value})")
        return value

    @property
    def mix_shares(self) -> list[float]:
        """One share per group of mixed-in episodes: [mix_share] (all folders pooled) or the list as given."""
        return list(self.mix_share) if isinstance(self.mix_share, list) else [self.mix_share]

    def mix_key(self, index: int) -> str:
        """The recipe key of mix folder `index`: train.mix_data, or train.mix_data[i] in a list."""
        return "train.mix_data" if isinstance(self.mix_data, str) else f"train.mix_data[{index}]"

    @field_validator("mix_share")
    @classmethod
    def _mix_shares(cls, value, info):
        shares = value if isinstance(value, list) else [value]
        if not shares or any(not 0 < share < 1 for share in shares):
            raise ValueError(f"must be a share between 0 and 1, or a list of them (got {value})")
        if sum(shares) >= 1:
            raise ValueError(f"the shares must leave part of each batch to train.data (sum {sum(shares):g} >= 1)")
        folders = info.data.get("mix_data")
        if isinstance(value, list) and len(value) != (len(folders) if isinstance(folders, list) else 1):
            raise ValueError(f"a list needs one share per train.mix_data folder (got {len(value)} shares for "
                             f"{len(folders) if isinstance(folders, list) else int(folders is not None)})")
        return value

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
