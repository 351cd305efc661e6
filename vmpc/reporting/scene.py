"""`vmpc scene`: the first image of a scene, with a pixel grid and where each object is, so a user can choose
designated and goal pixels for an explicit task without writing Python; and the check `vmpc run` makes that a
designated pixel is on its object.

Both use only the Env interface: reset(seed, task), and the optional object_pixels() / object_mask().
"""

from __future__ import annotations

import numpy as np

from vmpc.interfaces import Task, capability


def inspect(env, seed: int, objects: list[str] | None = None) -> dict:
    """Reset `env` to scene `seed` (with `objects`, or the env's own choice) and read the first image, where
    each object is and where it can be pushed to: {"image": (H, W, 3), "objects": name -> (row, col, visible)
    | None, "workspace": name -> (K, 2) polygon | None}."""
    task = None if objects is None else Task("scene", int(seed), np.zeros((0, 2)), np.zeros((0, 2)), list(objects))
    obs = env.reset(seed=int(seed), task=task)
    pixels = capability(env, "object_pixels")
    names = list(obs.objects)
    return {"image": obs.image, "objects": {n: (None if pixels is None else
                                                 tuple(float(v) for v in pixels[n])) for n in names},
            "workspace": {n: capability(env, "workspace_pixels", n) for n in names}}


def common_workspace(scene: dict) -> np.ndarray | None:
    """(K, 2) the image region every object of the scene can be pushed to (the intersection of their
    workspace polygons), None when the env does not say."""
    import cv2

    polygons = [np.asarray(q, np.float32) for q in scene["workspace"].values() if q is not None]
    if not polygons:
        return None
    common = polygons[0]
    for polygon in polygons[1:]:
        _, overlap = cv2.intersectConvexConvex(common, polygon)
        if overlap is None:
            return None
        common = overlap.reshape(-1, 2)
    return common.astype(np.float64)


PUSH_PX = 12  # how far the printed task line moves its first object (at 64x64, scaled with the image)


def task_line(seed: int, scene: dict) -> str | None:
    """A `task:` line that validates and runs as printed: every object of the scene designated at its pixel
    (a task's objects set the layout, so all of them, in the scene's order), the first one's goal PUSH_PX
    away, inside the region it can be pushed to and as far from the others as can be (they stay put). None
    when an object is hidden, or the env does not say where its objects are or where they can go."""
    from vmpc.planning.validation import outside_workspace  # lazy: torch

    objects = scene["objects"]
    region = scene["workspace"].get(next(iter(objects), None))
    if not objects or region is None or any(p is None or p[2] <= 0 for p in objects.values()):
        return None
    starts = np.array([[round(p[0]), round(p[1])] for p in objects.values()], dtype=np.float64)  # (P, 2)
    middle = np.asarray(region).mean(0)
    angles = np.linspace(0, 2 * np.pi, 16, endpoint=False)
    step = PUSH_PX * scene["image"].shape[0] / 64
    candidates = np.rint(starts[0] + step * np.stack([np.sin(angles), np.cos(angles)], -1))  # (16, 2)
    inside = [g for g in candidates if not outside_workspace(region, g)]
    if not inside:
        return None
    # the farthest from every other object (the one it is pushed past must stay put), then nearest the middle
    goal = max(inside, key=lambda g: (round(min((float(np.linalg.norm(g - o)) for o in starts[1:]), default=0.0)),
                                      -float(np.linalg.norm(g - middle))))
    goals = starts.copy()
    goals[0] = goal

    def pixels(rows):
        return ", ".join(f"[{int(r)}, {int(c)}]" for r, c in rows)

    return (f"task: {{seed: {seed}, objects: [{', '.join(objects)}], designated: [{pixels(starts)}], "
            f"goals: [{pixels(goals)}]}}")
