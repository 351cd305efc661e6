"""The words of the run report: numbers as the page prints them, the verdict, what the units mean, the success
threshold, the yardsticks beside the run, the timing and the components that ran (the pictures are
vmpc.reporting.report's)."""

from __future__ import annotations

import html
from pathlib import Path

import numpy as np

from vmpc.errors import PluginError
from vmpc.registry import registry


def table(header: list[str], rows: list[list]) -> str:
    def cell(v):
        return f"{v:.2f}" if isinstance(v, float) else html.escape(str(v))

    head = "".join(f"<th>{html.escape(h)}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{cell(v)}</td>" for v in row) + "</tr>" for row in rows)
    return f"<table><tr>{head}</tr>{body}</table>"


def fmt_pixel(pixel) -> str:
    return "(" + ", ".join(f"{v:.1f}" for v in pixel) + ")"


def num(value: float, digits: int = 2) -> str:
    """A rounded number without a negative zero (-0.001 reads 0.00)."""
    return f"{round(float(value), digits) + 0.0:.{digits}f}"


def fmt_action(action) -> str:
    """One env action as the Env interface defines it: dx, dy in metres (shown in cm) and integer lift steps."""
    action = [float(v) for v in action]
    if len(action) != 3:
        return "(" + ", ".join(f"{v:.4g}" for v in action) + ")"
    return f"dx {num(100 * action[0], 1)} cm, dy {num(100 * action[1], 1)} cm, lift {int(round(action[2]))}"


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
            parts.append(f"nothing moved towards the goal: {what} stayed {num(start, 1)} px from {its}")
        elif gain > 0:
            share = 100 * gain / start if start > 0 else 100.0
            parts.append(f"{what} got {num(gain, 1)} px closer to {its}, {num(start, 1)} → {num(end, 1)} px "
                         f"({share:.0f} % of the way)")
        else:
            parts.append(f"{what} ended {num(-gain, 1)} px farther from {its}, {num(start, 1)} → "
                         f"{num(end, 1)} px")
    if still:
        drift = max(p["final_distance_px"] for p in still)
        parts.append(f"the object{'s' if len(still) > 1 else ''} to keep still moved at most {num(drift, 1)} px")
    text = "; ".join(parts) or "no designated pixels"
    return text[0].upper() + text[1:] + "."


def recipe_summary(recipe: dict) -> str:
    """Which components ran: predictor (and checkpoint), cost, sampler, optimizer, from the run's recipe."""
    items = []
    for section in ("env", "predictor", "cost", "sampler", "optimizer"):
        params = recipe.get(section)
        if not isinstance(params, dict) or "type" not in params:
            continue
        text = f"{section} <b>{html.escape(str(params['type']))}</b>"
        if params.get("checkpoint"):
            text += f" (checkpoint <code>{html.escape(shown_path(params['checkpoint']))}</code>)"
        if section == "optimizer" and "samples" in params and "iterations" in params:
            text += f" ({html.escape(str(params['samples']))} samples × {html.escape(str(params['iterations']))} " \
                    "iterations)"
        items.append(text)
    return " · ".join(items)


def cost_meaning(recipe: dict) -> str:
    """The cost component's own one-line description, as `vmpc list` shows it."""
    try:
        cost = recipe.get("cost") or {}
        return f"{cost['type']}: {registry().get('cost', str(cost['type'])).description}"
    except (KeyError, TypeError, AttributeError, PluginError):
        return ""




def shown_path(path) -> str:
    """A path as a reader of the report looks for it: relative to the git repository it lies in (else to the
    current folder), as written where it is in neither."""
    path = Path(str(path))
    if not path.is_absolute():
        return str(path)
    for folder in path.parents:
        if (folder / ".git").exists():  # a checkout's folder, or a worktree's file
            return str(path.relative_to(folder))
    try:
        return str(path.relative_to(Path.cwd()))
    except ValueError:
        return str(path)


def _cm(px: float, cm_per_px: float | None) -> str:
    return f" (≈ {px * cm_per_px:.1f} cm)" if cm_per_px is not None else ""


def success_sentence(metrics: dict, cm_per_px: float | None) -> str:
    """Whether the episode counts as a success and by which threshold, from metrics.json ("" for a record
    made before runs recorded it)."""
    if "success" not in metrics or "success_px" not in metrics:
        return ""
    threshold = float(metrics["success_px"])
    worked = "A success" if metrics["success"] else "Not a success"
    return (f"{worked}: the threshold is {threshold:g} px{_cm(threshold, cm_per_px)} from the goal for the "
            f"pixels that must move (their mean) and for each pixel that must stay put.")


def units_paragraph(run: dict, cm_per_px: float | None) -> str:
    """What a px is here: the image the predictor sees, and about how many cm on the table it spans."""
    height, width = run["frames"].shape[1:3]
    text = (f"Units: distances are in px, pixels of the {height} × {width} camera image the predictor sees "
            f"(row, col; row 0 at the top). ")
    actions = np.asarray(run["actions"], np.float64)[int(run["first_step"]):]
    if cm_per_px is None:
        return text + ("The record gives no scale in cm: no designated object moved a whole pixel (the scale "
                       "is read off the recorded motion of the pushed objects).")
    text += (f"On the table 1 px ≈ {cm_per_px:.2f} cm here (measured from how far the pushed object moved in "
             f"the world against its projected pixels)")
    if actions.ndim == 2 and actions.shape[1] == 3 and len(actions):  # dx, dy in metres (the Env interface)
        step_cm = 100 * float(np.linalg.norm(actions[:, :2], axis=1).max())
        text += f"; the longest executed move, {step_cm:.1f} cm, is ≈ {step_cm / cm_per_px:.1f} px"
    return text + "."


def yardstick_section(neighbours: list[dict], cm_per_px: float | None) -> str:
    """The same task by every method of the bench this episode belongs to, or how to get such a table."""
    if not neighbours:
        return ("<p class='small'>No yardstick beside this run: `vmpc bench` with <code>bench.media: true</code> "
                "writes each episode's report next to the same task by every method of the bench, e.g. the "
                "random policy (what no planning gives) and a true-physics oracle (what the search can "
                "reach).</p>")
    rows = []
    for n in neighbours:
        distance = n["final_distance_px"]
        shown = "?" if distance is None else f"{distance:.1f}{_cm(distance, cm_per_px)}"
        success = {True: "yes", False: "no"}.get(n["success"], "?")
        rows.append([n["method"] + (" (this run)" if n["this"] else ""), n["policy"], shown, success])
    return ("<h2>Against the other methods</h2><p>The same task (scene and goals) by each method of this bench. "
            "random: the policy that does not plan; a method named oracle plans on the true physics.</p>"
            + table(["method", "policy", "final distance px", "success"], rows))


def timing_section(timing: dict) -> str:
    """The total wall time of the executed steps, and its parts in total and per step."""
    keys = list(timing["total"])
    total = float(sum(timing["total"].values()))
    steps = len(timing.get("steps") or [])
    rows = [["total s", *(timing["total"][k] for k in keys), total],
            ["mean s / step", *(timing["mean_per_step"][k] for k in keys), total / max(1, steps)]]
    if "median_per_step" in timing:
        rows.append(["median s / step", *(timing["median_per_step"][k] for k in keys), ""])
    counts = sorted({n for n in timing.get("threads") or [] if n})
    threads = ""
    if counts:  # one count, or those the plans took as other processes' load changed (vmpc.runtime.threads)
        shown = str(counts[0]) if len(counts) == 1 else f"{counts[0]}-{counts[-1]}"
        threads = f", on {shown} torch CPU thread{'s' if shown != '1' else ''}"
    return (f"<h2>Timing</h2><p>Total wall time of the {steps} executed steps: <b>{total:.1f} s</b>{threads} "
            f"(building the recipe's components and drawing this report not included).</p>"
            + table(["", *keys, "all"], rows))


def exploitation_section(gap: dict, plot: str | None) -> str:
    """How far the model's predictions were from the simulator for the chosen plans: the means, and per plan
    the picture `plot` (or, for one plan, where a plot has no axis to speak of, its numbers)."""
    plans = gap["per_plan"]
    optimistic = sum(p["predicted_cost"] < p["true_cost"] for p in plans)
    text = ("<h2>Exploitation gap</h2>"
            f"<p>Each chosen plan also rolled out in the real simulator from the same state: mean "
            f"|predicted − true| designated pixel <b>{gap['mean_final_pixel_gap_px']:.2f} px</b> at the last "
            f"predicted step, {gap['mean_executed_pixel_gap_px']:.2f} px at the executed step; predicted "
            f"cost − true cost {gap['mean_cost_gap']:.3g} on average, the model more optimistic than the "
            f"simulator in {optimistic} of {len(plans)} plans. (True cost: the same cost on "
            f"one-hot maps at the true pixels.)</p>")
    if plot is not None:
        return text + f"<img src='{plot}' alt='exploitation gap per plan'>"
    return text + table(["plan from step", "last predicted step px", "executed step px", "predicted cost",
                         "true cost"],
                        [[p["step"], float(p["final_pixel_gap_px"]), float(p["executed_pixel_gap_px"]),
                          float(p["predicted_cost"]), float(p["true_cost"])] for p in plans])
