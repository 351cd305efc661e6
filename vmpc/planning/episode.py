"""What one MPC episode leaves behind: its plans and frames (`Episode`, `PlanRecord`), its metrics
(`episode_metrics`, docs/interfaces.md#run-metrics), and the run folder files the report draws from
(`save_episode`: metrics.json, timing.json, episode.npz)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from vmpc.files import write_json_atomic
from vmpc.interfaces import Task, stationary_pixels

TIMING_KEYS = ("predictor_s", "cost_s", "optimizer_s", "env_s")


@dataclass
class PlanRecord:
    step: int  # index of the first executed action of this plan (0 = first real step)
    actions: np.ndarray  # (T, A) the chosen plan
    p0: np.ndarray | None = None  # (P, H, W) designated-pixel distributions the plan started from
    images: np.ndarray | None = None  # (T, H, W, 3) uint8 predicted frames of the chosen plan
    pixel_dists: np.ndarray | None = None  # (T, P, H, W) predicted pixel maps of the chosen plan
    cost: float | None = None  # the cost of the chosen plan
    true_pixels: np.ndarray | None = None  # (T, P, 2) the designated pixels when the plan runs in the simulator
    true_cost: float | None = None  # the cost on one-hot maps at true_pixels
    true_images: np.ndarray | None = None  # (T, H, W, 3) uint8 the simulator's frames for the same actions
    tracked: np.ndarray | None = None  # (P,) bool: the next P_0 came from the camera's match (vmpc.planning.tracking)
    scored: bool | None = None  # whether any candidate the optimizer saw got a finite cost (None: none seen)
    threads: int | None = None  # torch's CPU threads while it was planned (timings compare only at one count)


@dataclass
class Episode:
    task: Task
    frames: np.ndarray  # (N, H, W, 3) uint8: every real frame, context included
    states: np.ndarray  # (N, S)
    actions: np.ndarray  # (N-1, A): actions[i] led from frames[i] to frames[i+1]
    first_step: int  # frames[first_step] is where planning starts (the last context frame)
    objects: dict  # object name -> (N, 3) true world positions
    true_pixels: np.ndarray  # (N, P, 2) where each designated pixel truly is in each frame
    plans: list = field(default_factory=list)  # PlanRecord per replanning
    timing: list = field(default_factory=list)  # per executed step: TIMING_KEYS -> seconds
    metrics: dict = field(default_factory=dict)
    policy: str = "plan"
    observed: list = field(default_factory=list)  # per real frame: what run_episode's `observe` returned

    @property
    def threads(self) -> list:
        """torch's CPU threads of each plan."""
        return [plan.threads for plan in self.plans]


SUCCESS_PX_AT_64 = 4.0  # default success threshold: 4 px of a 64 x 64 image, about 3 cm on the table


def success_threshold(task: Task, image_hw) -> float:
    """The task's own success threshold (px), or the default scaled with the image's height."""
    return float(task.success_px) if task.success_px is not None else SUCCESS_PX_AT_64 * image_hw[0] / 64


def succeeded(metrics: dict, success_px: float | None = None) -> bool:
    """Whether an episode's metrics count as a success: its recorded `success`, or for a record made before
    runs recorded it, the rule applied to its distances at `success_px` (default: the 64 x 64 one)."""
    if "success" in metrics:
        return bool(metrics["success"])
    threshold = SUCCESS_PX_AT_64 if success_px is None else success_px
    return (metrics.get("final_distance_px", 0.0) <= threshold
            and -metrics.get("stationary_improvement_px", 0.0) <= threshold)


def episode_metrics(designated, goals, final_pixels, success_px: float | None = None) -> dict:
    """metrics.json's metrics (docs/interfaces.md) from start, goal and true final pixels, all (P, 2) (row, col).

    Distances of the pixels that must move are averaged into initial/final/improvement_px; pixels whose goal
    is their start (stationary) into stationary_improvement_px (= minus how far they were pushed away). With
    `success_px`: `success` (the moving pixels' mean final distance and every stationary pixel's displacement
    at most success_px) and the threshold itself."""
    designated, goals, final_pixels = (np.asarray(a, dtype=np.float64) for a in (designated, goals,
                                                                                    final_pixels))
    stationary = stationary_pixels(designated, goals)  # (P,)
    initial = np.linalg.norm(designated - goals, axis=-1)  # (P,)
    final = np.linalg.norm(final_pixels - goals, axis=-1)
    improvement = initial - final
    pixels = [{"start": designated[p].tolist(), "goal": goals[p].tolist(), "final": final_pixels[p].tolist(),
               "stationary": bool(stationary[p]), "initial_distance_px": float(initial[p]),
               "final_distance_px": float(final[p]), "improvement_px": float(improvement[p])}
              for p in range(len(designated))]
    moving = ~stationary
    metrics = {}
    if moving.any():
        metrics.update(initial_distance_px=float(initial[moving].mean()),
                       final_distance_px=float(final[moving].mean()),
                       improvement_px=float(improvement[moving].mean()))
    if stationary.any():
        metrics["stationary_improvement_px"] = float(improvement[stationary].mean())
    if success_px is not None:
        metrics["success_px"] = float(success_px)
        metrics["success"] = bool((not moving.any() or final[moving].mean() <= success_px)
                                  and (final[stationary] <= success_px).all())
    metrics["pixels"] = pixels
    return metrics


def timing_summary(timing: list, threads: list | None = None) -> dict:
    """Per step, total, mean and median seconds of each part; `threads`: torch's threads of each plan."""
    totals = {k: float(sum(t[k] for t in timing)) for k in TIMING_KEYS}
    return {"steps": timing, "total": totals, **({"threads": threads} if threads is not None else {}),
            "mean_per_step": {k: v / max(1, len(timing)) for k, v in totals.items()},
            # the first step also pays for set-up (env reset, a compiled predictor's compiling)
            "median_per_step": {k: float(np.median([t[k] for t in timing])) if timing else 0.0
                                for k in TIMING_KEYS}}


def padded_stack(per_plan: list) -> np.ndarray:  # K arrays (T_k, ...) -> (K, max T_k, ...)
    """Plan arrays stacked, each shorter one padded at its end: NaN where the dtype has it, else 0."""
    longest = max(len(a) for a in per_plan)
    out = np.full((len(per_plan), longest, *per_plan[0].shape[1:]),
                  np.nan if np.issubdtype(per_plan[0].dtype, np.floating) else 0, per_plan[0].dtype)
    for k, a in enumerate(per_plan):
        out[k, :len(a)] = a
    return out


def save_episode(episode: Episode, run_dir) -> None:
    """metrics.json, timing.json and episode.npz (everything the report draws) into `run_dir`."""
    run_dir = Path(run_dir)
    task = episode.task
    # scene_seed: the recipe's `seed` is the planner's; records before it was renamed say `seed`
    metrics = dict(episode.metrics, task=task.name, scene_seed=int(task.seed), policy=episode.policy,
                   steps=len(episode.actions) - episode.first_step)
    write_json_atomic(run_dir / "metrics.json", metrics, indent=2)
    write_json_atomic(run_dir / "timing.json", timing_summary(episode.timing, episode.threads), indent=2)
    arrays = {"frames": episode.frames, "states": episode.states, "actions": episode.actions,
              "true_pixels": episode.true_pixels, "first_step": np.int64(episode.first_step),
              "designated": np.asarray(task.designated, np.float64), "goals": np.asarray(task.goals, np.float64),
              "plan_steps": np.array([p.step for p in episode.plans], np.int64),
              # plans of a shrinking horizon are shorter: every plan array is padded to the longest
              "plan_lengths": np.array([len(p.actions) for p in episode.plans], np.int64),
              "plan_actions": padded_stack([p.actions for p in episode.plans])}
    for name, positions in episode.objects.items():
        arrays[f"object/{name}"] = positions
    if episode.plans and episode.plans[0].images is not None:
        arrays.update(plan_images=padded_stack([p.images for p in episode.plans]),  # (K, T, H, W, 3)
                      plan_pixel_dists=padded_stack([p.pixel_dists for p in episode.plans]).astype(np.float16),
                      plan_p0=np.stack([p.p0 for p in episode.plans]).astype(np.float16),
                      plan_costs=np.array([p.cost for p in episode.plans], np.float64))
    if episode.plans and episode.plans[0].true_pixels is not None:  # the exploitation gap
        arrays.update(plan_true_pixels=padded_stack([p.true_pixels for p in episode.plans]),  # (K, T, P, 2)
                      plan_true_costs=np.array([p.true_cost for p in episode.plans], np.float64))
    if episode.plans and all(p.true_images is not None for p in episode.plans):
        arrays["plan_true_images"] = padded_stack([p.true_images for p in episode.plans])  # (K, T, H, W, 3)
    np.savez_compressed(run_dir / "episode.npz", **arrays)
