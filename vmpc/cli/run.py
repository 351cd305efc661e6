"""`vmpc run RECIPE`: one episode of the recipe's task, written to a run folder with a report."""

from __future__ import annotations

from vmpc.errors import ConfigError, PredictionError
from vmpc.planning.episode import save_episode
from vmpc.planning.planner import Planner
from vmpc.planning.task import TaskConfig, resolve_task
from vmpc.planning.validation import check_devices, check_scene, prefixed
from vmpc.reporting import report
from vmpc.runtime.log import show_progress
from vmpc.runtime.threads import FreeCores, set_threads


def main_run(recipe, args) -> int:
    task_config: TaskConfig = recipe.config("task")
    threads = getattr(args, "threads", None)
    set_threads(threads)
    follow = FreeCores().update if threads is None else None  # before each plan, the cores the last one left
    try:
        check_devices(recipe)
    except ConfigError as exc:
        raise prefixed(recipe, exc) from None
    planner = Planner(recipe)
    env = recipe.build("env")
    try:
        try:
            task = resolve_task(task_config, env)
        except ConfigError as exc:
            raise prefixed(recipe, exc) from None
        planner.check(env, task)
        if task_config.suite is None:  # an explicit task's scene, checked before the run folder exists
            try:
                check_scene(env, task)
            except ConfigError as exc:
                raise prefixed(recipe, exc) from None
        run_dir = recipe.run_dir(getattr(args, "out", None), command="run", force=getattr(args, "force", False))
        failed = None
        try:
            episode = planner.episode(env, task, recipe.seed, validated=True, simulator_frames=True,
                                      progress=show_progress(), before_plan=follow)
        except PredictionError as exc:  # the run folder still shows what ran, the unusable plan included
            failed, episode = exc, exc.episode
    finally:
        env.close()
    save_episode(episode, run_dir)
    index = report.build_run_report(run_dir)
    if failed is not None:
        raise PredictionError(f"{failed} (report of what ran: {index})") from None
    m = episode.metrics
    line = ", ".join(f"{k} {m[k]:.2f}" for k in ("initial_distance_px", "final_distance_px", "improvement_px",
                                                 "stationary_improvement_px") if k in m)
    print(f"{task.name}: {line}\nreport: {index}")
    return 0
