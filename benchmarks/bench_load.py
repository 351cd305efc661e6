"""Seconds per plan while another process keeps one core busy, and just after it stops: torch's count of all
cores against the count `vmpc run` takes by default (vmpc.runtime.threads.free_cores: the cores other
processes leave free, measured as it starts).

One episode of the shipped planner (eager, as `vmpc run` plans) on a task, five times in this process: on the
idle machine with all cores; beside a busy-looping process with the free-core count and with all cores; and
a second after that process ended, when the 1-minute load average still counts it, with the free-core count
and then with the count the load average gives (each entry records that count, `load_average_threads`).
Prints and writes the median plan of each with the same run's float32 matmul rate and the load averages.

    .venv/bin/python benchmarks/bench_load.py [--task push-seen/12] [--out benchmarks/results/load.json]
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

import torch

from vmpc.runtime.threads import free_cores, usable_cores

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(Path(__file__).parent))
from bench_planning import _benchmark, cpu_flags, plan_seconds, write_results  # noqa: E402  (a sibling script)

SETTLE_S = 1.0  # for the busy-looping process to start, or to be gone


def episode_plans(runner, task, seed: int, threads: int) -> dict:
    torch.set_num_threads(threads)
    load = os.getloadavg()[0]
    start = time.perf_counter()
    episode = runner.planner.episode(runner.env, task, seed, progress=False)
    plans = plan_seconds(episode)
    cores = usable_cores()
    return {"threads": threads, "load_average_before": load,
            "load_average_threads": max(1, min(cores, round(cores - load))), "plans_s": plans,
            "median_plan_s": statistics.median(plans), "episode_s": time.perf_counter() - start,
            "final_distance_px": episode.metrics["final_distance_px"]}


def main(argv=None) -> int:
    from vmpc.evaluation.bench import MethodRunner

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--task", default="push-seen/12")
    parser.add_argument("--out", default=str(Path(__file__).parent / "results" / "load.json"))
    args = parser.parse_args(argv)
    os.environ.setdefault("MUJOCO_GL", "egl")
    cores = usable_cores()
    torch.set_num_threads(cores)
    matmul = _benchmark("bench_predictor").matmul_gflops(torch.float32)
    print(f"{cores} cores, float32 matmul (2048²) {matmul:.0f} GFLOP/s, flags {' '.join(cpu_flags())}, load "
          f"{os.getloadavg()[0]:.2f}", flush=True)
    runner = MethodRunner(str(ROOT / "recipes" / "sna_expdist.yaml"), ["predictor.compile=false"])
    suite, index = args.task.rsplit("/", 1)
    task, seed = runner.tasks(suite)[int(index)], runner.recipe.seed + int(index)
    results = {"date": time.strftime("%Y-%m-%d %H:%M"), "cpu": _benchmark("bench_cem").cpu_name(),
               "cpu_flags": cpu_flags(), "cores": cores, "matmul_gflops_float32": matmul, "task": args.task}
    results["idle_all_cores"] = episode_plans(runner, task, seed, cores)
    hog = subprocess.Popen([sys.executable, "-c", "while True: pass"])
    try:
        time.sleep(SETTLE_S)
        results["busy_free_cores"] = episode_plans(runner, task, seed, free_cores())
        results["busy_all_cores"] = episode_plans(runner, task, seed, cores)
    finally:
        hog.kill()
        hog.wait()
    time.sleep(SETTLE_S)
    results["after_busy_free_cores"] = episode_plans(runner, task, seed, free_cores())
    # the count the load average gives now, while it still counts the process that has ended
    results["after_busy_load_average_threads"] = episode_plans(
        runner, task, seed, results["after_busy_free_cores"]["load_average_threads"])
    idle = results["idle_all_cores"]["median_plan_s"]
    for name in ("idle_all_cores", "busy_free_cores", "busy_all_cores", "after_busy_free_cores",
                 "after_busy_load_average_threads"):
        entry = results[name]
        print(f"{name}: {entry['threads']} threads (the load average's rule: {entry['load_average_threads']}), "
              f"load {entry['load_average_before']:.2f}, median plan "
              f"{entry['median_plan_s']:.2f} s = {entry['median_plan_s'] / idle:.2f} x idle (plans "
              + " ".join(f"{s:.2f}" for s in entry["plans_s"]) + ")", flush=True)
    write_results(args.out, results)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
