"""The sim-oracle's cost: candidate roll-outs per second three ways, and seconds per executed step in episodes.

Roll-outs: from one state of a push task, the same candidates (`--candidates` x 15 steps) rolled out
  - batched: `env.rollouts`, the candidates simulated side by side with the compiled arm law;
  - stepped: `env.rollout` per candidate (the env's own lean control step, the same compiled law);
  - robosuite: `env.rollout` per candidate through robosuite's own env.step (`lean_control = False`);
in this process, one core; the three must agree bit for bit (`identical`), and their ratios are printed.

Episodes: each variant (a recipe plus overrides, default the shipped oracle recipe) plans a fixed handful of
tasks with `vmpc bench`'s planner seeds, its roll-out workers as configured, and as `vmpc bench` without
media plans (the chosen plans' frames not rendered; `vmpc run` renders them, about 0.4 s a plan more);
per variant the median seconds
per plan, per executed step (plan / mpc.execute_steps), roll-outs per plan and the quality (final distance,
success). One batched roll-out is timed on one core (`--candidates`' first 8, the workers idle) before each
variant's first episode and after every one, and each plan is read against the mean of the two around its
episode: `plan_over_rollouts`, the median over the plans after the first of plan / (roll-outs x one roll-out
/ workers), is 1 where a plan is its roll-outs and nothing else (this host's roll-out time moves by half
within minutes, so a single timing would not do). The same run's float32 matmul rate, the load average and
the CPU flags are recorded beside them.

    .venv/bin/python benchmarks/bench_oracle.py [--tasks push-seen/00,...] [--candidates 40]
        [--variant NAME=RECIPE[,OVERRIDE...]] [--out benchmarks/results/oracle.json]
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
import bench_planning as planning  # noqa: E402  (a sibling script)
from bench_planning import _benchmark  # noqa: E402

DEFAULT_TASKS = "push-seen/00,push-seen/03,push-unseen/00,push-unseen/05"
DEFAULT_VARIANTS = ["oracle=recipes/oracle_expdist.yaml"]


TIMED_STEPS = 15  # the length of the roll-outs timed


def candidate_plans(env, candidates: int, steps: int = TIMED_STEPS) -> np.ndarray:  # (candidates, steps, 3), seeded
    rng = np.random.default_rng(0)
    return np.concatenate([rng.normal(0.0, env.max_step_m, (candidates, steps, 2)),
                           rng.integers(0, env.lift_values, (candidates, steps, 1))
                           * (rng.random((candidates, steps, 1)) < 0.1)], axis=2)


def rollout_ms(env, plans) -> float:
    """One batched roll-out's milliseconds on this core: `plans` rolled out together, per candidate."""
    start = time.perf_counter()
    env.rollouts(plans)
    return (time.perf_counter() - start) / len(plans) * 1e3


def plan_over_rollouts(entry: dict, steps: int = TIMED_STEPS) -> float:
    """Median over a variant's plans after the first of plan seconds / (roll-outs x one roll-out / workers),
    each plan against the roll-out time measured around its episode (`steps` steps long: a plan of a
    shrinking horizon is read against its own frames' share of it)."""
    workers = max(1, int((entry["predictor_config"] or {}).get("workers", 1)))
    seconds = [s for episode in entry["episodes"] for s in episode["plan_s"]]
    ratios = [s / (frames / steps * ms / 1e3 / min(workers, count))
              for s, count, frames, ms in zip(seconds, entry["plan_predictions"], entry["plan_predicted_frames"],
                                               entry["rollout_ms_per_plan"], strict=True)]
    return float(np.median(planning.after_first(ratios)[0]))


def rollout_rates(env, task, plans) -> dict:
    """`plans` (candidates, steps, 3) rolled out three ways from `task`'s start; `env` is reset to it and
    left there (its roll-outs restore its state)."""
    from vmpc import registry
    from vmpc.interfaces import Env

    candidates, steps = plans.shape[:2]
    reference = registry.create("env", "sawyer-push", {})
    reference.lean_control = False
    try:
        reference.reset(task=task)
        env.rollouts(plans[:1, :1])  # compile (or load) the arm law first
        timed, results = {}, {}
        for name, run in [("batched", lambda: env.rollouts(plans)),
                          ("stepped", lambda: Env.rollouts(env, plans)),  # the default: rollout() each
                          ("robosuite", lambda: Env.rollouts(reference, plans))]:
            start = time.perf_counter()
            results[name] = run()
            timed[name] = (time.perf_counter() - start) / candidates * 1e3
        identical = all(np.array_equal(results["batched"][k], results[other][k])
                        for other in ("stepped", "robosuite") for k in results["batched"])
    finally:
        reference.close()
    out = {"candidates": candidates, "steps": steps, "ms_per_candidate": timed, "identical": identical,
           "batched_over_stepped": timed["stepped"] / timed["batched"],
           "batched_over_robosuite": timed["robosuite"] / timed["batched"]}
    print(f"roll-outs of {candidates} x {steps} steps, ms per candidate: " + ", ".join(
        f"{k} {v:.1f}" for k, v in timed.items()) + f"; batched {out['batched_over_stepped']:.2f}x stepped, "
        f"{out['batched_over_robosuite']:.2f}x robosuite's step; bit for bit: {identical}", flush=True)
    return out


def _plan_variants(out: dict, variants, tasks, timer, group) -> None:
    """Each variant's episodes into `out`, each plan read against `group`'s roll-out time on `timer`."""
    for name, recipe_path, overrides in variants:
        # as `vmpc bench` plans without media: the chosen plan's frames are not rendered
        entry = planning.bench_variant(name, recipe_path, overrides, tasks, flops_per_frame=0.0, plan_frames=False,
                                       around={"rollout_ms": lambda: rollout_ms(timer, group)})
        entry["plan_over_rollouts"] = plan_over_rollouts(entry)
        out[name] = entry
        print(f"{name}: median plan {entry['median_plan_s']:.2f} s, {entry['mean_step_after_first_s']:.2f} s per "
              f"executed step, {entry['predictions_per_plan']:.0f} roll-outs per plan, "
              f"{entry['plan_over_rollouts']:.2f} x their time (one roll-out "
              + "/".join(f"{m:.0f}" for m in entry["rollout_ms_around_episodes"])
              + f" ms around its episodes); final {entry['mean_final_distance_px']:.2f} px, "
              f"{entry['successes']}/{len(tasks)} successes", flush=True)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tasks", default=DEFAULT_TASKS, help="SUITE/INDEX,... planned by every variant "
                                                               "(empty: roll-outs only)")
    parser.add_argument("--candidates", type=int, default=40, help="candidates of the roll-out comparison")
    parser.add_argument("--variant", action="append", help="NAME=RECIPE[,OVERRIDE...] (repeatable; default: "
                                                           "recipes/oracle_expdist.yaml)")
    parser.add_argument("--out", default=str(Path(__file__).parent / "results" / "oracle.json"))
    args = parser.parse_args(argv)
    if args.candidates < 1:
        parser.error("--candidates must be >= 1")
    os.environ.setdefault("MUJOCO_GL", "egl")
    predictor_bench = _benchmark("bench_predictor")
    import torch

    load_before = os.getloadavg()
    matmul = predictor_bench.matmul_gflops(torch.float32)
    print(f"float32 matmul (2048², {torch.get_num_threads()} threads) {matmul:.0f} GFLOP/s; flags "
          f"{' '.join(planning.cpu_flags())}; load {load_before[0]:.2f}", flush=True)
    results = {"date": time.strftime("%Y-%m-%d %H:%M"), "cpu": _benchmark("bench_cem").cpu_name(),
               "cpu_flags": planning.cpu_flags(), "cores": os.cpu_count(), "float32_matmul_gflops": matmul,
               "load_average_before": load_before}
    from vmpc import registry

    # one env for the roll-out comparison and for the one-core roll-out timed around each episode
    timer = registry.create("env", "sawyer-push", {})
    try:
        task = timer.tasks("push-seen")[0]
        timer.reset(task=task)
        plans = candidate_plans(timer, args.candidates)
        results["rollouts"] = rollout_rates(timer, task, plans)
        tasks = [t.strip() for t in args.tasks.split(",") if t.strip()]
        results["tasks"], results["variants"] = tasks, {}
        variants = [planning.parse_variant(v) for v in (args.variant or DEFAULT_VARIANTS)] if tasks else []
        _plan_variants(results["variants"], variants, tasks, timer, plans[:8])
    finally:
        timer.close()
    results["load_average_after"] = os.getloadavg()
    planning.write_results(args.out, results)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
