"""Seeded scene layouts: where each object and the end-effector start. Pure numpy, no simulator.

Being a pure function of (seed, object names) lets task suites search many seeds for a wanted arrangement
cheaply, and lets `reset(seed)` recreate any layout exactly.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from vmpc_envs.objects import CATALOGUE

OBJECT_GAP_M = 0.01  # free space between two objects' footprint circles
EE_CLEARANCE_M = 0.05  # free space between the end-effector start and any object footprint


class Layout(NamedTuple):
    xy: dict  # object name -> (2,) world xy in metres
    yaw: dict  # object name -> rotation about z in radians
    ee_xy: np.ndarray  # (2,) end-effector start


def stream(seed: int, purpose: str) -> np.random.Generator:
    """Independent random streams of one seed, so e.g. drawing objects does not shift their placement."""
    index = {"objects": 0, "placement": 1, "start": 2, "goal": 3}[purpose]
    return np.random.default_rng([int(seed) & 0xFFFFFFFF, index])


def sample_layout(seed: int, names, workspace_xy, attempts: int = 1000) -> Layout:
    """Objects uniformly inside the workspace without overlap; the end-effector start clear of them all."""
    (x0, x1), (y0, y1) = workspace_xy
    low, high = np.array([x0, y0]), np.array([x1, y1])
    rng = stream(seed, "placement")
    for _ in range(attempts):  # an unlucky early object can leave no room: then start the scene over
        xy = _place(rng, names, low, high)
        if xy is not None:
            break
    else:
        raise RuntimeError(f"cannot place {list(names)} in workspace {workspace_xy} (seed {seed})")
    yaw = {name: float(rng.uniform(0, 2 * np.pi)) for name in names}
    start = stream(seed, "start")
    ee_xy, best_gap = None, -np.inf
    for _ in range(attempts):
        candidate = start.uniform(low, high)
        gap = min((np.linalg.norm(candidate - xy[n]) - CATALOGUE[n].footprint_radius_m for n in xy),
                  default=np.inf)
        if gap > best_gap:
            ee_xy, best_gap = candidate, gap
        if gap >= EE_CLEARANCE_M:
            break
    return Layout(xy, yaw, ee_xy)


def _place(rng, names, low, high, tries: int = 100) -> dict | None:
    xy = {}
    for name in names:
        radius = CATALOGUE[name].footprint_radius_m
        for _ in range(tries):
            candidate = rng.uniform(low + radius, high - radius)
            if all(np.linalg.norm(candidate - xy[other]) >= radius + CATALOGUE[other].footprint_radius_m
                   + OBJECT_GAP_M for other in xy):
                xy[name] = candidate
                break
        else:
            return None
    return xy
