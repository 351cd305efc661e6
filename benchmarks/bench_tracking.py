"""How well does appearance tracking (`mpc.pixel_tracking: appearance`) follow pushed objects?

The scripted pusher (`policy: expert`) pushes the object of each task of a suite; after every step the tracker
corrects a carried map that stands in for a model's: `still` (the model predicts no motion: the last P_0) or
`fooled` (the model predicts a push of `--fooled-px` towards the goal that may not happen). The error is the
distance of the tracked pixel from the simulator's true one, over all steps; `matched` the share of steps
where the camera's match replaced the carried map. Printed and written as JSON:

    MUJOCO_GL=egl .venv/bin/python benchmarks/bench_tracking.py [--suite push-seen] [--tasks 8] [--steps 15]
        [--out benchmarks/results/tracking-push-seen.json]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import torch

from vmpc.files import write_json_atomic
from vmpc.ground_truth import EpisodeTrack
from vmpc.mpc import TaskConfig, resolve_task
from vmpc.pixel_maps import expected_positions, point_maps
from vmpc.recipe import load_recipe
from vmpc.tracking import AppearanceTracker

RESULTS = Path(__file__).parent / "results"
ROOT = Path(__file__).resolve().parents[1]


def carried(mode: str, previous, goals, size_hw, fooled_px: float):
    """The map a model would carry over: still, or moved `fooled_px` towards the goal."""
    pos = expected_positions(previous)  # (P, 2)
    if mode == "fooled":
        towards = goals - pos
        pos = pos + fooled_px * towards / towards.norm(dim=-1, keepdim=True).clamp_min(1e-6)
    return point_maps(pos, size_hw)


def run(suite: str, tasks: int, steps: int, fooled_px: float) -> dict:
    recipe = load_recipe(ROOT / "recipes" / "expert.yaml")
    env = recipe.build("env")
    modes = ("still", "fooled")
    matched = {m: [] for m in modes}
    per_task = []
    start = time.perf_counter()
    try:
        for index in range(tasks):
            task = resolve_task(TaskConfig(suite=suite, index=index), env)
            obs = env.reset(seed=task.seed, task=task)
            track = EpisodeTrack(env, task, obs)
            size_hw = obs.image.shape[:2]
            goals = torch.as_tensor(np.asarray(task.goals), dtype=torch.float32)
            trackers, p0 = {}, {}
            for m in modes:
                trackers[m] = AppearanceTracker()
                trackers[m].start(track.frames[0], task.designated)
                p0[m] = point_maps(torch.as_tensor(np.asarray(task.designated), dtype=torch.float32), size_hw)
            task_errors = {m: [] for m in modes}
            for _ in range(steps):
                action = np.asarray(env.expert_action(task), dtype=np.float32)
                track.add(env.step(action), action)
                truth = track.true_pixels[-1]  # (P, 2)
                for m in modes:
                    p0[m], ok = trackers[m].correct(track.frames[-1], carried(m, p0[m], goals, size_hw, fooled_px),
                                                    p0[m])
                    error = float(np.linalg.norm(expected_positions(p0[m]).numpy() - truth, axis=-1).mean())
                    task_errors[m].append(error)
                    matched[m].append(float(ok.mean()))
            moved = float(np.linalg.norm(track.true_pixels[-1] - np.asarray(task.designated), axis=-1).mean())
            per_task.append({"task": task.name, "object_moved_px": moved, "errors": task_errors})
            print(f"{task.name}: object moved {moved:.1f} px; " + ", ".join(
                f"{m} max error {max(task_errors[m]):.2f} px" for m in modes), flush=True)
    finally:
        env.close()
    summary = {}
    for m in modes:
        all_errors = [e for t in per_task for e in t["errors"][m]]
        summary[m] = {"mean_error_px": float(np.mean(all_errors)),
                      "p95_error_px": float(np.percentile(all_errors, 95)),
                      "max_error_px": float(np.max(all_errors)), "matched_fraction": float(np.mean(matched[m]))}
    return {"suite": suite, "tasks": tasks, "steps": steps, "fooled_px": fooled_px, "summary": summary,
            "per_task": per_task, "seconds": time.perf_counter() - start}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--suite", default="push-seen")
    parser.add_argument("--tasks", type=int, default=8)
    parser.add_argument("--steps", type=int, default=15)
    parser.add_argument("--fooled-px", type=float, default=8.0)
    parser.add_argument("--out", type=Path, default=None, help="default: benchmarks/results/tracking-<suite>.json")
    args = parser.parse_args(argv)
    result = run(args.suite, args.tasks, args.steps, args.fooled_px)
    result["date"] = time.strftime("%Y-%m-%d")
    for m, s in result["summary"].items():
        print(f"{m}: error mean {s['mean_error_px']:.2f} px, p95 {s['p95_error_px']:.2f}, "
              f"max {s['max_error_px']:.2f}; camera matched in {100 * s['matched_fraction']:.0f} % of steps")
    out = args.out or RESULTS / f"tracking-{args.suite}.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    print(f"written: {write_json_atomic(out, result)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
