"""The run report's matplotlib plots: the designated pixels' distance to their goals over the episode, and the
exploitation gap per plan."""

from __future__ import annotations

import numpy as np

from vmpc.reporting.drawing import color


def _pyplot():
    import matplotlib  # lazy: matplotlib is only needed when a report is drawn

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def distance_plot(run: dict, path, success_px: float | None = None, cm_per_px: float | None = None) -> None:
    """True distance of each designated pixel to its goal over the executed steps, a dashed line at each
    replanning, the success threshold as a band, and with `cm_per_px` the same distance in cm on the right."""
    import matplotlib.ticker

    from vmpc.interfaces import stationary_pixels  # lazy: torch

    plt = _pyplot()
    first = int(run["first_step"])
    distances = np.linalg.norm(run["true_pixels"][first:] - run["goals"][None], axis=-1)  # (steps+1, P)
    stationary = stationary_pixels(run["designated"], run["goals"])
    fig, ax = plt.subplots(figsize=(7, 3.4), dpi=100)
    top = 1.15 * max(float(distances.max(initial=0.0)), success_px or 0.0) + 1.0  # a flat line stays off the border
    if success_px is not None:
        ax.axhspan(0, success_px, color="#2a2", alpha=0.12, lw=0)
        ax.axhline(success_px, color="#2a2", lw=1, ls="--", label=f"success threshold {success_px:g} px")
    for i, step in enumerate(run.get("plan_steps", [])):
        ax.axvline(int(step), color="0.3", lw=1.2, ls=":", label="replanning" if i == 0 else None)
    for p in range(distances.shape[1]):
        label = f"pixel {p} ({'stationary' if stationary[p] else 'moved'})"
        ax.plot(distances[:, p], marker="o", ms=3, color=np.asarray(color(p)) / 255, label=label)
    ax.set_xlabel("executed step")
    ax.set_ylabel("distance to goal (px)")
    if cm_per_px is not None:
        right = ax.secondary_yaxis("right", functions=(lambda px: px * cm_per_px, lambda cm: cm / cm_per_px))
        right.set_ylabel("≈ cm on the table")
    ax.xaxis.set_major_locator(matplotlib.ticker.MaxNLocator(integer=True))
    ax.set_ylim(0, top)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def exploitation_plot(gap: dict, path) -> None:
    """Per replanning: how far the chosen plan's predicted pixels were from where the simulator puts them
    (left), and its predicted cost beside the true one (right). Needs two plans or more (one is a table)."""
    plt = _pyplot()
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
        ax.set_xticks(steps if len(steps) <= 12 else steps[::-(-len(steps) // 12)])
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
