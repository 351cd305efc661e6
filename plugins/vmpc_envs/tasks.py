"""Benchmark task suites of `sawyer-push`, generated deterministically from seeded layouts.

Each task searches seeds (a fixed sequence per suite and index) for a layout with the wanted arrangement,
using the pure layout function, then resets the simulator on it: designated pixels are the projections of
the objects' true top centres after the reset (visible in the frame, checked with the segmentation
render), goals are projections of reachable table points. No hand labelling.

- push-seen / push-unseen: 20 each, one object, its designated pixel 10-25 px from its goal; the arm starts
  within reach of the object (at most 15 cm from its centre) on the side away from the goal (within 60 degrees
  of the line from the goal through the object), so that many of the first plan's candidates touch it.
- push-seen-anywhere / push-unseen-anywhere: the same without the arm condition (the arm starts anywhere clear
  of the object, up to 30 cm away): many first candidates never touch the object, so a planner must first
  find it.
- push-seen-far / push-unseen-far: 20 each, the paper's scale: the arm anywhere, the designated pixel 20-35 px
  from its goal (a goal 12-30 cm from the object), so a plan must first reach the object, then carry a long
  push; their bench recipes give the episode the steps the scripted pusher needs (docs/envs.md).
- stationary-seen / stationary-unseen: 8 each, push object A past object B, whose pixel must stay put.
- lift-over: 8, objects A and B side by side form a wall between the end-effector and A's far side; A must
  come towards the end-effector, so the arm goes over (or around) the wall, and B must stay put.

`practice_task(env, seed, kind)` draws one more push from any seed, on the env's own object set, for a planner
to collect training data on (`vmpc collect` with `collect.planner`): of the push-* kind (`push`, the default)
or the push-*-far kind (`push-far`); its layouts come from seeds far from every suite's and from the random
data's.
"""

from __future__ import annotations

import numpy as np

from vmpc.errors import VmpcError
from vmpc.interfaces import Task
from vmpc_envs.layout import sample_layout, stream
from vmpc_envs.objects import CATALOGUE, OBJECT_SETS

GOAL_PX = (10.0, 25.0)  # allowed designated-to-goal distance at 64x64 (scaled with image_size)
FAR_GOAL_PX = (20.0, 35.0)  # the same for the far suites (the paper's scale)
GOAL_M = (0.06, 0.2)  # goal distance from the object drawn from this range (m) ...
FAR_GOAL_M = (0.2, 0.32)  # ... and for the far suites
SEEDS_PER_TASK = 4000  # layout candidates tried per task; the pure filters make this cheap
NEAR_M = 0.15  # push suites: largest end-effector start distance from the object's centre
BEHIND_DEG = 60.0  # push suites: largest angle between the push direction and the arm-to-object line
SUITES = {  # suite -> (first seed, object set, number of tasks, generator name)
    "push-seen": (600_000, "seen", 20, "push_near"),
    "push-unseen": (700_000, "unseen", 20, "push_near"),
    "push-seen-anywhere": (100_000, "seen", 20, "push"),
    "push-unseen-anywhere": (200_000, "unseen", 20, "push"),
    "push-seen-far": (800_000, "seen", 20, "push_far"),
    "push-unseen-far": (900_000, "unseen", 20, "push_far"),
    "stationary-seen": (300_000, "seen", 8, "stationary"),
    "stationary-unseen": (400_000, "unseen", 8, "stationary"),
    "lift-over": (500_000, "seen", 8, "lift_over"),
}


def build_suite(env, suite: str) -> list[Task]:
    if suite not in SUITES:
        raise VmpcError(f"unknown task suite '{suite}'; valid suites: {', '.join(SUITES)}")
    first_seed, object_set, count, kind = SUITES[suite]
    pool = [spec.name for spec in OBJECT_SETS[object_set]]
    generator, per_task, goal_px = GENERATORS[kind]
    tasks = []
    for index in range(count):
        names = [pool[(index + k) % len(pool)] for k in range(per_task)]
        seeds = range(first_seed + index * SEEDS_PER_TASK, first_seed + (index + 1) * SEEDS_PER_TASK)
        task = _first_realised(env, f"{suite}/{index:02d}", seeds, names, generator, goal_px)
        if task is None:
            raise RuntimeError(f"{suite}: no layout found for task {index} in {SEEDS_PER_TASK} seeds")
        tasks.append(task)
    return tasks


def _first_realised(env, name, seeds, objects, generator, goal_px=GOAL_PX) -> Task | None:
    """The task of the first of `seeds` whose layout the generator accepts (None if none does)."""
    for seed in seeds:
        task = _realise(env, name, int(seed), objects, generator, goal_px)
        if task is not None:
            return task
    return None


PRACTICE_STREAM = 0x9AC7  # the practice tasks' layout-seed stream
# practice kind -> (the arrangement of GENERATORS it draws, its own layout-seed stream)
PRACTICE_KINDS = {"push": ("push_near", PRACTICE_STREAM), "push-far": ("push_far", PRACTICE_STREAM + 1)}
PRACTICE_SEEDS = (2_000_000_000, 2**32 - 1)  # layout seeds of practice tasks: clear of suites and random data

# Where each use of sawyer-push's scene seeds lives, [first, last): the one table the other docstrings point
# at. The suites' span follows from SUITES; random data and the probes start where the core's defaults say
# (`collect.base_seed`, vmpc.evaluation.probes.HELD_OUT_SEED), which tests/unit/test_env_config.py holds to it.
SEED_RANGES = {
    "benchmark suites": (min(first for first, *_ in SUITES.values()),
                         max(first + count * SEEDS_PER_TASK for first, _, count, _ in SUITES.values())),
    "random training data (collect.base_seed)": (1_000_000, 9_000_000),
    "predictor probes (vmpc probe)": (9_000_000, 10_000_000),
    "practice tasks (collect.planner)": PRACTICE_SEEDS,
}


def practice_task(env, seed: int, kind: str = "push") -> Task:
    """A task drawn deterministically from `seed`, one object of the env's object set: `push`, the arm behind
    it and a goal 10-25 px away (the push-* suites' arrangement); `push-far`, the arm anywhere and a goal 20-35
    px away (the push-*-far suites'). The object cycles through the set; the layout seeds are the seed's own."""
    if kind not in PRACTICE_KINDS:
        raise VmpcError(f"unknown practice kind '{kind}'; valid kinds: {', '.join(PRACTICE_KINDS)}")
    arrangement, stream_id = PRACTICE_KINDS[kind]
    generator, _, goal_px = GENERATORS[arrangement]
    pool = [spec.name for spec in OBJECT_SETS[env.config.object_set]]
    names = [pool[int(seed) % len(pool)]]
    candidates = np.random.default_rng([stream_id, int(seed)]).integers(*PRACTICE_SEEDS, SEEDS_PER_TASK)
    name = "practice" if kind == "push" else f"practice-{kind}"
    task = _first_realised(env, f"{name}/{seed}", candidates, names, generator, goal_px)
    if task is not None:
        return task
    raise RuntimeError(f"practice task {seed} ({kind}): no layout found for {names[0]} in {SEEDS_PER_TASK} seeds")


def _realise(env, name, seed, objects, generator, goal_px_range=GOAL_PX) -> Task | None:
    """Try one seed: the generator's pure plan, then the simulator's true positions, projected."""
    layout = sample_layout(seed, objects, env.workspace_xy)
    plan = generator(env, layout, objects, stream(seed, "goal"))
    if plan is None:  # plan: goal world xy per designated object (None: stays put)
        return None
    obs = env.reset(seed=seed, task=Task(name, seed, np.zeros((0, 2)), np.zeros((0, 2)), list(objects)))
    masks = env.object_mask()
    designated, goals = [], []
    for obj, goal_xy in plan.items():
        top = obs.objects[obj] + (0.0, 0.0, CATALOGUE[obj].half_height_m)
        start_px = np.rint(env.project(top)).astype(int)
        if not (_inside(env, start_px) and masks[obj][tuple(start_px)]):
            return None  # occluded by the arm, or off the picture
        goal_px = start_px if goal_xy is None else np.rint(env.project((*goal_xy, top[2]))).astype(int)
        if goal_xy is not None and not (_inside(env, goal_px) and _goal_distance_ok(env, start_px, goal_px,
                                                                                     goal_px_range)):
            return None
        designated.append(start_px)
        goals.append(goal_px)
    return Task(name, seed, np.array(designated), np.array(goals), list(plan))


def _push(env, layout, objects, rng):
    return _push_goal(env, layout, objects, rng, (0.0, 2 * np.pi))


def _push_far(env, layout, objects, rng):
    return _push_goal(env, layout, objects, rng, (0.0, 2 * np.pi), goal_m=FAR_GOAL_M, goal_px=FAR_GOAL_PX)


def _push_near(env, layout, objects, rng):
    """A push whose arm starts behind the object: within NEAR_M of it, the goal within BEHIND_DEG of straight on."""
    offset = layout.xy[objects[0]] - layout.ee_xy
    if np.linalg.norm(offset) > NEAR_M:
        return None
    ahead, spread = np.arctan2(offset[1], offset[0]), np.deg2rad(BEHIND_DEG)
    return _push_goal(env, layout, objects, rng, (ahead - spread, ahead + spread))


def _push_goal(env, layout, objects, rng, angles, goal_m=GOAL_M, goal_px=GOAL_PX):
    """A goal `goal_m` (m) from the object in a direction drawn from `angles` (radians), reachable, `goal_px`
    away in the picture."""
    (obj,) = objects
    for _ in range(20):
        angle = rng.uniform(*angles)
        goal = layout.xy[obj] + rng.uniform(*goal_m) * np.array([np.cos(angle), np.sin(angle)])
        if _reachable(env, obj, layout.xy[obj], goal) and _px_distance_ok(env, layout, obj, goal, goal_px):
            return {obj: goal}
    return None


def _stationary(env, layout, objects, rng):
    mover, obstacle = objects
    offset = layout.xy[obstacle] - layout.xy[mover]
    reach = _radius(mover) + _radius(obstacle)
    if not reach + 0.015 <= np.linalg.norm(offset) <= reach + 0.06:
        return None
    along = offset / np.linalg.norm(offset)
    side = np.array([-along[1], along[0]]) * rng.choice([-1.0, 1.0])
    # Right beside the obstacle: the straight push brushes it, a good plan steers around it.
    goal = layout.xy[obstacle] + along * rng.uniform(0.0, 0.03) + side * (reach + 0.005)
    if _reachable(env, mover, layout.xy[mover], goal) and _px_distance_ok(env, layout, mover, goal):
        return {mover: goal, obstacle: None}
    return None


def _lift_over(env, layout, objects, rng):
    mover, wall = objects
    offset = layout.xy[wall] - layout.xy[mover]
    gap = np.linalg.norm(offset) - _radius(mover) - _radius(wall)
    if gap > 0.025:
        return None
    along = offset / np.linalg.norm(offset)
    normal = np.array([-along[1], along[0]])
    middle = (layout.xy[mover] + layout.xy[wall]) / 2
    ee_side = np.dot(layout.ee_xy - middle, normal)
    ee_along = np.dot(layout.ee_xy - middle, along)
    if abs(ee_side) < 0.08 or abs(ee_along) > 0.05:  # the end-effector must face the wall, not its ends
        return None
    goal = layout.xy[mover] + np.sign(ee_side) * normal * rng.uniform(0.06, 0.12)
    if _reachable(env, mover, layout.xy[mover], goal) and _px_distance_ok(env, layout, mover, goal):
        return {mover: goal, wall: None}
    return None


# arrangement -> (generator, objects per task, allowed designated-to-goal px at 64x64)
GENERATORS = {"push": (_push, 1, GOAL_PX), "push_near": (_push_near, 1, GOAL_PX),
              "push_far": (_push_far, 1, FAR_GOAL_PX), "stationary": (_stationary, 2, GOAL_PX),
              "lift_over": (_lift_over, 2, GOAL_PX)}


def _radius(name) -> float:
    return CATALOGUE[name].footprint_radius_m


def _reachable(env, obj, start_xy, goal_xy) -> bool:
    """The goal keeps the object on the workspace, and the pushing point behind the start is reachable."""
    (x0, x1), (y0, y1) = env.workspace_xy
    radius = _radius(obj)
    direction = (goal_xy - start_xy) / max(1e-9, np.linalg.norm(goal_xy - start_xy))
    behind = start_xy - direction * (radius + 0.03)
    return bool(x0 + radius <= goal_xy[0] <= x1 - radius and y0 + radius <= goal_xy[1] <= y1 - radius
                and x0 <= behind[0] <= x1 and y0 <= behind[1] <= y1)


def _px_distance_ok(env, layout, obj, goal_xy, goal_px_range=GOAL_PX) -> bool:
    z = env.sim_env.table_top_z + 2 * CATALOGUE[obj].half_height_m  # the object's top face
    start_px, goal_px = env.project([(*layout.xy[obj], z), (*goal_xy, z)])
    return _goal_distance_ok(env, start_px, goal_px, goal_px_range)


def _goal_distance_ok(env, start_px, goal_px, goal_px_range=GOAL_PX) -> bool:
    scale = env.image_size / 64
    low, high = goal_px_range
    return low * scale <= float(np.linalg.norm(np.subtract(goal_px, start_px))) <= high * scale


def _inside(env, px) -> bool:
    return bool(np.all((0 <= px) & (px < env.image_size)))
