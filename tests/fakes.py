"""The one fake env and the one analytic predictor the unit tests share, built on the real interfaces.

The fake world is a table seen from straight above, PX_PER_M pixels per metre with the world origin at the
picture's centre: row = size/2 - PX_PER_M y, col = size/2 + PX_PER_M x. The end-effector carries some objects
(each action moves them by its (dx, dy), clipped to max_step_m) and leaves the others where they are. The
analytic predictor moves the frames and the designated-pixel maps by the same displacement, so it is an exact
model of the env: a planning test then checks the planning logic alone.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import torch
import torch.nn.functional as F

from vmpc.errors import VmpcError
from vmpc.interfaces import Env, Observation, Prediction, Task, VideoPredictor
from vmpc.planning.pixel_maps import expected_positions

PX_PER_M = 100.0
MAX_STEP_M = 0.07  # what step() clips each of dx, dy to
SIZE = 64


def to_pixel(xyz, size=SIZE, px_per_m=PX_PER_M):  # (..., 3) world metres -> (..., 2) (row, col)
    xyz = np.asarray(xyz, dtype=np.float64)
    return np.stack([size / 2 - px_per_m * xyz[..., 1], size / 2 + px_per_m * xyz[..., 0]], -1)


def to_world(pixel, size=SIZE, px_per_m=PX_PER_M, z=0.02):  # (row, col) -> (3,) the table point under it
    row, col = pixel
    return np.array([(col - size / 2) / px_per_m, (size / 2 - row) / px_per_m, z])


def default_tasks():
    return [Task("push-right", 7, np.array([[32.0, 20.0]]), np.array([[32.0, 44.0]]), ["cube"]),
            Task("push-keep-post", 8, np.array([[32.0, 20.0], [20.0, 40.0]]),
                 np.array([[40.0, 36.0], [20.0, 40.0]]), ["cube", "post"])]


class FakeEnv(Env):
    """The fake world: the carried objects (default: the "cube") start under a task's first designated pixel
    and move with the end-effector, which is where they are; the others (default: the "post" at pixel
    (20, 40)) never move. `wall_x_m`: step() silently stops the end-effector's x there, like the real env's
    workspace, and feasible_actions() says so. One suite, "push-seen", of `tasks`."""

    name = "fake"
    action_dim = 3
    max_step_m = MAX_STEP_M
    px_per_m = PX_PER_M

    def __init__(self, tasks=None, image_size=SIZE, carried=("cube",), still=None, wall_x_m=None,
                 lift_values=None):
        self._tasks = default_tasks() if tasks is None else tasks
        self.size = self.image_size = image_size  # a test may undeclare image_size; size is what is drawn
        self.carried = tuple(carried)
        self.still = {"post": to_world((20.0, 40.0))} if still is None else dict(still)
        self.wall_x_m = wall_x_m
        self.lift_values = lift_values
        self.resets, self.actions = 0, []  # what the test may count: reset() calls, the actions step() got

    @property
    def scene(self):  # the objects, carried first
        return [*self.carried, *self.still]

    def tasks(self, suite):
        if suite != "push-seen":
            raise VmpcError(f"unknown suite {suite}")
        return self._tasks

    def project(self, world_xyz):
        return to_pixel(world_xyz, self.size, self.px_per_m)

    def reset(self, seed=None, task=None):
        self.resets += 1
        self.seed = seed
        start = to_world(task.designated[0], self.size, self.px_per_m) if task is not None else (0.0, 0.0, 0.1)
        self.ee = np.array(start, dtype=np.float64)
        self.objects = {name: self.ee.copy() for name in self.carried}
        self.objects.update({name: np.array(xyz, dtype=np.float64) for name, xyz in self.still.items()})
        return self.observe()

    def step(self, action):
        action = np.asarray(action, dtype=np.float64)
        self.actions.append(action)
        move = np.clip(action[:2], -self.max_step_m, self.max_step_m)
        if self.wall_x_m is not None:
            move[0] = min(move[0], self.wall_x_m - self.ee[0])
        self.ee[:2] += move
        self.push_objects(move)
        return self.observe()

    def push_objects(self, move):  # the end-effector just moved by `move` (dx, dy)
        for name in self.carried:
            self.objects[name][:2] += move

    def feasible_actions(self, actions, state):  # state: the end-effector's position
        if self.wall_x_m is None:
            return super().feasible_actions(actions, state)
        out = torch.as_tensor(actions).clone()
        x = torch.full((out.shape[0],), float(state[0]), dtype=out.dtype)
        for t in range(out.shape[1]):
            dx = torch.minimum(out[:, t, 0].clamp(-self.max_step_m, self.max_step_m), self.wall_x_m - x)
            out[:, t, 0] = dx
            x = x + dx
        return out

    def render(self):  # (H, W, 3) uint8: a 3 x 3 red square per carried object, a blue one per still one
        image = np.zeros((self.size, self.size, 3), np.uint8)
        for name, xyz in self.objects.items():
            r, c = np.round(self.project(xyz)).astype(int)
            image[max(r - 1, 0):r + 2, max(c - 1, 0):c + 2, 0 if name in self.carried else 2] = 255
        return image

    def observe(self):
        return Observation(self.render(), self.ee.copy(), {n: p.copy() for n, p in self.objects.items()})


class SavingFakeEnv(FakeEnv):
    """FakeEnv whose state can be saved and restored (what privileged predictors and the exploitation gap need)."""

    name = "sim-fake"
    can_save_state = True

    def save_state(self):
        return {"ee": self.ee.copy(), "objects": {n: p.copy() for n, p in self.objects.items()},
                "actions": len(self.actions)}

    def restore_state(self, state):
        self.ee = state["ee"].copy()
        self.objects = {n: p.copy() for n, p in state["objects"].items()}
        del self.actions[state["actions"]:]

    def rollout(self, actions):
        state = self.save_state()
        try:
            steps = [self.observe().objects] + [self.step(a).objects for a in actions]
        finally:
            self.restore_state(state)
        return {name: np.stack([s[name] for s in steps]) for name in self.objects}


class Call(NamedTuple):  # one AnalyticPredictor.forward, batch element 0 of the context
    images: torch.Tensor  # (C0, 3, H, W)
    states_shape: tuple
    actions: torch.Tensor  # (B, C0+T-1, A), all of them
    p0: torch.Tensor  # (P, H, W)


def _sampling_grid(size):  # (H, W, 2) pixel centres as grid_sample's (x, y) in [-1, 1]
    rows, cols = torch.meshgrid(torch.arange(size) + 0.5, torch.arange(size) + 0.5, indexing="ij")
    return torch.stack([cols, rows], -1) * (2.0 / size) - 1.0


def shift(maps, drow, dcol):
    """Move (B, C, H, W) maps by (drow, dcol) pixels per batch element (B,), bilinear, zero outside."""
    size = maps.shape[-1]
    offset = torch.stack([dcol, drow], -1) * (2.0 / size)  # (B, 2): sample the input at (x - dcol, y - drow)
    grid = _sampling_grid(size)[None] - offset[:, None, None]  # (B, H, W, 2)
    return F.grid_sample(maps, grid, mode="bilinear", padding_mode="zeros", align_corners=False)


def blob_maps(centres, size, std_px):  # (..., 2) (row, col) -> (..., H, W) Gaussian blobs that sum to 1
    rows = torch.arange(size, dtype=torch.float32)[:, None]
    cols = torch.arange(size, dtype=torch.float32)[None, :]
    sq = (rows - centres[..., 0, None, None]) ** 2 + (cols - centres[..., 1, None, None]) ** 2
    # softmax, not exp / sum: a blob pushed off the picture keeps its mass at the border (as a learned
    # predictor's renormalised maps do) instead of underflowing to an all-zero, zero-cost map
    return torch.softmax((-sq / (2 * std_px**2)).flatten(-2), dim=-1).reshape(sq.shape)


class AnalyticPredictor(VideoPredictor):
    """FakeEnv's physics as a predictor: each step moves the last frame, and the map of every designated pixel
    whose `moves` entry is True (it sits on a carried object), by displacement_px() of that step's action.
    `blob_std_px` None: the maps are shifted bilinearly (a one-hot map's mean moves exactly, its mass is lost
    off the picture); a number: each moved map is redrawn as a Gaussian blob of that width around its moved
    expected position. Records every call (`calls`) and the with_images it got (`with_images`)."""

    name = "analytic"
    action_dim = 3
    state_dim = 3

    def __init__(self, moves=(True, False), image_size=SIZE, context_frames=2, blob_std_px=None,
                 batch_one_context=False, can_skip_images=False):
        super().__init__()
        self.moves = torch.tensor(moves)  # per designated pixel: does it sit on a carried object?
        self.image_size, self.context_frames, self.blob_std_px = image_size, context_frames, blob_std_px
        self.batch_one_context, self.can_skip_images = batch_one_context, can_skip_images
        self.calls, self.with_images = [], []

    def displacement_px(self, actions):  # (B, T, A) -> (B, T, 2) (drow, dcol) of each step
        step = actions[..., :2].clamp(-MAX_STEP_M, MAX_STEP_M)
        return torch.stack([-step[..., 1], step[..., 0]], -1) * PX_PER_M

    def forward(self, images, states, actions, pixel_dists=None, *, with_images=True, ground_truth=None,
                sampling_prob=0.0):
        # images (b, C0, 3, H, W), pixel_dists (b, P, H, W) with b = B, or 1 where batch_one_context; actions (B, ..)
        self.calls.append(Call(images[0].clone(), states.shape, actions.clone(), pixel_dists[0].clone()))
        self.with_images.append(with_images)
        n, c0 = actions.shape[0], images.shape[1]
        step_px = self.displacement_px(actions[:, c0 - 1:])  # (B, T, 2)
        frame = images[:, -1].expand(n, -1, -1, -1)  # (B, 3, H, W)
        maps = pixel_dists.expand(n, -1, -1, -1)  # (B, P, H, W)
        moving = self.moves[:maps.shape[1]][None, :, None, None]  # (1, P, 1, 1)
        if self.blob_std_px is not None:
            centres = expected_positions(maps)[:, None] + step_px.cumsum(1)[:, :, None]  # (B, T, P, 2)
            blobs = blob_maps(centres, maps.shape[-1], self.blob_std_px)  # (B, T, P, H, W)
            dists = torch.where(moving[:, None], blobs, maps[:, None])
        frames, dist_steps = [], []
        for t in range(step_px.shape[1]):
            drow, dcol = step_px[:, t, 0], step_px[:, t, 1]
            if with_images:
                frame = shift(frame, drow, dcol)
                frames.append(frame)
            if self.blob_std_px is None:
                maps = torch.where(moving, shift(maps, drow, dcol), maps)
                maps = maps / maps.sum(dim=(-2, -1), keepdim=True).clamp_min(1e-12)
                dist_steps.append(maps)
        if self.blob_std_px is None:
            dists = torch.stack(dist_steps, 1)
        return Prediction(torch.stack(frames, 1) if with_images else None, dists)  # (B, T, 3|P, H, W)
