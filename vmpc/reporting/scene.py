"""`vmpc scene`: the first image of a scene, with a pixel grid and where each object is, so a user can choose
designated and goal pixels for an explicit task without writing Python; and the check `vmpc run` makes that a
designated pixel is on its object.

Both use only the Env interface: reset(seed, task), and the optional object_pixels() / object_mask().
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from vmpc.errors import ConfigError, RecipeError, VmpcError
from vmpc.files import write_json_atomic
from vmpc.interfaces import Task, capability
from vmpc.outputs import claim


def inspect(env, seed: int, objects: list[str] | None = None) -> dict:
    """Reset `env` to scene `seed` (with `objects`, or the env's own choice) and read the first image and
    where each object is: {"image": (H, W, 3), "objects": name -> (row, col, visible) | None}."""
    task = None if objects is None else Task("scene", int(seed), np.zeros((0, 2)), np.zeros((0, 2)), list(objects))
    obs = env.reset(seed=int(seed), task=task)
    pixels = capability(env, "object_pixels")
    names = list(obs.objects)
    return {"image": obs.image, "objects": {n: (None if pixels is None else
                                                 tuple(float(v) for v in pixels[n])) for n in names}}


def task_line(seed: int, scene: dict) -> str | None:
    """A `task:` line designating every visible object's pixel, with goals equal to the starts (stay put) for
    the user to move; None when no object is visible."""
    visible = {n: p for n, p in scene["objects"].items() if p is not None and p[2] > 0}
    if not visible:
        return None
    names = ", ".join(visible)
    pixels = ", ".join(f"[{round(p[0])}, {round(p[1])}]" for p in visible.values())
    return f"task: {{seed: {seed}, objects: [{names}], designated: [{pixels}], goals: [{pixels}]}}"


def main_scene(recipe, args) -> int:
    """`vmpc scene RECIPE [--seed N] [--objects a,b]`: scene.png and scene.json in --out (default
    runs/scene-<seed>/), and the object pixels and a ready task line on stdout."""
    from vmpc.planning.task import resolve_task
    from vmpc.reporting import drawing

    if "env" not in recipe.data:
        raise RecipeError(f"{recipe.path}: env: section missing (vmpc scene shows the recipe's env)")
    objects = [o.strip() for o in args.objects.split(",") if o.strip()] if args.objects else None
    if objects is not None and args.seed is None:
        raise ConfigError("--objects", "needs --seed (the objects of a scene seed)")
    env = recipe.build("env")
    task = None
    try:
        if args.seed is None:  # the recipe's own task: its scene, designated pixels and goals
            try:
                task = resolve_task(recipe.config("task"), env)
            except ConfigError as exc:
                raise RecipeError(f"{recipe.path}: {exc}") from None
            seed, objects = task.seed, list(dict.fromkeys(task.objects))
        else:
            seed = int(args.seed)
        try:
            scene = inspect(env, seed, objects)
        except VmpcError as exc:  # e.g. an object name the env does not know
            raise ConfigError("--objects", str(exc).removeprefix("task objects: ")) from None
    finally:
        env.close()

    out = claim(args.out or Path("runs") / f"scene-{seed}", "scene", force=getattr(args, "force", False),
                resume=not args.out)  # the default folder's scene is a function of the seed: shown again
    picture = drawing.scene_picture(scene["image"], scene["objects"],
                                    designated=None if task is None else task.designated,
                                    goals=None if task is None else task.goals)
    drawing.write_png(out / "scene.png", picture)
    record = {"seed": seed, "image_size": list(scene["image"].shape[:2]),
              "objects": {n: (None if p is None else {"row": p[0], "col": p[1], "visible": bool(p[2])})
                          for n, p in scene["objects"].items()}}
    if task is not None:
        record["task"] = {"name": task.name, "designated": np.asarray(task.designated).tolist(),
                          "goals": np.asarray(task.goals).tolist(), "objects": list(task.objects)}
    write_json_atomic(out / "scene.json", record, indent=2)

    h, w = scene["image"].shape[:2]
    print(f"scene seed {seed} ({h}x{w} image; pixels are (row, col), row 0 at the top)")
    width = max((len(n) for n in scene["objects"]), default=0)
    for name, p in scene["objects"].items():
        if p is None:
            print(f"  {name:<{width}}  (this env does not say where its objects are)")
        else:
            state = "visible" if p[2] > 0 else "hidden (e.g. under the arm): choose another seed to designate it"
            print(f"  {name:<{width}}  top centre ({p[0]:.1f}, {p[1]:.1f})  {state}")
    if task is not None:
        for p, (start, goal, name) in enumerate(zip(task.designated, task.goals, task.objects, strict=True)):
            print(f"  task {task.name} pixel {p}: {name} at ({start[0]:.0f}, {start[1]:.0f}) -> goal "
                  f"({goal[0]:.0f}, {goal[1]:.0f})")
    line = task_line(seed, scene)
    if line:
        print(f"an explicit task on this scene (goals = starts: move them where the objects should go):\n  {line}")
    print(f"picture: {out / 'scene.png'} (grid every 8 px)")
    return 0
