"""Trajectory datasets: a folder of HDF5 shards plus `manifest.json` (docs/data.md, "Format").

Layout of one shard (robomimic-style), `shard-00000.h5`:

    /data                      attrs: identity (JSON: env + collection settings that shaped the data)
    /data/demo_<seed>          attrs: seed, num_samples (= T)
        obs/image   (T, H, W, 3) uint8    row 0 = top of the picture
        obs/state   (T, S) float32        end-effector position
        actions     (T, A) float32        action taken at frame t (dx_m, dy_m, lift)
        objects/<name> (T, 3) float32     object world positions
        pixels/<name> (T, 3) float32      optional: row, col of the object top centre, 1 if visible there

Every dataset carries a fletcher32 checksum per chunk, so a damaged chunk fails loudly on read. A shard is
written under a temporary name, fsync'd and renamed, so a shard with its final name is always complete; the
manifest (written the same way) records each shard's sha256, so readers detect truncation and bit rot.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import re
from pathlib import Path

import h5py
import numpy as np

from vmpc import files
from vmpc.errors import DataError
from vmpc.files import TEMP_SUFFIX

MANIFEST = "manifest.json"
FORMAT = "vmpc-dataset"
FORMAT_VERSION = 1
SHARD_RE = re.compile(r"^shard-(\d{5,})\.h5$")
SHARD_PREFIX_RE = re.compile(r"^shard-(\d{5,})\.h5")  # also matches its temp and set-aside files
COMPRESSIONS = ("gzip", "lzf", "none")
# gzip level 6 (benchmarks/bench_collect.py, docs/data.md): 64x64 rendered episodes shrink to ~22 % of raw
# vs 31 % at level 1 and 64 % with lzf, read back as fast (inflate speed hardly depends on the level) and cost
# 10-20 ms per episode to write, ~1 % of simulating one. One chunk per episode beats per-frame chunks.
GZIP_LEVEL = 6


def shard_name(index: int) -> str:
    return f"shard-{index:05d}.h5"


def episode_key(seed: int) -> str:
    return f"demo_{seed}"


def canonical_json(value) -> str:
    return json.dumps(value, sort_keys=True, separators=(",", ":"))


def fingerprint(identity: dict) -> str:
    """sha256 of the canonical JSON of everything that shaped the data (env config, steps, policy, seeds)."""
    return hashlib.sha256(canonical_json(identity).encode()).hexdigest()


def first_difference(old, new, prefix: str = "") -> str | None:
    """Dotted path of the first key whose value differs between two nested dicts (None when equal)."""
    if isinstance(old, dict) and isinstance(new, dict):
        for key in sorted(set(old) | set(new), key=str):
            path = f"{prefix}.{key}" if prefix else str(key)
            if key not in old or key not in new:
                return path
            found = first_difference(old[key], new[key], path)
            if found is not None:
                return found
        return None
    return None if old == new else (prefix or "<root>")


def lookup(tree: dict, dotted: str):
    for part in dotted.split("."):
        if not isinstance(tree, dict) or part not in tree:
            return "<absent>"
        tree = tree[part]
    return tree


def sha256_file(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def write_manifest(path: Path, value: dict) -> None:
    """A dataset's manifest.json, atomically: sorted keys, indent 1."""
    files.write_json_atomic(path, value, indent=1, sort_keys=True)


def remove_temp_files(folder: Path) -> list[str]:
    """Delete leftovers of interrupted writes (only call while holding the folder's collection lock)."""
    removed = []
    for path in folder.glob(f"*{TEMP_SUFFIX}"):
        if path.name.startswith(("shard-", MANIFEST)):
            path.unlink()
            removed.append(path.name)
    return sorted(removed)


# ----------------------------------------------------------------------------------------------- writing


def write_shard(path: Path, episodes: list[dict], identity: dict, compression: str = "gzip",
                level: int = GZIP_LEVEL, frames_per_chunk: int | None = None) -> dict:
    """Write episodes (dicts as returned by `Dataset.read_episode`) to one shard atomically.
    `level` is the gzip level; frames_per_chunk None stores each array of an episode as one chunk.

    Returns the manifest entry: sha256, bytes, seeds, frames."""
    if compression not in COMPRESSIONS:
        raise ValueError(f"compression must be one of {COMPRESSIONS} (got {compression!r})")
    if not episodes:
        raise ValueError("a shard needs at least one episode")
    path = Path(path)
    temp = files.temp_path(path)
    options = {} if compression == "none" else {"compression": compression}
    if compression == "gzip":
        options["compression_opts"] = level
    try:
        with h5py.File(temp, "w") as f:
            data = f.create_group("data")
            data.attrs["identity"] = canonical_json(identity)
            data.attrs["total"] = sum(len(ep["actions"]) for ep in episodes)
            for ep in sorted(episodes, key=lambda e: int(e["seed"])):
                _write_episode(data, ep, options, frames_per_chunk)
        files.commit(temp, path)
    finally:
        temp.unlink(missing_ok=True)
    return {"sha256": sha256_file(path), "bytes": path.stat().st_size,
            "seeds": sorted(int(ep["seed"]) for ep in episodes),
            "frames": sum(len(ep["actions"]) for ep in episodes)}


def _write_episode(data: h5py.Group, ep: dict, options: dict, frames_per_chunk: int | None) -> None:
    image = np.asarray(ep["image"])
    steps = len(image)
    if image.dtype != np.uint8 or image.ndim != 4 or image.shape[-1] != 3:
        raise ValueError(f"image must be (T, H, W, 3) uint8, got {image.shape} {image.dtype}")
    arrays = {"obs/image": image,
              "obs/state": np.asarray(ep["state"], dtype=np.float32),
              "actions": np.asarray(ep["actions"], dtype=np.float32)}
    arrays.update({f"objects/{name}": np.asarray(pos, dtype=np.float32)
                   for name, pos in sorted(ep["objects"].items())})
    arrays.update({f"pixels/{name}": np.asarray(px, dtype=np.float32)  # optional: the env's pixel labels
                   for name, px in sorted(ep.get("pixels", {}).items())})
    group = data.create_group(episode_key(int(ep["seed"])))
    group.attrs["seed"] = int(ep["seed"])
    group.attrs["num_samples"] = steps
    for name, array in arrays.items():
        if len(array) != steps:
            raise ValueError(f"{name} has {len(array)} steps, image has {steps}")
        # Default one chunk per episode: readers take whole episodes (training slices windows in memory).
        chunks = array.shape if frames_per_chunk is None else (min(frames_per_chunk, steps), *array.shape[1:])
        group.create_dataset(name, data=array, chunks=chunks, fletcher32=True, **options)


# ----------------------------------------------------------------------------------------------- reading


def inspect_shard(path: Path) -> dict:
    """Read every array of a shard (checksums verified) and check its structure.

    Returns {"seeds", "frames", "identity", "image_size"}; raises DataError naming the file."""
    path = Path(path)
    seeds, frames, sizes = [], 0, set()
    try:
        with h5py.File(path, "r") as f:
            identity = json.loads(f["data"].attrs["identity"])
            for key, group in f["data"].items():
                ep = _read_group(group)
                _check_episode(ep, key)
                seeds.append(ep["seed"])
                frames += len(ep["actions"])
                sizes.add(ep["image"].shape[1:3])
    except DataError as exc:
        raise DataError(f"{path}: {exc}") from None
    except (OSError, KeyError, ValueError, TypeError, RuntimeError) as exc:  # h5py: RuntimeError on a bad B-tree
        raise DataError(f"{path}: corrupt shard ({_short(exc)})") from None
    if not seeds:
        raise DataError(f"{path}: shard holds no episodes")
    if len(sizes) != 1:
        raise DataError(f"{path}: episodes of different image sizes {sorted(sizes)}")
    (height, width), = sizes
    return {"seeds": sorted(seeds), "frames": frames, "identity": identity, "image_size": height}


def _check_episode(ep: dict, key: str) -> None:
    steps = len(ep["image"])
    if ep["image"].dtype != np.uint8 or ep["image"].ndim != 4 or ep["image"].shape[-1] != 3:
        raise DataError(f"{key}: obs/image is {ep['image'].shape} {ep['image'].dtype}, not (T, H, W, 3) uint8")
    if key != episode_key(ep["seed"]) or ep["num_samples"] != steps:
        raise DataError(f"{key}: seed/num_samples attributes do not match the arrays")
    shapes = {"obs/state": ep["state"].shape, "actions": ep["actions"].shape}
    shapes.update({f"objects/{n}": a.shape for n, a in ep["objects"].items()})
    shapes.update({f"pixels/{n}": a.shape for n, a in ep["pixels"].items()})
    for name, shape in shapes.items():
        if len(shape) != 2 or shape[0] != steps or (name.startswith(("objects", "pixels")) and shape[1] != 3):
            raise DataError(f"{key}: {name} has shape {shape}, expected ({steps}, ...)")


def _read_group(group: h5py.Group) -> dict:
    # ep: image (T, H, W, 3) uint8, state (T, S), actions (T, A), objects {name: (T, 3)}, pixels {name: (T, 3)}
    return {"image": group["obs/image"][()],
            "state": group["obs/state"][()].astype(np.float32, copy=False),
            "actions": group["actions"][()].astype(np.float32, copy=False),
            "objects": {name: ds[()].astype(np.float32, copy=False) for name, ds in group["objects"].items()},
            "pixels": {name: ds[()].astype(np.float32, copy=False)
                       for name, ds in (group["pixels"].items() if "pixels" in group else ())},
            "seed": int(group.attrs["seed"]),
            "num_samples": int(group.attrs["num_samples"])}


def _short(exc: Exception) -> str:
    return " ".join(str(exc).split())[:160] or type(exc).__name__


def load_manifest(folder: Path) -> dict:
    folder = Path(folder)
    path = folder / MANIFEST
    if not folder.is_dir():
        raise DataError(f"{folder}: no such dataset folder")
    if not path.is_file():
        raise DataError(f"{path}: missing manifest (not a vmpc dataset, or no shard finished yet)")
    try:
        manifest = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise DataError(f"{path}: unreadable manifest ({_short(exc)})") from None
    if not isinstance(manifest, dict) or manifest.get("format") != FORMAT:
        raise DataError(f"{path}: not a vmpc dataset manifest")
    if manifest.get("version") != FORMAT_VERSION:
        raise DataError(f"{path}: dataset format version {manifest.get('version')} "
                        f"(this vmpc reads version {FORMAT_VERSION})")
    if not isinstance(manifest.get("shards"), dict):
        raise DataError(f"{path}: shards: missing or not a mapping (a damaged manifest)")
    return manifest


def verify_shard(path: Path, entry: dict) -> None:
    """Cheap size check, then the sha256 recorded in the manifest."""
    if not path.is_file():
        raise DataError(f"{path}: shard listed in the manifest is missing")
    size = path.stat().st_size
    if size != entry["bytes"]:
        raise DataError(f"{path}: truncated or altered shard ({size} bytes, manifest says {entry['bytes']})")
    if sha256_file(path) != entry["sha256"]:
        raise DataError(f"{path}: corrupt shard (sha256 differs from {MANIFEST})")


class Dataset:
    """Read access to a dataset folder. h5py files are opened lazily and per process, so a Dataset made
    before DataLoader workers fork (or pickled to spawned workers) never shares an HDF5 handle."""

    def __init__(self, folder: Path, manifest: dict):
        self.folder = Path(folder)
        self.manifest = manifest
        pairs = [(self.folder / name, seed) for name, entry in manifest["shards"].items()
                 for seed in entry["seeds"]]
        pairs.sort(key=lambda pair: pair[1])  # by seed: the order does not depend on how shards were filled
        self.episodes = [(path, episode_key(seed)) for path, seed in pairs]
        self.seeds = [seed for _, seed in pairs]
        self._files: dict = {}
        self._pid = os.getpid()

    @property
    def image_size(self) -> int:
        """Image height = width in pixels."""
        return int(self.manifest["image_size"])

    def __len__(self) -> int:
        return len(self.episodes)

    def _file(self, path: Path) -> h5py.File:
        if self._pid != os.getpid():  # forked: the parent's handles belong to the parent
            self._files, self._pid = {}, os.getpid()
        handle = self._files.get(path)
        if handle is None:
            try:
                handle = self._files[path] = h5py.File(path, "r")
            except OSError as exc:
                raise DataError(f"{path}: unreadable shard ({_short(exc)})") from None
        return handle

    def read_episode(self, index: int) -> dict:
        """dict(image (T,H,W,3) uint8, state (T,S) float32, actions (T,A) float32, objects {name: (T,3)},
        seed int)."""
        path, key = self.episodes[index]
        try:
            ep = _read_group(self._file(path)["data"][key])
        except (OSError, KeyError, ValueError, RuntimeError) as exc:
            raise DataError(f"{path}: cannot read {key} ({_short(exc)})") from None
        del ep["num_samples"]
        return ep

    def close(self) -> None:
        if self._pid == os.getpid():
            for handle in self._files.values():
                handle.close()
        self._files = {}

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __getstate__(self):
        state = self.__dict__.copy()
        state["_files"] = {}
        return state

    def __del__(self):
        with contextlib.suppress(Exception):
            self.close()


def open_dataset(folder, verify: bool = True) -> Dataset:
    """Open a dataset folder. verify=True checks every shard's sha256 (reads each file once);
    verify=False only checks that each shard exists with the recorded size. Raises DataError naming the file."""
    folder = Path(folder)
    manifest = load_manifest(folder)
    for name, entry in manifest["shards"].items():
        path = folder / name
        if verify:
            verify_shard(path, entry)
        elif not path.is_file() or path.stat().st_size != entry["bytes"]:
            raise DataError(f"{path}: shard listed in the manifest is missing or truncated")
    if manifest["shards"] and manifest.get("image_size") is None:
        raise DataError(f"{folder / MANIFEST}: has shards but no image_size")
    return Dataset(folder, manifest)
