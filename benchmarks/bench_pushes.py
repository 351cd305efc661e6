"""How predictable are the simulated pushes? Random collection episodes, measured per object and step.

For every object-step of `--episodes` random episodes (the collection policy of `vmpc collect`, held-out
seeds) it records the object's horizontal displacement, whether the arm was near it (end-effector within the
object's footprint radius + `--near-m` at the start or end of the step), its tilt from upright and how far its
centre sank below its resting height. Printed and written as JSON, for one or more env settings side by side
(`--set key=value` applies to every setting; each `--variant name:key=value,key=value` adds one):

    MUJOCO_GL=egl .venv/bin/python benchmarks/bench_pushes.py --episodes 30 \\
        --variant undamped:object_settle_s=null,max_step_m=0.07 --variant default:

A quasi-static table has: untouched objects that never move, touched ones that move about as far as the arm
does in a step, and nothing tilted or pressed.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
import yaml
from vmpc_envs.env import SawyerPushEnv
from vmpc_envs.objects import CATALOGUE
from vmpc_envs.random_policy import PolicyConfig, PushPolicy

RESULTS = Path(__file__).parent / "results" / "pushes.json"


def _tilt_deg(quat_wxyz) -> float:
    w, x, y, z = quat_wxyz
    up_z = 1 - 2 * (x * x + y * y)  # world z component of the body's z axis
    return float(np.degrees(np.arccos(np.clip(up_z, -1, 1))))


def measure(env_overrides: dict, episodes: int, first_seed: int, steps: int, near_m: float) -> dict:
    config = SawyerPushEnv.Config(**env_overrides)
    env = SawyerPushEnv(config)
    policy_config = PolicyConfig()
    near_moves, far_moves, tilts, presses = [], [], [], []
    arm_steps = []
    start = time.perf_counter()
    try:
        for seed in range(first_seed, first_seed + episodes):
            obs = env.reset(seed=seed)
            policy = PushPolicy(policy_config, env, seed)
            sim = env.sim_env
            rest_z = {n: sim.table_top_z + CATALOGUE[n].half_height_m for n in env.scene}
            for _ in range(steps - 1):
                before = obs
                obs = env.step(policy(obs))
                arm_steps.append(float(np.linalg.norm(obs.state[:2] - before.state[:2])))
                for name in env.scene:
                    radius = CATALOGUE[name].footprint_radius_m + near_m
                    near = min(np.linalg.norm(s.state[:2] - s.objects[name][:2]) for s in (before, obs)) < radius
                    moved = float(np.linalg.norm(obs.objects[name][:2] - before.objects[name][:2]))
                    (near_moves if near else far_moves).append(moved)
                    body = sim.object_body_ids[name]
                    tilts.append(_tilt_deg(sim.sim.data.xquat[body]))
                    presses.append(max(0.0, rest_z[name] - float(obs.objects[name][2])))
    finally:
        env.close()
    near_moves, far_moves = np.array(near_moves), np.array(far_moves)
    tilts, presses = np.array(tilts), np.array(presses)

    def frac(a, threshold):
        return float((a > threshold).mean()) if a.size else 0.0

    return {"env": env_overrides, "episodes": episodes, "object_steps": int(near_moves.size + far_moves.size),
            "wall_s": round(time.perf_counter() - start, 1),
            "arm_step_m": {"mean": float(np.mean(arm_steps)), "max": float(np.max(arm_steps))},
            "near": {"steps": int(near_moves.size), "moved_gt_1cm": frac(near_moves, 0.01),
                     "p95_m": float(np.percentile(near_moves, 95)) if near_moves.size else 0.0,
                     "max_m": float(near_moves.max()) if near_moves.size else 0.0},
            "untouched": {"steps": int(far_moves.size), "moved_gt_1cm": frac(far_moves, 0.01),
                          "moved_gt_2mm": frac(far_moves, 0.002),
                          "max_m": float(far_moves.max()) if far_moves.size else 0.0},
            "tilted_gt_10deg": frac(tilts, 10.0), "pressed_gt_5mm": frac(presses, 0.005),
            "max_press_m": float(presses.max()), "max_tilt_deg": float(tilts.max())}


def _parse_assignments(text: str) -> dict:
    pairs = [p for p in text.split(",") if p]
    return {k: yaml.safe_load(v) for k, v in (p.split("=", 1) for p in pairs)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=30)
    parser.add_argument("--steps", type=int, default=30)
    parser.add_argument("--first-seed", type=int, default=9_000_000, help="clear of training and task seeds")
    parser.add_argument("--near-m", type=float, default=0.05)
    parser.add_argument("--variant", action="append", default=[], help="name:key=value,... (repeatable)")
    parser.add_argument("--out", type=Path, default=RESULTS)
    args = parser.parse_args()
    variants = args.variant or ["default:"]
    results = {}
    for variant in variants:
        name, _, assignments = variant.partition(":")
        results[name] = measure(_parse_assignments(assignments), args.episodes, args.first_seed, args.steps,
                                args.near_m)
        r = results[name]
        print(f"{name}: arm step {r['arm_step_m']['mean'] * 100:.1f} cm mean; near the arm "
              f"{r['near']['moved_gt_1cm']:.1%} of {r['near']['steps']} steps move > 1 cm (p95 "
              f"{r['near']['p95_m'] * 100:.1f} cm, max {r['near']['max_m'] * 100:.1f} cm); untouched "
              f"{r['untouched']['moved_gt_1cm']:.1%} > 1 cm, {r['untouched']['moved_gt_2mm']:.1%} > 2 mm of "
              f"{r['untouched']['steps']}; tilted > 10 deg {r['tilted_gt_10deg']:.1%}, pressed > 5 mm "
              f"{r['pressed_gt_5mm']:.1%} (max {r['max_press_m'] * 1000:.0f} mm); {r['wall_s']} s")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    record = {"benchmark": "pushes", "date": time.strftime("%Y-%m-%d"),
              "load_avg": open("/proc/loadavg").read().split()[:3], "variants": results}
    args.out.write_text(json.dumps(record, indent=2) + "\n")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
