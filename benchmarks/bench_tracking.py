"""How well do the camera trackers (`mpc.pixel_tracking: appearance`, `colour`) follow pushed objects?

The scripted pusher (`policy: expert`) pushes the object of each task of a suite (with `--noise`, each move
gets Gaussian noise of that share of its largest component, seeded by `--seed`, so pushes also go astray);
after every step each tracker corrects a carried map that stands in for a model's: `still` (the model
predicts no motion: the last P_0) or `fooled` (the model predicts a push of `--fooled-px` towards the goal
that may not happen). The error is the distance of the tracked pixel from the simulator's true one, over all
steps, the frames where the arm hides the object included (`visible` counts the others); `matched` the share
of steps where the camera replaced the carried map. Printed and written as JSON:

    MUJOCO_GL=egl .venv/bin/python benchmarks/bench_tracking.py [--suite push-seen] [--tasks 8] [--steps 15]
        [--trackers appearance,colour] [--noise 0.3] [--out benchmarks/results/tracking-push-seen.json]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import torch

from vmpc.files import write_json_atomic
from vmpc.planning.pixel_maps import expected_positions, point_maps
from vmpc.planning.task import TaskConfig, resolve_task
from vmpc.planning.tracking import TRACKERS
from vmpc.planning.truth import EpisodeTrack
from vmpc.recipe import load_recipe

RESULTS = Path(__file__).parent / "results"
ROOT = Path(__file__).resolve().parents[1]


def carried(mode: str, previous, goals, size_hw, fooled_px: float):
    """The map a model would carry over: still, or moved `fooled_px` towards the goal."""
    pos = expected_positions(previous)  # (P, 2)
    if mode == "fooled":
        towards = goals - pos
        pos = pos + fooled_px * towards / towards.norm(dim=-1, keepdim=True).clamp_min(1e-6)
    return point_maps(pos, size_hw)


def run(suite: str, tasks: int, steps: int, fooled_px: float, trackers=("appearance", "colour"),
        noise: float = 0.0, seed: int = 0) -> dict:
    recipe = load_recipe(ROOT / "recipes" / "expert.yaml")
    env = recipe.build("env")
    modes = [f"{name}/{carry}" for name in trackers for carry in ("still", "fooled")]
    matched = {m: [] for m in modes}
    per_task, visible = [], []
    rng = np.random.default_rng(seed)
    start = time.perf_counter()
    try:
        for index in range(tasks):
            task = resolve_task(TaskConfig(suite=suite, index=index), env)
            obs = env.reset(seed=task.seed, task=task)
            track = EpisodeTrack(env, task, obs)
            size_hw = obs.image.shape[:2]
            goals = torch.as_tensor(np.asarray(task.goals), dtype=torch.float32)
            tracking, p0 = {}, {}
            for m in modes:
                tracking[m] = TRACKERS[m.split("/")[0]]()
                tracking[m].start(track.frames[0], task.designated)
                p0[m] = point_maps(torch.as_tensor(np.asarray(task.designated), dtype=torch.float32), size_hw)
            task_errors = {m: [] for m in modes}
            for _ in range(steps):
                action = np.asarray(env.expert_action(task), dtype=np.float32)
                if noise:
                    action[:2] += rng.normal(0.0, noise, 2) * np.abs(action[:2]).max()
                track.add(env.step(action), action)
                truth = track.true_pixels[-1]  # (P, 2)
                visible.append(float(np.mean([env.object_pixels()[name][2] for name in task.objects])))
                for m in modes:
                    carry = carried(m.split("/")[1], p0[m], goals, size_hw, fooled_px)
                    p0[m], ok = tracking[m].correct(track.frames[-1], carry, p0[m])
                    error = float(np.linalg.norm(expected_positions(p0[m]).numpy() - truth, axis=-1).mean())
                    task_errors[m].append(error)
                    matched[m].append(float(ok.mean()))
            moved = float(np.linalg.norm(track.true_pixels[-1] - np.asarray(task.designated), axis=-1).mean())
            per_task.append({"task": task.name, "object_moved_px": moved, "errors": task_errors})
            print(f"{task.name}: object moved {moved:.1f} px; " + ", ".join(
                f"{m} mean error {np.mean(task_errors[m]):.2f} px" for m in modes), flush=True)
    finally:
        env.close()
    summary = {}
    for m in modes:
        all_errors = [e for t in per_task for e in t["errors"][m]]
        summary[m] = {"mean_error_px": float(np.mean(all_errors)),
                      "p95_error_px": float(np.percentile(all_errors, 95)),
                      "max_error_px": float(np.max(all_errors)), "matched_fraction": float(np.mean(matched[m]))}
    return {"suite": suite, "tasks": tasks, "steps": steps, "fooled_px": fooled_px, "noise": noise, "seed": seed,
            "visible_fraction": float(np.mean(visible)), "summary": summary,
            "per_task": per_task, "seconds": time.perf_counter() - start}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--suite", default="push-seen")
    parser.add_argument("--tasks", type=int, default=8)
    parser.add_argument("--steps", type=int, default=15)
    parser.add_argument("--fooled-px", type=float, default=8.0)
    parser.add_argument("--trackers", default="appearance,colour", help="comma-separated: " + ", ".join(TRACKERS))
    parser.add_argument("--noise", type=float, default=0.0, help="push noise, a share of each move (default 0)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the push noise")
    parser.add_argument("--out", type=Path, default=None, help="default: benchmarks/results/tracking-<suite>.json")
    args = parser.parse_args(argv)
    names = tuple(n for n in args.trackers.split(",") if n)
    unknown = [n for n in names if n not in TRACKERS]
    if unknown or not names:
        parser.error(f"--trackers: unknown {', '.join(unknown) or '(none given)'}; known: {', '.join(TRACKERS)}")
    result = run(args.suite, args.tasks, args.steps, args.fooled_px, names, args.noise, args.seed)
    result["date"] = time.strftime("%Y-%m-%d")
    print(f"object visible in {100 * result['visible_fraction']:.0f} % of steps")
    for m, s in result["summary"].items():
        print(f"{m}: error mean {s['mean_error_px']:.2f} px, p95 {s['p95_error_px']:.2f}, "
              f"max {s['max_error_px']:.2f}; camera matched in {100 * s['matched_fraction']:.0f} % of steps")
    out = args.out or RESULTS / f"tracking-{args.suite}.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    print(f"written: {write_json_atomic(out, result)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
