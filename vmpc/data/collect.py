"""Pushing data collection (`vmpc collect`), resumable after a kill at any moment.

Episode i uses seed `base_seed + i`; `env.reset(seed=...)` fixes the scene and the policy draws from its own
generator seeded by the same number, so an episode is a pure function of its seed. The policy is the env's
random pusher, or (`collect.planner: RECIPE`) a visual-MPC planner pushing towards goals the env draws from
the seed (`env.practice_task`): data where the model's own favourite plans meet the true physics. Workers only simulate;
the parent process alone writes shards and the manifest (each atomically), so a killed run leaves at worst
temp files (removed on the next run) and a finished shard not yet in the manifest (verified and adopted).
A rerun skips every seed that is in a verified shard or was dropped as unstable.
"""

from __future__ import annotations

import contextlib
import json
import logging
import multiprocessing
import os
import time
from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import Field

from vmpc import registry
from vmpc.config import Seed, validate_config
from vmpc.data import shards as data
from vmpc.data.folder import DatasetFolder
from vmpc.errors import ConfigError, RecipeError, WorkerLost, shown
from vmpc.interfaces import ComponentConfig, capability, offers, path_field
from vmpc.planning.planner import Planner, build_predictor
from vmpc.recipe import load_recipe
from vmpc.runtime.threads import cores_per_worker
from vmpc.runtime.workers import close_pool, completed, process_pool, start_worker

log = logging.getLogger("vmpc.data.collect")


class CollectConfig(ComponentConfig):
    episodes: int = Field(100, ge=1, description="seeds to collect: base_seed .. base_seed+episodes-1 "
                          "(unstable ones are dropped and counted)")
    steps: int = Field(30, ge=2, description="frames per episode (the paper: 30)")
    workers: int = Field(2, ge=1, description="simulation processes (or Ray actors)")
    executor: Literal["multiprocessing", "ray"] = Field("multiprocessing", description="ray needs the "
                                                        "optional extra: pip install 'vmpc[ray]'")
    out: str = path_field("data/push-seen", kind="output", description="dataset folder")
    episodes_per_shard: int = Field(50, ge=1, description="episodes per HDF5 shard")
    base_seed: Seed = Field(1_000_000, description="seed of episode 0; the default keeps training "
                           "scenes apart from the built-in env's benchmark task seeds (vmpc_envs.tasks.SEED_RANGES)")
    compression: Literal["gzip", "lzf", "none"] = Field("gzip", description="HDF5 filter for the arrays")
    policy: dict = Field(default_factory=dict, description="options of the env's random policy "
                         "(its random_policy_config; the built-in pusher's: docs/data.md), defaults filled in by it")
    planner: str | None = path_field(
        None, kind="input", description="a planning recipe (vmpc run's): its predictor, cost, sampler, optimizer "
        "and mpc push each episode towards the goal of env.practice_task(seed) instead of the random policy "
        "(its env and task sections are not used: this recipe's env runs); null: the random policy")
    planner_overrides: list[str] = Field(default_factory=list, description="`--set` style overrides of the "
                                         "planner recipe, e.g. [optimizer.samples=100]")
    practice: str | None = Field(None, description="with a planner: the kind of practice task it pushes on, one "
                                 "of the env's practice_kinds (sawyer-push: push, push-far); null: the env's first")


# ----------------------------------------------------------------------------------------------- workers


def random_policy_config(env_cls: type, params: dict):
    """`collect.policy` validated by the env's own policy options (`random_policy_config`), defaults filled
    in. Raises ConfigError("collect.policy[.option]") for an env without a random policy or a bad option."""
    policy_cls = env_cls.random_policy_config
    if policy_cls is None:
        raise ConfigError("collect.policy", f"env '{env_cls.name or env_cls.__name__}' has no random policy to collect "
                                            f"with (it declares no random_policy_config)")
    try:
        return validate_config(policy_cls, params)
    except ConfigError as exc:
        raise ConfigError(f"collect.policy.{exc.key}" if exc.key else "collect.policy", exc.message) from None


class EpisodeRunner:
    """Holds one env and turns seeds into episodes; used in-process, in pool workers and as a Ray actor."""

    def __init__(self, env_cls: type, env_config, config: CollectConfig, policy=None):
        # The class itself (pickled by reference) rather than a registry lookup: spawned workers then
        # need no plugin discovery, and an env registered at run time works too.
        self.env = env_cls(env_config)
        self.config = config
        # `policy`: the validated options (collect() checks them once for all workers)
        self.policy_config = policy if policy is not None else random_policy_config(env_cls, config.policy)
        self.planner = PlannedEpisodes(config) if config.planner else None

    def run(self, seed: int) -> dict:
        """An episode dict (image, state, actions, objects, seed) or {"seed", "dropped": reason}, with
        "cpu_s": this process's CPU time for it (wall time above it means the cores were busy elsewhere)."""
        start_cpu_s = time.process_time()
        result = self._simulate(seed)
        result["cpu_s"] = time.process_time() - start_cpu_s
        return result

    def _simulate(self, seed: int) -> dict:
        if self.planner is not None:
            return self.planner.episode(self.env, seed, self.config.steps)
        env, steps = self.env, self.config.steps
        unstable = env.unstable  # an optional Env method (the interface's says None)
        obs = env.reset(seed=seed)
        labels = capability(env, "object_pixels")  # optional: pixel labels for the tracking loss
        policy = env.random_policy(self.policy_config, seed)  # obs -> (A,) action
        images, states, actions = [], [], []
        objects = {name: [] for name in obs.objects}
        pixels = {name: [] for name in obs.objects} if labels is not None else {}
        for t in range(steps):
            reason = unstable()
            if reason:
                return {"seed": seed, "dropped": str(reason)}
            action = policy(obs)
            images.append(obs.image)
            states.append(obs.state)
            actions.append(action)
            for name, pos in obs.objects.items():
                objects[name].append(pos)
            if labels is not None:
                for name, label in (labels if t == 0 else env.object_pixels()).items():
                    pixels[name].append(label)
            if t < steps - 1:  # the last action is recorded with its frame; its outcome is never needed
                obs = env.step(action)
        return {"seed": seed,
                "image": np.stack(images).astype(np.uint8, copy=False),  # (T, H, W, 3)
                "state": np.stack(states).astype(np.float32),  # (T, S)
                "actions": np.stack(actions),  # (T, A)
                "objects": {name: np.stack(pos).astype(np.float32) for name, pos in objects.items()},
                "pixels": {name: np.stack(px).astype(np.float32) for name, px in pixels.items()}}

    def close(self) -> None:
        self.env.close()


class PlannedEpisodes:
    """collect.planner's components, built once per process: episodes of visual MPC on practice tasks."""

    def __init__(self, config: CollectConfig):
        import torch

        torch.set_num_threads(cores_per_worker(config.workers))  # workers share the cores
        self.planner = Planner(load_recipe(config.planner, config.planner_overrides))
        self.context = int(self.planner.predictor.context_frames)  # check_planner: < steps
        self.practice = config.practice  # check_planner: one of the env's kinds

    def episode(self, env, seed: int, steps: int) -> dict:
        """An episode dict of `steps` frames: the context frames, then the planner's executed actions."""
        mpc = self.planner.mpc.model_copy(update={"steps": steps - self.context, "exploitation_gap": False})
        labels = env.object_pixels if offers(env, "object_pixels") else dict
        unstable = env.unstable
        task = env.practice_task(seed, self.practice) if self.practice else env.practice_task(seed)
        episode = self.planner.episode(env, task, seed, mpc, progress=False,
                                       observe=lambda: (labels(), unstable()))
        reasons = [reason for _, reason in episode.observed[1:] if reason]
        if reasons:
            return {"seed": seed, "dropped": str(reasons[0])}
        actions = np.concatenate([episode.actions, np.zeros_like(episode.actions[:1])])  # the last frame's: unused
        pixels = {name: np.stack([frame[name] for frame, _ in episode.observed]).astype(np.float32)
                  for name in episode.observed[0][0]}
        return {"seed": seed, "image": episode.frames.astype(np.uint8, copy=False), "state": episode.states,
                "actions": actions.astype(np.float32),
                "objects": {name: pos.astype(np.float32) for name, pos in episode.objects.items()},
                "pixels": pixels}


_RUNNER: EpisodeRunner | None = None
_RUNNER_ERROR: BaseException | None = None


def _init_worker(main_pid: int, env_cls: type, env_config, config: CollectConfig, policy) -> None:
    global _RUNNER, _RUNNER_ERROR
    start_worker(main_pid)
    try:
        _RUNNER = EpisodeRunner(env_cls, env_config, config, policy)
    except BaseException as exc:  # reported per task, with the env's own error, not as a broken pool
        _RUNNER_ERROR = exc


def _run_in_worker(seed: int) -> dict:
    if _RUNNER_ERROR is not None:
        raise _RUNNER_ERROR
    return _RUNNER.run(seed)


def _require_ray(key: str = "collect.executor"):
    try:
        import ray
    except ImportError:
        raise ConfigError(key, "'ray' needs the optional ray extra: pip install 'vmpc[ray]'") from None
    return ray


@contextlib.contextmanager
def episode_results(env_cls: type, env_config, config: CollectConfig, seeds: list[int], policy=None):
    """Yield an iterator of episode results for `seeds`, in completion order."""
    workers = max(1, min(config.workers, len(seeds)))
    if config.executor == "ray":
        ray = _require_ray()
        from ray.util import ActorPool

        if not ray.is_initialized():
            ray.init()  # RAY_ADDRESS (or `ray start`) selects a cluster; otherwise a local one
        actor_cls = ray.remote(EpisodeRunner)
        actors = [actor_cls.remote(env_cls, env_config, config, policy) for _ in range(workers)]
        try:
            yield ActorPool(actors).map_unordered(lambda actor, seed: actor.run.remote(seed), seeds)
        finally:
            for actor in actors:
                ray.kill(actor)
    elif workers == 1:
        runner = EpisodeRunner(env_cls, env_config, config, policy)
        try:
            yield (runner.run(seed) for seed in seeds)
        finally:
            runner.close()
    else:
        # Not plain fork: a child forked from a process that has rendered (an EGL context, e.g. after an
        # in-process run) hangs in its first render. The fork server is a clean process that has imported
        # torch and vmpc once, so workers start fast.
        ctx = multiprocessing.get_context("forkserver")
        ctx.set_forkserver_preload(["vmpc.data.collect"])
        # A worker that dies ends the collection with WorkerLost (vmpc.runtime.workers), not a wait forever.
        executor = process_pool(ctx, workers, _init_worker, (os.getpid(), env_cls, env_config, config, policy))
        interrupted = True
        try:
            yield completed(executor, _run_in_worker, seeds,
                            f"{config.out}: a collection worker died (killed, or out of memory); the finished "
                            f"episodes are kept: run the same command again to collect the rest")
            interrupted = False
        finally:
            close_pool(executor, interrupted=interrupted)


# ------------------------------------------------------------------------------------------- collection


def env_identity(env_section: dict) -> tuple[type, object, dict]:
    """(env class, validated Config, identity) for an env section {type: ..., ...}. The identity holds the validated
    config with every default filled in, plus whatever else the env says shapes its data
    (`config_fingerprint()`, e.g. the object catalogue; such envs must construct without simulating)."""
    params = {k: v for k, v in env_section.items() if k != "type"}
    env_type = env_section["type"]
    validated = registry.validate_params("env", env_type, params)
    identity = {"env": {"type": env_type, **validated.model_dump(mode="json")}}
    env_cls = registry.get_class("env", env_type)
    if offers(env_cls, "config_fingerprint"):
        env = env_cls(validated)
        try:
            details = env.config_fingerprint()
        finally:
            env.close()
        identity["env_details"] = json.loads(data.canonical_json(details))  # tuples -> lists, as on disk
    return env_cls, validated, identity


def collect(env_section: dict, config: CollectConfig, *, progress: bool = True, policy=None) -> dict:
    """Collect (or finish collecting) episodes base_seed .. base_seed+episodes-1 into config.out. `policy`:
    config.policy as random_policy_config returned it (checked here when not given)."""
    if config.executor == "ray":
        _require_ray()
    env_cls, env_config, identity = env_identity(env_section)
    if policy is None:
        policy = random_policy_config(env_cls, config.policy)
    identity["collect"] = {"steps": config.steps, "base_seed": config.base_seed,
                           "policy": policy.model_dump(mode="json")}
    if config.planner:
        identity["collect"]["planner"] = planner_identity(config)
        if config.practice:  # (absent for the env's default kind, as before kinds existed)
            identity["collect"]["practice"] = config.practice
    folder = DatasetFolder(Path(config.out).resolve(), identity)
    try:
        repaired = folder.open()
        done = folder.kept_seeds() | folder.dropped_seeds()
        todo = [seed for seed in range(config.base_seed, config.base_seed + config.episodes) if seed not in done]
        start = time.perf_counter()
        collected, dropped, buffer, arrivals_s, cpu_s = [], [], [], [], []
        if todo:
            from tqdm import tqdm

            with episode_results(env_cls, env_config, config, todo, policy) as results, \
                    tqdm(total=len(todo), unit="ep", desc="collect", disable=not progress,
                         dynamic_ncols=True) as bar:
                try:
                    for result in results:
                        cpu_s.append(result.pop("cpu_s"))
                        if "dropped" in result:
                            folder.add_dropped(result["seed"], result["dropped"])
                            dropped.append(result["seed"])
                            log.warning("dropped episode seed %d: %s", result["seed"], result["dropped"])
                        else:
                            buffer.append(result)
                            collected.append(result["seed"])
                        if len(buffer) >= config.episodes_per_shard:
                            folder.add_shard(buffer, config.compression)
                            buffer = []
                        arrivals_s.append(time.perf_counter() - start)
                        bar.update(1)
                        bar.set_postfix(dropped=len(dropped), refresh=False)
                except (KeyboardInterrupt, WorkerLost):  # Ctrl-C, SIGTERM, a lost worker: keep what is finished
                    if buffer:
                        folder.add_shard(buffer, config.compression)
                    raise
                if buffer:
                    folder.add_shard(buffer, config.compression)
        seconds = time.perf_counter() - start
    finally:
        folder.close()
    return {"out": str(folder.folder), "requested": config.episodes, "skipped": config.episodes - len(todo),
            "collected": len(collected), "collected_seeds": sorted(collected), "dropped": len(dropped),
            "episodes": len(folder.kept_seeds()), "shards": len(folder.manifest["shards"]),
            "seconds": round(seconds, 3),
            "episodes_per_s": round(len(arrivals_s) / seconds, 3) if todo else 0.0,
            "steady_episodes_per_s": steady_rate(arrivals_s, min(config.workers, len(todo))),
            "worker_cpu_s_per_episode": round(float(np.mean(cpu_s)), 3) if cpu_s else None,
            **repaired}


def planner_identity(config: CollectConfig) -> dict:
    """What makes a planner's episodes what they are: its merged recipe (with overrides) and the sha256 of
    its checkpoint, so a dataset folder refuses to be continued by another planner."""
    recipe = load_recipe(config.planner, config.planner_overrides)
    sections = {key: recipe.data.get(key) for key in ("seed", "predictor", "cost", "sampler", "optimizer", "mpc")}
    checkpoint = (recipe.data.get("predictor") or {}).get("checkpoint")
    if checkpoint:
        sections["checkpoint_sha256"] = data.sha256_file(Path(checkpoint))
    return json.loads(data.canonical_json(sections))


def steady_rate(arrivals_s: list[float], workers: int) -> float | None:
    """Episodes/s once every worker has finished its first episode (which pays for imports and building
    the simulator): (n - workers) episodes over the time from the workers-th to the last arrival."""
    if len(arrivals_s) <= workers or arrivals_s[-1] <= arrivals_s[workers - 1]:
        return None
    return round((len(arrivals_s) - workers) / (arrivals_s[-1] - arrivals_s[workers - 1]), 3)


def format_summary(summary: dict) -> str:
    lines = [f"{summary['out']}: {summary['episodes']} episodes in {summary['shards']} shards "
             f"(this run: {summary['collected']} collected, {summary['dropped']} dropped as unstable, "
             f"{summary['skipped']} already done; {summary['episodes_per_s']:.2f} episodes/s)"]
    if summary["adopted"]:
        lines.append(f"adopted finished shards missing from the manifest: {', '.join(summary['adopted'])}")
    if summary["rejected"]:
        lines.append(f"set aside damaged shards (episodes re-collected): {', '.join(summary['rejected'])}")
    if summary["removed_temp"]:
        lines.append(f"removed {len(summary['removed_temp'])} temp files of an interrupted run")
    return "\n".join(lines)


def check_collect_recipe(recipe) -> tuple[CollectConfig, ComponentConfig]:
    """`vmpc validate` of a collection recipe, without simulating: an env section, and a policy the env
    has and accepts. Returns the collect config and the validated policy options; raises RecipeError
    naming the file and key."""
    config = recipe.config("collect")
    if "env" not in recipe.data:
        raise RecipeError(f"{recipe.path}: env: missing section (collection needs an env)")
    try:
        policy = random_policy_config(registry.get_class("env", recipe.data["env"]["type"]), config.policy)
    except ConfigError as exc:
        raise RecipeError(f"{recipe.path}: {exc.key}: {exc.message}") from None
    if config.planner:
        check_planner(recipe, config)
    elif config.practice is not None:
        raise RecipeError(f"{recipe.path}: collect.practice: only with collect.planner (the random policy pushes "
                          f"on no task)")
    return config, policy


def check_planner(recipe, config: CollectConfig) -> None:
    """collect.planner: a recipe that plans, with an env that draws practice tasks; one-line RecipeErrors."""
    planner = load_recipe(config.planner, config.planner_overrides)  # its own errors name its file
    if planner.config("mpc").policy != "plan":
        raise RecipeError(f"{recipe.path}: collect.planner: {config.planner} does not plan "
                          f"(mpc.policy {shown(planner.config('mpc').policy)}); collect random data without planner")
    env_type = recipe.data["env"]["type"]
    env_cls = registry.get_class("env", env_type)
    if not offers(env_cls, "practice_task"):
        raise RecipeError(f"{recipe.path}: collect.planner: env '{env_type}' draws no practice tasks "
                          f"(it declares no practice_task)")
    kinds = tuple(env_cls.practice_kinds)
    if config.practice is not None and config.practice not in kinds:
        raise RecipeError(f"{recipe.path}: collect.practice: env '{env_type}' draws no '{config.practice}' practice "
                          f"tasks; its kinds: {', '.join(kinds) or 'none named'}")
    if "predictor" not in planner.data:
        raise RecipeError(f"{recipe.path}: collect.planner: {config.planner} has no predictor section")
    context = int(build_predictor(planner).context_frames)
    if config.steps <= context:
        raise RecipeError(f"{recipe.path}: collect.steps: {config.steps} frames leave no planned step after the "
                          f"{context} context frames of {config.planner}'s predictor")
