"""The visual MPC loop (paper section 3): plan over the predictor, execute, replan after every step.

One episode:
  1. Context. The predictor conditions on `context_frames` (C0) real frames and the C0-1 actions between
     them. With `context: zero-actions` (default) the env is stepped C0-1 times with a zero action after
     reset, so the context is made of real frames exactly as in the training data; with `context: repeat`
     the first frame is repeated C0 times (no simulation, but a still scene the model never saw in training).
     The designated pixels are given in the reset image; a zero action does not move the objects.
  2. P_0 is one-hot at the designated pixels at the first real step; at every later step it is the chosen
     plan's prediction for the frame that was actually reached (the 1-step-ahead prediction when one action
     is executed per plan), the carry-over of the paper; with `pixel_tracking: appearance` that map is
     corrected by what the camera shows (vmpc.planning.tracking).
  3. Plan: objective(actions (n, T, A)) -> predictor -> pixel_dists (n, T, P, H, W) -> cost(., goals) (n,).
     The optimizer returns the best sequence (T, A); `execute_steps` of it are executed (1 in the paper; set
     it to the sampler's repeat to execute a whole repeated block), then the loop replans. An env with
     `feasible_actions` projects every candidate (and the chosen plan) onto what it would really execute
     first, so the predictor never scores actions the env would silently clip.
  4. Exploitation gap (env with `can_save_state`, `mpc.exploitation_gap`): before it is executed, the chosen
     plan is also rolled out in the real simulator from the same state; its predicted final pixels and cost
     are recorded beside the true ones.
True positions come from the simulator (vmpc.planning.truth): the designated pixel moves by the projected
displacement of the object it sits on (object rotation is ignored).

Torch and the components are imported inside the functions that need them.
"""

from __future__ import annotations

import logging
import math
import sys
import time
import warnings
from functools import partial

import numpy as np

from vmpc.errors import ConfigError, PredictionError
from vmpc.interfaces import Task, images_option, plan_cost
from vmpc.planning.config import MpcConfig
from vmpc.planning.episode import (
    TIMING_KEYS,
    Episode,
    PlanRecord,
    episode_metrics,
    success_threshold,
)
from vmpc.planning.pixel_maps import one_hot_pixels
from vmpc.planning.tracking import TRACKERS
from vmpc.planning.truth import EpisodeTrack, GapRecorder
from vmpc.planning.validation import (
    check_observation,
    sampler_action_dim,
    validate,
)

log = logging.getLogger(__name__)


def _gap_enabled(env, mpc: MpcConfig) -> bool:
    """Whether the exploitation gap is measured: asked for, or left unset with an env that can (a plan needs
    predicted maps, so never for the random policy)."""
    wanted = mpc.exploitation_gap if mpc.exploitation_gap is not None else True
    return wanted and mpc.policy == "plan" and bool(env.can_save_state)


# --- the loop -----------------------------------------------------------------------------------------


def _module_device(module):
    import torch

    try:
        return next(module.parameters()).device
    except (StopIteration, AttributeError):
        return torch.device("cpu")


class _Clock:
    """Accumulates seconds per phase; synchronises CUDA so GPU work is charged to the phase that queued it."""

    def __init__(self, device):
        import torch

        self._sync = torch.cuda.synchronize if device.type == "cuda" else (lambda: None)
        self.seconds = dict.fromkeys(TIMING_KEYS, 0.0)

    def timed(self, key, fn, *args):
        self._sync()
        start = time.perf_counter()
        out = fn(*args)
        self._sync()
        self.seconds[key] += time.perf_counter() - start
        return out


def _to_uint8_frames(images) -> np.ndarray:  # (T, 3, H, W) float in [0, 1] -> (T, H, W, 3) uint8
    frames = (images.detach().float().clamp(0, 1) * 255).round().byte()
    return frames.permute(0, 2, 3, 1).cpu().numpy()


def _plan(predictor, cost, optimizer, sampler, horizon, context, p0, goals, generator, clock,
          feasible=None, frames: bool = True) -> PlanRecord:
    """One replanning: optimise the action sequence, then predict the chosen plan once more (its pixel maps
    carry over to the next step, its frames, with `frames`, go to the report); without `frames` a chosen plan
    that was one of the scored candidates keeps the pixel maps and cost it was scored with. `feasible`
    ((n, T, A) -> (n, T, A)) projects sequences onto what the env would execute: candidates are scored, and
    the plan returned, projected."""
    import torch

    feasible = feasible or (lambda actions: actions)

    device = p0.device
    images, states, history = (t.to(device) for t in context)  # (C0, 3, H, W), (C0, S), (C0-1, A)

    def predict(actions, with_images=True):  # (n, T, A) -> Prediction with (n, T, ...) tensors
        n = actions.shape[0]
        actions = actions.to(device=device, dtype=torch.float32)
        full = torch.cat([history.expand(n, *history.shape), actions], 1) if history.numel() else actions
        # the candidates' costs read only pixel maps: a predictor that can skips storing their frames
        kwargs = images_option(predictor, with_images)
        if predictor.batch_one_context:  # it runs the shared warm-up once
            return predictor(images[None], states[None], full, p0[None], **kwargs)  # full: (n, C0-1+T, A)
        return predictor(images.expand(n, *images.shape), states.expand(n, *states.shape), full,
                         p0.expand(n, *p0.shape), **kwargs)

    state = states[-1]  # (S,) where every candidate starts from

    def score(prediction, actions):  # (n,) costs of predicted candidates
        actions = torch.as_tensor(actions, dtype=torch.float32, device=device)
        return plan_cost(cost, prediction.pixel_dists, goals, actions, state)

    lowest = {}  # the lowest-cost candidate scored so far: its actions, pixel maps and cost
    scored = []  # per objective call: whether any of its costs is finite

    def objective(actions):  # (n, T, A) -> (n,)
        actions = feasible(actions)
        prediction = clock.timed("predictor_s", predict, actions, False)
        costs = clock.timed("cost_s", score, prediction, actions).cpu()
        if costs.numel():
            scored.append(bool(torch.isfinite(costs).any()))
        if not frames and costs.numel():
            i = int(torch.argmin(torch.nan_to_num(costs, nan=float("inf"))))  # a NaN cost is never the lowest
            cost_i = float(costs[i])
            if math.isfinite(cost_i) and (not lowest or cost_i < lowest["cost"]):
                lowest.update(actions=torch.as_tensor(actions[i], dtype=torch.float32).cpu().clone(),
                              pixel_dists=prediction.pixel_dists[i].float().cpu().clone(), cost=cost_i)
        return costs

    with torch.inference_mode():
        best = torch.as_tensor(optimizer.optimize(objective, sampler, horizon, generator),
                               dtype=torch.float32).cpu()  # (T, A)
        best = torch.as_tensor(feasible(best[None]), dtype=torch.float32)[0]  # what will really be executed
        if lowest and torch.equal(lowest["actions"], best):  # (only without frames) scored already
            pixel_dists, chosen_cost = lowest["pixel_dists"], lowest["cost"]
        else:
            chosen = clock.timed("predictor_s", predict, best[None], frames)
            chosen_cost = float(clock.timed("cost_s", score, chosen, best[None])[0])
            pixel_dists = chosen.pixel_dists[0].float().cpu()
    images = _to_uint8_frames(chosen.images[0]) if frames else None
    return PlanRecord(step=0, actions=best.numpy(), p0=p0.cpu().numpy(), images=images,
                      pixel_dists=pixel_dists.numpy(), cost=chosen_cost, scored=any(scored) if scored else None)


def plan_horizon(mpc: MpcConfig, sampler, step: int) -> int:
    """The frames the plan made at `step` predicts: `mpc.horizon`, or with `mpc.shrink_horizon` the episode's
    steps left, raised to the next horizon the sampler accepts (at most `mpc.horizon`, which it does)."""
    if not mpc.shrink_horizon:
        return mpc.horizon
    for horizon in range(max(1, min(mpc.horizon, mpc.steps - step)), mpc.horizon):
        try:
            sampler.initial(horizon)
        except ConfigError:  # e.g. a repeat that does not divide it
            continue
        return horizon
    return mpc.horizon


def _random_plan(sampler, horizon, generator) -> PlanRecord:
    mean, cov = sampler.initial(horizon)
    actions = sampler.to_actions(sampler.sample(mean, cov, 1, generator))[0]  # (T, A)
    return PlanRecord(step=0, actions=actions.float().cpu().numpy())


def patch_pixels(designated, goals, patch, size_hw) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(P, 2) designated pixels and goals, (K-1, 2) patch offsets -> (P*K, 2) starts and goals (each designated
    pixel, then its offsets, each goal moved as its start; clamped into the image) and the (P,) indices of the
    designated pixels themselves among them."""
    offsets = np.concatenate([np.zeros((1, 2)), np.asarray(patch, dtype=float).reshape(-1, 2)])  # (K, 2)
    limit = np.asarray(size_hw, dtype=float) - 1
    starts = np.clip(np.asarray(designated, dtype=float)[:, None] + offsets, 0, limit).reshape(-1, 2)
    ends = np.clip(np.asarray(goals, dtype=float)[:, None] + offsets, 0, limit).reshape(-1, 2)
    return starts, ends, np.arange(len(designated)) * len(offsets)


def run_episode(env, task: Task, mpc: MpcConfig, *, sampler, predictor=None, cost=None, optimizer=None,
                seed: int = 0, progress: bool = True, validated: bool = False, observe=None,
                simulator_frames: bool = False, plan_frames: bool = True, before_plan=None) -> Episode:
    """Run one visual-MPC episode (see the module docstring) and return its record with metrics.
    `validated`: the caller has already run `validate` on these components and this task. `observe`:
    optional () -> anything, called at every real frame; its results are the episode's `observed`.
    `simulator_frames`: the exploitation gap's roll-out of each chosen plan also renders what the simulator
    shows (`PlanRecord.true_images`, for a report; off by default, it costs a render per predicted step).
    `plan_frames`: each chosen plan's predicted frames are kept (`PlanRecord.images`, for a report); without,
    a chosen plan that was a scored candidate keeps the pixel maps and cost it was scored with, and any other
    is predicted as the candidates were, pixel maps only (the sim-oracle then renders nothing).
    `before_plan`: optional () -> anything, called before every plan (`vmpc run` follows the free cores there:
    vmpc.runtime.threads.FreeCores)."""
    import torch
    from tqdm import tqdm

    if not validated:
        validate(env, task, mpc, predictor=predictor, sampler=sampler, cost=cost, optimizer=optimizer)
    planning = mpc.policy == "plan"
    device = _module_device(predictor) if planning else torch.device("cpu")
    context_frames = int(predictor.context_frames) if planning else 1
    action_dim = sampler_action_dim(sampler, mpc.horizon)
    generator = torch.Generator().manual_seed(seed)
    zero_action = np.zeros(action_dim, dtype=np.float32)

    env_start = time.perf_counter()
    obs = env.reset(seed=task.seed, task=task)
    check_observation(obs, task, predictor if planning else None, env=env)
    if planning:
        predictor.eval()
        optimizer.reset()  # nothing carries over from another episode
        if predictor.needs_env:
            predictor.attach(env, task)
        if cost.reads_plan:
            cost.attach(env, task)
    track = EpisodeTrack(env, task, obs, observe)
    for _ in range(context_frames - 1):
        if mpc.context == "zero-actions":
            obs = env.step(zero_action)
        track.add(obs, zero_action)
    first_step = len(track.frames) - 1
    setup_env_s = time.perf_counter() - env_start

    size_hw = obs.image.shape[:2]
    # (P*K, 2) pixels planned with; `own`: where the designated pixels' own maps are among them
    starts, patch_goals, own = patch_pixels(task.designated, task.goals, mpc.designated_patch, size_hw)
    goals = torch.as_tensor(patch_goals, dtype=torch.float32, device=device)  # (P*K, 2)
    p0 = torch.from_numpy(one_hot_pixels(starts, size_hw)).to(device)  # (P*K, H, W)
    moving = ~task.stationary
    plans, timing = [], []
    tracker = None
    if planning and mpc.pixel_tracking != "model":
        tracker = TRACKERS[mpc.pixel_tracking]()
        tracker.start(track.frames[0], starts)  # the designated pixels are given in the reset image
    gap = GapRecorder(track, cost, goals[own], size_hw, frames=simulator_frames and planning) \
        if _gap_enabled(env, mpc) else None
    bar = tqdm(total=mpc.steps, desc=f"{task.name} {mpc.policy}", unit="step", disable=not progress,
               file=sys.stderr)
    step = 0
    while step < mpc.steps:
        if before_plan is not None:
            before_plan()
        clock = _Clock(device)
        plan_start = time.perf_counter()
        horizon = plan_horizon(mpc, sampler, step)
        if planning:
            # projected from where the plan starts: the last real observation's state
            feasible = partial(env.feasible_actions, state=track.states[-1])
            plan = _plan(predictor, cost, optimizer, sampler, horizon, track.context(context_frames), p0, goals,
                         generator, clock, feasible=feasible, frames=plan_frames)
            patch_maps = plan.pixel_dists  # (T, P*K, H, W): all of them carry over
            if len(own) < len(starts):  # the record keeps the designated pixels' own maps and their cost
                plan.pixel_dists, plan.p0 = patch_maps[:, own], plan.p0[own]
                with torch.inference_mode():
                    plan.cost = float(plan_cost(cost, torch.from_numpy(plan.pixel_dists)[None].to(device),
                                                goals[own], torch.from_numpy(plan.actions)[None].to(device),
                                                torch.as_tensor(track.states[-1], device=device))[0])
        elif mpc.policy == "expert":
            plan = PlanRecord(step=0, actions=np.asarray(env.expert_action(task), dtype=np.float32)[None])
        else:
            plan = _random_plan(sampler, horizon, generator)
        plan.step, plan.threads = step, torch.get_num_threads()
        clock.seconds["optimizer_s"] = max(0.0, time.perf_counter() - plan_start - clock.seconds["predictor_s"]
                                           - clock.seconds["cost_s"])
        plans.append(plan)
        if planning and not np.isfinite(plan.pixel_dists).all():  # no cost can rank it: nothing to execute
            message = not_finite_message(predictor, step)
            episode = record_episode(track, task, mpc, first_step, plans, timing, setup_env_s, gap, tracker)
            episode.metrics["error"] = message
            raise PredictionError(message, episode)
        if planning and plan.scored is False:  # the optimizer ranked nothing: its choice is arbitrary
            warnings.warn(unscored_message(predictor, step), stacklevel=2)

        executed = min(mpc.execute_steps, mpc.steps - step, len(plan.actions))
        if gap is not None:  # from the state the plan starts in, before anything of it is executed
            gap.record(plan, executed)
        env_start = time.perf_counter()
        for action in plan.actions[:executed]:
            track.add(env.step(action), action)
        clock.seconds["env_s"] = time.perf_counter() - env_start
        if planning:  # carry-over: the plan's prediction of the frame just reached is the next P_0
            carried = torch.from_numpy(patch_maps[executed - 1]).to(device)  # (P*K, H, W)
            if tracker is not None:  # ... unless the camera shows where the designated pixels are
                carried, tracked = tracker.correct(track.frames[-1], carried, p0)
                plan.tracked = tracked[own]
            p0 = carried
            optimizer.advance(executed)  # a warm start shifts the plan it carries
        # A plan's seconds are spread over the steps it executed, so every step has one timing entry.
        timing.extend({k: v / executed for k, v in clock.seconds.items()} for _ in range(executed))
        log.debug("plan %d at step %d: %s", len(plans), step, ", ".join(  # -v
            f"{k.removesuffix('_s')} {v:.2f} s" for k, v in clock.seconds.items()))
        step += executed
        bar.update(executed)
        distance_px = np.linalg.norm(track.true_pixels[-1] - task.goals, axis=-1)[moving].mean()
        bar.set_postfix(dist_px=f"{distance_px:.1f}")
    bar.close()
    return record_episode(track, task, mpc, first_step, plans, timing, setup_env_s, gap, tracker)


def record_episode(track: EpisodeTrack, task: Task, mpc: MpcConfig, first_step: int, plans: list, timing: list,
                   setup_env_s: float, gap, tracker) -> Episode:
    """The Episode of what ran: every real frame of `track` (the context's at least), the plans, their
    metrics (the exploitation gap and the tracking where they were measured)."""
    if timing:
        timing[0]["env_s"] += setup_env_s  # reset and context steps are charged to the first step
    true_pixels = np.stack(track.true_pixels)  # (N, P, 2)
    actions = np.asarray(track.actions, np.float32).reshape(len(track.actions), -1)  # (N-1, A), maybe none
    episode = Episode(task=task, frames=np.stack(track.frames), states=np.stack(track.states),
                      actions=actions, first_step=first_step,
                      objects={k: np.stack(v) for k, v in track.objects.items()}, true_pixels=true_pixels,
                      plans=plans, timing=timing, policy=mpc.policy, observed=track.observed)
    episode.metrics = episode_metrics(task.designated, task.goals, true_pixels[-1],
                                      success_threshold(task, episode.frames.shape[1:3]))
    if gap is not None and gap.per_plan:
        episode.metrics["exploitation"] = gap.summary()
    tracked = [p.tracked for p in plans if p.tracked is not None]  # (replannings, P)
    if tracker is not None and tracked:  # how often the camera's match replaced the model's carried map
        episode.metrics["tracking"] = {"method": mpc.pixel_tracking, "matched_fraction": float(np.mean(tracked))}
    return episode


def _predictor_source(predictor) -> str:
    checkpoint = getattr(getattr(predictor, "config", None), "checkpoint", None)
    return f"{checkpoint}: predictor.checkpoint" if checkpoint else f"predictor '{predictor.name}'"


def not_finite_message(predictor, step: int) -> str:
    """The line for a chosen plan whose predicted pixel maps are NaN or inf, naming the weights' file."""
    return (f"{_predictor_source(predictor)} predicts NaN or inf pixel maps (its weights are not finite?): the "
            f"plan of step {step} has no usable prediction; stopped before executing it")


def unscored_message(predictor, step: int) -> str:
    """The line for a plan none of whose candidates got a finite cost (their predictions NaN or inf)."""
    return (f"{_predictor_source(predictor)}: no candidate of the plan of step {step} got a finite cost (its "
            f"predictions of them are NaN or inf), so the plan executed is arbitrary")
