"""Seconds per plan while another process keeps one core busy, just after it stops, and when it starts
mid-episode: torch's count of all cores against what `vmpc run` does by default (vmpc.runtime.threads: the
cores other processes leave free as it starts, followed between plans).

One episode of the shipped planner (eager, as `vmpc run` plans) on a task, seven times in this process: on the
idle machine with all cores; beside a busy-looping process with the free-core count and with all cores; a
second after that process ended, when the 1-minute load average still counts it, with the free-core count
and with the count the load average gives (each entry records it, `load_average_threads`); and with such a
process started before the second plan, following the free cores between plans (`FreeCores`) and staying on
the count it started with. Prints and writes the median plan of each (per-plan threads beside it) with the
same run's float32 matmul rate and the load averages.

    .venv/bin/python benchmarks/bench_load.py [--task push-seen/12] [--out benchmarks/results/load.json]
"""

from __future__ import annotations

import argparse
import os
import signal
import statistics
import subprocess
import sys
import time
from pathlib import Path

import torch

from vmpc.runtime.threads import FreeCores, cores_left, free_cores, usable_cores

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(Path(__file__).parent))
from bench_planning import _benchmark, cpu_flags, plan_seconds, write_results  # noqa: E402  (a sibling script)

SETTLE_S = 1.0  # for the busy-looping process to start, or to be gone


def episode_plans(runner, task, seed: int, threads: int, before_plan=None) -> dict:
    torch.set_num_threads(threads)
    load = os.getloadavg()[0]
    start = time.perf_counter()
    episode = runner.planner.episode(runner.env, task, seed, progress=False, before_plan=before_plan)
    plans = plan_seconds(episode)
    return {"threads": threads, "plan_threads": episode.threads, "load_average_before": load,
            "load_average_threads": cores_left(usable_cores(), load), "plans_s": plans,
            "median_plan_s": statistics.median(plans), "episode_s": time.perf_counter() - start,
            "final_distance_px": episode.metrics["final_distance_px"]}


def busy_loop() -> int:
    """The pid of a busy-looping process that is not this one's descendant (its parent has exited): the free-core
    count leaves this process's own children out of what other processes keep busy."""
    start = ("import subprocess, sys; print(subprocess.Popen([sys.executable, '-c', 'while True: pass'], "
             "stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL).pid)")
    return int(subprocess.run([sys.executable, "-c", start], capture_output=True, text=True, check=True).stdout)


def busy_from_the_second_plan(follow: bool):
    """A `before_plan` that starts a busy-looping process before the second plan (and, with `follow`, keeps the
    thread count on the free cores as `vmpc run` does); and a function that stops that process."""
    hog, calls, follower = [], [], FreeCores() if follow else None

    def before_plan():
        calls.append(None)
        if len(calls) == 2:
            hog.append(busy_loop())
        if follower is not None:
            follower.update()

    def stop():
        for pid in hog:
            os.kill(pid, signal.SIGKILL)
    return before_plan, stop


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
    hog = busy_loop()
    try:
        time.sleep(SETTLE_S)
        results["busy_free_cores"] = episode_plans(runner, task, seed, free_cores())
        results["busy_all_cores"] = episode_plans(runner, task, seed, cores)
    finally:
        os.kill(hog, signal.SIGKILL)
    time.sleep(SETTLE_S)
    results["after_busy_free_cores"] = episode_plans(runner, task, seed, free_cores())
    # the count the load average gives now, while it still counts the process that has ended
    results["after_busy_load_average_threads"] = episode_plans(
        runner, task, seed, results["after_busy_free_cores"]["load_average_threads"])
    for follow in (True, False):  # a process that starts while an episode runs, after its first plan
        before_plan, stop = busy_from_the_second_plan(follow)
        try:
            name = "busy_from_the_second_plan_" + ("followed" if follow else "all_cores")
            results[name] = episode_plans(runner, task, seed, free_cores(), before_plan)
        finally:
            stop()
        time.sleep(SETTLE_S)
    idle = results["idle_all_cores"]["median_plan_s"]
    for name in ("idle_all_cores", "busy_free_cores", "busy_all_cores", "after_busy_free_cores",
                 "after_busy_load_average_threads", "busy_from_the_second_plan_followed",
                 "busy_from_the_second_plan_all_cores"):
        entry = results[name]
        print(f"{name}: {entry['threads']} threads (per plan {entry['plan_threads']}; the load average's rule: "
              f"{entry['load_average_threads']}), "
              f"load {entry['load_average_before']:.2f}, median plan "
              f"{entry['median_plan_s']:.2f} s = {entry['median_plan_s'] / idle:.2f} x idle (plans "
              + " ".join(f"{s:.2f}" for s in entry["plans_s"]) + ")", flush=True)
    write_results(args.out, results)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
