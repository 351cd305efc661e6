"""The scripted episodes `vmpc probe` asks `sawyer-push` for (Env.probe_episode): straight pushes through an
object (follow), moves away from it (stays-put) and lifted passes over it (occlusion). Each starts with the
predictor's context frames under zero actions; the scene's first object is the designated one.
"""

from __future__ import annotations

import numpy as np

from vmpc.interfaces import ScriptedEpisode


def _run_script(env, obs, obj, moves):
    """From observation `obs`, record the frames of `moves` (each obs -> (A,) action)."""
    frames, states, labels, positions, actions = [], [], [], [], []
    while True:
        frames.append(np.asarray(obs.image, dtype=np.uint8))
        states.append(np.asarray(obs.state, dtype=np.float32))
        labels.append(np.asarray(env.object_pixels()[obj], dtype=np.float64))  # (row, col, visible)
        positions.append(np.asarray(obs.objects[obj], dtype=np.float64))
        if len(actions) == len(moves):
            break
        actions.append(np.asarray(moves[len(actions)](obs), dtype=np.float32))
        obs = env.step(actions[-1])
    labels = np.stack(labels)
    return (np.stack(frames), np.stack(states), np.stack(actions), labels[:, :2], labels[:, 2] > 0.5,
            np.stack(positions))


def _towards(target_xy, step_m, lift=0.0):
    def move(obs):
        delta = np.asarray(target_xy) - np.asarray(obs.state[:2])
        norm = float(np.linalg.norm(delta))
        if norm > step_m:
            delta = delta * (step_m / norm)
        return [delta[0], delta[1], lift]
    return move


def _hold(obs):
    return [0.0, 0.0, 0.0]


def _line_episode(env, seed, steps, context_frames, step_m, target_of) -> ScriptedEpisode:
    """Context frames with zero actions, then the end-effector heads straight for target_of(start_xy,
    object_xy, unit vector from the first to the second), the first object of the scene designated."""
    obs = env.reset(seed=seed)
    obj = env.scene[0]
    start_xy, obj_xy = np.asarray(obs.state[:2]), np.asarray(obs.objects[obj][:2])
    towards = (obj_xy - start_xy) / max(float(np.linalg.norm(obj_xy - start_xy)), 1e-6)
    target = target_of(start_xy, obj_xy, towards)
    moves = [_hold] * (context_frames - 1) + [_towards(target, step_m)] * (steps - context_frames + 1)
    return ScriptedEpisode(seed, obj, *_run_script(env, obs, obj, moves))


def push_episode(env, seed, steps, context_frames, step_m=0.035, overshoot_m=0.08) -> ScriptedEpisode:
    """Straight for the first object's centre and `overshoot_m` past it, pushing the object along the way."""
    return _line_episode(env, seed, steps, context_frames, step_m,
                         lambda start, obj, towards: obj + overshoot_m * towards)


def away_episode(env, seed, steps, context_frames, step_m=0.035, travel_m=1.0) -> ScriptedEpisode:
    """Straight away from the first object, towards a point `travel_m` off (the env keeps the arm in its
    workspace)."""
    return _line_episode(env, seed, steps, context_frames, step_m,
                         lambda start, obj, towards: start - travel_m * towards)


def occlusion_offset_m(env, obj_xyz) -> float:
    """How far towards the camera (+x) the lifted end-effector must be for its image to cover the object's:
    the camera looks down at an angle, so a point above the object appears behind it."""
    lifted_z = env.ee_height(lifted=True)
    offsets = np.arange(0.0, 0.2, 0.0025)
    rows = env.project(np.stack([[obj_xyz[0] + dx, obj_xyz[1], lifted_z] for dx in offsets]))[:, 0]
    return float(offsets[np.argmin(np.abs(rows - env.project(obj_xyz)[0]))])


def occlusion_episode(env, seed, steps, context_frames, step_m=0.035, margin_m=0.12):
    """The arm is lifted and moved (unrecorded) to `margin_m` on one side of the object, on the line where the
    lifted end-effector's image covers the object's; after the context frames it passes over the object,
    still lifted, to `margin_m` on the other side and stays there. None if the layout leaves no room."""
    obs = env.reset(seed=seed)
    obj = env.scene[0]
    (x0, x1), (y0, y1) = env.workspace_xy
    line_x = obs.objects[obj][0] + occlusion_offset_m(env, obs.objects[obj])
    obj_y = obs.objects[obj][1]
    if not (x0 <= line_x <= x1 and y0 <= obj_y - margin_m and obj_y + margin_m <= y1):
        return None
    # From +y (the right of the picture) to -y: coming the other way, the forearm covers the object from the
    # start.
    begin, end = np.array([line_x, obj_y + margin_m]), np.array([line_x, obj_y - margin_m])
    for _ in range(8):  # lifted moves that settle the arm at `begin` (not recorded)
        obs = env.step(_towards(begin, env.max_step_m, lift=1.0)(obs))
    hold = lambda o: [0.0, 0.0, 1.0]  # noqa: E731  (stay lifted)
    moves = [hold] * (context_frames - 1) + [_towards(end, step_m, lift=1.0)] * (steps - context_frames + 1)
    return ScriptedEpisode(seed, obj, *_run_script(env, obs, obj, moves))


SCRIPTS = {"push": push_episode, "away": away_episode, "occlusion": occlusion_episode}


def probe_params(params: dict, object_set: str | None = None, single: bool = False) -> dict:
    """sawyer-push params with only the scene changed: `object_set` draws scenes from that set instead of
    recorded fixed objects; `single` keeps one object per scene."""
    params = dict(params)
    if object_set is not None:
        params["object_set"] = object_set
        if params.get("objects") is not None:
            params["objects"] = None
    if single:
        if params.get("objects"):
            params["objects"] = params["objects"][:1]
        params["num_objects"] = [1, 1]
    return params
