"""Predictor speed on this machine: planning (CEM iterations, MPC steps), training, GFLOP/s vs. a matmul.

    .venv/bin/python benchmarks/bench_predictor.py [--quick] [--out benchmarks/results/predictor.json]

A CEM iteration is one forward pass over `samples` action sequences of `horizon` predicted frames from one
shared context (images at batch 1, as the planner passes them), pixel maps only (the planner's candidates
are predicted with `with_images=False`); an MPC step is `iterations` of those. The
paper-size model is timed on fewer samples and scaled linearly to 200 (it says so in the JSON). Training is
forward + backward + Adam on random data. The machine is shared; the load average is recorded.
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
from torch.utils.flop_counter import FlopCounterMode
from vmpc_predictors import compiled as compiled_module
from vmpc_predictors import native

from vmpc import registry

CONTEXT = 2


def best_of(fn, repeats: int, clock=time.perf_counter, warm_up=True) -> float:
    if warm_up:
        fn()  # allocator, oneDNN primitive caches
    times = []
    for _ in range(repeats):
        start = clock()
        fn()
        times.append(clock() - start)
    return min(times)


def single_thread_cpu_s(fn) -> float:
    """CPU seconds of one thread: unlike wall time, barely moved by other jobs on this shared machine."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        return best_of(fn, 1, clock=time.process_time, warm_up=False)
    finally:
        torch.set_num_threads(threads)


def matmul_gflops(dtype, n=2048, repeats=5) -> float:
    """torch's n x n matmul (MKL's GEMM in this build)."""
    a, b = torch.randn(n, n, dtype=dtype), torch.randn(n, n, dtype=dtype)
    return 2 * n ** 3 / best_of(lambda: a @ b, repeats) / 1e9


def onednn_gemm_gflops(dtype, n=2048, repeats=5) -> float:
    """The same n x n product as a 1x1 convolution, which torch hands to oneDNN, the library of the model's
    convolutions. On some CPUs it is much the faster GEMM (on a 2-core AVX-512 EPYC about twice MKL's)."""
    x, w = torch.randn(1, n, 1, n, dtype=dtype), torch.randn(n, n, 1, 1, dtype=dtype)
    return 2 * n ** 3 / best_of(lambda: torch.nn.functional.conv2d(x, w), repeats) / 1e9


def planning_inputs(samples, horizon, seed=0, pixels=2):
    g = torch.Generator().manual_seed(seed)
    images = torch.rand(1, CONTEXT, 3, 64, 64, generator=g)
    states = torch.rand(1, CONTEXT, 3, generator=g)
    actions = (torch.rand(samples, CONTEXT - 1 + horizon, 3, generator=g) - 0.5) * 0.1
    actions[:, :CONTEXT - 1] = actions[:1, :CONTEXT - 1]  # one shared past action
    maps = torch.zeros(1, pixels, 64, 64)
    # one-hot maps: the first two at (30, 20) and (40, 44), any more 2 px apart in rows of 8 from (20, 20)
    spots = [(30, 20), (40, 44)] + [(20 + 2 * (p // 8), 20 + 2 * (p % 8)) for p in range(max(0, pixels - 2))]
    for p, (row, col) in enumerate(spots[:pixels]):
        maps[0, p, row, col] = 1.0
    return images, states, actions, maps


def flops_per_frame(model, horizon) -> float:
    """The model's matmul and convolution FLOPs per predicted frame, counted on torch's code (the one-pass
    compositing computes the head's matmul in C, where the counter does not see it)."""
    images, states, actions, maps = planning_inputs(1, horizon)
    with torch.inference_mode(), native.turned_off(), FlopCounterMode(display=False) as counter:
        model(images, states, actions, maps)
    return counter.get_total_flops() / actions.shape[1]


def default_variant() -> str:
    """What the planner's defaults (`autocast: auto`, `compile: true`) run on this CPU: bf16 where the CPU
    has native bf16 (AMX or AVX-512 BF16), else float32 (emulated bf16 is several times slower)."""
    return "bf16+compile" if compiled_module.fast_bf16("cpu") else "none+compile"


def default_precisions() -> list[str]:
    """float32 always; bf16 only where the CPU runs it natively (emulated bf16 takes many minutes to time and
    is not what the planner uses there)."""
    return ["none", "bf16"] if compiled_module.fast_bf16("cpu") else ["none"]


def bench_planning(name, params, samples, horizon, repeats, pixels=2, precisions=("none", "bf16")):
    """Eager and compiled, per precision, the two alternated `repeats` times (medians): this machine's speed
    drifts by +-20 % within minutes, so back-to-back pairs compare."""
    out = {}
    predictions = {}
    for autocast in precisions:
        torch.manual_seed(0)  # the same weights for both precisions
        model = registry.create("predictor", name, {**params, "autocast": autocast}).eval()
        images, states, actions, maps = planning_inputs(samples, horizon, pixels=pixels)
        variants = [(autocast, False), (f"{autocast}+compile", True)]
        with torch.inference_mode():
            def run():  # as the planner asks for its candidates: pixel maps only
                return model(images, states, actions, maps, with_images=False)  # noqa: B023
            times = {key: [] for key, _ in variants}
            first = {}
            for key, compiled in variants:  # first calls: warm-up, and for the compiled one its compiling
                model.config.compile = compiled
                start = time.perf_counter()
                run()
                first[key] = time.perf_counter() - start
            for _ in range(repeats):
                for key, compiled in variants:
                    model.config.compile = compiled
                    times[key].append(best_of(run, 1, warm_up=False))
            for key, compiled in variants:
                model.config.compile = compiled
                out[key] = {"measured_samples": samples, "measured_iteration_s": statistics.median(times[key]),
                            "repeats": repeats, "all_s": times[key],
                            # a compiled graph is built for one thread count: not re-timed at 1 thread
                            "measured_single_thread_cpu_s": None if compiled else single_thread_cpu_s(run)}
                if compiled:
                    out[key]["first_call_s"] = first[key]  # includes compiling (or loading it from cache)
                    # True: compiling failed and these are eager numbers (the run warned)
                    out[key]["compile_fell_back"] = compiled_module.compile_failed()
            model.config.compile = False
            predictions[autocast] = model(images, states, actions[:8], maps)
    return out, predictions


def bench_training(name, params, batch, frames, repeats, precisions=("none", "bf16")):
    out = {}
    for autocast in precisions:
        torch.manual_seed(0)
        model = registry.create("predictor", name, {**params, "autocast": autocast})
        optimizer = torch.optim.Adam(model.parameters(), lr=1e-3)
        seq = torch.rand(batch, frames, 3, 64, 64)
        states = torch.rand(batch, frames, 3)
        actions = torch.rand(batch, frames - 1, 3) - 0.5

        def step():
            rollout = model.forward_with_states(seq[:, :CONTEXT], states[:, :CONTEXT], actions,  # noqa: B023
                                                ground_truth=seq, ground_truth_states=states,  # noqa: B023
                                                sampling_prob=0.5)
            loss = ((rollout.images - seq[:, CONTEXT:]) ** 2).mean() \
                + 1e-3 * ((rollout.states - states[:, CONTEXT:]) ** 2).mean()  # noqa: B023
            optimizer.zero_grad()  # noqa: B023
            loss.backward()
            optimizer.step()  # noqa: B023

        seconds = best_of(step, repeats)
        out[autocast] = {"iteration_s": seconds, "iterations_per_s": 1 / seconds,
                         "single_thread_cpu_s": single_thread_cpu_s(step)}
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="benchmarks/results/predictor.json")
    parser.add_argument("--quick", action="store_true", help="fewer repeats and samples (smoke test)")
    parser.add_argument("--name", default="sna")
    parser.add_argument("--sizes", default="compact,paper", help="comma-separated presets to time")
    parser.add_argument("--repeats", type=int, default=5, help="alternated planning runs per variant (median)")
    parser.add_argument("--pixels", type=int, default=2,
                        help="designated-pixel maps moved with the frames (a designated patch of K pixels: K per "
                             "designated pixel)")
    parser.add_argument("--no-training", action="store_true", help="time planning only")
    parser.add_argument("--precisions", default=None,
                        help="comma-separated autocast settings to time, of none (float32) and bf16 (default: "
                             "both where the CPU has native bf16, else none only)")
    args = parser.parse_args(argv)
    sizes = args.sizes.split(",")
    precisions = ([p.strip() for p in args.precisions.split(",") if p.strip()] if args.precisions
                  else default_precisions())
    if not precisions or set(precisions) - {"none", "bf16"} or len(set(precisions)) < len(precisions):
        parser.error(f"--precisions: expected none and/or bf16, each once, got {args.precisions!r}")
    if default_variant().split("+")[0] not in precisions:
        parser.error(f"--precisions: leaves out {default_variant()}, what the planner runs on this CPU")
    samples, horizon, iterations = 200, 15, 3
    repeats = 1 if args.quick else args.repeats
    matmul = {"float32": matmul_gflops(torch.float32)}
    if "bf16" in precisions:  # an emulated bf16 matmul alone takes minutes
        matmul["bfloat16"] = matmul_gflops(torch.bfloat16)
    print("matmul 2048^2: " + ", ".join(f"{k} {v:.0f} GFLOP/s" for k, v in matmul.items()))
    result = {
        "predictor": args.name, "torch": torch.__version__, "threads": torch.get_num_threads(),
        "cpu": platform.processor() or platform.machine(), "load_average_before": os.getloadavg(),
        "matmul_2048_gflops": matmul,
        "cem_iteration": f"{samples} samples x {horizon} predicted frames, context at batch 1, pixel maps "
                         "only (with_images=False, as the planner asks for its candidates)",
        "mpc_step": f"{iterations} CEM iterations", "pixel_maps": args.pixels, "precisions": precisions,
        "configs": {},
    }
    plans = [(size, n) for size, n in (("compact", 8 if args.quick else samples), ("paper", 8 if args.quick else 10))
             if size in sizes]
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    for size, measured_samples in plans:
        params = {"size": size}
        fp32_model = registry.create("predictor", args.name, {**params, "autocast": "none"})
        flops = flops_per_frame(fp32_model, horizon)
        timing, predictions = bench_planning(args.name, params, measured_samples, horizon, repeats, args.pixels,
                                             precisions)
        entry = {"gflop_per_frame": flops / 1e9, "planning": {}}
        for autocast, t in timing.items():
            scale = samples / measured_samples
            iteration_s = t["measured_iteration_s"] * scale
            cpu = t["measured_single_thread_cpu_s"]
            achieved = flops * samples * horizon / iteration_s / 1e9
            peak = matmul["bfloat16" if autocast.startswith("bf16") else "float32"]
            entry["planning"][autocast] = {
                **t, "cem_iteration_s": iteration_s, "mpc_step_s": iteration_s * iterations,
                "cem_iteration_single_thread_cpu_s": None if cpu is None else cpu * scale,
                "extrapolated_from_samples": measured_samples if scale != 1 else None,
                "model_gflops": achieved, "fraction_of_matmul": achieved / peak}
            cpu_text = "   n/a" if cpu is None else f"{cpu * scale:6.2f}"
            print(f"{size:8s} {autocast:12s} CEM iteration {iteration_s:7.2f} s (1-thread CPU {cpu_text} s)  MPC step "
                  f"{iteration_s * iterations:7.2f} s  ({achieved:.1f} GFLOP/s, {achieved / peak:.1%} of "
                  "matmul)" + (f"  [measured on {measured_samples} samples, x{scale:.0f}]" * (scale != 1)))
        entry["default_variant"] = default_variant()
        default = entry["planning"][entry["default_variant"]]
        if size == "compact":  # the 3 s target is for the compact default on this CPU
            entry["mpc_step_target_s"] = 3.0
            entry["mpc_step_target_met"] = default["mpc_step_s"] <= 3.0
            verdict = f"vs target <= 3 s: {'met' if entry['mpc_step_target_met'] else 'NOT met'}"
        else:
            verdict = "(the 3 s target is for the compact default; this size is for GPUs)"
        print(f"{size:8s} default ({entry['default_variant']}): MPC step {default['mpc_step_s']:.2f} s {verdict}; "
              f"first call {default['first_call_s']:.1f} s (compiling, at {measured_samples} samples)")
        if len(predictions) == 2:
            diff_images = (predictions["none"].images - predictions["bf16"].images).abs().max().item()
            diff_maps = (predictions["none"].pixel_dists - predictions["bf16"].pixel_dists).abs().max().item()
            entry["bf16_vs_fp32_max_abs_diff"] = {"images": diff_images, "pixel_dists": diff_maps,
                                                  "over_frames": horizon, "weights": "random init (untrained)"}
            print(f"{size:8s} bf16 vs fp32 over {horizon} frames: images {diff_images:.4f}, "
                  f"maps {diff_maps:.2e}")
        result["configs"][size] = entry
        if not args.no_training:
            # The paper model trains on a batch of 4, scaled linearly to 32 (said in the JSON).
            batch = 4 if args.quick or size == "paper" else 32
            train_repeats = 1 if args.quick else 3
            entry["training"] = {"batch": 32, "measured_batch": batch, "window_frames": horizon,
                                 "timed": f"best of {train_repeats} steps after a warm-up step",
                                 **bench_training(args.name, params, batch, horizon, train_repeats, precisions)}
            for autocast in precisions:
                timing = entry["training"][autocast]
                timing["iteration_s"] *= 32 / batch
                timing["single_thread_cpu_s"] *= 32 / batch
                timing["iterations_per_s"] = 1 / timing["iteration_s"]
                print(f"{size:8s} {autocast:5s} training {timing['iterations_per_s']:.2f} it/s (1-thread CPU "
                      f"{timing['single_thread_cpu_s']:.2f} s/it) (batch 32 x "
                      f"{horizon} frames" + (f", measured on batch {batch})" if batch != 32 else ")"))
        result["load_average_after"] = os.getloadavg()
        out.write_text(json.dumps(result, indent=2) + "\n")  # after each config: partial runs keep data
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
