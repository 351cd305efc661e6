"""Probes of a trained predictor on scripted, held-out simulator episodes.

* `follow`: the arm pushes straight through an object; does the predicted distribution of a designated pixel
  on that object move with it? Per episode: the expected position of the last predicted map against the
  object's true (projected) position, and the start pixel's distance to that same position.
* `occlusion`: the lifted arm passes over a resting object; the predicted probability that the object's
  designated pixel is still at its original position, step by step (paper Sec. 5: the skip connection of SNA
  lets it come back after the occlusion, DNA's does not).
* `stays-put`: the arm moves away from an object and never touches it; how far does the expected position of
  the object's designated pixel drift from where the object stays? Once open loop (one prediction from the
  start) and once closed loop (replanning's carry-over: each step predicts from the latest real frames, with
  P_0 the map the previous step predicted for the frame just reached).

Each checkpoint is probed in the env its training data was collected with (its `training.env` metadata; only
the scene fields change, e.g. to a single object). Designated pixels are the projection of an object's top
centre, as in the benchmark tasks, and a seed whose designated pixel does not show the object at the start is
skipped. Episodes come from seeds clear of the training data and of the benchmark tasks (the built-in env's
table of seed ranges: vmpc_envs.tasks.SEED_RANGES), so they are held out.
Run: `vmpc probe follow checkpoints/sna-push64.pt` (see docs/mpc.md).
"""

from __future__ import annotations

import contextlib

import numpy as np

from vmpc import registry
from vmpc.errors import CheckpointError, ConfigError, PluginError, VmpcError, shown
from vmpc.interfaces import ScriptedEpisode, offers
from vmpc.planning.pixel_maps import expected_positions, one_hot_pixels
from vmpc.planning.tracking import TRACKERS

HELD_OUT_SEED = 9_000_000  # follow: seeds 9,000,000 + i; occlusion: 9,500,000 + i; stays-put: 9,700,000 + i
STAYS_PUT_SEED = HELD_OUT_SEED + 700_000


def scripted_episodes(env, script: str, steps: int, context_frames: int):
    """seed -> the env's scripted episode `script` (a ScriptedEpisode, None where the layout has no room)."""
    if not offers(env, "probe_episode"):
        raise VmpcError(f"env '{getattr(env, 'name', '') or type(env).__name__}' has no scripted probe "
                        f"episodes (probe_episode)")
    return lambda seed: env.probe_episode(script, seed, steps, context_frames)


def held_out_episodes(make, seed: int, episodes: int, accept, probe: str, skipped: list | None = None):
    """Yield `episodes` scripted episodes make(seed), make(seed + 1), ... that `accept`; seeds `make` has no
    layout for (None) or `accept` refuses are appended to `skipped` and passed over."""
    found = tried = 0
    while found < episodes:
        if tried >= 50 * episodes:
            raise VmpcError(f"{probe} probe: only {found} of {episodes} usable layouts in seeds {seed}-"
                            f"{seed + tried - 1}")
        episode = make(seed + tried)
        tried += 1
        if episode is None or not accept(episode):
            if skipped is not None:
                skipped.append(seed + tried - 1)
            continue
        found += 1
        yield episode


def designated_pixel(episode: ScriptedEpisode, context_frames: int) -> np.ndarray:
    """(2,) the designated pixel: the object's top centre in the last context frame, rounded to a pixel."""
    return np.rint(episode.pixels[context_frames - 1])


def shows_object(episode: ScriptedEpisode, context_frames: int) -> bool:
    """The designated pixel shows the object in every context frame (not the arm, not the table)."""
    return bool(episode.visible[:context_frames].all())


def predict(predictor, frames, states, actions, p0) -> np.ndarray:
    """One predictor call: real context frames (C0, H, W, 3) uint8 with their states (C0, S), actions
    (C0-1+T, A) and the designated pixel's map p0 (H, W) at the last context frame -> predicted maps (T, H, W)."""
    import torch

    images = torch.from_numpy(np.ascontiguousarray(frames)).permute(0, 3, 1, 2).float()[None] / 255.0
    p0 = torch.as_tensor(np.asarray(p0), dtype=torch.float32)[None, None]  # (1, 1, H, W)
    with torch.inference_mode():
        prediction = predictor(images, torch.from_numpy(np.asarray(states, np.float32))[None],
                               torch.from_numpy(np.asarray(actions, np.float32))[None], p0)
    return prediction.pixel_dists[0, :, 0].float().cpu().numpy()


def _one_hot(pixel, size_hw) -> np.ndarray:  # (2,) -> (H, W)
    return one_hot_pixels(np.asarray(pixel)[None], size_hw)[0]


def predict_maps(predictor, episode: ScriptedEpisode, context_frames: int) -> np.ndarray:
    """Open loop: the predictor's maps (T', H, W) of the designated pixel for frames C0 .. T, from the first
    C0 frames and the whole action sequence."""
    c0 = context_frames
    p0 = _one_hot(designated_pixel(episode, c0), episode.frames.shape[1:3])
    return predict(predictor, episode.frames[:c0], episode.states[:c0], episode.actions, p0)


def closed_loop_maps(predictor, episode: ScriptedEpisode, context_frames: int,
                     tracking: str | None = None) -> np.ndarray:
    """Closed loop, as replanning after every step sees it (vmpc/planning/loop.py): for each frame t = C0-1 .. T-1 the
    predictor gets the real frames t-C0+1 .. t with their states, the actions from t-C0+1 to the one executed
    at t, and P_0 = the map it predicted for frame t at the previous step (the one-hot designated pixel at
    the first); -> its maps (T', H, W) for frames C0 .. T. Later actions are left out: a prediction of frame
    t+1 does not depend on them. `tracking` (`appearance` or `colour`): each carried map is first corrected
    with the real frame t+1, as that `mpc.pixel_tracking` does (vmpc.planning.tracking); the maps returned are those
    corrected ones."""
    c0 = context_frames
    designated = designated_pixel(episode, c0)
    p0 = _one_hot(designated, episode.frames.shape[1:3])
    tracker = None
    if tracking is not None:
        import torch

        if tracking not in TRACKERS or tracking == "model":
            raise VmpcError(f"--tracking: {shown(tracking)} is not a camera tracker "
                            f"(one of {', '.join(t for t in TRACKERS if t != 'model')})")
        tracker = TRACKERS[tracking]()
        tracker.start(episode.frames[c0 - 1], designated[None])
    maps = []
    for t in range(c0 - 1, len(episode.actions)):
        window = slice(t - c0 + 1, t + 1)
        predicted = predict(predictor, episode.frames[window], episode.states[window], episode.actions[window],
                            p0)[0]
        if tracker is not None:
            corrected, _ = tracker.correct(episode.frames[t + 1], torch.from_numpy(predicted)[None],
                                           torch.from_numpy(p0)[None])
            predicted = corrected[0].numpy()
        p0 = predicted
        maps.append(p0)  # carried over to the next step
    return np.stack(maps)


def drift_px(maps: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """(T, H, W) maps, (T, 2) true pixels -> (T,) distance of each map's expected position from its pixel."""
    return np.linalg.norm(expected_positions(maps) - np.asarray(reference, np.float64), axis=-1)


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
    rows, skipped = [], []
    usable = held_out_episodes(scripted_episodes(env, "push", steps, c0), seed, episodes,
                               lambda e: shows_object(e, c0), "follow", skipped)
    for episode in usable:
        maps = predict_maps(predictor, episode, c0)
        start, true_final = episode.pixels[c0 - 1], episode.pixels[-1]
        fed = designated_pixel(episode, c0)  # where the one-hot P_0 sits: a map left in place ends there
        predicted_final = expected_positions(maps[-1])
        rows.append({"seed": episode.seed, "object": episode.obj,
                     "moved_px": float(np.linalg.norm(true_final - start)),
                     "start_error_px": float(np.linalg.norm(fed - true_final)),
                     "predicted_error_px": float(np.linalg.norm(predicted_final - true_final)),
                     "start": start.tolist(), "true_final": true_final.tolist(),
                     "predicted_final": predicted_final.tolist()})
        if progress:
            progress(rows[-1])
    used = [r for r in rows if r["moved_px"] >= min_motion_px]
    summary = {"episodes": rows, "skipped_seeds": skipped, "used": len(used), "min_motion_px": min_motion_px,
               "steps": steps, "margin_px": margin_px}
    if used:
        summary["mean_start_error_px"] = float(np.mean([r["start_error_px"] for r in used]))
        summary["mean_predicted_error_px"] = float(np.mean([r["predicted_error_px"] for r in used]))
        summary["closer_in"] = int(sum(r["predicted_error_px"] < r["start_error_px"] for r in used))
        summary["follows"] = summary["mean_predicted_error_px"] < summary["mean_start_error_px"] - margin_px
    return summary


STAYS_PUT_MODES = ("open_loop", "closed_loop", "closed_loop_tracked")


def drift_summary(rows: list, mode: str) -> dict:
    """Over episodes (each with rows[i][mode]["drift_px"] per step): the mean of the per-episode worst drift,
    the worst episode, and the mean drift per step."""
    worst = np.array([r[mode]["worst_px"] for r in rows])
    at = int(np.argmax(worst))
    return {"mean_worst_px": float(worst.mean()), "worst_px": float(worst[at]), "worst_seed": rows[at]["seed"],
            "mean_drift_px": np.mean([r[mode]["drift_px"] for r in rows], axis=0).tolist()}


def stays_put(predictor, env, episodes=8, steps=14, max_motion_mm=1.0, seed=STAYS_PUT_SEED,
              progress=None, tracking: str = "appearance") -> dict:
    """The arm moves away from an object it never touches (a seed where the object's true position moves
    `max_motion_mm` or more, or whose designated pixel does not show the object at the start, is skipped).
    Per episode and predicted step, the drift of the designated pixel's expected position from the pixel
    the object still sits on, open loop, closed loop, and closed loop with `tracking` correcting each carried
    map; summaries per mode (`drift_summary`)."""
    c0 = predictor.context_frames
    rows, skipped = [], []

    def untouched(episode):
        moved_mm = 1000 * np.linalg.norm(episode.positions - episode.positions[0], axis=-1).max()
        return moved_mm < max_motion_mm and shows_object(episode, c0)

    usable = held_out_episodes(scripted_episodes(env, "away", steps, c0), seed, episodes, untouched,
                               "stays-put", skipped)
    for episode in usable:
        designated = designated_pixel(episode, c0)
        # where the designated pixel is in each predicted frame: it moves with the object (by < 1 mm here)
        reference = designated + episode.pixels[c0:] - episode.pixels[c0 - 1]  # (T', 2)
        row = {"seed": episode.seed, "object": episode.obj, "designated": designated.tolist(),
               "object_moved_mm": float(1000 * np.linalg.norm(episode.positions - episode.positions[0],
                                                              axis=-1).max()),
               "hidden_steps": int((~episode.visible[c0:]).sum())}  # predicted frames the arm hides it in
        for mode, maps in (("open_loop", predict_maps(predictor, episode, c0)),
                           ("closed_loop", closed_loop_maps(predictor, episode, c0)),
                           ("closed_loop_tracked", closed_loop_maps(predictor, episode, c0, tracking))):
            drift = drift_px(maps, reference)
            row[mode] = {"drift_px": drift.tolist(), "worst_px": float(drift.max())}
        rows.append(row)
        if progress:
            progress(row)
    return {"episodes": rows, "skipped_seeds": skipped, "steps": steps, "predicted_steps": steps - c0 + 1,
            "max_motion_mm": max_motion_mm, "tracking": tracking,
            **{mode: drift_summary(rows, mode) for mode in STAYS_PUT_MODES}}


def occlusion(predictor, env, episodes=4, steps=14, radius=1, seed=HELD_OUT_SEED + 500_000) -> dict:
    """Per episode and step: the predicted probability within `radius` px of the original pixel, and
    whether the object was visible there in the true frame."""
    c0 = predictor.context_frames
    rows = []
    # skipped: no room for the pass, or the pixel is hidden in the context or never
    usable = held_out_episodes(scripted_episodes(env, "occlusion", steps, c0), seed, episodes,
                               lambda e: e.visible[:c0].all() and not e.visible.all(), "occlusion")
    for episode in usable:
        maps = predict_maps(predictor, episode, c0)
        original = episode.pixels[c0 - 1]
        rows.append({"seed": episode.seed, "object": episode.obj,
                     "probability": mass_near(maps, original, radius).tolist(),
                     "visible": episode.visible[c0:].tolist(),
                     "object_moved_px": float(np.linalg.norm(episode.pixels[-1] - original))})
    probability = np.array([r["probability"] for r in rows])
    return {"episodes": rows, "radius": radius, "steps": steps, "mean_probability": probability.mean(0).tolist()}


@contextlib.contextmanager
def _step_plot(path, ylabel: str, width_in: float = 6.0, **legend):
    """Axes for a per-predicted-step plot, saved to `path` when the block ends; `legend`: ax.legend options."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(width_in, 3.2), dpi=100)
    try:
        yield ax
        ax.set_xlabel("predicted step")
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
        ax.legend(**{"fontsize": 8, **legend})
        fig.tight_layout()
        fig.savefig(path)
    finally:
        plt.close(fig)


def occlusion_plot(results: dict, path) -> None:
    """Mean predicted probability at the original position per predicted step, one line per predictor;
    steps where the object was hidden at that pixel in some episode are shaded by how many."""
    first = next(iter(results.values()))
    with _step_plot(path, f"P(within {first['radius']} px of the start)") as ax:
        hidden = 1.0 - np.array([r["visible"] for r in first["episodes"]], dtype=float).mean(0)
        steps = np.arange(1, len(hidden) + 1)
        ax.bar(steps, hidden, width=1.0, color="0.85", label="object hidden (fraction of episodes)")
        for name, res in results.items():
            ax.plot(steps, res["mean_probability"], marker="o", ms=3, label=name)
        ax.set_ylim(0, 1)


def stays_put_plot(results: dict, path) -> None:
    """Mean drift of the designated pixel's expected position per predicted step, one colour per predictor:
    open loop solid, closed loop dashed, closed loop with camera tracking dotted."""
    # one line per predictor and mode: the legend goes beside the axes
    with _step_plot(path, "drift of the expected position (px)", width_in=9.0, fontsize=7, loc="upper left",
                    bbox_to_anchor=(1.01, 1.0)) as ax:
        for i, (name, res) in enumerate(results.items()):
            for mode, style in zip(STAYS_PUT_MODES, ("-", "--", ":"), strict=True):
                drift = res[mode]["mean_drift_px"]
                label = mode.replace("_", " ") + (f", {res.get('tracking')}" if mode == "closed_loop_tracked" else "")
                ax.plot(np.arange(1, len(drift) + 1), drift, style, color=f"C{i}", marker="o", ms=3,
                        label=f"{name} ({label})")
        ax.set_ylim(bottom=0)


def probe_env_config(predictor, object_set: str | None = None, single: bool = False,
                     path="checkpoint") -> tuple[str, dict]:
    """The env (type, params) a checkpoint is probed in: the one its training data was collected with
    (metadata `training.env`, whose `type` names the env), with only its scene changed by the env's own
    `probe_params` (where it has one): `object_set` draws the scenes from that set, `single` keeps one
    object per scene."""
    from vmpc.checkpoint import trained_env  # lazy: torch

    trained = trained_env(predictor)
    if not isinstance(trained, dict) or not trained.get("type"):
        raise CheckpointError(f"{path}: training.env: missing (the checkpoint does not say which env its data "
                              f"came from, so there is nothing to probe it in)")
    params = dict(trained)
    kind = params.pop("type")
    try:
        env_cls = registry.get_class("env", kind)
    except PluginError as exc:
        raise CheckpointError(f"{path}: training.env.type: {exc}") from None
    if object_set is not None or single:
        params = env_cls.probe_params(params, object_set=object_set, single=single)
    return kind, params


def make_env(kind: str, params: dict, path="checkpoint"):
    """Build the env `probe_env_config` chose for the checkpoint at `path`; errors name its metadata key."""
    try:
        return registry.create("env", kind, params)
    except ConfigError as exc:
        raise CheckpointError(f"{path}: training.env.{exc.key}: {exc.message}") from None
    except PluginError as exc:
        raise CheckpointError(f"{path}: training.env.type: {exc}") from None


def probe_env(predictor, path="checkpoint", object_set: str | None = None, single: bool = False):
    """The env to probe the checkpoint `predictor` (loaded from `path`) in; see probe_env_config."""
    return make_env(*probe_env_config(predictor, object_set, single, path), path)


PROBES = {"follow": follow, "occlusion": occlusion, "stays-put": stays_put}
PLOTS = {"occlusion": occlusion_plot, "stays-put": stays_put_plot}
