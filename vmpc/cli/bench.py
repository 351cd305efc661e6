"""`vmpc bench RECIPE`: every method of a bench recipe on every task of its suite, resumable."""

from __future__ import annotations

import contextlib
import json
import logging
import sys
from pathlib import Path

from vmpc.errors import ConfigError, RecipeError, VmpcError
from vmpc.evaluation.bench import BenchConfig, episode_path, load_records, method_recipes, run_jobs, task_indices
from vmpc.evaluation.results import write_results
from vmpc.outputs import claim
from vmpc.recipe import new_run_folder, with_options
from vmpc.runtime.compiling import compile_by_default
from vmpc.runtime.log import show_progress

log = logging.getLogger(__name__)


def main_bench(recipe, args) -> int:
    """`vmpc bench SUITE_RECIPE [--episodes N] [--workers N] [--out DIR]`."""
    from tqdm import tqdm

    recipe = with_options(recipe, "bench", args, ("episodes", "workers"), paths=("out",))
    config: BenchConfig = recipe.config("bench")
    if config.executor == "ray":
        from vmpc.data.collect import _require_ray  # lazy: torch

        try:
            _require_ray("bench.executor")
        except ConfigError as exc:
            raise RecipeError(f"{recipe.path}: {exc}") from None
    methods = method_recipes(recipe, config)
    indices = task_indices(recipe, config, methods)
    episodes = len(indices)
    workers = config.workers
    out = claim(config.out or new_run_folder(recipe.name), "bench", force=getattr(args, "force", False),
                resume=True, key="--out" if getattr(args, "out", None) else "bench.out")
    _check_resumable(out, methods, indices)
    recipe.write_to(out)
    jobs = [{"method": name, "recipe": path, "overrides": overrides, "fingerprint": digest, "suite": config.suite,
             "index": i, "out": str(out), "media": config.media}
            for name, (path, overrides, digest, _) in methods.items() for i in indices
            if not episode_path(out, name, i).is_file()]
    done = len(methods) * episodes - len(jobs)
    if show_progress():
        print(f"{config.suite}: {len(methods)} methods x {episodes} tasks -> {out} ({done} done, {len(jobs)} to run, "
              f"{workers} workers)", file=sys.stderr)
    records = run_jobs(jobs, min(workers, max(1, len(jobs))), config.executor)
    # (closing: an interruption ends the workers at once, not when the generator is collected)
    # (compiled: a method plans many times, unless its recipe says predictor.compile: false)
    with compile_by_default(True), contextlib.closing(records), \
            tqdm(total=len(jobs), desc=config.suite, unit="episode", disable=not show_progress()) as bar:
        for record in records:
            bar.update(1)
            bar.set_postfix(last=f"{record['method']} {record['metrics'].get('final_distance_px', 0):.1f}px")
            log.debug("%s %03d: final distance %.2f px in %.1f s", record["method"], record["index"],
                      record["metrics"].get("final_distance_px", float("nan")), record.get("wall_s", float("nan")))
    write_results(out, config.suite, load_records(out, methods, indices))
    print((out / "results.md").read_text() + f"\nresults: {out / 'results.json'}")
    return 0


def _check_resumable(out: Path, methods: dict, indices) -> None:
    """Refuse to resume on episodes another setup produced."""
    for name, (_, _, digest, _) in methods.items():
        for i in indices:
            path = episode_path(out, name, i)
            if path.is_file() and json.loads(path.read_text()).get("recipe_sha256") != digest:
                raise VmpcError(f"{path}: was run with another '{name}' recipe or overrides (use another "
                                f"--out, or delete {path.parent} to rerun that method)")
