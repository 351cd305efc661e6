"""Fixed-length training windows cut from the episodes of an HDF5 trajectory dataset.

The paper trains on 15-step windows randomly shifted within 30-step trajectories. Which windows a batch holds
is a pure function of (seed, iteration, rank), so a resumed run draws exactly the batches the uninterrupted
run would have drawn, with no sampler state to save.
"""

from __future__ import annotations

import hashlib

import h5py
import numpy as np
import torch

from vmpc.errors import DataError

MAX_OBJECTS = 3  # pixel-label slots per window; episodes with fewer objects leave the rest invisible


def episode_group(key: str) -> str:
    """The HDF5 group path of an episode: keys may be given bare ('demo_3') or as paths ('data/demo_3')."""
    key = key.strip("/")
    return key if key.startswith("data/") else f"data/{key}"


def episode_lengths(episodes: list[tuple[str, str]]) -> np.ndarray:
    """(E,) frame count of each (shard_path, key) episode, read from HDF5 metadata only (no pixels)."""
    lengths = np.zeros(len(episodes), dtype=np.int64)
    by_shard: dict[str, list[int]] = {}
    for index, (shard, _) in enumerate(episodes):
        by_shard.setdefault(str(shard), []).append(index)
    for shard, indices in by_shard.items():
        with h5py.File(shard, "r") as f:
            for index in indices:
                lengths[index] = f[episode_group(episodes[index][1])]["obs/image"].shape[0]
    return lengths


def split_episodes(keys: list[str], val_fraction: float) -> tuple[list[int], list[int]]:
    """Deterministic train/validation split by episode: the order of sha1(key) decides, so the split does not
    depend on the training seed or on the order the shards were listed in."""
    n_val = 0 if val_fraction <= 0 else max(1, round(val_fraction * len(keys)))
    if n_val >= len(keys):
        raise DataError(f"dataset has {len(keys)} episode(s): too few for val_fraction {val_fraction} "
                        "(need at least one training episode)")
    order = sorted(range(len(keys)), key=lambda i: hashlib.sha1(keys[i].encode()).hexdigest())
    val = sorted(order[:n_val])
    train = sorted(order[n_val:])
    return train, val


def random_start(lengths: np.ndarray, episode: int, window: int, generator: torch.Generator) -> int:
    """A uniformly random first frame among every offset at which a `window`-frame slice fits."""
    return int(torch.randint(int(lengths[episode]) - window + 1, (1,), generator=generator))


def sample_windows(lengths: np.ndarray, episode_ids: list[int], count: int, window: int,
                   generator: torch.Generator) -> list[tuple[int, int]]:
    """`count` random (episode, start) pairs: episodes uniformly from `episode_ids`, random starts."""
    picks = torch.randint(len(episode_ids), (count,), generator=generator).tolist()
    return [(episode_ids[p], random_start(lengths, episode_ids[p], window, generator)) for p in picks]


def fixed_windows(lengths: np.ndarray, episode_ids: list[int], count: int, window: int) -> list[tuple[int, int]]:
    """`count` windows round-robin over `episode_ids` with starts from a generator of their own: the same
    validation windows for every run, whatever its seed."""
    generator = torch.Generator().manual_seed(0)
    return [(episode_ids[i % len(episode_ids)],
             random_start(lengths, episode_ids[i % len(episode_ids)], window, generator)) for i in range(count)]


def mixed_seed(*parts) -> int:
    """One 63-bit seed from several numbers; distinct tuples give unrelated seeds."""
    digest = hashlib.blake2b(":".join(map(str, parts)).encode(), digest_size=8).digest()
    return int.from_bytes(digest, "little") >> 1


def batch_generator(seed: int, iteration: int, rank: int) -> torch.Generator:
    """The generator that draws the windows of one (iteration, rank) batch."""
    return torch.Generator().manual_seed(mixed_seed("batch", seed, iteration, rank))


def mix_count(batch_size: int, share: float) -> int:
    """Windows of a batch drawn from the mixed-in dataset: share x batch, rounded, at least 1 and at most all
    but one."""
    return min(batch_size - 1, max(1, round(share * batch_size))) if batch_size > 1 else 0


class WindowBatches(torch.utils.data.Sampler):
    """Yields, for iterations start..stop-1, the list of (episode, start) windows of this rank's batch. With
    `mix_groups`, a list of (episode ids, share), mix_count(batch, share) of each batch's windows come from
    each group's episodes instead (the groups' counts together leave at least one window to `episode_ids`)."""

    def __init__(self, lengths, episode_ids, batch_size: int, window: int, seed: int, start: int, stop: int,
                 rank: int = 0, mix_groups=()):
        self.lengths, self.episode_ids = lengths, episode_ids
        self.batch_size, self.window, self.seed, self.rank = batch_size, window, seed, rank
        self.start, self.stop = start, stop
        self.mixes = [(list(ids), mix_count(batch_size, share)) for ids, share in mix_groups if len(ids)]
        self.mixes = [(ids, count) for ids, count in self.mixes if count]
        if sum(count for _, count in self.mixes) >= batch_size:
            raise ValueError(f"mixed-in windows {[count for _, count in self.mixes]} leave none of a batch of "
                             f"{batch_size} to the training data")

    def __len__(self):
        return max(0, self.stop - self.start)

    def __iter__(self):
        own = self.batch_size - sum(count for _, count in self.mixes)
        for iteration in range(self.start, self.stop):
            gen = batch_generator(self.seed, iteration, self.rank)
            batch = sample_windows(self.lengths, self.episode_ids, own, self.window, gen)
            for ids, count in self.mixes:
                batch += sample_windows(self.lengths, ids, count, self.window, gen)
            yield batch


class ConcatEpisodes:
    """Two (or more) vmpc.data.shards.Dataset objects read as one: episode indices run through each in turn."""

    def __init__(self, *datasets):
        self.datasets = datasets
        self.offsets = np.cumsum([0] + [len(ds) for ds in datasets])

    def __len__(self) -> int:
        return int(self.offsets[-1])

    def ids(self, part: int) -> list[int]:
        """The combined indices of dataset `part`'s episodes."""
        return list(range(int(self.offsets[part]), int(self.offsets[part + 1])))

    def read_episode(self, index: int) -> dict:
        part = int(np.searchsorted(self.offsets, index, side="right")) - 1
        return self.datasets[part].read_episode(index - int(self.offsets[part]))


class EpisodeWindows(torch.utils.data.Dataset):
    """Map-style dataset indexed by (episode, start) over a vmpc.data.shards.Dataset.

    Episodes are stored as one compressed chunk each, so reading the whole episode and slicing costs the
    same as reading the slice. The Dataset opens its h5py handles lazily per process, so DataLoader workers
    (forked or spawned after this is built) never share one."""

    def __init__(self, dataset, window: int):
        self.dataset = dataset
        self.window = window

    def __getitem__(self, item: tuple[int, int]) -> dict:
        episode, start = item
        ep = self.dataset.read_episode(episode)
        stop = start + self.window
        pixels = np.zeros((self.window, MAX_OBJECTS, 3), dtype=np.float32)  # row, col, visible; 0: no object
        for slot, name in enumerate(sorted(ep.get("pixels", {}))[:MAX_OBJECTS]):
            pixels[:, slot] = ep["pixels"][name][start:stop]
        return {"image": torch.from_numpy(np.ascontiguousarray(ep["image"][start:stop])),  # (L, H, W, 3) uint8
                "state": torch.from_numpy(np.ascontiguousarray(ep["state"][start:stop])),  # (L, S)
                "actions": torch.from_numpy(np.ascontiguousarray(ep["actions"][start:stop])),  # (L, A)
                "pixels": torch.from_numpy(pixels)}  # (L, K, 3)

    def __len__(self):  # windows are drawn by WindowBatches; this is only informative
        return len(self.dataset)

    def collate(self, pairs: list[tuple[int, int]]) -> dict:
        """The batch of the given (episode, start) windows, read in this process."""
        return torch.utils.data.default_collate([self[p] for p in pairs])


def to_model_batch(batch: dict, device) -> dict:
    """Collated uint8 windows -> float tensors on `device`: image (B, L, H, W, 3) -> (B, L, 3, H, W) in [0, 1]."""
    image = batch["image"].to(device, non_blocking=True).permute(0, 1, 4, 2, 3).float().div_(255.0)
    out = {"image": image, "state": batch["state"].to(device), "actions": batch["actions"].to(device)}
    if "pixels" in batch:  # (B, L, K, 3) the objects' pixel labels (visible 0 where there are none)
        out["pixels"] = batch["pixels"].to(device)
    return out
