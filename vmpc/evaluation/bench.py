"""Benchmarks (`vmpc bench SUITE_RECIPE`): every method on every task of a suite, resumable per episode.

A suite recipe names the env's task suite and the methods, each a `vmpc run` recipe (plus overrides):

    bench:
      suite: push-seen
      out: runs/bench/push-seen          # fixed folder, so a rerun resumes
      methods:
        random: recipes/random.yaml
        sna-expdist: {recipe: recipes/sna_expdist.yaml, overrides: [optimizer.samples=100]}

Episode (method, i) runs task i of the suite with the method recipe's components and the planner seed
`method recipe seed + i` (the task fixes the scene), so it is a pure function of the recipes and i. Each
finished episode is written atomically to `episodes/<method>/<i>.json`; a rerun skips those. Episodes run in
worker processes (spawned: each builds its own simulator and models, once per method). At the end the
parent writes results.json (docs/interfaces.md), results.md and results.png from every episode on disk.
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import time
from pathlib import Path
from typing import Literal, NamedTuple

from pydantic import Field, field_validator

from vmpc.errors import ConfigError, RecipeError, VmpcError
from vmpc.files import write_json_atomic  # a killed bench leaves a finished episode or none
from vmpc.interfaces import ComponentConfig, path_field
from vmpc.planning.planner import Planner
from vmpc.recipe import load_recipe, resolve_path
from vmpc.reporting import report
from vmpc.runtime.threads import cores_per_worker
from vmpc.runtime.workers import close_pool, completed, process_pool, start_worker


class MethodConfig(ComponentConfig):
    recipe: str = Field(description="a `vmpc run` recipe: its env, predictor, cost, sampler, optimizer and mpc")
    overrides: list[str] = Field(default_factory=list, description="--set style key.path=value for it")


class BenchConfig(ComponentConfig):
    suite: str = Field(description="the env's task suite, e.g. push-seen")
    methods: dict[str, MethodConfig] = Field(description="method name -> recipe (a path, or {recipe, overrides})")
    episodes: int | None = Field(None, ge=1, description="run N tasks of the suite from `first` (default: all the "
                                                         "rest)")
    first: int = Field(0, ge=0, description="index of the first task to run (a later range of the suite goes into "
                                            "a folder of its own; `vmpc compare` merges folders)")
    workers: int = Field(1, ge=1, description="parallel worker processes (ray: episodes in flight)")
    executor: Literal["multiprocessing", "ray"] = Field(
        "multiprocessing", description="ray (pip install 'vmpc[ray]') runs the episodes as Ray tasks on a local "
                                       "or RAY_ADDRESS cluster")
    overrides: list[str] = Field(default_factory=list, description="key.path=value applied to every method")
    out: str | None = path_field(None, kind="output", description="results folder (default runs/<name>-<time>)")
    media: bool = Field(False, description="also write a `vmpc run` folder (GIF, plans, index.html) per episode")

    @field_validator("methods", mode="before")
    @classmethod
    def _paths_are_methods(cls, methods):
        if isinstance(methods, dict):
            methods = {k: {"recipe": v} if isinstance(v, str) else v for k, v in methods.items()}
        return methods

    @field_validator("methods")
    @classmethod
    def _names(cls, methods):
        if not methods:
            raise ValueError("needs at least one method")
        bad = [m for m in methods if not re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9_.-]*", m)]
        if bad:
            raise ValueError(f"method names must be letters, digits, '-', '_' or '.' (got '{bad[0]}')")
        return methods


# --- one episode --------------------------------------------------------------------------------------


def episode_path(out: Path, method: str, index: int) -> Path:
    return Path(out) / "episodes" / method / f"{index:03d}.json"


class MethodRunner:
    """A method's components, built once per process, and the suite's tasks of its env (cached per env)."""

    _envs: dict = {}  # env section json -> (env, {suite: tasks})

    def __init__(self, recipe_path: str, overrides: list[str]):
        self.recipe_path, self.overrides = recipe_path, list(overrides)
        self.recipe = load_recipe(recipe_path, overrides)
        key = json.dumps(self.recipe.data["env"], sort_keys=True)
        if key not in MethodRunner._envs:
            MethodRunner._envs[key] = (self.recipe.build("env"), {})
        self.env, self._tasks = MethodRunner._envs[key]
        self.planner = Planner(self.recipe)

    def tasks(self, suite: str) -> list:
        if suite not in self._tasks:
            self._tasks[suite] = self.env.tasks(suite)
        return self._tasks[suite]

    def run(self, suite: str, index: int, media_dir: Path | None = None) -> dict:
        from vmpc.planning.episode import save_episode, timing_summary  # lazy: torch
        from vmpc.planning.task import TaskConfig, resolve_task  # lazy: torch

        task = resolve_task(TaskConfig(suite=suite, index=index), self)  # it only asks for .tasks(suite)
        planner_seed = self.recipe.seed + index
        episode = self.planner.episode(self.env, task, planner_seed, progress=False,
                                       simulator_frames=media_dir is not None, plan_frames=media_dir is not None)
        if media_dir is not None:
            media_dir.mkdir(parents=True, exist_ok=True)
            save_episode(episode, media_dir)
            report.build_run_report(media_dir)
        return {"task": task.name, "index": index, "scene_seed": int(task.seed),
                "planner_seed": planner_seed, "policy": self.planner.mpc.policy,
                "metrics": episode.metrics, "timing": timing_summary(episode.timing)["total"],
                "steps": len(episode.timing), "threads": episode.threads,
                "replay": replay_command(self.recipe_path, self.overrides, suite, index, planner_seed)}


def replay_command(recipe_path: str, overrides: list[str], suite: str, index: int, planner_seed: int) -> str:
    """The `vmpc run` command line that plays a bench episode again, in full, with a report: the method's
    recipe and overrides, the task (replacing the recipe's `task:`), the planner seed and this process's torch
    threads (a roll-out's numbers depend on them)."""
    import shlex

    import torch

    path = Path(recipe_path)
    with contextlib.suppress(ValueError):  # a recipe below the current folder is named relative to it
        path = path.resolve().relative_to(Path.cwd())
    words = ["vmpc", "run", str(path)]
    kept = [item for item in overrides if not _replaced(item)]  # the method's own seed and task: set below
    for item in [*kept, f"task={{suite: {suite}, index: {index}}}", f"seed={planner_seed}"]:
        words += ["--set", item]
    return shlex.join([*words, "--threads", str(torch.get_num_threads())])


def _replaced(override: str) -> bool:
    """Whether an override sets what a replay line sets again: the planner seed or (part of) the task."""
    key = override.partition("=")[0].strip()
    return key in ("seed", "task") or key.startswith("task.")


_RUNNERS: dict = {}


def run_job(job: dict, write: bool = True) -> dict:
    """One (method, task) episode in this process; writes its JSON (unless `write` is False: the caller
    does) and returns the record."""
    key = (job["recipe"], tuple(job["overrides"]))
    if key not in _RUNNERS:
        _RUNNERS[key] = MethodRunner(job["recipe"], job["overrides"])
    out = Path(job["out"])
    media = out / "media" / job["method"] / f"{job['index']:03d}" if job["media"] else None
    start = time.perf_counter()
    record = _RUNNERS[key].run(job["suite"], job["index"], media)
    record.update(method=job["method"], recipe_sha256=job["fingerprint"], wall_s=time.perf_counter() - start)
    if write:
        write_json_atomic(episode_path(out, job["method"], job["index"]), record)
    return record




def _run_ray_job(job: dict, threads: int) -> dict:
    import torch

    torch.set_num_threads(threads)
    # Ray reuses its worker processes, so the method's models stay built between tasks. The record goes back
    # to the driver, which writes it: on a cluster the worker's disk is not the driver's.
    return run_job(job, write=False)


def run_ray_jobs(jobs: list[dict], workers: int):
    """Ray tasks, at most `workers` in flight, each reserving an equal share of the cluster's CPUs (at
    least one); completion order. Recipes, checkpoints (and `media`) must be at the same paths on every
    node: a local instance, or a cluster on a shared file system."""
    from vmpc.data.collect import _require_ray  # lazy: torch

    ray = _require_ray("bench.executor")
    if not ray.is_initialized():
        ray.init()  # RAY_ADDRESS (or `ray start`) selects a cluster; otherwise a local one
    threads = max(1, int(ray.cluster_resources().get("CPU", 1)) // workers)
    remote = ray.remote(num_cpus=threads)(_run_ray_job)
    queue, pending = list(jobs), {}  # pending: object ref -> job
    try:
        while queue or pending:
            while queue and len(pending) < workers:
                job = queue.pop(0)
                pending[remote.remote(job, threads)] = job
            (ref,), _ = ray.wait(list(pending), num_returns=1)
            job = pending.pop(ref)
            try:
                record = ray.get(ref)
            except ray.exceptions.RayTaskError as exc:  # a worker's VmpcError stays a one-line error
                if isinstance(getattr(exc, "cause", None), VmpcError):
                    raise exc.cause from None
                raise
            write_json_atomic(episode_path(Path(job["out"]), job["method"], job["index"]), record)
            yield record
    finally:
        for ref in pending:
            ray.cancel(ref, force=True)


def run_jobs(jobs: list[dict], workers: int, executor: str = "multiprocessing"):
    """Yield finished records in completion order: in this process for one worker (on the cores other
    processes leave free), else a spawned pool (spawn, not fork: the parent has built a simulator to count
    the tasks, and CUDA does not survive fork) whose workers split those cores, or Ray tasks."""
    if not jobs:
        return
    if executor == "ray":
        yield from run_ray_jobs(jobs, workers)
        return
    if workers == 1:
        import torch

        before = torch.get_num_threads()
        torch.set_num_threads(cores_per_worker(1))
        try:
            yield from (run_job(job) for job in jobs)
        finally:
            torch.set_num_threads(before)
        return
    import multiprocessing

    threads = cores_per_worker(workers)
    ctx = multiprocessing.get_context("spawn")
    executor = process_pool(ctx, workers, start_worker, (os.getpid(), threads))
    interrupted = True
    try:
        yield from completed(executor, run_job, jobs, "a benchmark worker died (killed, or out of memory); the "
                                                      "finished episodes are kept: run the same command again "
                                                      "to run the rest")
        interrupted = False
    finally:
        close_pool(executor, interrupted=interrupted)


# --- results ------------------------------------------------------------------------------------------


def load_records(out: Path, methods, indices) -> dict:
    """{method: [record, ...]} of the finished episodes among `indices`."""
    records = {}
    for method in methods:
        paths = [episode_path(out, method, i) for i in indices]
        records[method] = [json.loads(p.read_text()) for p in paths if p.is_file()]
    return records


# --- CLI ----------------------------------------------------------------------------------------------


class Method(NamedTuple):
    path: str  # the method recipe, resolved
    overrides: list  # the suite's overrides, then the method's
    digest: str  # its fingerprint
    recipe: object  # as loaded here (workers load their own from path and overrides)


def method_recipes(recipe, config: BenchConfig) -> dict:
    """{method: Method}, each recipe loaded once here (and only here in this process), so that a broken
    method recipe (or a missing checkpoint) fails before any episode runs. The fingerprint is the sha256 of the
    method's validated recipe (and of its checkpoint file), taken like a dataset's (`vmpc.data.shards.fingerprint`)
    and kept in every episode record, so a resumed bench cannot mix two setups."""
    from vmpc.data.shards import fingerprint, sha256_file  # lazy: h5py

    methods = {}
    for name, method in config.methods.items():
        path = resolve_path(recipe.path, method.recipe, f"bench.methods.{name}.recipe", must_exist=True)
        overrides = [*config.overrides, *method.overrides]
        loaded = load_recipe(path, overrides)
        missing = [s for s in ("env", "sampler") if s not in loaded.data]
        if loaded.config("mpc").policy == "plan":
            missing += [s for s in ("predictor", "cost", "optimizer") if s not in loaded.data]
        if missing:
            raise RecipeError(f"{path}: {missing[0]}: section missing (bench method '{name}')")
        identity = {"recipe": loaded.data}
        weights = (loaded.data.get("predictor") or {}).get("checkpoint")
        if weights:  # retrained weights at the same path are another setup too
            identity["checkpoint_sha256"] = sha256_file(Path(weights))
        digest = fingerprint(identity)
        methods[name] = Method(str(path), overrides, digest, loaded)
    return methods


def _task_count(method_recipe, suite: str, key: str = "bench.suite") -> int:
    """How many tasks `suite` has in the method recipe's env: what the env declares (suites()), else by
    building the suite. Raises ConfigError(key) for a suite the env does not have."""
    from vmpc.planning.validation import suite_size  # lazy: torch

    env = method_recipe.build("env")
    try:
        count = suite_size(env, suite, key)
        return len(env.tasks(suite)) if count is None else count
    finally:
        env.close()


def task_indices(recipe, config: BenchConfig, methods: dict) -> range:
    """The suite's tasks to run: bench.episodes of them (which --episodes sets; else all the rest) from
    bench.first, checked against the suite the first method's env declares."""
    try:
        count = _task_count(next(iter(methods.values())).recipe, config.suite)
    except ConfigError as exc:
        raise RecipeError(f"{recipe.path}: {exc}") from None
    if config.first >= count:
        raise RecipeError(f"{recipe.path}: bench.first: {config.first} is past the last of the {count} tasks of "
                          f"suite '{config.suite}'")
    episodes = config.episodes or count - config.first
    if config.first + episodes > count:
        since = f" from task {config.first}" if config.first else ""
        raise RecipeError(f"{recipe.path}: bench.episodes: {episodes} is more than the {count - config.first} "
                          f"tasks of suite '{config.suite}'{since}")
    return range(config.first, config.first + episodes)


def check_bench_recipe(recipe) -> None:
    """`vmpc validate` of a suite recipe, without simulating: the suite exists, bench.episodes fits it, and
    every method recipe loads (its checkpoint included) and passes `vmpc validate` on the suite's first task."""
    from vmpc.planning.validation import check_recipe  # lazy: torch

    config: BenchConfig = recipe.config("bench")
    methods = method_recipes(recipe, config)
    task_indices(recipe, config, methods)
    for method in methods.values():
        check_recipe(method.recipe.with_overrides([f"task={{suite: {config.suite}, index: 0}}"]))
