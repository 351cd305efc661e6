"""Time CEM's own work for one planning step at the paper's size: 3 iterations x 200 samples x 15 steps,
with the expected-distance cost over 64x64 maps. Precomputed random maps stand in for the predictor, so the
time is sampling + rounding/clipping + the cost's distance product + the elite refit, nothing else.

    .venv/bin/python benchmarks/bench_cem.py [--repeats 30] [--pixels 1] [--threads 1]
        [--out benchmarks/results/cem.json]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import time
from pathlib import Path

import torch

from vmpc import registry

TARGET_MS = 30.0  # one planning step's CEM overhead on this CPU, next to ~seconds of prediction


def cpu_name() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=30)
    parser.add_argument("--pixels", type=int, default=1, help="designated pixels P")
    parser.add_argument("--sampler", default="hybrid-lift")
    # CEM's work is a few small ops plus one memory-bound product: one thread does it best, and on a shared
    # machine extra intra-op threads mostly wait on each other (measured: 15 ms with 1 thread, 72 ms with 2
    # at load 4.4 on 2 cores)
    parser.add_argument("--threads", type=int, default=1, help="torch intra-op threads")
    parser.add_argument("--out", default=str(Path(__file__).parent / "results" / "cem.json"))
    args = parser.parse_args(argv)
    torch.set_num_threads(args.threads)

    samples, horizon, size, iterations = 200, 15, 64, 3
    cost = registry.create("cost", "expected-distance", {})
    sampler = registry.create("sampler", args.sampler, {})
    cem = registry.create("optimizer", "cem", {"iterations": iterations, "samples": samples, "elites": 10})
    gen = torch.Generator().manual_seed(0)
    logits = torch.randn(samples, horizon, args.pixels, size * size, generator=gen)
    maps = torch.softmax(logits, dim=-1).reshape(samples, horizon, args.pixels, size, size)  # (B, T, P, H, W)
    goals = torch.rand(args.pixels, 2, generator=gen) * (size - 1)

    def objective(actions):  # (n, T, A) -> (n,): the maps do not depend on the actions here
        return cost(maps[: actions.shape[0]], goals)

    cem.optimize(objective, sampler, horizon, torch.Generator().manual_seed(1))  # warm-up (and grid cache)
    totals, phases = [], {"time_sample_s": [], "time_objective_s": [], "time_refit_s": []}
    for seed in range(args.repeats):
        start = time.perf_counter()
        cem.optimize(objective, sampler, horizon, torch.Generator().manual_seed(seed))
        totals.append((time.perf_counter() - start) * 1000)
        for key in phases:
            phases[key].append(cem.last_info[key] * 1000)
    median_ms = statistics.median(totals)
    result = {
        "what": f"CEM {iterations} it x {samples} samples x {horizon} steps, {args.pixels} px, "
                f"{size}x{size} maps, {args.sampler}, expected-distance",
        "median_ms": round(median_ms, 3),
        "min_ms": round(min(totals), 3),
        "phase_median_ms": {k.removeprefix("time_").removesuffix("_s"): round(statistics.median(v), 3)
                            for k, v in phases.items()},
        "repeats": args.repeats,
        "target_ms": TARGET_MS,
        "ratio_to_target": round(median_ms / TARGET_MS, 3),
        "torch": torch.__version__,
        "threads": torch.get_num_threads(),
        "load_average_1min": round(os.getloadavg()[0], 2),  # other work on the machine while measuring
        "cpu": cpu_name(),
    }
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=2) + "\n")
    print(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
