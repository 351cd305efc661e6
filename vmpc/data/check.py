"""`vmpc data check DIR`: verify every shard of a dataset and summarise it (episodes, sizes, actions, pushes)."""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

import numpy as np

from vmpc.data.shards import MANIFEST, SHARD_RE, canonical_json, inspect_shard, load_manifest, open_dataset
from vmpc.errors import DataError, shown


def check_dataset(folder) -> dict:
    """Verify every shard (sha256, then every array with its checksums), that the manifest lists every shard
    on disk and says what they hold (image size, episode count), and summarise the dataset."""
    folder = Path(folder)
    check_every_shard_listed(folder, load_manifest(folder))
    dataset = open_dataset(folder, verify=True)
    manifest = dataset.manifest
    frames, lengths, actions, moved = 0, [], [], 0
    for name in manifest["shards"]:
        info = inspect_shard(folder / name)  # decodes every chunk: catches damage the sha cannot explain
        if info["seeds"] != sorted(manifest["shards"][name]["seeds"]):
            raise DataError(f"{folder / name}: episodes differ from those listed in {MANIFEST}")
        check_manifest_says(folder, "image_size", manifest.get("image_size"), info["image_size"],
                            f"{folder / name} holds {info['image_size']} px images")
    check_manifest_says(folder, "episodes", manifest.get("episodes"), len(dataset),
                        f"its shards hold {len(dataset)}")
    for index in range(len(dataset)):
        ep = dataset.read_episode(index)
        lengths.append(len(ep["actions"]))
        actions.append(ep["actions"])
        frames += len(ep["actions"])
        moved += episode_moved_object(ep["objects"])
    dataset.close()
    all_actions = np.concatenate(actions) if actions else np.zeros((0, 3), np.float32)  # (N*T, A)
    dropped = manifest.get("dropped", {})
    return {
        "folder": str(folder),
        "episodes": len(dataset),
        "shards": len(manifest["shards"]),
        "frames": frames,
        "steps_per_episode": [min(lengths), max(lengths)] if lengths else [0, 0],
        "bytes_on_disk": sum(entry["bytes"] for entry in manifest["shards"].values()),
        "image_size": manifest.get("image_size"),
        "env": manifest["env"],
        "action_mean": all_actions.mean(0).round(5).tolist() if len(all_actions) else [],
        "action_std": all_actions.std(0).round(5).tolist() if len(all_actions) else [],
        "action_min": all_actions.min(0).round(5).tolist() if len(all_actions) else [],
        "action_max": all_actions.max(0).round(5).tolist() if len(all_actions) else [],
        "episodes_moving_an_object": moved,
        "dropped": int(dropped.get("count", 0)),
        "dropped_reasons": dict(dropped.get("reasons", {})),
        "rejected_files": len(manifest.get("rejected", [])),
    }


def check_every_shard_listed(folder: Path, manifest: dict) -> None:
    """A finished shard the manifest does not list (a collection killed between writing it and updating the
    manifest, or a file copied in) is data no reader sees: say so instead of summarising without it."""
    for path in sorted(folder.glob("shard-*.h5")):
        if SHARD_RE.match(path.name) and path.name not in manifest["shards"]:
            raise DataError(f"{path}: shard not listed in {folder / MANIFEST} (rerun the same `vmpc collect` "
                            f"to adopt it, or move it out of the folder)")


def check_manifest_says(folder: Path, key: str, said, real: int, where: str) -> None:
    if type(said) is not int or said != real:  # a bool or a string "64" is no count either
        raise DataError(f"{folder / MANIFEST}: {key} is {shown(said)}, but {where} (a damaged or edited "
                        f"manifest)")


OBJECT_MOVED_M = 0.01  # an object displaced this far during an episode counts as pushed


def episode_moved_object(objects: dict) -> bool:
    return any(float(np.linalg.norm(pos[-1, :2] - pos[0, :2])) > OBJECT_MOVED_M for pos in objects.values())


def format_stats(stats: dict) -> str:
    mib = stats["bytes_on_disk"] / 2**20
    frames = max(stats["frames"], 1)
    episodes = max(stats["episodes"], 1)
    lines = [
        f"dataset      {stats['folder']}",
        f"env          {canonical_json(stats['env'])}",
        f"episodes     {stats['episodes']} in {stats['shards']} shards "
        f"({stats['steps_per_episode'][0]}-{stats['steps_per_episode'][1]} steps each, {stats['frames']} frames)",
        f"images       {stats['image_size']}x{stats['image_size']} px",
        f"size         {mib:.1f} MiB on disk ({stats['bytes_on_disk'] / frames / 1024:.1f} KiB/frame)",
        f"pushes       {stats['episodes_moving_an_object']} episodes moved an object > {OBJECT_MOVED_M} m "
        f"({100 * stats['episodes_moving_an_object'] / episodes:.0f} %)",
        f"actions      mean {_fmt(stats['action_mean'])}  std {_fmt(stats['action_std'])}",
        f"             min  {_fmt(stats['action_min'])}  max {_fmt(stats['action_max'])}",
        f"dropped      {stats['dropped']} unstable episodes",
    ]
    lines += [f"             {count:5d}  {reason}" for reason, count in sorted(stats["dropped_reasons"].items())]
    if stats["rejected_files"]:
        lines.append(f"rejected     {stats['rejected_files']} damaged files set aside during collection")
    return "\n".join(lines)


def _fmt(values: Iterable[float]) -> str:
    return "[" + ", ".join(f"{v:+.4f}" for v in values) + "]"
