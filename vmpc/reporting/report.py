"""Pictures and an HTML page for a `vmpc run` folder (the drawing itself is vmpc.reporting.drawing's)."""

from __future__ import annotations

import html
import json
import zipfile
from pathlib import Path

import numpy as np

from vmpc.errors import VmpcError
from vmpc.reporting import sections
from vmpc.reporting.drawing import (
    caption,
    colour_bar,
    column,
    draw_markers,
    grid,
    overlay_pixel_dists,
    upscale,
    wrap,
    write_gif,
    write_png,
)
from vmpc.reporting.plots import distance_plot, exploitation_plot
from vmpc.reporting.yardsticks import bench_neighbours, cm_per_px
from vmpc.safe_yaml import read_mapping

PAGE_PX = 1180  # the page's content width: no picture is wider, so a 1280 px browser window never scrolls sideways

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

    from vmpc.data.windows import to_model_batch  # lazy: torch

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


def filmstrip(run: dict, tile_px: int = 192, most: int = 12) -> np.ndarray:
    """Large tiles of evenly spaced real frames from the first planned one (start) to the last (end), at most
    `most`, in whole rows of the page: goal cross, start ring and true current dot drawn on each, captioned
    with the step and the (mean) distance of the pixels that must move to their goals."""
    from vmpc.interfaces import stationary_pixels  # lazy: torch

    frames, first = run["frames"], int(run["first_step"])
    last = len(frames) - 1
    scale = max(1, tile_px // frames.shape[2])
    per_row = max(1, (PAGE_PX + 4) // (scale * frames.shape[2] + 4))
    count = min(last - first + 1, most)
    if count > per_row:  # whole rows: a last row of one tile reads as an afterthought
        count = per_row * (count // per_row)
    picks = np.unique(np.linspace(first, last, max(count, 1)).round().astype(int))  # start and end included
    moving = ~stationary_pixels(run["designated"], run["goals"])
    chosen = moving if moving.any() else ~moving
    tiles = []
    for i in picks:
        distance = np.linalg.norm(run["true_pixels"][i] - run["goals"], axis=-1)[chosen].mean()
        name, band = ("START ", (200, 240, 200)) if i == first else ("END ", (255, 230, 170)) if i == last \
            else ("", (255, 255, 255))
        image = draw_markers(upscale(frames[i], scale), scale, goals=run["goals"], starts=run["designated"],
                             current=run["true_pixels"][i])
        tiles.append(caption(image, f"{name}step {i - first}: {distance:.1f} px", background=band))
    return wrap([tiles], PAGE_PX, gap=4)


def plan_length(run: dict, k: int) -> int:
    """Plan k's frames: a shorter plan (a shrinking horizon) is padded to the longest one in the record;
    records written before plans could differ in length keep no lengths."""
    if "plan_lengths" in run:
        return int(run["plan_lengths"][k])
    return len(run["plan_images"][k] if "plan_images" in run else run["plan_actions"][k])


def plan_strip(run: dict, k: int, scale: int = 2) -> np.ndarray:
    """Plan k, wrapped to the page: top row the real frame it started from then its predicted frames; second
    row the pixel maps (P_0 on the real frame, then the predicted maps on the predicted frames) coloured on one
    probability scale, drawn beneath; where the exploitation gap was measured, a third row: what the
    simulator shows for the same actions, a dot where the designated pixels truly are."""
    step = int(run["first_step"]) + int(run["plan_steps"][k])  # the real frame the plan started from
    frame = run["frames"][step]
    length = plan_length(run, k)
    images = run["plan_images"][k][:length]  # (T, H, W, 3)
    dists = run["plan_pixel_dists"][k][:length].astype(np.float32)  # (T, P, H, W)
    p0 = run["plan_p0"][k].astype(np.float32)  # (P, H, W)
    # One scale for the whole strip, topped by the predicted maps: a one-hot P_0 would leave them all faint.
    finite = [m for m in (dists, p0) if np.isfinite(m).all() and m.max() > 0]
    peak = float(finite[0].max()) if finite else 1.0
    goals = run["goals"]

    def pixel_map(image, maps, label):
        return caption(draw_markers(overlay_pixel_dists(image, maps, scale, peak=peak, ring=False), scale,
                                    goals=goals, open_goals=True), label)

    top = [caption(draw_markers(upscale(frame, scale), scale, goals=goals), "now")]
    bottom = [pixel_map(frame, p0, "P_0")]
    for t in range(len(images)):
        top.append(caption(draw_markers(upscale(images[t], scale), scale, goals=goals), f"t+{t + 1}"))
        bottom.append(pixel_map(images[t], dists[t], f"t+{t + 1}"))
    rows = [top, bottom]
    if "plan_true_images" in run:
        sim = [caption(draw_markers(upscale(frame, scale), scale, goals=goals, current=run["true_pixels"][step]),
                       "simulator")]
        for t, (image, pixels) in enumerate(zip(run["plan_true_images"][k][:length],
                                                run["plan_true_pixels"][k][:length], strict=True)):
            sim.append(caption(draw_markers(upscale(image, scale), scale, goals=goals, current=pixels),
                               f"t+{t + 1}"))
        rows.append(sim)
    strip = wrap(rows, PAGE_PX)
    return column([strip, colour_bar(strip.shape[1], peak, dists.shape[1])], gap=4)


def run_recipe(run_dir: Path) -> dict:
    """The run folder's recipe.yaml (what ran); RecipeError naming it if it is unreadable or not a mapping."""
    return read_mapping(run_dir / "recipe.yaml", what="a run's recipe")


def _plans_section(run: dict, recipe: dict, plan_files: list) -> list[str]:
    costs, true_costs = run.get("plan_costs"), run.get("plan_true_costs")
    meaning = sections.cost_meaning(recipe)
    simulated = "plan_true_images" in run
    parts = ["<h2>Plans</h2><p>Top: the real frame the plan started from, then the predicted frames of the chosen "
             "action sequence. " + ("Middle" if simulated else "Bottom")
             + ": the designated-pixel distributions, coloured by probability on the scale beneath the strip "
             "(one log scale per plan, so that a spread map shows beside a peaked one; there the goal's "
             "cross is open so as not to hide the map)."
             + (" Bottom: what the simulator shows for the same actions from the same state, a dot where the "
                "designated pixels truly are." if simulated else "")
             + " Cost: the planner's cost of that sequence as the predictor saw it"
             + (f" ({html.escape(meaning)}), summed over the predicted steps" if meaning else "")
             + "; true: the same cost with the pixels where the simulator puts them. Actions: end-effector "
             "moves (dx, dy) and lift steps.</p>"]
    for k, name in plan_files:
        cost = f", cost {costs[k]:.3g}" if costs is not None else ""
        cost += f" (true {true_costs[k]:.3g})" if true_costs is not None else ""
        actions = "; ".join(sections.fmt_action(a) for a in run["plan_actions"][k][:min(3, plan_length(run, k))])
        parts.append(f"<h3>step {int(run['plan_steps'][k])}{cost}</h3><p class='small'>first actions: "
                     f"{html.escape(actions)} …</p><img src='{name}' alt='plan {k}'>")
    return parts


def build_run_report(run_dir) -> Path:
    """Render episode.gif, filmstrip.png, plans/plan-XX.png and distance.png from episode.npz, then write
    index.html."""
    run_dir = Path(run_dir)
    run = load_run(run_dir)
    metrics, timing = run["metrics"], run["timing"]
    try:  # a bench episode's media folder has none
        recipe = run_recipe(run_dir) if (run_dir / "recipe.yaml").exists() else {}
    except VmpcError:  # the report shows what is known; `vmpc report` says what was wrong with the recipe
        recipe = {}
    scale_cm = cm_per_px(run)
    write_gif(run_dir / "episode.gif", episode_frames(run))
    write_png(run_dir / "filmstrip.png", filmstrip(run))
    distance_plot(run, run_dir / "distance.png", metrics.get("success_px"), scale_cm)
    plan_files = []
    if "plan_images" in run:
        (run_dir / "plans").mkdir(exist_ok=True)
        for k in range(len(run["plan_steps"])):
            name = f"plans/plan-{k:02d}.png"
            write_png(run_dir / name, plan_strip(run, k))
            plan_files.append((k, name))

    num, table = sections.num, sections.table
    summary_keys = ("initial_distance_px", "final_distance_px", "improvement_px", "stationary_improvement_px")
    summary = table(["metric", "value"], [[k, num(metrics[k])] for k in summary_keys if k in metrics])
    pixels = table(["pixel", "start", "goal", "true final", "stationary", "initial px", "final px",
                    "improvement px"],
                   [[p, sections.fmt_pixel(e["start"]), sections.fmt_pixel(e["goal"]), sections.fmt_pixel(e["final"]),
                     e["stationary"], num(e["initial_distance_px"]), num(e["final_distance_px"]),
                     num(e["improvement_px"])] for p, e in enumerate(metrics["pixels"])])
    components = sections.recipe_summary(recipe)
    headline = " ".join(filter(None, [sections.verdict(metrics), sections.success_sentence(metrics, scale_cm)]))
    wall = f", {sum(timing['total'].values()):.1f} s wall time" if timing is not None else ""
    parts = [f"<h1>{html.escape(str(metrics.get('task', run_dir.name)))}</h1>",
             f"<p class='verdict'>{html.escape(headline)}</p>",
             f"<p class='error'>Stopped: {html.escape(str(metrics['error']))}</p>" if "error" in metrics else "",
             f"<p>policy <b>{html.escape(str(metrics.get('policy', '?')))}</b>, scene seed "
             f"{metrics.get('scene_seed', metrics.get('seed', '?'))}, {metrics.get('steps', '?')} executed "
             f"steps{wall}. "
             f"<a href='recipe.yaml'>recipe</a> · <a href='metrics.json'>metrics.json</a> · "
             f"<a href='timing.json'>timing.json</a></p>",
             f"<p>{components}</p>" if components else "",
             f"<p>{html.escape(sections.units_paragraph(run, scale_cm))}</p>",
             "<h2>Episode</h2><img src='filmstrip.png' alt='the episode, every few steps'>",
             "<p>Cross: goal · ring: where the designated pixel started · dot: where it truly is now (one colour "
             "per designated pixel; drawn on top, so they show where the arm hides the object). The caption gives "
             "the step and the distance to the goal.</p>",
             "<div class='row'><img src='episode.gif' alt='episode'>"
             "<img src='distance.png' alt='distance over time'></div>",
             "<p>Right: the distance to the goal at each executed step; dotted lines where the planner planned "
             "again, the green band is within the success threshold.</p>",
             sections.yardstick_section(bench_neighbours(run_dir), scale_cm),
             "<h2>Metrics</h2>", summary, pixels,
             "<p>True final position: the designated pixel moved by the projected displacement of the object "
             "it sits on. Improvement = initial − final distance to the goal.</p>"]
    gap = metrics.get("exploitation")
    if gap and gap.get("per_plan"):
        plot = None
        if len(gap["per_plan"]) > 1:
            plot = "exploitation.png"
            exploitation_plot(gap, run_dir / plot)
        elif (run_dir / "exploitation.png").exists():  # from an earlier report: it is not shown any more
            (run_dir / "exploitation.png").unlink()
        parts.append(sections.exploitation_section(gap, plot))
    if timing is not None:
        parts.append(sections.timing_section(timing))
    if plan_files:
        parts += _plans_section(run, recipe, plan_files)
    style = (f"body{{font-family:sans-serif;margin:2em auto;padding:0 1em;max-width:{PAGE_PX}px}} "
             "img{max-width:100%} table{border-collapse:collapse;margin:0.5em 0} "
             "td,th{border:1px solid #ccc;padding:3px 8px;text-align:right} "
             ".row img{margin-right:1em;vertical-align:top} .small{font-size:90%} "
             ".verdict{font-size:120%;font-weight:bold} .error{color:#b00;font-weight:bold}")
    page = (f"<!doctype html><html><head><meta charset='utf-8'><title>vmpc run {html.escape(run_dir.name)}"
            f"</title><style>{style}</style></head><body>{''.join(parts)}</body></html>\n")
    index = run_dir / "index.html"
    index.write_text(page)
    return index
