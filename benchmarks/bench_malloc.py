"""Planning speed with and without vmpc.runtime.malloc's thresholds, each in fresh processes (alternated).

    .venv/bin/python benchmarks/bench_malloc.py [--rounds 3] [--out benchmarks/results/malloc.json]

glibc adapts its mmap threshold to the blocks a process has freed, so the effect shows only in a process
that has not already freed large blocks: each child builds the compact sna (random weights), plans once
(warm-up, compiling) and times `--calls` CEM iterations of 200 x 15 frames (pixel maps only, as the
planner asks). Children with VMPC_MALLOC_TUNING=0 and with the default alternate, `--rounds` of each.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

VARIANTS = {"glibc default (VMPC_MALLOC_TUNING=0)": "0", "vmpc.runtime.malloc thresholds": "1"}


def child(compile_: bool, calls: int) -> None:
    import torch
    from bench_predictor import planning_inputs

    from vmpc import registry

    torch.manual_seed(0)
    model = registry.create("predictor", "sna", {"size": "compact", "compile": compile_}).eval()
    images, states, actions, maps = planning_inputs(200, 15)
    times = []
    with torch.inference_mode():
        model(images, states, actions, maps, with_images=False)
        for _ in range(calls):
            start = time.perf_counter()
            model(images, states, actions, maps, with_images=False)
            times.append(time.perf_counter() - start)
    print(json.dumps(times))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--calls", type=int, default=4)
    parser.add_argument("--out", default="benchmarks/results/malloc.json")
    parser.add_argument("--child", choices=["compiled", "eager"], help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.child:
        child(args.child == "compiled", args.calls)
        return 0
    result = {"what": "one CEM iteration (compact sna, random weights, bf16, 200 x 15 frames, maps only), "
                      "seconds per call in fresh processes", "threads": os.cpu_count(), "modes": {}}
    for mode in ("compiled", "eager"):
        samples = {name: [] for name in VARIANTS}
        for _ in range(args.rounds):
            for name, flag in VARIANTS.items():
                env = dict(os.environ, VMPC_MALLOC_TUNING=flag)
                env.pop("MALLOC_MMAP_THRESHOLD_", None)
                env.pop("MALLOC_TRIM_THRESHOLD_", None)
                out = subprocess.run([sys.executable, __file__, "--child", mode, "--calls", str(args.calls)],
                                     env=env, capture_output=True, text=True, check=True).stdout
                samples[name] += json.loads(out.strip().splitlines()[-1])
        medians = {name: statistics.median(s) for name, s in samples.items()}
        before, after = medians.values()
        result["modes"][mode] = {"median_s": medians, "all_s": samples, "speedup": before / after}
        print(f"{mode:8s} " + "  ".join(f"{name}: {m:.3f} s" for name, m in medians.items())
              + f"  -> {before / after:.2f}x")
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(result, indent=2) + "\n")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
