"""`vmpc scene RECIPE --seed N`: a scene's first image with a pixel grid, where each object is, and a task line."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from vmpc.errors import ConfigError, RecipeError, VmpcError
from vmpc.files import write_json_atomic
from vmpc.outputs import claim
from vmpc.reporting import drawing
from vmpc.reporting.scene import PUSH_PX, common_workspace, inspect, task_line


def main_scene(recipe, args) -> int:
    """`vmpc scene RECIPE [--seed N] [--objects a,b]`: scene.png and scene.json in --out (default
    runs/scene-<seed>/), and the object pixels and a ready task line on stdout."""
    from vmpc.planning.task import resolve_task  # lazy: torch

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
    workspace = common_workspace(scene)
    picture = drawing.scene_picture(scene["image"], scene["objects"],
                                    designated=None if task is None else task.designated,
                                    goals=None if task is None else task.goals, outline=workspace)
    drawing.write_png(out / "scene.png", picture)
    record = {"seed": seed, "image_size": list(scene["image"].shape[:2]),
              "objects": {n: (None if p is None else {"row": p[0], "col": p[1], "visible": bool(p[2])})
                          for n, p in scene["objects"].items()},
              "workspace": None if workspace is None else workspace.tolist()}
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
    names = ",".join(scene["objects"])
    print(f"  the objects set the layout: a task on this scene names all of them, in this order (with other objects, "
          f"or fewer, they may lie elsewhere: see them with --objects); this scene is `--seed {seed} --objects "
          f"{names}`")
    if workspace is not None:
        (r0, c0), (r1, c1) = workspace.min(0), workspace.max(0)
        print(f"  goals must be inside the outlined region the arm can push the objects to (rows {r0:.0f}-{r1:.0f}, "
              f"columns {c0:.0f}-{c1:.0f})")
    line = task_line(seed, scene)
    if line:
        first = next(iter(scene["objects"]))
        print(f"an explicit task on this scene: {first} pushed {PUSH_PX} px, any other object kept where it "
              f"is (move the goals where the objects should go); as a recipe's task: line, or with --set:\n"
              f"  {line}\n  --set 'task={line.removeprefix('task: ')}'")
    else:
        print("no task line: an object is hidden (or the env does not say where it is); choose another seed")
    print(f"picture: {out / 'scene.png'} (grid every 8 px)")
    return 0
