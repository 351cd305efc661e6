"""What the run report reads its numbers against: the image's scale on the table (how many cm one px spans),
and the other methods of a bench on the same task (random: what no planning gives; an oracle: what planning
with true physics gives)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np


def cm_per_px(run: dict) -> float | None:
    """About how many cm on the table one pixel of the image spans where the designated objects moved, from the
    record alone: a designated pixel's true position follows the env's projection of its object's world
    position (vmpc.planning.truth), so the object's path in the world over the pixel's path in the image is the
    projection's scale there. The record does not say which object a pixel sits on: it is the one whose
    per-step motion matches the pixel's. None where no designated pixel moved a whole pixel."""
    pixels = np.asarray(run["true_pixels"], np.float64)  # (N, P, 2)
    objects = {k.removeprefix("object/"): np.asarray(v, np.float64) for k, v in run.items()
               if k.startswith("object/")}  # name -> (N, 3) world positions in metres
    if len(pixels) < 2 or not objects:
        return None
    scales = []
    for p in range(pixels.shape[1]):
        px_steps = np.linalg.norm(np.diff(pixels[:, p], axis=0), axis=-1)  # (N-1,)
        if px_steps.sum() < 1.0:
            continue
        best, best_match = None, 0.0
        for world in objects.values():
            world_steps = np.linalg.norm(np.diff(world[:, :2], axis=0), axis=-1)  # (N-1,) on the table plane
            norm = float(np.linalg.norm(px_steps) * np.linalg.norm(world_steps))
            match = float(px_steps @ world_steps) / norm if norm > 0 else 0.0
            if match > best_match:
                best, best_match = world_steps, match
        if best is not None and best_match > 0.9:
            scales.append(100.0 * float(best.sum()) / float(px_steps.sum()))
    return float(np.median(scales)) if scales else None


def bench_neighbours(run_dir) -> list[dict]:
    """For a bench episode's media folder (OUT/media/METHOD/NNN, written with `bench.media: true`): each
    method's record of the same task, OUT/episodes/METHOD/NNN.json (vmpc.evaluation.bench.episode_path), as
    {method, policy, final_distance_px, success, success_px, this}; [] for any other folder."""
    run_dir = Path(run_dir).resolve()
    if run_dir.parent.parent.name != "media":
        return []
    out, method = run_dir.parents[2], run_dir.parent.name
    found = []
    for path in sorted((out / "episodes").glob(f"*/{run_dir.name}.json")):
        try:
            record = json.loads(path.read_text())
            metrics = record["metrics"]
        except (OSError, ValueError, KeyError, TypeError):  # a record being written or from elsewhere
            continue
        found.append({"method": path.parent.name, "policy": record.get("policy", "?"),
                      "final_distance_px": metrics.get("final_distance_px"), "success": metrics.get("success"),
                      "success_px": metrics.get("success_px"), "this": path.parent.name == method})
    return found
