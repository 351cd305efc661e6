"""`vmpc probe`: what a trained predictor does with designated pixels (follow, occlusion, stays-put)."""

from __future__ import annotations

import json
import sys
from pathlib import Path

from vmpc.errors import VmpcError
from vmpc.evaluation.probes import PLOTS, PROBES, STAYS_PUT_MODES, make_env, probe_env_config
from vmpc.files import write_json_atomic
from vmpc.outputs import claim
from vmpc.runtime.log import show_progress
from vmpc.runtime.threads import set_threads


def main_probe(args) -> int:
    from vmpc import checkpoint  # lazy: torch

    set_threads(args.threads)
    if args.tracking is not None and args.probe != "stays-put":
        raise VmpcError(f"--tracking: only stays-put tracks (not {args.probe})")
    names = [Path(path).name for path in args.checkpoints]
    predictors = {}
    for path, name in zip(args.checkpoints, names, strict=True):  # a missing or damaged file: CheckpointError
        # results are keyed by file name, or by the path where two files share one
        predictors[name if names.count(name) == 1 else str(path)] = (path, checkpoint.load(path))
    if args.episodes < 1:
        raise VmpcError(f"--episodes: must be >= 1 (got {args.episodes})")
    context = max(predictor.context_frames for _, predictor in predictors.values())
    if args.steps <= context:
        raise VmpcError(f"--steps: must be > the predictors' {context} context frames, so that one step at least "
                        f"is predicted (got {args.steps})")
    out = claim(args.out, "probe", force=getattr(args, "force", False)) if args.out else None
    envs = {}  # one env per distinct config: checkpoints trained on the same data share it
    results = {}
    try:
        for name, (path, predictor) in predictors.items():
            kind, params = probe_env_config(predictor, args.object_set, single=args.probe != "follow", path=path)
            key = json.dumps([kind, params], sort_keys=True)
            if key not in envs:
                envs[key] = make_env(kind, params, path)
            env = envs[key]
            checkpoint.check_env(predictor, env)
            options = {"tracking": args.tracking or "appearance"} if args.probe == "stays-put" else {}
            res = PROBES[args.probe](predictor, env, episodes=args.episodes, steps=args.steps, **options)
            res["env"] = {"type": kind, **env.config.model_dump(mode="json")}
            _print_summary(args.probe, name, res)
            results[name] = res
    finally:
        for env in envs.values():
            env.close()
    if out:
        write_json_atomic(out / f"{args.probe}.json", results)
        if args.probe in PLOTS:
            PLOTS[args.probe](results, out / f"{args.probe}.png")
        if show_progress():
            print(f"wrote {out}/{args.probe}.json", file=sys.stderr)
    unjudged = [name for name, res in results.items() if args.probe == "follow" and not res["used"]]
    if unjudged:  # the means would be NaN: say why instead of printing them
        raise VmpcError(f"--steps: in no episode did the object move >= {results[unjudged[0]]['min_motion_px']} px "
                        f"within {args.steps} steps, so {unjudged[0]} cannot be judged (use more --steps or "
                        f"--episodes)")
    return 0


def _print_summary(probe: str, name: str, res: dict) -> None:
    if probe == "follow":
        if not res["used"]:
            print(f"{name}: no episode moved the object >= {res['min_motion_px']} px: nothing to judge")
            return
        verdict = "follows" if res.get("follows") else "does NOT follow"
        print(f"{name}: predicted {res.get('mean_predicted_error_px', float('nan')):.2f} px vs start "
              f"{res.get('mean_start_error_px', float('nan')):.2f} px from the object's final position "
              f"({res.get('closer_in', 0)}/{res['used']} episodes closer): {verdict}")
    elif probe == "occlusion":
        print(f"{name}: P(at start) per step " + " ".join(f"{p:.2f}" for p in res["mean_probability"]))
    else:
        for mode in STAYS_PUT_MODES:
            summary = res[mode]
            label = mode.replace("_", " ") + (f" ({res['tracking']})" if mode == "closed_loop_tracked" else "")
            print(f"{name}: {label} drift over {res['predicted_steps']} steps: mean worst "
                  f"{summary['mean_worst_px']:.2f} px, worst {summary['worst_px']:.2f} px (seed "
                  f"{summary['worst_seed']}), per step " + " ".join(f"{d:.2f}" for d in summary["mean_drift_px"]))
