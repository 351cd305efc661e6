"""What really happened in an episode, from the simulator: the real frames, states and actions as the MPC
loop runs, where the designated pixels truly are, and the exploitation gap (each chosen plan's prediction
beside the simulator's outcome for the same actions).

A designated pixel moves by the projected displacement of the object it sits on (object rotation is ignored).
"""

from __future__ import annotations

import time

import numpy as np

from vmpc.interfaces import Task, plan_cost
from vmpc.planning.episode import PlanRecord
from vmpc.planning.pixel_maps import expected_positions, point_maps


def stepped_rollout(env, actions) -> list:
    """The observations after each action of `actions`, executed with env.step (so rendered) from the env's
    current state, which is then restored: the env is left as it was. Needs `can_save_state`."""
    state = env.save_state()
    try:
        return [env.step(action) for action in np.asarray(actions)]
    finally:
        env.restore_state(state)


class EpisodeTrack:
    """Real frames, states, actions and true designated-pixel positions as the episode unfolds."""

    def __init__(self, env, task: Task, obs, observe=None):
        # observe: optional () -> anything, called at every real frame (its results in `observed`)
        self.env, self.task, self._observe = env, task, observe
        self.observed = []
        self.designated = np.asarray(task.designated, dtype=np.float64)
        self.frames, self.states, self.actions = [], [], []
        self.objects = {name: [] for name in obs.objects}
        self._start_px = None
        self.true_pixels = []
        self.add(obs)

    def add(self, obs, action=None):
        if action is not None:
            self.actions.append(np.asarray(action, dtype=np.float32))
        self.frames.append(np.asarray(obs.image, dtype=np.uint8))
        self.states.append(np.asarray(obs.state, dtype=np.float32))
        for name in self.objects:
            self.objects[name].append(np.asarray(obs.objects[name], dtype=np.float64))
        if self._start_px is None:  # the designated pixels are given in the reset image
            self._start_px = self._projected(obs.objects)
        self.true_pixels.append(self.pixels_of(obs.objects))
        if self._observe is not None:
            self.observed.append(self._observe())

    def _projected(self, objects) -> np.ndarray:  # (P, 2) projection of each designated pixel's object
        return np.stack([np.asarray(self.env.project(objects[name]), dtype=np.float64)
                         for name in self.task.objects])

    def pixels_of(self, objects) -> np.ndarray:  # object name -> (3,) world position; -> (P, 2)
        """Where the designated pixels are with the objects at `objects`."""
        return self.designated + self._projected(objects) - self._start_px

    def rollout_pixels(self, actions) -> np.ndarray:  # (T, A) -> (T+1, P, 2), row 0 = now
        """Where the designated pixels would be after each action of `actions`, executed from the env's
        current state in the simulator (env.rollout: nothing rendered, the env left as it was)."""
        objects = self.env.rollout(actions)  # name -> (T+1, 3)
        return np.stack([self.pixels_of({name: positions[t] for name, positions in objects.items()})
                         for t in range(len(actions) + 1)])

    def rollout_frames(self, actions) -> tuple[np.ndarray, np.ndarray]:
        """rollout_pixels with the simulator's frames too (`stepped_rollout`).
        -> ((T+1, P, 2), (T, H, W, 3) uint8)."""
        observations = stepped_rollout(self.env, actions)
        pixels = [self.true_pixels[-1]] + [self.pixels_of(obs.objects) for obs in observations]
        return np.stack(pixels), np.stack([np.asarray(obs.image, dtype=np.uint8) for obs in observations])

    def context(self, frames: int):
        """The last `frames` frames (C0, 3, H, W) in [0, 1], states (C0, S), and the C0-1 actions between."""
        import torch

        images = torch.from_numpy(np.stack(self.frames[-frames:])).permute(0, 3, 1, 2).float() / 255.0
        states = torch.from_numpy(np.stack(self.states[-frames:]))
        history = self.actions[len(self.actions) - (frames - 1):] if frames > 1 else []
        actions = torch.from_numpy(np.stack(history)) if history else torch.zeros(0, 0)
        return images, states, actions


class GapRecorder:
    """The exploitation gap: each chosen plan's prediction against the real simulator for the same actions.

    The plan is rolled out from the env's current state (`EpisodeTrack.rollout_pixels`, or with `frames`
    `EpisodeTrack.rollout_frames`, which renders); the true
    designated pixels follow their objects as in `EpisodeTrack`, and the true cost is the recipe's cost on
    one-hot maps at those pixels. Per plan: predicted and true pixels at the first executed step reached
    (`executed`) and at the last predicted step, their gaps (mean over designated pixels), both costs. With
    `frames`, each plan also gets the simulator's frames for the same actions (`true_images`), so a report can
    show them beneath the predicted ones."""

    def __init__(self, track: EpisodeTrack, cost, goals, size_hw, frames: bool = False):
        self.track, self.cost, self.goals, self.size_hw = track, cost, goals, size_hw
        self.frames = frames
        self.per_plan: list[dict] = []
        self.seconds = 0.0

    def record(self, plan: PlanRecord, executed: int) -> None:
        import torch

        start = time.perf_counter()
        if self.frames:
            true_px, plan.true_images = self.track.rollout_frames(plan.actions)
            true_px = true_px[1:]  # (T, P, 2)
        else:
            true_px = self.track.rollout_pixels(plan.actions)[1:]
        device = self.goals.device
        maps = point_maps(torch.from_numpy(true_px), self.size_hw).to(device)  # (T, P, H, W)
        with torch.inference_mode():
            actions = torch.as_tensor(plan.actions, dtype=torch.float32, device=device)[None]
            state = torch.as_tensor(self.track.states[-1], dtype=torch.float32, device=device)
            true_cost = float(plan_cost(self.cost, maps[None], self.goals, actions, state)[0])
        predicted_px = expected_positions(torch.from_numpy(plan.pixel_dists)).double().numpy()  # (T, P, 2)
        plan.true_pixels = true_px
        plan.true_cost = true_cost

        def gap(t):
            return float(np.linalg.norm(predicted_px[t] - true_px[t], axis=-1).mean())

        self.per_plan.append({
            "step": int(plan.step), "executed_step": executed,
            "predicted_executed_px": predicted_px[executed - 1].tolist(), "true_executed_px":
                true_px[executed - 1].tolist(), "executed_pixel_gap_px": gap(executed - 1),
            "predicted_final_px": predicted_px[-1].tolist(), "true_final_px": true_px[-1].tolist(),
            "final_pixel_gap_px": gap(-1), "predicted_cost": plan.cost, "true_cost": true_cost})
        self.seconds += time.perf_counter() - start

    def summary(self) -> dict:
        plans = self.per_plan
        return {"mean_final_pixel_gap_px": float(np.mean([p["final_pixel_gap_px"] for p in plans])),
                "mean_executed_pixel_gap_px": float(np.mean([p["executed_pixel_gap_px"] for p in plans])),
                # negative: the model promised a lower cost than the simulator delivers (an exploited error)
                "mean_cost_gap": float(np.mean([p["predicted_cost"] - p["true_cost"] for p in plans])),
                "plans": len(plans), "seconds": self.seconds, "per_plan": plans}
