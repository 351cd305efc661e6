"""Seconds per plan of the shipped planner and its variants, on real episodes, beside this CPU's matmul rate.

Each variant (a recipe plus overrides) plans a fixed handful of tasks in the real simulator, in this process,
with the same planner seeds as `vmpc bench` (the recipe's seed + the task index). Per plan: the seconds spent
predicting, scoring and in the optimizer (the env's steps and the exploitation gap's roll-outs are not
planning); per variant: the median and the first plan, the predictions per plan, the model's GFLOP/s while
planning (GFLOP per predicted frame x frames / predictor seconds, over the plans after the variant's first,
which also pays warm-up and any compiling) and its fraction of the matmul rate, in the precision the model runs
in (float32, or bfloat16 where it autocasts), measured before and after each episode (the ratio is what carries
over between hosts; both precisions' rates are also taken once at the start), and the quality on those tasks
(final distance, success). The host's CPU flags and load average are recorded, since timings only compare
within one run on one host.

    .venv/bin/python benchmarks/bench_planning.py [--tasks push-seen/12,push-seen/01,...] [--threads 2]
        [--variant NAME=RECIPE[,OVERRIDE...]] [--bench-variant NAME=RECIPE[,OVERRIDE...]]
        [--out benchmarks/results/planning.json]

A `--variant` plans as `vmpc run` does (each chosen plan's frames predicted too, for the report); a
`--bench-variant` as `vmpc bench` does, without media (a chosen plan that was one of the scored candidates
keeps the pixel maps it was scored with and is not predicted again).
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import platform
import statistics
import time
from pathlib import Path

import torch

from vmpc.files import write_json_atomic

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_TASKS = "push-seen/12,push-seen/01,push-unseen/00,push-unseen/05"
DEFAULT_VARIANTS = [  # the shipped planner (iCEM) and the paper's CEM, both eager as `make run` plans
    "icem=recipes/sna_expdist.yaml,predictor.compile=false",
    "cem-3x200=recipes/sna_expdist.yaml,predictor.compile=false,"
    "optimizer={type: cem, iterations: 3, samples: 200, elites: 10, warm_start: true}",
]
FLAGS = ("avx2", "avx512f", "avx512_bf16", "amx_tile", "amx_bf16")


def _benchmark(name: str):  # a sibling script as a module (the folder holds scripts, not a package)
    spec = importlib.util.spec_from_file_location(name, Path(__file__).parent / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


ISA_LIMITS = ("ATEN_CPU_CAPABILITY", "ONEDNN_MAX_CPU_ISA", "MKL_ENABLE_INSTRUCTIONS")


def instruction_sets() -> dict:
    """The kernels torch runs here and any environment variable holding torch, oneDNN or MKL to fewer
    instructions than the CPU has (as when an AVX2-only host is emulated): what a run's figures are for."""
    get = getattr(torch.backends.cpu, "get_cpu_capability", lambda: None)
    return {"torch_cpu_capability": get(), "limits": {k: os.environ[k] for k in ISA_LIMITS if k in os.environ}}


def cpu_flags() -> list[str]:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("flags"):
                present = set(line.split(":", 1)[1].split())
                return [f for f in FLAGS if f in present]
    except OSError:
        pass
    return []


def parse_variant(text: str) -> tuple[str, str, list[str]]:
    """NAME=RECIPE[,OVERRIDE...]; an override may hold commas inside {...} or [...]."""
    name, _, rest = text.partition("=")
    parts, depth, current = [], 0, ""
    for char in rest:
        if char in "{[":
            depth += 1
        elif char in "}]":
            depth -= 1
        if char == "," and depth == 0:
            parts.append(current)
            current = ""
        else:
            current += char
    parts.append(current)
    return name.strip(), parts[0].strip(), [p.strip() for p in parts[1:] if p.strip()]


def variant_list(variants, bench_variants) -> list[tuple[str, str, list[str], bool]]:
    """(name, recipe, overrides, plan_frames) of every `--variant` (frames predicted, as `vmpc run`) and then
    every `--bench-variant` (none, as `vmpc bench`); with neither, the default variants."""
    if not variants and not bench_variants:
        variants = DEFAULT_VARIANTS
    out = ([(*parse_variant(v), True) for v in variants or ()]
           + [(*parse_variant(v), False) for v in bench_variants or ()])
    names = [name for name, *_ in out]
    if len(set(names)) < len(names):
        raise ValueError(f"variant names must differ (got {', '.join(names)})")
    return out


def variant_dtype(recipe_path, overrides) -> torch.dtype:
    """The precision a variant's predictor computes its trunk in on this CPU: bfloat16 where it autocasts
    (`runs_bf16`), float32 otherwise (and for a predictor without a trunk, such as the sim-oracle)."""
    from vmpc.recipe import load_recipe

    predictor = load_recipe(ROOT / recipe_path, overrides).build("predictor")
    runs_bf16 = getattr(predictor, "runs_bf16", None)
    return torch.bfloat16 if runs_bf16 is not None and runs_bf16("cpu") else torch.float32


def write_results(path, results: dict) -> None:
    """A benchmark's JSON (its folder made if needed), and where it went."""
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    write_json_atomic(out, results, indent=2)
    print(f"wrote {out}")


def plan_seconds(episode, parts=("predictor_s", "cost_s", "optimizer_s")) -> list[float]:
    """Per plan: its planning seconds (predictor + cost + optimizer, or the `parts` named) over the steps it
    executed (the loop spreads a plan's time evenly over them)."""
    steps = [plan.step - episode.plans[0].step for plan in episode.plans] + [len(episode.timing)]
    return [sum(t[part] for t in episode.timing[a:b] for part in parts)
            for a, b in zip(steps[:-1], steps[1:], strict=True)]


def after_first(*per_plan: list) -> list[list]:
    """Each per-plan list without the run's first plan (which also pays warm-up and any compiling), unless
    that is the only one."""
    skip = 1 if len(per_plan[0]) > 1 else 0
    return [values[skip:] for values in per_plan]


def model_rate(gflop_per_plan, predictor_s_per_plan) -> float:
    """The model's GFLOP/s over a run's plans after its first (`after_first`)."""
    gflop, seconds = after_first(gflop_per_plan, predictor_s_per_plan)
    return sum(gflop) / sum(seconds)


def matmul_fraction(gflop_per_plan, predictor_s_per_plan, matmul_per_plan) -> float:
    """The model's work over what the matmul (of the model's precision) would have done in the same predictor
    seconds, at the rate measured around each plan's episode (this host's rate moves within minutes), over the
    plans after the first, as `model_rate`."""
    gflop, seconds, matmul = after_first(gflop_per_plan, predictor_s_per_plan, matmul_per_plan)
    return sum(gflop) / sum(s * m for s, m in zip(seconds, matmul, strict=True))


def bench_variant(name, recipe_path, overrides, tasks, flops_per_frame, plan_frames: bool = True,
                  around=None) -> dict:
    """`plan_frames`: each chosen plan's frames are predicted too, as `vmpc run` does for its report (False: as
    `vmpc bench` plans without media). `around`: {NAME: () -> float}, the host's speed measured before the
    first episode and after every one (this host's moves within minutes): the entry records each NAME's
    readings (NAME_around_episodes) and, per plan, the mean of the two around its episode (NAME_per_plan).
    With `flops_per_frame` > 0 (a model), each is a GFLOP/s rate (NAME: X_gflops, such as the matmul in the
    precision the model runs in), and the model's fraction of it is computed (fraction_of_X); with 0 (the
    oracle, which predicts with the simulator) there are no model figures."""
    from vmpc.evaluation.bench import MethodRunner

    runner = MethodRunner(str(ROOT / recipe_path), overrides)
    optimizer, mpc = runner.planner.parts["optimizer"], runner.planner.mpc
    predictor = runner.planner.parts["predictor"]
    history = int(getattr(predictor, "context_frames", 1)) - 1  # past actions before each plan's
    sequences, frames, starts = [], [], []  # each prediction's batch and frames; where each plan's began
    optimize, forward = optimizer.optimize, predictor.forward

    def counted_optimize(*args, **kwargs):
        starts.append(len(sequences))
        return optimize(*args, **kwargs)

    def counted_forward(images, states, actions, *args, **kwargs):  # candidates and the chosen plan, if predicted
        sequences.append(actions.shape[0])
        frames.append(actions.shape[0] * (actions.shape[1] - history))  # a shrinking horizon's vary
        return forward(images, states, actions, *args, **kwargs)

    optimizer.optimize, predictor.forward = counted_optimize, counted_forward
    plans, predictor_s, episodes = [], [], []
    around = around or {}
    readings = {key: [fn()] for key, fn in around.items()}
    per_plan = {key: [] for key in around}
    for spec in tasks:
        suite, index = spec.rsplit("/", 1)
        task = runner.tasks(suite)[int(index)]
        episode = runner.planner.episode(runner.env, task, runner.recipe.seed + int(index), progress=False,
                                         plan_frames=plan_frames)
        seconds = plan_seconds(episode)
        plans.append(seconds)
        predictor_s += plan_seconds(episode, ("predictor_s",))
        for key, fn in around.items():
            readings[key].append(fn())
            per_plan[key] += [(readings[key][-2] + readings[key][-1]) / 2] * len(seconds)
        m = episode.metrics
        episodes.append({"task": spec, "plan_s": seconds, "final_distance_px": m["final_distance_px"],
                         "initial_distance_px": m["initial_distance_px"], "success": m.get("success")})
        print(f"  {name} {spec}: {m['initial_distance_px']:.2f} -> {m['final_distance_px']:.2f} px, plans "
              + " ".join(f"{s:.2f}" for s in seconds) + " s", flush=True)
    bounds = list(zip(starts, [*starts[1:], len(sequences)], strict=True))  # each plan's predictions

    def summed(values):  # per plan
        return [sum(values[lo:hi]) for lo, hi in bounds]

    evaluations, plan_frames_predicted = summed(sequences), summed(frames)
    every = [s for episode_plans in plans for s in episode_plans]
    firsts = [episode_plans[0] for episode_plans in plans]
    gflop = [flops_per_frame * count / 1e9 for count in plan_frames_predicted]
    model = {}
    if flops_per_frame > 0:
        model["model_gflops"] = model_rate(gflop, predictor_s)
        for key, rates in per_plan.items():
            model[f"fraction_of_{key.removesuffix('_gflops')}"] = matmul_fraction(gflop, predictor_s, rates)
    config = getattr(predictor, "config", None)
    return {"recipe": recipe_path, "overrides": overrides, "plan_frames": plan_frames,
            "predictor_config": config.model_dump(mode="json") if config is not None else None,
            "predictions_per_plan": statistics.mean(evaluations), "plan_predictions": evaluations,
            "predicted_frames_per_plan": statistics.mean(plan_frames_predicted),
            "plan_predicted_frames": plan_frames_predicted,
            "execute_steps": mpc.execute_steps, "shrink_horizon": mpc.shrink_horizon,
            "plans": len(every), "median_plan_s": statistics.median(every),
            # planning seconds over the steps executed: what a shrinking horizon's shorter plans change; also
            # without the run's first plan (warm-up, compiling, starting workers)
            "mean_step_s": sum(every) / (mpc.steps * len(episodes)),
            "mean_step_after_first_s": sum(every[1:]) / max(1, mpc.steps * len(episodes) - mpc.execute_steps),
            "median_first_plan_s": statistics.median(firsts),
            "first_over_median": statistics.median(firsts) / statistics.median(every),
            "run_first_plan_s": every[0],  # the variant's very first plan: warm-up, and compiling where it compiles
            **model, "episodes": episodes,
            **{f"{key}_around_episodes": values for key, values in readings.items()},
            **{f"{key}_per_plan": values for key, values in per_plan.items()},
            "mean_final_distance_px": statistics.mean(e["final_distance_px"] for e in episodes),
            "successes": sum(bool(e["success"]) for e in episodes)}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tasks", default=DEFAULT_TASKS, help="SUITE/INDEX,... planned by every variant")
    parser.add_argument("--variant", action="append", help="NAME=RECIPE[,OVERRIDE...] (repeatable; without it "
                                                           "or --bench-variant: the shipped iCEM planner and the "
                                                           "paper's CEM)")
    parser.add_argument("--bench-variant", action="append", default=[],
                        help="NAME=RECIPE[,OVERRIDE...] planned without media, as `vmpc bench` plans (repeatable)")
    parser.add_argument("--threads", type=int, default=2, help="torch intra-op threads")
    parser.add_argument("--out", default=str(Path(__file__).parent / "results" / "planning.json"))
    args = parser.parse_args(argv)
    if args.threads < 1:
        parser.error("--threads must be >= 1")
    torch.set_num_threads(args.threads)
    os.environ.setdefault("MUJOCO_GL", "egl")
    tasks = [t.strip() for t in args.tasks.split(",") if t.strip()]
    try:
        variants = variant_list(args.variant, args.bench_variant)
    except ValueError as error:
        parser.error(str(error))

    predictor_bench = _benchmark("bench_predictor")
    load_before = os.getloadavg()
    # emulated bf16 (no AVX-512 BF16 or AMX) runs a 2048² product in about a minute: time a 512² one there
    bf16_size = 2048 if predictor_bench.compiled_module.fast_bf16("cpu") else 512
    sizes = {torch.float32: 2048, torch.bfloat16: bf16_size}
    matmul = {"float32": predictor_bench.matmul_gflops(torch.float32),
              "bfloat16": predictor_bench.matmul_gflops(torch.bfloat16, n=bf16_size, repeats=2)}
    onednn = {"float32": predictor_bench.onednn_gemm_gflops(torch.float32),
              "bfloat16": predictor_bench.onednn_gemm_gflops(torch.bfloat16, n=bf16_size, repeats=2)}
    print(f"matmul on {args.threads} threads: float32 (2048²) {matmul['float32']:.0f}, bfloat16 ({bf16_size}²) "
          f"{matmul['bfloat16']:.1f} GFLOP/s; as oneDNN's 1x1 convolution {onednn['float32']:.0f} and "
          f"{onednn['bfloat16']:.1f}; flags {' '.join(cpu_flags())}; {instruction_sets()}; "
          f"load {load_before[0]:.2f}", flush=True)
    from vmpc.recipe import load_recipe

    model = load_recipe(ROOT / variants[0][1], variants[0][2]).build("predictor").eval()
    flops = predictor_bench.flops_per_frame(model, 15)
    results = {"date": time.strftime("%Y-%m-%d %H:%M"), "cpu": _benchmark("bench_cem").cpu_name(),
               "cpu_flags": cpu_flags(), "instruction_sets": instruction_sets(), "machine": platform.machine(),
               "threads": args.threads,
               "matmul_gflops": matmul, "onednn_gemm_gflops": onednn, "bf16_matmul_size": bf16_size,
               "load_average_before": load_before,
               "tasks": tasks, "gflop_per_predicted_frame": flops / 1e9, "variants": {}}
    for name, recipe_path, overrides, plan_frames in variants:
        # this host's speed drifts within minutes: the model's rate is read against the matmul's around each
        # episode, in the precision the model runs in (bf16 autocast where it is native, `predictor.autocast`)
        dtype = variant_dtype(recipe_path, overrides)
        key = f"{str(dtype).removeprefix('torch.')}_matmul"
        size = sizes[dtype]
        around = {f"{key}_gflops": lambda dtype=dtype, size=size: predictor_bench.matmul_gflops(dtype, n=size),
                  f"{key}_onednn_gflops":
                      lambda dtype=dtype, size=size: predictor_bench.onednn_gemm_gflops(dtype, n=size)}
        entry = bench_variant(name, recipe_path, overrides, tasks, flops, plan_frames=plan_frames, around=around)
        after = entry[f"{key}_gflops_around_episodes"][-1]
        results["variants"][name] = entry
        print(f"{name}: median plan {entry['median_plan_s']:.2f} s (first of each episode "
              f"{entry['median_first_plan_s']:.2f} s, of the run {entry['run_first_plan_s']:.2f} s), "
              f"{entry['predictions_per_plan']:.0f} predictions per plan, model {entry['model_gflops']:.0f} GFLOP/s "
              f"= {entry[f'fraction_of_{key}']:.0%} of the {key.replace('_', ' ')} (measured "
              + "/".join(f"{m:.0f}" for m in entry[f"{key}_gflops_around_episodes"])
              + f" around its episodes, {after:.0f} last), {entry[f'fraction_of_{key}_onednn']:.0%} of it as "
              f"oneDNN's 1x1 convolution; final "
              f"{entry['mean_final_distance_px']:.2f} px, {entry['successes']}/{len(tasks)} successes", flush=True)
    results["load_average_after"] = os.getloadavg()
    base = next(iter(results["variants"].values()))["median_plan_s"]
    for name, entry in results["variants"].items():
        print(f"{name}: {entry['median_plan_s'] / base:.2f} x the first variant's median plan")
    write_results(args.out, results)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
