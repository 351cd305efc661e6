"""Where an eager planning roll-out's time goes, beside this CPU's float32 matmul: each convolution of a
predictor (the 1x1 head included) timed alone at the planning batch, on the input it saw in a roll-out, and
the roll-out itself; what the convolutions leave of the roll-out's time is its pointwise work.

    .venv/bin/python benchmarks/bench_layers.py [--checkpoint checkpoints/sna-push64.pt] [--batch 60]
        [--repeats 2] [--threads 2] [--out benchmarks/results/layers.json]

The matmul is measured before and after every repeat, and each rate is read against the mean of the two
around it (this host's speed drifts within minutes); so is the same product as oneDNN's 1x1 convolution,
the library of the model's convolutions, which on some CPUs is much the faster GEMM. A layer timed alone
finds its input and weights in cache: inside a roll-out it may take longer, so what the convolutions leave
is an upper bound on the pointwise work. The roll-out is also timed compositing with torch instead of the
one-pass C code (vmpc_predictors/native.py), in turns with the shipped one, and the ratio of the two kept.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

import torch
from torch.utils.flop_counter import FlopCounterMode
from vmpc_predictors import native

from vmpc import checkpoint
from vmpc.errors import CheckpointError

sys.path.insert(0, str(Path(__file__).resolve().parent))  # this folder's scripts: their timing helpers
import bench_cem  # noqa: E402
import bench_planning  # noqa: E402
import bench_predictor  # noqa: E402

HORIZON = 15


def median_s(fn, repeats: int) -> float:
    fn()  # warm-up: oneDNN's primitive cache, the allocator
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def alternated(shipped, other, repeats: int) -> tuple[float, float, float]:
    """Both timed in turns (this host's speed drifts within minutes): (median seconds of each, median of
    the per-turn ratios shipped / other)."""
    shipped(), other()  # warm-up
    times = ([], [])
    for _ in range(repeats):
        for fn, kept in zip((shipped, other), times, strict=True):
            start = time.perf_counter()
            fn()
            kept.append(time.perf_counter() - start)
    ratios = [a / b for a, b in zip(*times, strict=True)]
    return statistics.median(times[0]), statistics.median(times[1]), statistics.median(ratios)


def rollout_without_native(model, inputs):
    with native.turned_off():
        return model(*inputs, with_images=False)


def layer_inputs(model, inputs, batch: int) -> dict:
    """name -> (module, a copy of its input) for every convolution a roll-out runs at `batch` sequences."""
    seen, hooks = {}, []
    for name, module in model.named_modules():
        if isinstance(module, torch.nn.Conv2d | torch.nn.ConvTranspose2d):
            def keep(mod, args, name=name):
                if args[0].shape[0] == batch:
                    seen[name] = (mod, args[0].clone())
            hooks.append(module.register_forward_pre_hook(keep))
    try:
        with native.turned_off():  # torch's code: the one-pass compositing computes the 1x1 head in C
            model(*inputs, with_images=False)
    finally:
        for hook in hooks:
            hook.remove()
    return seen


def gflop(fn) -> float:
    with FlopCounterMode(display=False) as counter:
        fn()
    return counter.get_total_flops() / 1e9


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--checkpoint", default="checkpoints/sna-push64.pt")
    parser.add_argument("--batch", type=int, default=60, help="action sequences (the shipped planner's first "
                                                              "iteration: 60)")
    parser.add_argument("--repeats", type=int, default=2, help="rounds of matmul, layers, roll-out")
    parser.add_argument("--threads", type=int, default=2, help="torch intra-op threads")
    parser.add_argument("--timings", type=int, default=15, help="timed calls per layer and round (median)")
    parser.add_argument("--out", default="benchmarks/results/layers.json")
    args = parser.parse_args(argv)
    for key in ("batch", "repeats", "threads", "timings"):
        if getattr(args, key) < 1:
            parser.error(f"--{key} must be >= 1")
    torch.set_num_threads(args.threads)
    try:
        model = checkpoint.load(args.checkpoint, overrides={"compile": False, "autocast": "none"})
    except CheckpointError as error:
        parser.error(str(error))
    inputs = bench_predictor.planning_inputs(args.batch, HORIZON)
    load_before = os.getloadavg()
    with torch.inference_mode():
        layers = layer_inputs(model, inputs, args.batch)
        flops = {name: gflop(lambda m=m, x=x: m(x)) for name, (m, x) in layers.items()}
        model_gflop = bench_predictor.flops_per_frame(model, HORIZON) * args.batch * HORIZON / 1e9
        rounds = []
        for index in range(args.repeats):
            before = bench_predictor.matmul_gflops(torch.float32)
            onednn_before = bench_predictor.onednn_gemm_gflops(torch.float32)
            layer_s = {name: median_s(lambda m=m, x=x: m(x), args.timings) for name, (m, x) in layers.items()}
            # the roll-out as it ships, alternated with the same roll-out compositing with torch
            rollout_s, torch_compositing_s, ratio = alternated(
                lambda: model(*inputs, with_images=False), lambda: rollout_without_native(model, inputs),
                max(3, args.timings // 3))
            after = bench_predictor.matmul_gflops(torch.float32)
            onednn_after = bench_predictor.onednn_gemm_gflops(torch.float32)
            matmul, onednn = (before + after) / 2, (onednn_before + onednn_after) / 2
            convs_s = HORIZON * sum(layer_s.values())  # each runs once per predicted step at the full batch
            rounds.append({"float32_matmul_gflops": [before, after],
                           "float32_onednn_gemm_gflops": [onednn_before, onednn_after], "rollout_s": rollout_s,
                           "model_gflops": model_gflop / rollout_s,
                           "model_fraction_of_matmul": model_gflop / rollout_s / matmul,
                           "model_fraction_of_onednn_gemm": model_gflop / rollout_s / onednn,
                           "convolutions_s_alone": convs_s, "convolutions_share_of_rollout": convs_s / rollout_s,
                           "rollout_s_compositing_with_torch": torch_compositing_s,
                           "one_pass_compositing_time_ratio": ratio,
                           "layers": {name: {"input": list(layers[name][1].shape), "gflop": flops[name],
                                             "ms": 1e3 * s, "gflops": flops[name] / s,
                                             "fraction_of_matmul": flops[name] / s / matmul}
                                      for name, s in layer_s.items()}})
            conv_gflop = sum(flops.values())
            print(f"round {index}: float32 matmul {before:.0f}/{after:.0f} GFLOP/s (as oneDNN's 1x1 convolution "
                  f"{onednn_before:.0f}/{onednn_after:.0f}); roll-out of {args.batch} x "
                  f"{HORIZON} {rollout_s:.3f} s, the model {model_gflop / rollout_s:.0f} GFLOP/s = "
                  f"{model_gflop / rollout_s / matmul:.0%} of the matmul ({model_gflop / rollout_s / onednn:.0%} of "
                  f"oneDNN's); its convolutions alone "
                  f"{conv_gflop * HORIZON / convs_s:.0f} GFLOP/s = {conv_gflop * HORIZON / convs_s / matmul:.0%}, "
                  f"{convs_s / rollout_s:.0%} of the roll-out's time; compositing with torch instead "
                  f"{torch_compositing_s:.3f} s (the one-pass compositing {ratio:.3f} x its time)", flush=True)
            for name, entry in rounds[-1]["layers"].items():
                print(f"  {name:22s} {str(tuple(entry['input'])):20s} {entry['gflop']:.3f} GFLOP "
                      f"{entry['ms']:6.2f} ms {entry['gflops']:5.0f} GFLOP/s = {entry['fraction_of_matmul']:.0%}")
    result = {"date": time.strftime("%Y-%m-%d %H:%M"), "cpu": bench_cem.cpu_name(),
              "cpu_flags": bench_planning.cpu_flags(), "instruction_sets": bench_planning.instruction_sets(),
              "torch": torch.__version__, "threads": args.threads, "checkpoint": args.checkpoint,
              "batch": args.batch, "horizon": HORIZON, "model_gflop_per_rollout": model_gflop,
              "load_average_before": load_before, "rounds": rounds, "load_average_after": os.getloadavg()}
    bench_planning.write_results(args.out, result)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
