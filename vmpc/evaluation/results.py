"""A benchmark's results from its episode records: results.json (docs/interfaces.md), the results.md table
and the results.png plot, one bar per method and metric with every episode as a dot."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from vmpc.files import write_json_atomic
from vmpc.planning.episode import SUCCESS_PX_AT_64, succeeded

METRICS = ("final_distance_px", "improvement_px", "stationary_improvement_px")
GAP = "final_pixel_gap_px"  # per method: mean over episodes of the exploitation gap (episodes that measured it)


def _gap(record: dict) -> float | None:
    """An episode's mean |predicted - true| final designated pixel over its plans (None if not measured)."""
    gap = record["metrics"].get("exploitation")
    return None if not gap else gap["mean_final_pixel_gap_px"]


def wilson_interval(successes: int, trials: int) -> list[float]:
    """The Wilson score 95 % interval of a success rate ([nan, nan] without trials)."""
    if trials == 0:
        return [float("nan"), float("nan")]
    from scipy.stats import binomtest  # scipy is slow to import; only summaries need it

    ci = binomtest(successes, trials).proportion_ci(confidence_level=0.95, method="wilson")
    return [float(ci.low), float(ci.high)]


def success_summary(recs: list) -> dict:
    """How many of the episodes succeeded (vmpc.planning.episode.succeeded), the rate and its Wilson 95 % interval."""
    wins = sum(succeeded(r["metrics"]) for r in recs)
    thresholds = sorted({r["metrics"].get("success_px", SUCCESS_PX_AT_64) for r in recs})
    return {"successes": int(wins), "episodes": len(recs), "rate": wins / len(recs) if recs else float("nan"),
            "ci95": wilson_interval(int(wins), len(recs)), "threshold_px": thresholds}


def summarize(suite: str, records: dict) -> dict:
    """results.json (docs/interfaces.md) from {method: [episode record, ...]}; std is the population std."""
    methods = {}
    for method, recs in records.items():
        entry = {"success": success_summary(recs)}
        for key in METRICS:
            values = [r["metrics"][key] for r in recs if key in r["metrics"]]
            if values:
                entry[key] = {"mean": float(np.mean(values)), "std": float(np.std(values))}
        gaps = [g for g in map(_gap, recs) if g is not None]
        if gaps:
            entry[GAP] = {"mean": float(np.mean(gaps)), "std": float(np.std(gaps))}
        entry["episodes"] = len(recs)
        methods[method] = entry
    return {"suite": suite, "methods": methods}


def _seconds_per_step(recs: list) -> float:
    steps = sum(r["steps"] for r in recs)
    return sum(sum(r["timing"].values()) for r in recs) / max(1, steps)


def results_markdown(results: dict, records: dict) -> str:
    stationary = any("stationary_improvement_px" in m for m in results["methods"].values())
    header = ["method", "success [95 %]", "final distance (px)", "improvement (px)"]
    header += ["stationary improvement (px)"] if stationary else []
    gap = any(GAP in m for m in results["methods"].values())
    header += ["plan gap (px)"] if gap else []
    header += ["episodes", "s / step"]
    # the thresholds the episodes themselves recorded (each task's, scaled with the image it was run at)
    thresholds = sorted({t for m in results["methods"].values() for t in m["success"]["threshold_px"]})
    threshold = "/".join(f"{t:g}" for t in thresholds) or "–"
    lines = [f"# {results['suite']}", "",
             "Mean ± std (population) over the suite's tasks; distances are true (simulator) positions of the "
             "designated pixels in the image. Success: the pixels that had to move ended within the task's "
             f"threshold of their goals ({threshold} px in these episodes) and those that had to stay "
             "put moved no further, with the Wilson 95 % interval. Stationary improvement: minus how far a "
             "pixel that had to stay put was pushed."
             + (" Plan gap: how far each chosen plan's predicted final designated pixel was from where the "
                "simulator puts it for the same actions (the exploitation gap; mean over plans, then episodes)."
                if gap else ""), "",
             "| " + " | ".join(header) + " |", "|" + "---|" * len(header)]

    def cell(entry, key):
        return f"{entry[key]['mean']:.2f} ± {entry[key]['std']:.2f}" if key in entry else "–"

    for method, entry in results["methods"].items():
        row = [method, success_cell(entry["success"]), cell(entry, "final_distance_px"),
               cell(entry, "improvement_px")]
        row += [cell(entry, "stationary_improvement_px")] if stationary else []
        row += [cell(entry, GAP)] if gap else []
        row += [str(entry["episodes"]), f"{_seconds_per_step(records[method]):.2f}"]
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines) + "\n"


def success_cell(success: dict) -> str:
    """'55 % [34, 74] (11/20)': the rate, its interval and the count."""
    low, high = success["ci95"]
    if not success["episodes"]:
        return "–"
    return (f"{100 * success['rate']:.0f} % [{100 * low:.0f}, {100 * high:.0f}] "
            f"({success['successes']}/{success['episodes']})")


def results_plot(results: dict, records: dict, path: Path) -> None:
    """Per metric, one bar per method (mean ± std) with every episode as a dot."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    keys = [k for k in METRICS if any(k in e for e in results["methods"].values())]
    names = list(results["methods"])
    fig, axes = plt.subplots(1, len(keys), figsize=(4 * len(keys), 3.6), dpi=100, squeeze=False)
    for ax, key in zip(axes[0], keys, strict=True):
        for i, name in enumerate(names):
            entry = results["methods"][name].get(key)
            if entry is None:
                continue
            ax.bar(i, entry["mean"], yerr=entry["std"], color="#9ecae1", edgecolor="#3182bd", capsize=4)
            values = [r["metrics"][key] for r in records[name] if key in r["metrics"]]
            jitter = np.linspace(-0.15, 0.15, len(values)) if len(values) > 1 else [0.0]
            ax.scatter(i + np.asarray(jitter), values, s=8, color="#08519c", zorder=3)
        ax.axhline(0, color="black", lw=0.6)
        ax.set_xticks(range(len(names)), names, rotation=30, ha="right", fontsize=8)
        ax.set_title(key.replace("_px", " (px)").replace("_", " "), fontsize=9)
        ax.grid(axis="y", alpha=0.3)
    fig.suptitle(results["suite"], fontsize=10)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def write_results(out: Path, suite: str, records: dict) -> dict:
    results = summarize(suite, records)
    write_json_atomic(out / "results.json", results, indent=2)
    (out / "results.md").write_text(results_markdown(results, records))
    results_plot(results, records, out / "results.png")
    return results
