"""A term that brings the arm to the object: how close the plan takes the end-effector to the pushing point
behind each designated pixel. Where the arm starts far from the object, the paper's expected distance is flat
over every candidate that does not touch it; this term is not, so the search has a reason to go there.

It needs no privileged state: the end-effector's position is the robot's own (the observation's state), the
plan's positions follow from its (dx, dy) actions, and the env's camera (`Env.project`) puts them in the
image. Per candidate and designated pixel that must move: min over the plan's steps of the pixel distance
between the end-effector and the point `behind_px` behind the pixel's predicted position, on the side away
from its goal; zero once the arm is there, so it fades while the push goes on. Add it to the paper's cost
with a weight (`weighted-sum`).
"""

from __future__ import annotations

import numpy as np
import torch
from pydantic import Field
from torch import Tensor

from vmpc.errors import ConfigError
from vmpc.interfaces import ComponentConfig, PlanningCost, offers
from vmpc.planning.pixel_maps import expected_positions
from vmpc_costs.goal_grid import pixel_weights

STILL_PX = 1.0  # a designated pixel predicted this close to its goal needs no pushing point


def camera_matrix(project, centre_xyz, extent_m: float = 0.3) -> np.ndarray:  # (3, 4): world -> (row, col)
    """The pinhole projection behind `project` ((N, 3) world -> (N, 2) (row, col)), fitted exactly (direct
    linear transform) to 27 points of a cube of side `extent_m` around `centre_xyz` (all in front of it)."""
    axis = np.linspace(-extent_m / 2, extent_m / 2, 3)
    points = np.stack(np.meshgrid(axis, axis, axis, indexing="ij"), -1).reshape(-1, 3) + np.asarray(centre_xyz)
    pixels = np.asarray(project(points), dtype=np.float64).reshape(-1, 2)
    rows = []
    for (x, y, z), (r, c) in zip(points, pixels, strict=True):
        h = [x, y, z, 1.0]
        rows.append([*h, 0, 0, 0, 0, *(-r * v for v in h)])
        rows.append([0, 0, 0, 0, *h, *(-c * v for v in h)])
    _, _, vt = np.linalg.svd(np.asarray(rows))
    matrix = vt[-1].reshape(3, 4)
    return matrix / matrix[2, :3].dot(matrix[2, :3]) ** 0.5


def project_points(matrix: Tensor, xyz: Tensor) -> Tensor:  # (3, 4), (..., 3) -> (..., 2) (row, col)
    homogeneous = xyz @ matrix[:, :3].T + matrix[:, 3]  # (..., 3)
    return homogeneous[..., :2] / homogeneous[..., 2:]


class Approach(PlanningCost):
    name = "approach"
    reads_plan = True

    class Config(ComponentConfig):
        behind_px: float = Field(4.0, ge=0, le=64, description="how far behind the designated pixel, away from "
                                                              "its goal, the end-effector is drawn (px)")

    def __init__(self, config: Approach.Config):
        self.config = config
        self._project = None  # the env's Env.project
        self._camera = None  # (3, 4) float64
        self._still_goals = None  # (Q, 2) the goals of the task's pixels that must stay put

    def attach(self, env, task) -> None:
        if not offers(env, "project"):
            raise ConfigError("cost", f"'approach' needs an env that projects world points into its camera "
                                      f"(Env.project); '{getattr(env, 'name', type(env).__name__)}' does not")
        self._project, self._camera = env.project, None  # fitted at the first call, around the arm (in view)
        self._still_goals = torch.as_tensor(np.asarray(task.goals)[task.stationary], dtype=torch.float64)

    def __call__(self, pixel_dists, goals, weights=None, *, actions, state) -> Tensor:  # (B,)
        if self._project is None:
            raise RuntimeError("Approach.attach(env, task) must be called before the cost is")
        if state.shape[-1] < 3:
            raise ConfigError("cost", f"'approach' needs the end-effector's (x, y, z) as the state (got "
                                      f"{state.shape[-1]} values)")
        if self._camera is None:
            self._camera = torch.from_numpy(camera_matrix(self._project, state[:3].double().cpu().numpy()))
        dtype, device = torch.float64, pixel_dists.device
        state = state.to(dtype)
        ee_xy = state[:2] + torch.cumsum(actions[..., :2].to(dtype), dim=1)  # (B, T, 2)
        ee_xyz = torch.cat([ee_xy, state[2].expand(*ee_xy.shape[:-1], 1)], -1)  # its height kept
        ee_px = project_points(self._camera.to(device), ee_xyz)  # (B, T, 2)
        expected = expected_positions(pixel_dists).to(dtype)  # (B, T, P, 2)
        goals = torch.as_tensor(goals, dtype=dtype, device=device).reshape(-1, 2)  # (P, 2)
        ahead = goals - expected  # (B, T, P, 2)
        length = ahead.norm(dim=-1, keepdim=True)
        behind = expected - ahead / length.clamp_min(1e-9) * self.config.behind_px
        distance = (ee_px[:, :, None] - behind).norm(dim=-1)  # (B, T, P)
        # no pushing point for a pixel that must stay put, or one predicted at its goal already
        still = (goals[:, None] - self._still_goals.to(device)).norm(dim=-1).lt(0.5).any(-1)  # (P,)
        distance = torch.where((length[..., 0] > STILL_PX) & ~still, distance, torch.zeros_like(distance))
        closest = distance.min(dim=1).values  # (B, P)
        return (closest * pixel_weights(weights, closest)).sum(-1).to(pixel_dists.dtype)
