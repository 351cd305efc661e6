"""Throughput of the sawyer-push env against raw robosuite.

    .venv/bin/python benchmarks/bench_env.py [--steps 60] [--image-size 64] [--out benchmarks/results/env.json]
                                             [--picture docs/img/sawyer-push.png]

Measures, on the same task, controller and control period:
  raw robosuite steps/s with robosuite's own camera observation (the baseline the wrapper must keep >= 80%
  of), raw robosuite steps/s without a camera, vmpc env steps/s (its fast renderer included), frames/s of the
  renderer alone, one 30-step episode (reset + 30 steps + frames), soft vs hard reset time, and one 15-step
  candidate roll-out (what sim-oracle runs per candidate) with the env's lean control step against
  robosuite's own step (alternated, medians of --rollouts; the two give the same simulation bit for bit).
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

import numpy as np
from vmpc_envs.layout import sample_layout
from vmpc_envs.robosuite_build import make_robosuite_task

import vmpc.registry

SCENE = ["cube", "block", "cylinder"]


def _random_goals(task, rng, steps, height_m):
    """Absolute (x, y, z, grip) commands a random pusher would send: small moves around the start."""
    site = task.robots[0].eef_site_id["right"]
    for _ in range(steps):
        xy = task.sim.data.site_xpos[site][:2] + rng.normal(0, 0.035, 2)
        yield np.array([*np.clip(xy, -0.15, 0.15), height_m, 1.0])


def _raw_steps_per_s(config, steps, rng, **robosuite_kwargs) -> float:
    task = make_robosuite_task(config, **robosuite_kwargs)
    layout = sample_layout(0, SCENE, config.workspace_xy)
    task.placements = {n: (layout.xy[n], layout.yaw[n]) for n in SCENE}
    task.reset()
    height_m = task.table_top_z + config.push_height_m
    task.step(next(_random_goals(task, rng, 1, height_m)))  # warm-up (first render, JIT)
    start = time.perf_counter()
    for goal in _random_goals(task, rng, steps, height_m):
        obs, *_ = task.step(goal)
    elapsed = time.perf_counter() - start
    if robosuite_kwargs.get("use_camera_obs"):
        assert obs["pushview_image"].shape == (config.image_size, config.image_size, 3)
    task.close()
    return steps / elapsed


def _hard_reset_s(config, repeats=3) -> float:
    task = make_robosuite_task(config, hard_reset=True)
    start = time.perf_counter()
    for _ in range(repeats):
        task.reset()
    elapsed = (time.perf_counter() - start) / repeats
    task.close()
    return elapsed


def _rollout_seconds(image_size, repeats, rng) -> dict:
    """Median wall seconds of one 15-step roll-out, lean control step vs robosuite's step, alternated."""
    envs = {}
    for lean in (True, False):
        env = vmpc.registry.create("env", "sawyer-push", {"objects": SCENE, "image_size": image_size})
        env.lean_control = lean
        env.reset(seed=0)
        envs["lean" if lean else "robosuite"] = env
    times = {name: [] for name in envs}
    for _ in range(repeats):
        plan = np.concatenate([rng.normal(0, 0.035, (15, 2)), rng.integers(0, 2, (15, 1))], axis=1)
        for name, env in envs.items():
            start = time.perf_counter()
            env.rollout(plan)
            times[name].append(time.perf_counter() - start)
    for env in envs.values():
        env.close()
    lean, robosuite = (float(np.median(times[name])) for name in ("lean", "robosuite"))
    return {"rollout_15_lean_s": lean, "rollout_15_robosuite_s": robosuite,
            "ratio_rollout_robosuite_to_lean": robosuite / lean}


def save_picture(path: Path, scale: int = 4) -> None:
    """First frames of push-seen/00, push-unseen/00, stationary-seen/00 and lift-over/00, side by side;
    white circles: designated pixels, black crosses: goals (a stationary pixel's goal is its start)."""
    import cv2
    import imageio.v2 as imageio

    def centre(row, col):  # pixel (row, col) -> (x, y) of its centre in the upscaled picture
        return int((col + 0.5) * scale), int((row + 0.5) * scale)

    env = vmpc.registry.create("env", "sawyer-push", {})
    panels = []
    for suite in ("push-seen", "push-unseen", "stationary-seen", "lift-over"):
        task = env.tasks(suite)[0]
        frame = env.reset(seed=task.seed, task=task).image
        big = cv2.resize(frame, None, fx=scale, fy=scale, interpolation=cv2.INTER_NEAREST)
        for (row, col), (goal_row, goal_col) in zip(task.designated, task.goals, strict=True):
            cv2.circle(big, centre(row, col), 2 * scale, (255, 255, 255), 1)
            cv2.drawMarker(big, centre(goal_row, goal_col), (0, 0, 0), cv2.MARKER_CROSS, 3 * scale, 1)
        panels.append(np.pad(big, ((0, 0), (0, 4), (0, 0)), constant_values=255))
    env.close()
    path.parent.mkdir(parents=True, exist_ok=True)
    imageio.imwrite(path, np.concatenate(panels, axis=1)[:, :-4])
    print(f"wrote {path}")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=60, help="timed steps per measurement")
    parser.add_argument("--image-size", type=int, default=64)
    parser.add_argument("--out", type=Path, default=Path(__file__).parent / "results" / "env.json")
    parser.add_argument("--rollouts", type=int, default=5, help="timed roll-outs per control-step kind")
    parser.add_argument("--picture", type=Path, default=None,
                        help="also save frames of four tasks (x4 nearest-neighbour) with start/goal marks")
    args = parser.parse_args(argv)
    if args.picture is not None:
        save_picture(args.picture)

    env = vmpc.registry.create("env", "sawyer-push", {"objects": SCENE, "image_size": args.image_size})
    config = env.config
    rng = np.random.default_rng(0)
    results = {"image_size": args.image_size, "steps": args.steps, "load_average_1min": os.getloadavg()[0],
               "control_period_s": config.control_period_s, "sim_timestep_s": config.sim_timestep_s}

    results["raw_camera_steps_per_s"] = _raw_steps_per_s(
        config, max(10, args.steps // 3), rng, use_camera_obs=True, has_offscreen_renderer=True,
        camera_names="pushview", camera_heights=args.image_size, camera_widths=args.image_size)
    results["raw_no_camera_steps_per_s"] = _raw_steps_per_s(config, args.steps, rng)

    env.reset(seed=0)
    env.step([0.0, 0.0, 0])
    start = time.perf_counter()
    for _ in range(args.steps):
        env.step([*rng.normal(0, 0.035, 2), 0])
    results["vmpc_steps_per_s"] = args.steps / (time.perf_counter() - start)

    start = time.perf_counter()
    for _ in range(3 * args.steps):
        env.render()
    results["render_frames_per_s"] = 3 * args.steps / (time.perf_counter() - start)

    episodes = []
    for seed in range(3):
        start = time.perf_counter()
        env.reset(seed=seed)
        for _ in range(30):
            env.step([*rng.normal(0, 0.035, 2), int(rng.random() < 0.2) * rng.integers(1, env.lift_values)])
        episodes.append(time.perf_counter() - start)
    results["episode_30_steps_s"] = float(np.mean(episodes))

    start = time.perf_counter()
    for seed in range(5):
        env.reset(seed=seed)
    results["soft_reset_s"] = (time.perf_counter() - start) / 5
    env.close()
    results["hard_reset_s"] = _hard_reset_s(config)

    results.update(_rollout_seconds(args.image_size, args.rollouts, rng))

    results["ratio_vmpc_to_raw_camera"] = results["vmpc_steps_per_s"] / results["raw_camera_steps_per_s"]
    results["ratio_vmpc_to_raw_no_camera"] = results["vmpc_steps_per_s"] / results["raw_no_camera_steps_per_s"]
    results["targets"] = {"ratio_vmpc_to_raw_camera >= 0.8": results["ratio_vmpc_to_raw_camera"] >= 0.8,
                          "episode_30_steps_s < 1": results["episode_30_steps_s"] < 1.0}
    for key, value in results.items():
        print(f"{key:32s} {value:.3f}" if isinstance(value, float) else f"{key:32s} {value}")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(results, indent=2) + "\n")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
