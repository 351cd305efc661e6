"""Probes of a trained predictor on scripted, held-out simulator episodes.

* `follow`: the arm pushes straight through an object; does the predicted distribution of a designated pixel
  on that object move with it? Per episode: the expected position of the last predicted map against the
  object's true (projected) position, and the start pixel's distance to that same position.
* `occlusion`: the lifted arm passes over a resting object; the predicted probability that the object's
  designated pixel is still at its original position, step by step (paper Sec. 5: the skip connection of SNA
  lets it come back after the occlusion, DNA's does not).

Episodes come from seeds clear of the training data (base_seed 1,000,000) and of the benchmark tasks
(100,000-516,000), so they are held out. Run: `vmpc probe follow checkpoints/sna-push64.pt` (see docs/mpc.md).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import NamedTuple

import numpy as np

from vmpc.errors import VmpcError
from vmpc.report import expected_pixels

HELD_OUT_SEED = 9_000_000  # follow: seeds 9,000,000 + i; occlusion: 9,500,000 + i


class ScriptedEpisode(NamedTuple):
    seed: int
    obj: str  # the designated object
    frames: np.ndarray  # (T+1, H, W, 3) uint8
    states: np.ndarray  # (T+1, S)
    actions: np.ndarray  # (T, A)
    pixels: np.ndarray  # (T+1, 2) the object's true projected position (row, col)
    visible: np.ndarray  # (T+1,) bool: the designated start pixel shows the object


def _record(env, obs, obj, start_pixel, episode):
    frames, states, pixels, visible = episode
    frames.append(np.asarray(obs.image, dtype=np.uint8))
    states.append(np.asarray(obs.state, dtype=np.float32))
    pixels.append(np.asarray(env.project(obs.objects[obj]), dtype=np.float64))
    row, col = start_pixel if start_pixel is not None else np.rint(pixels[-1]).astype(int)
    mask = env.object_mask()[obj]
    inside = 0 <= row < mask.shape[0] and 0 <= col < mask.shape[1]
    visible.append(bool(inside and mask[row, col]))


def _run_script(env, obs, obj, moves):
    """From observation `obs`, record the frames of `moves` (each obs -> (A,) action)."""
    episode = ([], [], [], [])
    _record(env, obs, obj, None, episode)
    start = np.rint(episode[2][0]).astype(int)
    actions = []
    for move in moves:
        action = np.asarray(move(obs), dtype=np.float32)
        obs = env.step(action)
        actions.append(action)
        _record(env, obs, obj, start, episode)
    frames, states, pixels, visible = (np.stack(x) for x in episode)
    return frames, states, np.stack(actions), pixels, visible


def _towards(target_xy, step_m, lift=0.0):
    def move(obs):
        delta = np.asarray(target_xy) - np.asarray(obs.state[:2])
        norm = float(np.linalg.norm(delta))
        if norm > step_m:
            delta = delta * (step_m / norm)
        return [delta[0], delta[1], lift]
    return move


def push_episode(env, seed, steps, context_frames, step_m=0.035, overshoot_m=0.08) -> ScriptedEpisode:
    """Context frames with zero actions, then the end-effector heads straight for the first object's centre
    and goes `overshoot_m` past it, so it pushes the object along the way."""
    obs = env.reset(seed=seed)
    obj = env.scene[0]
    start_xy, obj_xy = np.asarray(obs.state[:2]), np.asarray(obs.objects[obj][:2])
    direction = (obj_xy - start_xy) / max(float(np.linalg.norm(obj_xy - start_xy)), 1e-6)
    target = obj_xy + overshoot_m * direction
    moves = [lambda o: [0.0, 0.0, 0.0]] * (context_frames - 1)
    moves += [_towards(target, step_m)] * (steps - context_frames + 1)
    return ScriptedEpisode(seed, obj, *_run_script(env, obs, obj, moves))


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


def predict_maps(predictor, episode: ScriptedEpisode, context_frames: int):
    """The predictor's pixel maps (T', H, W) for the designated start pixel, frames C0 .. T."""
    import torch

    from vmpc.mpc import one_hot_pixels

    c0 = context_frames
    images = torch.from_numpy(episode.frames[:c0]).permute(0, 3, 1, 2).float()[None] / 255.0
    states = torch.from_numpy(episode.states[:c0])[None]
    actions = torch.from_numpy(episode.actions)[None]
    pixel = np.rint(episode.pixels[c0 - 1])[None]
    p0 = torch.from_numpy(one_hot_pixels(pixel, episode.frames.shape[1:3]))[None].float()
    with torch.inference_mode():
        prediction = predictor(images, states, actions, p0)
    return prediction.pixel_dists[0, :, 0].float().numpy()  # (T - C0 + 1, H, W)


def mass_near(maps: np.ndarray, pixel, radius: int = 1) -> np.ndarray:
    """(..., H, W) -> (...,): probability within `radius` px (Chebyshev) of `pixel`."""
    r, c = (int(v) for v in np.rint(pixel))
    return maps[..., max(r - radius, 0):r + radius + 1, max(c - radius, 0):c + radius + 1].sum((-2, -1))


def follow(predictor, env, episodes=8, steps=14, min_motion_px=2.0, margin_px=1.0, seed=HELD_OUT_SEED,
           progress=None) -> dict:
    """Scripted pushes; per episode the object's travel and the final-frame errors of the predicted
    expected position and of the start pixel (the one P_0 was put on). Episodes where the object moved
    < min_motion_px are listed but left out of the means (a pixel that stays put is trivially right there).
    `follows`: the mean predicted error is below the mean start error by more than `margin_px`."""
    c0 = predictor.context_frames
    rows = []
    for i in range(episodes):
        episode = push_episode(env, seed + i, steps, c0)
        maps = predict_maps(predictor, episode, c0)
        start, true_final = episode.pixels[c0 - 1], episode.pixels[-1]
        fed = np.rint(start)  # the pixel the one-hot P_0 sits on: a map left in place ends exactly there
        predicted_final = expected_pixels(maps[-1][None])[0]
        rows.append({"seed": episode.seed, "object": episode.obj,
                     "moved_px": float(np.linalg.norm(true_final - start)),
                     "start_error_px": float(np.linalg.norm(fed - true_final)),
                     "predicted_error_px": float(np.linalg.norm(predicted_final - true_final)),
                     "start": start.tolist(), "true_final": true_final.tolist(),
                     "predicted_final": predicted_final.tolist()})
        if progress:
            progress(rows[-1])
    used = [r for r in rows if r["moved_px"] >= min_motion_px]
    summary = {"episodes": rows, "used": len(used), "min_motion_px": min_motion_px, "steps": steps,
               "margin_px": margin_px}
    if used:
        summary["mean_start_error_px"] = float(np.mean([r["start_error_px"] for r in used]))
        summary["mean_predicted_error_px"] = float(np.mean([r["predicted_error_px"] for r in used]))
        summary["closer_in"] = int(sum(r["predicted_error_px"] < r["start_error_px"] for r in used))
        summary["follows"] = summary["mean_predicted_error_px"] < summary["mean_start_error_px"] - margin_px
    return summary



def occlusion(predictor, env, episodes=4, steps=14, radius=1, seed=HELD_OUT_SEED + 500_000) -> dict:
    """Per episode and step: the predicted probability within `radius` px of the original pixel, and
    whether the object was visible there in the true frame."""
    c0 = predictor.context_frames
    rows, tried = [], 0
    while len(rows) < episodes:
        if tried >= 50 * episodes:
            raise VmpcError(f"occlusion probe: no room for the arm's pass in {tried} layouts")
        episode = occlusion_episode(env, seed + tried, steps, c0)
        tried += 1
        if episode is None or not episode.visible[:c0].all() or episode.visible.all():
            continue  # no room for the pass, or the pixel is hidden in the context or never
        maps = predict_maps(predictor, episode, c0)
        original = episode.pixels[c0 - 1]
        rows.append({"seed": episode.seed, "object": episode.obj,
                     "probability": mass_near(maps, original, radius).tolist(),
                     "visible": episode.visible[c0:].tolist(),
                     "object_moved_px": float(np.linalg.norm(episode.pixels[-1] - original))})
    probability = np.array([r["probability"] for r in rows])
    return {"episodes": rows, "radius": radius, "steps": steps, "mean_probability": probability.mean(0).tolist()}


def occlusion_plot(results: dict, path) -> None:
    """Mean predicted probability at the original position per predicted step, one line per predictor;
    steps where the object was hidden at that pixel in some episode are shaded by how many."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 3.2), dpi=100)
    first = next(iter(results.values()))
    hidden = 1.0 - np.array([r["visible"] for r in first["episodes"]], dtype=float).mean(0)
    steps = np.arange(1, len(hidden) + 1)
    ax.bar(steps, hidden, width=1.0, color="0.85", label="object hidden (fraction of episodes)")
    for name, res in results.items():
        ax.plot(steps, res["mean_probability"], marker="o", ms=3, label=name)
    ax.set_xlabel("predicted step")
    ax.set_ylabel(f"P(within {first['radius']} px of the start)")
    ax.set_ylim(0, 1)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def _env(object_set: str, single: bool):
    from vmpc import registry

    params = {"object_set": object_set}
    if single:
        params["num_objects"] = [1, 1]
    return registry.create("env", "sawyer-push", params)


def main_probe(args) -> int:
    import torch

    from vmpc import checkpoint

    torch.set_num_threads(args.threads)
    names = [Path(path).name for path in args.checkpoints]
    predictors = {}
    for path, name in zip(args.checkpoints, names, strict=True):  # a missing or damaged file: CheckpointError
        # results are keyed by file name, or by the path where two files share one
        predictors[name if names.count(name) == 1 else str(path)] = checkpoint.load(path)
    out = Path(args.out) if args.out else None
    env = _env(args.object_set, single=args.probe == "occlusion")
    results = {}
    try:
        for name, predictor in predictors.items():
            if args.probe == "follow":
                res = follow(predictor, env, episodes=args.episodes, steps=args.steps)
                verdict = "follows" if res.get("follows") else "does NOT follow"
                print(f"{name}: predicted {res.get('mean_predicted_error_px', float('nan')):.2f} px vs start "
                      f"{res.get('mean_start_error_px', float('nan')):.2f} px from the object's final position "
                      f"({res.get('closer_in', 0)}/{res['used']} episodes closer): {verdict}")
            else:
                res = occlusion(predictor, env, episodes=args.episodes, steps=args.steps)
                print(f"{name}: P(at start) per step " + " ".join(f"{p:.2f}" for p in res["mean_probability"]))
            results[name] = res
    finally:
        env.close()
    if out:
        out.mkdir(parents=True, exist_ok=True)
        (out / f"{args.probe}.json").write_text(json.dumps(results, indent=1) + "\n")
        if args.probe == "occlusion":
            occlusion_plot(results, out / "occlusion.png")
        print(f"wrote {out}/{args.probe}.json", file=sys.stderr)
    return 0
