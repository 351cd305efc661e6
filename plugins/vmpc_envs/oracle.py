"""`sim-oracle`: a privileged ground-truth predictor that rolls every action sequence out in the real simulator.

It has the VideoPredictor interface, so any recipe can swap it in for a learned model and read its results
against an oracle: same planner, cost, sampler and optimizer, but predictions that are the simulator's own.
Each forward() call rolls every candidate out from the env's current state (env.rollouts: the candidates
simulated from the saved state, bit for bit what env.step would do, without rendering; the env left as it was)
and returns, per predicted step, a narrow map at the true pixel of each designated pixel: its start (the
expected position of the map it was given) moved by the projected displacement of the object it sits on, as
the MPC loop tracks true pixels. Frames are rendered only when asked for (the chosen plan, for the report).

Candidates are rolled out by a small pool of persistent worker processes, each with its own simulator built
from the env's config; a job carries the saved state (physics, controller goals, lift countdown, scene) and a
chunk of action sequences, and returns object positions per step. `workers: 0` or `1` rolls out in process,
and so does an oracle inside a pool worker (of `vmpc bench`), where the cores are already shared out.

Importing this module imports neither robosuite nor mujoco (the workers' envs import them when built).
"""

from __future__ import annotations

import json
import os
import weakref
from typing import Literal

import numpy as np
import torch
from pydantic import Field

from vmpc.errors import ConfigError
from vmpc.interfaces import ComponentConfig, Env, Prediction, VideoPredictor, offers
from vmpc.planning.pixel_maps import expected_positions, point_maps
from vmpc.planning.truth import stepped_rollout
from vmpc.runtime.workers import in_worker, mapped, process_pool, start_worker


class SimOracle(VideoPredictor):
    name = "sim-oracle"
    needs_env = True  # the MPC loop attaches the env after reset
    can_skip_images = True  # candidates: positions only; the chosen plan: also rendered frames
    batch_one_context = True  # the context is read from the simulator, so one copy is enough

    class Config(ComponentConfig):
        sigma_px: float = Field(1.0, ge=0, description="std (px) of the Gaussian map at each true pixel; 0: "
                                                       "one-hot, split bilinearly over the 4 nearest pixels")
        workers: int = Field(2, ge=0, le=64, description="worker processes rolling candidates out, each with "
                                                        "its own simulator; 0 or 1: in this process")
        context_frames: int = Field(2, ge=1, description="real frames the planner passes (as for the learned "
                                                         "predictors); only the last one's maps are used")
        rollouts: Literal["auto", "batched", "each"] = Field(
            "auto", description="how candidates are simulated: batched (the env's own env.rollouts, all "
                                "candidates side by side; refused where the env has none), each (env.rollout "
                                "per candidate), auto: batched where the env offers it")

    def __init__(self, config: SimOracle.Config):
        super().__init__()
        self.config = config
        self.context_frames = config.context_frames
        self._env = None
        self._objects: list[str] = []  # the object each designated pixel sits on
        self._pool = None
        self._pool_key = None  # (env name, env config) the pool's simulators were built from
        self.last_pixels = None  # (B, T, P, 2) float64: the true pixels of the last forward()

    def check_planning_env(self, env) -> None:
        name = getattr(env, "name", type(env).__name__)
        if not env.can_save_state:
            raise ConfigError("env.type", f"env '{name}' cannot save and restore its simulator state, which "
                                          f"predictor 'sim-oracle' needs")
        if self.config.rollouts == "batched" and not offers(env, "rollouts"):
            raise ConfigError("predictor.rollouts", f"is batched but env '{name}' has no batched roll-outs of "
                                                    f"its own (Env.rollouts): use auto or each")

    def attach(self, env, task) -> None:
        self.check_planning_env(env)
        self._env, self._objects = env, list(task.objects)
        # in a pool worker (of `vmpc bench`), roll out in the worker itself
        if self.config.workers > 1 and not in_worker():
            self._ensure_pool(env)

    def forward(self, images, states, actions, pixel_dists=None, *, ground_truth=None, sampling_prob=0.0,
                with_images=True) -> Prediction:
        # images (1|B, C0, 3, H, W): only their size is used; actions (B, C0-1+T, A); pixel_dists (1|B, P, H, W)
        if self._env is None:
            raise RuntimeError("sim-oracle: attach(env, task) before forward() (run_episode does)")
        plans = actions[:, images.shape[1] - 1:].detach().cpu().double().numpy()  # (B, T, A): the history ran
        size_hw = tuple(pixel_dists.shape[-2:])
        frames = None
        if with_images:
            positions, frames = self._rendered_rollouts(plans)
        else:
            positions = self._rollouts(plans)  # (B, T+1, P, 3)
        projected = self._env.project(positions)  # (B, T+1, P, 2)
        start = expected_positions(pixel_dists).double().cpu().numpy()  # (1|B, P, 2)
        pixels = start[:, None] + projected[:, 1:] - projected[:, :1]  # (B, T, P, 2)
        self.last_pixels = pixels
        maps = point_maps(torch.from_numpy(pixels), size_hw, self.config.sigma_px)  # (B, T, P, H, W)
        return Prediction(frames, maps.to(pixel_dists.device))

    # -- roll-outs ------------------------------------------------------------------------------------

    def _designated_positions(self, objects: dict) -> np.ndarray:  # name -> (B, T+1, 3)  ->  (B, T+1, P, 3)
        return np.stack([objects[name] for name in self._objects], axis=2)

    def _rollouts(self, plans) -> np.ndarray:  # (B, T, A) -> (B, T+1, P, 3)
        if self._pool is None or len(plans) < 2:
            return self._designated_positions(_rollouts(self._env, plans, self.config.rollouts))
        state = self._env.save_state()
        chunks = np.array_split(plans, min(self.config.workers, len(plans)))
        results = mapped(self._pool, _worker_rollouts, [(state, chunk, self.config.rollouts) for chunk in chunks],
                         "sim-oracle: a roll-out worker died (killed, or out of memory)")
        return np.concatenate([self._designated_positions(objects) for objects in results])

    def _rendered_rollouts(self, plans):  # (B, T, A) -> positions (B, T+1, P, 3), frames (B, T, 3, H, W)
        env = self._env
        now = {name: positions[0] for name, positions in env.rollout(plans[0][:0]).items()}  # no actions: now
        positions, frames = [], []
        for plan in plans:
            observations = stepped_rollout(env, plan)
            steps = [now] + [obs.objects for obs in observations]
            positions.append(np.stack([[np.asarray(objects[name]) for name in self._objects] for objects in steps]))
            frames.append(np.stack([obs.image for obs in observations]))
        images = torch.from_numpy(np.stack(frames)).permute(0, 1, 4, 2, 3).float() / 255.0  # (B, T, 3, H, W)
        return np.stack(positions), images

    # -- the worker pool --------------------------------------------------------------------------------

    def _ensure_pool(self, env) -> None:
        key = (env.name, json.dumps(env.config.model_dump(mode="json"), sort_keys=True))
        if self._pool is not None and self._pool_key == key:
            return
        self.close()
        import multiprocessing

        # spawn, not fork: this process holds a simulator with a GL context (and maybe CUDA)
        ctx = multiprocessing.get_context("spawn")
        self._pool = process_pool(ctx, self.config.workers, _init_worker, (os.getpid(), env.name, key[1]))
        self._pool_key = key
        self._finalizer = weakref.finalize(self, _stop, self._pool)

    def close(self) -> None:
        """Stop the worker processes (a later attach() starts new ones)."""
        if self._pool is not None:
            self._finalizer.detach()
            _stop(self._pool)
            self._pool = self._pool_key = None


def _stop(executor) -> None:
    executor.shutdown(wait=True, cancel_futures=True)


_WORKER_ENV = None


def _init_worker(parent_pid: int, env_name: str, config_json: str) -> None:
    from vmpc import registry

    global _WORKER_ENV
    start_worker(parent_pid, threads=1)
    _WORKER_ENV = registry.create("env", env_name, json.loads(config_json))
    _WORKER_ENV.reset(seed=0)  # builds the simulator; restore_state then sets the scene and everything else


def _worker_rollouts(job) -> dict:  # (state, plans (k, T, A), how) -> name -> (k, T+1, 3)
    state, plans, how = job
    _WORKER_ENV.restore_state(state)
    return _rollouts(_WORKER_ENV, plans, how)


def _rollouts(env, plans, how: str) -> dict:  # (B, T, A) -> name -> (B, T+1, 3)
    if how == "each":
        return Env.rollouts(env, plans)  # the interface's: env.rollout per candidate
    return env.rollouts(plans)
