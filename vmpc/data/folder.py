"""A dataset folder while `vmpc collect` writes to it: one writer at a time (a file lock), the manifest, and
what a killed run left behind (temp files removed, finished shards verified and adopted, damaged ones set
aside with the reason so that their episodes are collected again)."""

from __future__ import annotations

import fcntl
import logging
import os
import re
import time
from pathlib import Path

from vmpc.data import shards as data
from vmpc.errors import DataError, shown

log = logging.getLogger("vmpc.data.collect")

LOCK_WAIT_S = 20.0  # workers of a killed run die with their parent; give them this long to release the lock


def reason_kind(reason: str) -> str:
    """Count "MuJoCo warning (3 so far)" and "MuJoCo warning (4 so far)" as one reason."""
    return re.sub(r"\s*\([^)]*\)\s*$", "", reason) or reason


class DatasetFolder:
    """A dataset folder while collection writes to it: lock, manifest, resume, adoption."""

    def __init__(self, folder: Path, identity: dict):
        self.folder = Path(folder)
        self.identity = identity
        self.manifest_path = self.folder / data.MANIFEST
        self.manifest: dict = {}
        self._lock_fd: int | None = None

    def check_identity(self) -> None:
        """Refuse a folder collected with another configuration before anything on disk is touched."""
        if self.manifest_path.exists():
            self._compare(data.load_manifest(self.folder))

    def _compare(self, manifest: dict) -> None:
        theirs = {key: manifest.get(key) for key in self.identity}
        key = data.first_difference(theirs, self.identity)
        if key is not None:
            raise DataError(f"{self.manifest_path}: dataset was collected with another configuration: {key} "
                            f"is {shown(data.lookup(theirs, key))} there, {shown(data.lookup(self.identity, key))} "
                            f"here (choose another output folder)")

    def open(self) -> dict:
        """Lock the folder and bring it to a consistent state. Returns what was repaired."""
        self.check_identity()
        self.folder.mkdir(parents=True, exist_ok=True)
        self._lock()
        if self.manifest_path.exists():
            self.manifest = data.load_manifest(self.folder)
            self._compare(self.manifest)  # again, now under the lock
        report = {"removed_temp": data.remove_temp_files(self.folder), "adopted": [], "rejected": []}
        if not self.manifest:
            self.manifest = {"format": data.FORMAT, "version": data.FORMAT_VERSION, **self.identity,
                             "fingerprint": data.fingerprint(self.identity), "image_size": None,
                             "shards": {}, "dropped": {"count": 0, "reasons": {}, "seeds": {}},
                             "rejected": []}
        for name, entry in sorted(self.manifest["shards"].items()):
            try:
                data.verify_shard(self.folder / name, entry)
            except DataError as exc:
                del self.manifest["shards"][name]
                report["rejected"].append(self._set_aside(name, str(exc)))
        for path in sorted(self.folder.glob("shard-*.h5")):
            if data.SHARD_RE.match(path.name) and path.name not in self.manifest["shards"]:
                self._adopt(path, report)
        self.save()
        return report

    def _adopt(self, path: Path, report: dict) -> None:
        try:
            info = data.inspect_shard(path)
            if info["identity"] != self.identity:
                raise DataError(f"{path}: written with another configuration "
                                f"({data.first_difference(info['identity'], self.identity)} differs)")
            if set(info["seeds"]) & (self.kept_seeds() | self.dropped_seeds()):
                raise DataError(f"{path}: holds episodes that other shards already hold")
            self._check_image_size(path, info["image_size"])
        except DataError as exc:
            report["rejected"].append(self._set_aside(path.name, str(exc)))
            return
        self.manifest["shards"][path.name] = {"sha256": data.sha256_file(path), "bytes": path.stat().st_size,
                                              "seeds": info["seeds"], "frames": info["frames"]}
        report["adopted"].append(path.name)
        log.info("adopted %s (%d episodes, finished before the manifest was updated)", path.name,
                 len(info["seeds"]))

    def _check_image_size(self, path: Path, size: int) -> None:
        if self.manifest["image_size"] is None:
            self.manifest["image_size"] = size
        elif self.manifest["image_size"] != size:
            raise DataError(f"{path}: {size} px images, the dataset has {self.manifest['image_size']} px")

    def _set_aside(self, name: str, why: str) -> str:
        """Rename a damaged file out of the dataset (kept for inspection); its episodes get re-collected."""
        source = self.folder / name
        target = source.with_name(name + ".rejected")
        counter = 1
        while target.exists():
            target, counter = source.with_name(f"{name}.rejected{counter}"), counter + 1
        if source.exists():
            os.replace(source, target)
        self.manifest.setdefault("rejected", []).append({"file": name, "moved_to": target.name, "why": why})
        log.warning("set aside %s: %s", name, why)
        return name

    def _lock(self) -> None:
        fd = os.open(self.folder / ".lock", os.O_RDWR | os.O_CREAT, 0o644)
        deadline = time.monotonic() + LOCK_WAIT_S
        while True:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                break
            except BlockingIOError:
                if time.monotonic() > deadline:
                    os.close(fd)
                    raise DataError(f"{self.folder}: another `vmpc collect` is writing to this folder "
                                    f"(lock {self.folder / '.lock'} is held)") from None
                time.sleep(0.5)
        self._lock_fd = fd

    def close(self) -> None:
        if self._lock_fd is not None:
            os.close(self._lock_fd)  # releases the flock
            self._lock_fd = None

    def kept_seeds(self) -> set[int]:
        return {seed for entry in self.manifest["shards"].values() for seed in entry["seeds"]}

    def dropped_seeds(self) -> set[int]:
        return {int(seed) for seed in self.manifest["dropped"]["seeds"]}

    def next_index(self) -> int:
        """One past the highest shard number in use, counting temp and set-aside files too."""
        names = list(self.manifest["shards"]) + [p.name for p in self.folder.glob("shard-*")]
        indices = [int(m.group(1)) for m in map(data.SHARD_PREFIX_RE.match, names) if m]
        return max(indices, default=-1) + 1

    def add_shard(self, episodes: list[dict], compression: str) -> str:
        self._check_image_size(self.folder, int(episodes[0]["image"].shape[1]))
        name = data.shard_name(self.next_index())
        self.manifest["shards"][name] = data.write_shard(self.folder / name, episodes, self.identity,
                                                         compression)
        self.save()
        return name

    def add_dropped(self, seed: int, reason: str) -> None:
        dropped = self.manifest["dropped"]
        dropped["seeds"][str(seed)] = reason
        kind = reason_kind(reason)
        dropped["reasons"][kind] = dropped["reasons"].get(kind, 0) + 1
        dropped["count"] = len(dropped["seeds"])
        self.save()

    def save(self) -> None:
        self.manifest["episodes"] = len(self.kept_seeds())
        data.write_manifest(self.manifest_path, self.manifest)
