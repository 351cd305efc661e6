"""Pictures and an HTML page for a `vmpc run` folder (the drawing itself is vmpc.reporting.drawing's)."""

from __future__ import annotations

import html
import json
import zipfile
from pathlib import Path

import numpy as np

from vmpc.errors import VmpcError
from vmpc.reporting.drawing import (
    caption,
    color,
    draw_markers,
    grid,
    overlay_pixel_dists,
    upscale,
    write_gif,
    write_png,
)

# --- training windows ---------------------------------------------------------------------------------

def designated_pixel(image) -> tuple[int, int]:
    """(row, col) of the most salient pixel of one frame (3, H, W): the largest colour distance from the
    frame's median colour after a 5x5 blur, which lands on the object or the arm rather than on the table."""
    import torch.nn.functional as F

    blurred = F.avg_pool2d(image[None].float(), 5, stride=1, padding=2, count_include_pad=False)[0]
    median = blurred.flatten(1).median(dim=1).values[:, None, None]  # (3, 1, 1)
    contrast = (blurred - median).abs().sum(0)  # (H, W)
    index = int(contrast.argmax())
    return index // image.shape[-1], index % image.shape[-1]


def prediction_frames(model, window: dict, device, panel_px: int = 192) -> list[np.ndarray]:
    """Frames of a GIF for one training window, labelled panels: truth | prediction | the designated pixel's
    map (see episode_panels). Context frames show the truth."""
    import torch

    from vmpc.data.windows import to_model_batch

    batch = to_model_batch({k: v[:1] for k, v in window.items()}, device)
    images, c0 = batch["image"], model.context_frames
    _, length, _, height, width = images.shape
    row, col = designated_pixel(images[0, c0 - 1])
    start = torch.zeros(1, 1, height, width, device=device)  # (B, P, H, W) one-hot at the last context frame
    start[0, 0, row, col] = 1.0
    was_training = model.training
    model.eval()
    with torch.no_grad():
        pred = model(images[:, :c0], batch["state"][:, :c0], batch["actions"][:, :-1], start)
    model.train(was_training)
    predicted = torch.cat([images[:, :c0], pred.images.float().clamp(0, 1)], dim=1)[0]  # (L, 3, H, W)
    dists = torch.cat([start[:, None].expand(1, c0, 1, height, width), pred.pixel_dists.float()], dim=1)
    truth = (images[0].permute(0, 2, 3, 1).cpu().numpy() * 255).round().astype(np.uint8)  # (L, H, W, 3)
    guess = (predicted.permute(0, 2, 3, 1).cpu().numpy() * 255).round().astype(np.uint8)
    maps = dists[0].cpu().numpy()  # (L, 1, H, W)
    return episode_panels(truth, guess, maps, c0, max(1, panel_px // height))[:length]


def episode_panels(truth, predicted, maps, context: int, scale: int) -> list[np.ndarray]:
    """GIF frames of labelled panels: the true frame, the predicted one, and the designated pixel's predicted
    map on the grey prediction (overlay_pixel_dists: its own colour, scaled to its maximum, a ring at
    its expected position), for frames (L, H, W, 3) uint8 and maps (L, P, H, W)."""
    frames = []
    for t in range(len(truth)):
        step = f"t={t}" + (" (context)" if t < context else "")
        panels = [caption(upscale(truth[t], scale), f"truth {step}"),
                  caption(upscale(predicted[t], scale), "prediction"),
                  caption(overlay_pixel_dists(predicted[t], maps[t], scale), "designated pixel map")]
        frames.append(grid([panels]))
    return frames


# --- a run folder -------------------------------------------------------------------------------------


def load_run(run_dir) -> dict:
    """episode.npz arrays plus metrics.json and timing.json of a run folder."""
    run_dir = Path(run_dir)
    path = run_dir / "episode.npz"
    try:
        with np.load(path) as data:
            run = {k: data[k] for k in data.files}
        path = run_dir / "metrics.json"
        run["metrics"] = json.loads(path.read_text())
        path = run_dir / "timing.json"
        run["timing"] = json.loads(path.read_text()) if path.exists() else None
    except FileNotFoundError:
        raise VmpcError(f"{path}: missing (is {run_dir} a folder written by `vmpc run`?)") from None
    except (OSError, ValueError, zipfile.BadZipFile) as exc:
        raise VmpcError(f"{path}: unreadable ({type(exc).__name__}: {exc})") from None
    return run


def episode_frames(run: dict, scale: int = 4) -> list[np.ndarray]:
    """Every real frame, upscaled, with goals, starts and the true current positions, captioned."""
    first = int(run["first_step"])
    out = []
    for i, frame in enumerate(run["frames"]):
        label = "context" if i < first else f"step {i - first}/{len(run['frames']) - 1 - first}"
        image = draw_markers(upscale(frame, scale), scale, goals=run["goals"], starts=run["designated"],
                             current=run["true_pixels"][i])
        out.append(caption(image, label))
    return out


def plan_strip(run: dict, k: int, scale: int = 2) -> np.ndarray:
    """Plan k: top row the real frame it started from then its predicted frames; second row the pixel maps
    (P_0 on the real frame, then the predicted maps on the predicted frames); where the exploitation gap was
    measured, a third row: what the simulator shows for the same actions, a dot where the designated pixels
    truly are."""
    step = int(run["first_step"]) + int(run["plan_steps"][k])  # the real frame the plan started from
    frame = run["frames"][step]
    images, dists = run["plan_images"][k], run["plan_pixel_dists"][k].astype(np.float32)  # (T,H,W,3), (T,P,H,W)
    goals = run["goals"]
    top = [caption(draw_markers(upscale(frame, scale), scale, goals=goals), "now")]
    bottom = [caption(draw_markers(overlay_pixel_dists(frame, run["plan_p0"][k], scale), scale, goals=goals),
                      "P_0")]
    for t in range(len(images)):
        top.append(caption(draw_markers(upscale(images[t], scale), scale, goals=goals), f"t+{t + 1}"))
        bottom.append(caption(draw_markers(overlay_pixel_dists(images[t], dists[t], scale), scale, goals=goals),
                              f"t+{t + 1}"))
    if "plan_true_images" not in run:
        return grid([top, bottom])
    sim = [caption(draw_markers(upscale(frame, scale), scale, goals=goals, current=run["true_pixels"][step]),
                   "simulator")]
    for t, (image, pixels) in enumerate(zip(run["plan_true_images"][k], run["plan_true_pixels"][k], strict=True)):
        sim.append(caption(draw_markers(upscale(image, scale), scale, goals=goals, current=pixels), f"t+{t + 1}"))
    return grid([top, bottom, sim])


def distance_plot(run: dict, path) -> None:
    """True distance of each designated pixel to its goal over the executed steps."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker

    first = int(run["first_step"])
    distances = np.linalg.norm(run["true_pixels"][first:] - run["goals"][None], axis=-1)  # (steps+1, P)
    from vmpc.interfaces import stationary_pixels

    stationary = stationary_pixels(run["designated"], run["goals"])
    fig, ax = plt.subplots(figsize=(5, 3), dpi=100)
    for p in range(distances.shape[1]):
        label = f"pixel {p} ({'stationary' if stationary[p] else 'moved'})"
        ax.plot(distances[:, p], marker="o", ms=3, color=np.asarray(color(p)) / 255, label=label)
    ax.set_xlabel("executed step")
    ax.set_ylabel("distance to goal (px)")
    ax.xaxis.set_major_locator(matplotlib.ticker.MaxNLocator(integer=True))
    ax.set_ylim(0, 1.15 * float(distances.max(initial=0.0)) + 1.0)  # a flat line stays off the border
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def exploitation_plot(gap: dict, path) -> None:
    """Per replanning: how far the chosen plan's predicted pixels were from where the simulator puts them
    (left), and its predicted cost beside the true one (right)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    plans = gap["per_plan"]
    steps = [p["step"] for p in plans]
    fig, (left, right) = plt.subplots(1, 2, figsize=(9, 3), dpi=100)
    left.plot(steps, [p["final_pixel_gap_px"] for p in plans], marker="o", ms=3, label="last predicted step")
    left.plot(steps, [p["executed_pixel_gap_px"] for p in plans], marker="s", ms=3, label="executed step")
    left.set_ylabel("|predicted - true| pixel (px)")
    left.set_ylim(bottom=0)
    right.plot(steps, [p["predicted_cost"] for p in plans], marker="o", ms=3, label="predicted")
    right.plot(steps, [p["true_cost"] for p in plans], marker="s", ms=3, label="true (simulator)")
    right.set_ylabel("cost of the chosen plan")
    for ax in (left, right):
        ax.set_xlabel("step the plan started at")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def _table(header: list[str], rows: list[list]) -> str:
    def cell(v):
        return f"{v:.2f}" if isinstance(v, float) else html.escape(str(v))

    head = "".join(f"<th>{html.escape(h)}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{cell(v)}</td>" for v in row) + "</tr>" for row in rows)
    return f"<table><tr>{head}</tr>{body}</table>"


def _fmt_pixel(pixel) -> str:
    return "(" + ", ".join(f"{v:.1f}" for v in pixel) + ")"


def _num(value: float, digits: int = 2) -> str:
    """A rounded number without a negative zero (-0.001 reads 0.00)."""
    return f"{round(float(value), digits) + 0.0:.{digits}f}"


def fmt_action(action) -> str:
    """One env action as the Env interface defines it: dx, dy in metres (shown in cm) and integer lift steps."""
    action = [float(v) for v in action]
    if len(action) != 3:
        return "(" + ", ".join(f"{v:.4g}" for v in action) + ")"
    return f"dx {_num(100 * action[0], 1)} cm, dy {_num(100 * action[1], 1)} cm, lift {int(round(action[2]))}"


def verdict(metrics: dict) -> str:
    """One sentence on what happened to the designated pixels, from metrics.json."""
    pixels = metrics.get("pixels") or []
    moved = [p for p in pixels if not p["stationary"]]
    still = [p for p in pixels if p["stationary"]]
    parts = []
    if moved:
        start = sum(p["initial_distance_px"] for p in moved) / len(moved)
        end = sum(p["final_distance_px"] for p in moved) / len(moved)
        gain = start - end
        what, its = ("the object", "its goal") if len(moved) == 1 else (f"the {len(moved)} pushed objects",
                                                                          "their goals (mean)")
        if abs(gain) < 0.05:
            parts.append(f"nothing moved towards the goal: {what} stayed {_num(start, 1)} px from {its}")
        elif gain > 0:
            share = 100 * gain / start if start > 0 else 100.0
            parts.append(f"{what} got {_num(gain, 1)} px closer to {its}, {_num(start, 1)} → {_num(end, 1)} px "
                         f"({share:.0f} % of the way)")
        else:
            parts.append(f"{what} ended {_num(-gain, 1)} px farther from {its}, {_num(start, 1)} → "
                         f"{_num(end, 1)} px")
    if still:
        drift = max(p["final_distance_px"] for p in still)
        parts.append(f"the object{'s' if len(still) > 1 else ''} to keep still moved at most {_num(drift, 1)} px")
    text = "; ".join(parts) or "no designated pixels"
    return text[0].upper() + text[1:] + "."


def run_recipe(run_dir: Path) -> dict:
    """The run folder's recipe.yaml (what ran); RecipeError naming it if it is unreadable or not a mapping."""
    from vmpc.safe_yaml import read_mapping

    return read_mapping(run_dir / "recipe.yaml", what="a run's recipe")


def _recipe_summary(recipe: dict) -> str:
    """Which components ran: predictor (and checkpoint), cost, sampler, optimizer, from the run's recipe."""
    items = []
    for section in ("env", "predictor", "cost", "sampler", "optimizer"):
        params = recipe.get(section)
        if not isinstance(params, dict) or "type" not in params:
            continue
        text = f"{section} <b>{html.escape(str(params['type']))}</b>"
        if params.get("checkpoint"):
            text += f" (checkpoint <code>{html.escape(str(params['checkpoint']))}</code>)"
        if section == "optimizer" and "samples" in params and "iterations" in params:
            text += f" ({html.escape(str(params['samples']))} samples × {html.escape(str(params['iterations']))} " \
                    "iterations)"
        items.append(text)
    return " · ".join(items)


def _cost_meaning(recipe: dict) -> str:
    """The cost component's own one-line description, as `vmpc list` shows it."""
    from vmpc.errors import PluginError
    from vmpc.registry import registry

    try:
        cost = recipe.get("cost") or {}
        return f"{cost['type']}: {registry().get('cost', str(cost['type'])).description}"
    except (KeyError, TypeError, AttributeError, PluginError):
        return ""


def build_run_report(run_dir) -> Path:
    """Render episode.gif, plans/plan-XX.png and distance.png from episode.npz, then write index.html."""
    run_dir = Path(run_dir)
    run = load_run(run_dir)
    metrics, timing = run["metrics"], run["timing"]
    try:  # a bench episode's media folder has none
        recipe = run_recipe(run_dir) if (run_dir / "recipe.yaml").exists() else {}
    except VmpcError:  # the report shows what is known; `vmpc report` says what was wrong with the recipe
        recipe = {}
    write_gif(run_dir / "episode.gif", episode_frames(run))
    distance_plot(run, run_dir / "distance.png")
    plan_files = []
    if "plan_images" in run:
        (run_dir / "plans").mkdir(exist_ok=True)
        for k in range(len(run["plan_steps"])):
            name = f"plans/plan-{k:02d}.png"
            write_png(run_dir / name, plan_strip(run, k))
            plan_files.append((k, name))

    summary_keys = ("initial_distance_px", "final_distance_px", "improvement_px", "stationary_improvement_px")
    summary = _table(["metric", "value"], [[k, _num(metrics[k])] for k in summary_keys if k in metrics])
    pixels = _table(["pixel", "start", "goal", "true final", "stationary", "initial px", "final px",
                     "improvement px"],
                    [[p, _fmt_pixel(e["start"]), _fmt_pixel(e["goal"]), _fmt_pixel(e["final"]), e["stationary"],
                      _num(e["initial_distance_px"]), _num(e["final_distance_px"]), _num(e["improvement_px"])]
                     for p, e in enumerate(metrics["pixels"])])
    components = _recipe_summary(recipe)
    parts = [f"<h1>{html.escape(str(metrics.get('task', run_dir.name)))}</h1>",
             f"<p class='verdict'>{html.escape(verdict(metrics))}</p>",
             f"<p class='error'>Stopped: {html.escape(str(metrics['error']))}</p>" if "error" in metrics else "",
             f"<p>policy <b>{html.escape(str(metrics.get('policy', '?')))}</b>, scene seed "
             f"{metrics.get('scene_seed', metrics.get('seed', '?'))}, {metrics.get('steps', '?')} executed steps. "
             f"<a href='recipe.yaml'>recipe</a> · <a href='metrics.json'>metrics.json</a> · "
             f"<a href='timing.json'>timing.json</a></p>",
             f"<p>{components}</p>" if components else "",
             "<h2>Metrics</h2>", summary, pixels,
             "<p>True final position: the designated pixel moved by the projected displacement of the object "
             "it sits on. Improvement = initial − final distance to the goal.</p>",
             "<h2>Episode</h2><div class='row'><img src='episode.gif' alt='episode'>"
             "<img src='distance.png' alt='distance over time'></div>",
             "<p>Cross: goal · ring: start · dot: true current position (one colour per designated pixel).</p>"]
    gap = metrics.get("exploitation")
    if gap and gap.get("per_plan"):
        exploitation_plot(gap, run_dir / "exploitation.png")
        optimistic = sum(p["predicted_cost"] < p["true_cost"] for p in gap["per_plan"])
        parts += ["<h2>Exploitation gap</h2>",
                  f"<p>Each chosen plan also rolled out in the real simulator from the same state: mean "
                  f"|predicted − true| designated pixel <b>{gap['mean_final_pixel_gap_px']:.2f} px</b> at the last "
                  f"predicted step, {gap['mean_executed_pixel_gap_px']:.2f} px at the executed step; predicted "
                  f"cost − true cost {gap['mean_cost_gap']:.3g} on average, the model more optimistic than the "
                  f"simulator in {optimistic} of {len(gap['per_plan'])} plans. (True cost: the same cost on "
                  f"one-hot maps at the true pixels.)</p>",
                  "<img src='exploitation.png' alt='exploitation gap per plan'>"]
    if timing is not None:
        keys = list(timing["total"])
        parts += ["<h2>Timing</h2>",
                  _table(["", *keys], [["total s", *(timing["total"][k] for k in keys)],
                                       ["mean s / step", *(timing["mean_per_step"][k] for k in keys)]]
                                 + ([["median s / step", *(timing["median_per_step"][k] for k in keys)]]
                                    if "median_per_step" in timing else []))]
    if plan_files:
        costs, true_costs = run.get("plan_costs"), run.get("plan_true_costs")
        meaning = _cost_meaning(recipe)
        parts.append("<h2>Plans</h2><p>Top: the real frame the plan started from, then the predicted frames of "
                     "the chosen action sequence. "
                     + ("Middle" if "plan_true_images" in run else "Bottom")
                     + ": the designated-pixel distributions (each map scaled to its own maximum)."
                     + (" Bottom: what the simulator shows for the same actions from the same state, a dot where "
                        "the designated pixels truly are." if "plan_true_images" in run else "")
                     + " Cost: the planner's cost of that sequence as the predictor saw it"
                     + (f" ({html.escape(meaning)}), summed over the predicted steps" if meaning else "")
                     + "; true: the same cost with the pixels where the simulator puts them. Actions: "
                     "end-effector moves (dx, dy) and lift steps.</p>")
        for k, name in plan_files:
            cost = f", cost {costs[k]:.3g}" if costs is not None else ""
            cost += f" (true {true_costs[k]:.3g})" if true_costs is not None else ""
            actions = "; ".join(fmt_action(a) for a in run["plan_actions"][k][:3])
            parts.append(f"<h3>step {int(run['plan_steps'][k])}{cost}</h3><p class='small'>first actions: "
                         f"{html.escape(actions)} …</p><div class='strip'><img src='{name}' alt='plan {k}'></div>")
    style = ("body{font-family:sans-serif;margin:2em;max-width:1400px} table{border-collapse:collapse;"
             "margin:0.5em 0} td,th{border:1px solid #ccc;padding:3px 8px;text-align:right} "
             ".row img{margin-right:1em;vertical-align:top} .strip{overflow-x:auto} .small{font-size:90%} "
             ".verdict{font-size:120%;font-weight:bold} .error{color:#b00;font-weight:bold}")
    page = (f"<!doctype html><html><head><meta charset='utf-8'><title>vmpc run {html.escape(run_dir.name)}"
            f"</title><style>{style}</style></head><body>{''.join(parts)}</body></html>\n")
    index = run_dir / "index.html"
    index.write_text(page)
    return index


def main_report(args) -> int:
    """`vmpc report RUN_DIR`: (re)build the media and index.html of a run folder from its episode.npz."""
    run_dir = Path(args.run_dir)
    missing = [name for name in ("episode.npz", "metrics.json") if not (run_dir / name).is_file()]
    if missing:
        raise VmpcError(f"{run_dir}: not a run folder (no {' or '.join(missing)}; `vmpc run RECIPE` writes one)")
    index = build_run_report(run_dir)
    try:
        if (run_dir / "recipe.yaml").exists():
            run_recipe(run_dir)
    except VmpcError as exc:
        raise VmpcError(f"{exc} (report written without the components it names: {index})") from None
    print(f"{index}\nopen it in a browser: {index.resolve().as_uri()} "
          f"(on a remote machine: python -m http.server -d {run_dir} 8000, then http://localhost:8000)")
    return 0
