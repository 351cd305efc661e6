"""Collection throughput with 1 and 2 workers (real sawyer-push env), and shard compression choices.

    MUJOCO_GL=egl .venv/bin/python benchmarks/bench_collect.py [--episodes 12] [--steps 30]

Writes benchmarks/results/collect.json. Throughput is reported twice: over the whole run (pool start,
imports and simulator builds included) and "steady" (after every worker finished its first episode).
The compression part rewrites the 1-worker episodes with each filter and times reading them back.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

from vmpc.data import shards as data
from vmpc.data.collect import CollectConfig, collect

ROOT = Path(__file__).resolve().parents[1]
ENV = {"type": "sawyer-push", "object_set": "seen"}
# (label, compression, gzip level, frames per chunk)
STORAGE = [("gzip-1", "gzip", 1, None), ("gzip-4", "gzip", 4, None), ("gzip-6", "gzip", 6, None),
           ("gzip-9", "gzip", 9, None),
           ("lzf", "lzf", 1, None), ("none", "none", 1, None), ("gzip-1 per-frame chunks", "gzip", 1, 1),
           ("lzf per-frame chunks", "lzf", 1, 1)]


def throughput(folder: Path, episodes: int, steps: int, workers: int) -> dict:
    config = CollectConfig(episodes=episodes, steps=steps, workers=workers, out=str(folder),
                           episodes_per_shard=episodes)
    load_before = os.getloadavg()[0]
    summary = collect(ENV, config, progress=False)
    return {"workers": workers, "episodes": summary["collected"] + summary["dropped"],
            "dropped": summary["dropped"], "seconds": summary["seconds"],
            "episodes_per_s": summary["episodes_per_s"],
            "steady_episodes_per_s": summary["steady_episodes_per_s"],
            "worker_cpu_s_per_episode": summary["worker_cpu_s_per_episode"],
            "load_average_1min_before": round(load_before, 2)}


def storage(folder: Path, repeats: int = 5) -> list[dict]:
    source = data.open_dataset(folder)
    episodes = [source.read_episode(i) for i in range(len(source))]
    frames = sum(len(ep["actions"]) for ep in episodes)
    raw_bytes = sum(ep["image"].nbytes for ep in episodes)
    rows = []
    with tempfile.TemporaryDirectory() as scratch:
        for label, compression, level, frames_per_chunk in STORAGE:
            path = Path(scratch) / "shard-00000.h5"
            start = time.perf_counter()
            entry = data.write_shard(path, episodes, {}, compression, level, frames_per_chunk)
            write_s = time.perf_counter() - start
            manifest = {"format": data.FORMAT, "version": data.FORMAT_VERSION, "env": {},
                        "image_size": source.image_size, "shards": {path.name: entry}}
            data.write_manifest(Path(scratch) / data.MANIFEST, manifest)
            timings = []
            for _ in range(repeats):
                ds = data.open_dataset(scratch, verify=False)
                start = time.perf_counter()
                for i in range(len(ds)):
                    ds.read_episode(i)
                timings.append(time.perf_counter() - start)
                ds.close()
            read_s = min(timings)
            rows.append({"storage": label, "image_size": source.image_size, "bytes": entry["bytes"],
                         "ratio_vs_raw_images": round(entry["bytes"] / raw_bytes, 4),
                         "write_ms_per_episode": round(1e3 * write_s / len(episodes), 2),
                         "read_ms_per_episode": round(1e3 * read_s / len(episodes), 3),
                         "read_frames_per_s": round(frames / read_s)})
            path.unlink()
    return rows


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=12, help="episodes per worker count")
    parser.add_argument("--steps", type=int, default=30)
    parser.add_argument("--out", default=str(ROOT / "benchmarks/results/collect.json"))
    args = parser.parse_args(argv)
    os.environ.setdefault("MUJOCO_GL", "egl")
    runs = []
    with tempfile.TemporaryDirectory() as scratch:
        for workers in (1, 2):
            runs.append(throughput(Path(scratch) / f"w{workers}", args.episodes, args.steps, workers))
            print(json.dumps(runs[-1]), flush=True)
        rows = storage(Path(scratch) / "w1")
    for row in rows:
        print(json.dumps(row), flush=True)
    one, two = runs
    result = {
        "benchmark": "collect", "env": ENV, "steps": args.steps,
        "machine": {"cpus": os.cpu_count(), "python": sys.version.split()[0], "platform": platform.platform()},
        "runs": runs,
        "speedup_2_workers": round(two["episodes_per_s"] / one["episodes_per_s"], 3),
        "steady_speedup_2_workers": (round(two["steady_episodes_per_s"] / one["steady_episodes_per_s"], 3)
                                     if one["steady_episodes_per_s"] and two["steady_episodes_per_s"] else None),
        "target_speedup": 1.8,
        "storage": rows,
        "storage_episodes": args.episodes,
    }
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=1) + "\n")
    print(f"speedup with 2 workers: {result['speedup_2_workers']} overall, "
          f"{result['steady_speedup_2_workers']} steady (target 1.8); wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
