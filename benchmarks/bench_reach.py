"""What the planner's first candidates can reach: the sampler's initial action sequences under true physics.

CEM starts every episode from the sampler's initial distribution. With a perfect model (the sim-oracle) the
expected-distance cost changes only when a candidate moves the object, so if no first candidate does, every
cost ties and CEM has nothing to refit to. For each task of a suite this rolls `--candidates` draws of the
recipe's sampler (horizon 15) out in the simulator from the state the first plan starts from (reset, then the
loop's zero-action context step) and reports the share that move the designated pixel by more than 1 px, the
share that end more than 2 px closer to the goal, the best final distance, and how far the arm starts from
the object. Printed and written as JSON:

    MUJOCO_GL=egl .venv/bin/python benchmarks/bench_reach.py [--suite push-seen] [--tasks 8] [--candidates 100]
        [--recipe recipes/oracle_expdist.yaml] [--set sampler.initial_std_m=0.06] [--out reach.json]
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import numpy as np
import torch

from vmpc.files import write_json_atomic
from vmpc.planning.task import TaskConfig, resolve_task
from vmpc.planning.truth import EpisodeTrack
from vmpc.planning.validation import sampler_action_dim
from vmpc.recipe import load_recipe

ROOT = Path(__file__).resolve().parents[1]
HORIZON = 15


def task_reach(env, sampler, task, candidates: int, generator) -> dict:
    obs = env.reset(seed=task.seed, task=task)
    obs = env.step(np.zeros(sampler_action_dim(sampler, HORIZON), np.float32))  # the loop's context step
    track = EpisodeTrack(env, task, obs)
    start = track.true_pixels[-1]  # (P, 2)
    goals = np.asarray(task.goals, dtype=np.float64)
    initial = float(np.linalg.norm(start - goals, axis=-1).mean())
    mean, cov = sampler.initial(HORIZON)
    actions = sampler.to_actions(sampler.sample(mean, cov, candidates, generator)).numpy()  # (n, T, A)
    moved, finals = [], []
    for plan in actions:
        pixels = track.rollout_pixels(plan)  # (T+1, P, 2)
        moved.append(float(np.linalg.norm(pixels - pixels[0], axis=-1).max()))
        finals.append(float(np.linalg.norm(pixels[-1] - goals, axis=-1).mean()))
    moved, finals = np.asarray(moved), np.asarray(finals)
    arm = np.asarray(obs.state[:2], dtype=np.float64)
    obj = np.asarray(obs.objects[task.objects[0]][:2], dtype=np.float64)
    return {"task": task.name, "initial_distance_px": initial,
            "arm_to_object_cm": float(100 * np.linalg.norm(arm - obj)),
            "moved_1px_fraction": float(np.mean(moved > 1.0)),
            "closer_2px_fraction": float(np.mean(finals < initial - 2.0)),
            "best_final_px": float(finals.min()), "lifted_step_fraction": float(np.mean(actions[..., 2] > 0))}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--suite", default="push-seen")
    parser.add_argument("--tasks", type=int, default=8)
    parser.add_argument("--candidates", type=int, default=100)
    parser.add_argument("--recipe", type=Path, default=ROOT / "recipes" / "oracle_expdist.yaml",
                        help="the recipe whose env and sampler are used")
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                        help="override a recipe value, e.g. --set sampler.initial_std_m=0.06 (repeatable)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=None, help="default: benchmarks/results/reach-<suite>.json")
    args = parser.parse_args(argv)
    recipe = load_recipe(args.recipe, args.overrides)
    env, sampler = recipe.build("env"), recipe.build("sampler")
    generator = torch.Generator().manual_seed(args.seed)
    start, rows = time.perf_counter(), []
    load_before = os.getloadavg()
    try:
        for index in range(args.tasks):
            row = task_reach(env, sampler, resolve_task(TaskConfig(suite=args.suite, index=index), env),
                             args.candidates, generator)
            rows.append(row)
            print(f"{row['task']}: arm {row['arm_to_object_cm']:.1f} cm from the object; of {args.candidates} "
                  f"first candidates {100 * row['moved_1px_fraction']:.0f} % move it > 1 px, "
                  f"{100 * row['closer_2px_fraction']:.0f} % end > 2 px closer (best {row['best_final_px']:.1f} "
                  f"of {row['initial_distance_px']:.1f} px)", flush=True)
    finally:
        env.close()
    summary = {key: float(np.mean([r[key] for r in rows]))
               for key in ("moved_1px_fraction", "closer_2px_fraction", "arm_to_object_cm")}
    summary["tasks_with_a_closer_candidate"] = int(sum(r["closer_2px_fraction"] > 0 for r in rows))
    print(f"{args.suite}: mean {100 * summary['moved_1px_fraction']:.0f} % of first candidates move the object, "
          f"{100 * summary['closer_2px_fraction']:.1f} % bring it > 2 px closer; "
          f"{summary['tasks_with_a_closer_candidate']} of {len(rows)} tasks have such a candidate")
    out = args.out or ROOT / "benchmarks" / "results" / f"reach-{args.suite}.json"
    result = {"suite": args.suite, "tasks": len(rows), "candidates": args.candidates, "horizon": HORIZON,
              "recipe": str(args.recipe), "overrides": args.overrides, "seed": args.seed, "summary": summary,
              "per_task": rows,
              "seconds": time.perf_counter() - start, "load_average_before": load_before,
              "date": time.strftime("%Y-%m-%d")}
    out.parent.mkdir(parents=True, exist_ok=True)
    print(f"written: {write_json_atomic(out, result)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
