"""A scripted pushing policy that reads the true simulator state: the `expert` policy of `vmpc run`.

A reference for what a plain, competent pusher reaches on a task, beside random actions and the true-physics
oracle. It is closed loop (it looks at the true positions before every step) and knows nothing of images:

1. The goal pixel is lifted back onto the table: the point at the object's top-face height that projects
   onto it. The push direction u points from the object's centre to that point.
2. Approach: the end-effector heads for the pushing point behind the object (footprint radius + 4 cm before
   its centre, against u), lifted over the object when the straight path would sweep through it.
3. Push: once down behind the object and on the push line, it moves along u (with a correction back onto the line
   through the object's centre) until the object's centre is at the goal point.

It ignores every other object (a stationary obstacle included): the number it gives is a plain pusher's,
not the best possible.
"""

from __future__ import annotations

import numpy as np

from vmpc_envs.objects import CATALOGUE

BEHIND_M = 0.04  # land the end-effector this far behind the object's footprint radius (the hand is bulky)
ON_LINE_M = 0.012  # lateral distance from the push line within which the pusher pushes
CLEARANCE_M = 0.03  # an approach path closer than radius + this to the object's centre goes lifted
DONE_M = 0.004  # the object's centre this close to the goal point: stop


def _segment_distance(a, b, p) -> float:
    """Distance from point p to the segment a-b (all (2,))."""
    ab = b - a
    t = np.clip(np.dot(p - a, ab) / max(np.dot(ab, ab), 1e-12), 0.0, 1.0)
    return float(np.linalg.norm(a + t * ab - p))


def expert_action(env, task) -> np.ndarray:
    """The next (dx, dy, lift) for the first designated pixel that must move, from the true state."""
    moving = [i for i, still in enumerate(task.stationary) if not still]
    index = moving[0]
    name = task.objects[index]
    spec = CATALOGUE[name]
    centre = env.sim_env.object_position(name)
    top = env.sim_env.table_top_z + 2 * spec.half_height_m
    # The goal pixel is where the designated pixel (on the top face) must end: move the centre by the same.
    goal = env._renderer.unproject(task.goals[index], top)  # where the top centre (over the centre) must end
    offset = goal - centre[:2]
    distance = float(np.linalg.norm(offset))
    ee = env.ee_position()[:2]
    if distance < DONE_M:
        return np.zeros(3, dtype=np.float32)
    u = offset / distance
    radius = spec.footprint_radius_m
    rel = ee - centre[:2]
    along = float(np.dot(rel, u))
    lateral = rel - along * u
    step = env.max_step_m
    lifted = env.ee_position()[2] > env.ee_height(lifted=False) + 0.02
    on_line = np.linalg.norm(lateral) < ON_LINE_M
    if lifted and on_line and along < -(radius + 0.01):
        return np.zeros(3, dtype=np.float32)  # over the pushing point, clear of the object: come down
    if not lifted and on_line and along < -radius * 0.5:
        # Pushing: along u, no further than the goal needs, and back onto the line through the centre.
        move = u * min(step, distance + 0.005) - 0.5 * lateral
        return np.array([*np.clip(move, -step, step), 0.0], dtype=np.float32)
    behind = centre[:2] - u * (radius + BEHIND_M)
    lift = _segment_distance(ee, behind, centre[:2]) < radius + CLEARANCE_M
    move = np.clip(behind - ee, -step, step)
    # A lift of 1 raises the arm for this step only; it stays up until over the pushing point, then lands there.
    return np.array([*move, 1.0 if lift else 0.0], dtype=np.float32)
