"""`vmpc compare`: several benchmark folders of one suite read side by side, each method against a reference.

Runs of one suite are often made by separate commands (the references in one folder, each checkpoint in its
own, the slow oracle resumed over days). This merges their episode records (`episodes/<method>/NNN.json`,
as `vmpc bench` writes them) into one table, with two ratios per method computed over the tasks it shares
with the other method:

- share: the method's mean improvement divided by the reference's (default the `sim-oracle` method,
  `oracle-expdist`) on the same tasks, the fraction of what the task allows that the method reaches;
- × baseline: the method's mean final distance divided by the baseline's (default `random`) on the same tasks.

Each share comes with a 95 % interval from a bootstrap over those tasks (the tasks drawn with replacement, the
ratio recomputed), since with twenty tasks which tasks a suite holds moves a share by several points.
`--group NAME=A,B,...` pools methods that are one planner under several seeds into one more row, whose value
per task is the mean over its members (on the tasks every member ran). `--against METHOD` adds a paired column:
per task, the row's final distance minus METHOD's, as mean ± standard error and how many tasks ended closer.

It writes compare.json, compare.md and compare.png (the bench plot of every method) into --out.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from vmpc.errors import VmpcError
from vmpc.evaluation.results import success_cell, summarize

DEFAULT_REFERENCE = "oracle-expdist"  # the method name of recipes/oracle_expdist.yaml in the suite recipes
DEFAULT_BASELINE = "random"
BOOTSTRAP_SAMPLES = 2000  # task resamples per interval; seeded, so a table is the same on every run


def load_bench_folder(folder: Path) -> dict:
    """{method: {task index: record}} from a benchmark folder's episodes/<method>/NNN.json."""
    episodes = Path(folder) / "episodes"
    if not episodes.is_dir():
        raise VmpcError(f"{folder}: not a benchmark folder (no episodes/; `vmpc bench SUITE_RECIPE` writes one)")
    methods = {}
    for method_dir in sorted(p for p in episodes.iterdir() if p.is_dir()):
        records = {}
        for path in sorted(method_dir.glob("[0-9]*.json")):
            record = _read_record(path)
            records[int(record["index"])] = record
        if records:
            methods[method_dir.name] = records
    if not methods:
        raise VmpcError(f"{folder}: no episode records under episodes/<method>/")
    return methods


def _read_record(path: Path) -> dict:
    """An episode record with the fields compared here, or a one-line error naming the file."""
    try:
        record = json.loads(path.read_text())
        int(record["index"]), str(record["task"])
        for key in ("initial_distance_px", "final_distance_px", "improvement_px"):
            float(record["metrics"][key])
    except (ValueError, KeyError, TypeError) as exc:
        raise VmpcError(f"{path}: not an episode record ({type(exc).__name__}: {exc})") from None
    return record


def _suite(record: dict) -> str:
    return record["task"].rsplit("/", 1)[0]


def merge_folders(folders: list[Path]) -> tuple[str, dict]:
    """(suite, {method: {index: record}}) over the folders. A method may be in several folders with different
    tasks (ranges of a suite run apart, `bench.first`); one task of a method in two folders, or a second suite,
    is an error naming the folders."""
    suite, merged, origin = None, {}, {}
    for folder in folders:
        for method, records in load_bench_folder(folder).items():
            twice = sorted(set(records) & set(merged.get(method, {})))
            if twice:
                raise VmpcError(f"{folder}: method '{method}' task {twice[0]} is also in {origin[(method, twice[0])]} "
                                f"(each task of a method once)")
            suites = {_suite(r) for r in records.values()}
            if suite is None:
                suite = sorted(suites)[0]
            if suites != {suite}:
                other = sorted(suites - {suite})[0]
                raise VmpcError(f"{folder}: episodes/{method} holds suite '{other}', the others '{suite}'")
            merged.setdefault(method, {}).update(records)
            origin.update({(method, index): folder for index in records})
    return suite, merged


def common_tasks(methods: dict, members: list[str]) -> set[int]:
    """The task indices every one of `members` ran."""
    return set.intersection(*(set(methods[m]) for m in members))


def parse_groups(items: list[str] | None, methods: dict) -> dict[str, list[str]]:
    """{name: [member method, ...]} from `--group NAME=A,B,...` options; one line naming the option if a
    member is missing or a name is taken."""
    groups = {}
    for item in items or []:
        name, sep, members = item.partition("=")
        name, names = name.strip(), [m.strip() for m in members.split(",") if m.strip()]
        if not sep or not name or not names:
            raise VmpcError(f"--group {item}: expected NAME=METHOD,METHOD,...")
        if name in methods or name in groups:
            raise VmpcError(f"--group {item}: the name '{name}' is already a method or group")
        missing = [m for m in names if m not in methods]
        if missing:
            raise VmpcError(f"--group {item}: no method '{missing[0]}' (methods: {', '.join(methods)})")
        if len(set(names)) < len(names):
            raise VmpcError(f"--group {item}: a method listed twice")
        if not common_tasks(methods, names):
            raise VmpcError(f"--group {item}: its methods share no task")
        groups[name] = names
    return groups


def per_task(methods: dict, groups: dict, name: str, key: str) -> dict[int, float]:
    """{task index: the metric} of a method, or of a group the mean over its members on the tasks all ran."""
    members = groups.get(name, [name])
    return {i: float(np.mean([methods[m][i]["metrics"][key] for m in members]))
            for i in sorted(common_tasks(methods, members))}


def bootstrap_ratio(num: np.ndarray, den: np.ndarray, samples: int = BOOTSTRAP_SAMPLES) -> list[float]:
    """95 % interval of sum(num) / sum(den) with the (paired) tasks resampled; [nan, nan] under two tasks."""
    if len(num) < 2:
        return [float("nan"), float("nan")]
    draws = np.random.default_rng(0).integers(0, len(num), size=(samples, len(num)))
    with np.errstate(divide="ignore", invalid="ignore"):
        ratios = num[draws].sum(1) / den[draws].sum(1)
    ratios[~np.isfinite(ratios)] = np.nan  # a resample whose reference improved by nothing in sum
    low, high = np.percentile(ratios, [2.5, 97.5])  # NaN if a value is: no interval beside a NaN share
    return [float(low), float(high)]


def _on_common_tasks(mine: dict, theirs: dict) -> tuple[np.ndarray, np.ndarray]:
    """Two {task: value} maps as paired arrays over the tasks both have, in task order."""
    common = sorted(set(mine) & set(theirs))
    return (np.array([mine[i] for i in common], dtype=np.float64),
            np.array([theirs[i] for i in common], dtype=np.float64))


def _share(mine: dict, theirs: dict) -> dict:
    num, den = _on_common_tasks(mine, theirs)
    value = num.sum() / den.sum() if len(num) and den.sum() else float("nan")
    return {"value": float(value), "tasks": len(num), "ci95": bootstrap_ratio(num, den)}


def _ratio(mine: dict, theirs: dict) -> dict:
    a, b = _on_common_tasks(mine, theirs)
    if not len(a):
        return {"value": float("nan"), "tasks": 0}
    return {"value": float(a.mean() / b.mean()) if b.mean() else float("nan"), "tasks": len(a)}


def _paired(mine: dict, theirs: dict) -> dict:
    """Per-task final distance minus the other's: mean, its standard error, and tasks ended closer."""
    a, b = _on_common_tasks(mine, theirs)
    d = a - b
    return {"mean": float(d.mean()) if len(d) else float("nan"),
            "se": float(d.std(ddof=1) / np.sqrt(len(d))) if len(d) > 1 else float("nan"),
            "closer": int((d < 0).sum()), "tasks": len(d)}


def in_task_order(methods: dict, groups: dict | None = None) -> dict:
    """{method: [record, ...]} in task order, the form vmpc.evaluation.results takes; a group's rows are its
    members' episodes on the tasks they all ran, pooled."""
    rows = {m: [recs[i] for i in sorted(recs)] for m, recs in methods.items()}
    for name, members in (groups or {}).items():
        common = sorted(common_tasks(methods, members))
        rows[name] = [methods[m][i] for m in members for i in common]
    return rows


def compare(suite: str, methods: dict, reference: str | None, baseline: str | None,
            groups: dict | None = None, against: str | None = None) -> dict:
    """compare.json: the bench summary of every method (and group) plus, where the reference / baseline is
    present, `share` (mean improvement / the reference's, with its bootstrap `ci95`) and `final_ratio` (mean
    final / the baseline's), each over the tasks the two have in common (`tasks` says how many); with
    `against`, `paired` (final distance minus against's, per task)."""
    groups = groups or {}
    result = summarize(suite, in_task_order(methods, groups))
    result["reference"], result["baseline"], result["against"] = reference, baseline, against
    known = set(methods) | set(groups)
    improvement = {name: per_task(methods, groups, name, "improvement_px") for name in known}
    final = {name: per_task(methods, groups, name, "final_distance_px") for name in known}
    for name, entry in result["methods"].items():
        entry["tasks"] = sorted(final[name])
        if name in groups:
            entry["members"] = groups[name]
        if reference in known:
            entry["share"] = _share(improvement[name], improvement[reference])
            if name in groups:  # each member on the group's tasks, so they compare with the group's value
                on_tasks = {i: improvement[reference][i] for i in improvement[name] if i in improvement[reference]}
                entry["share"]["members"] = [_share(improvement[m], on_tasks)["value"] for m in groups[name]]
        if baseline in known:
            entry["final_ratio"] = _ratio(final[name], final[baseline])
        if against in known and name != against:
            entry["paired"] = _paired(final[name], final[against])
    return result


def compare_markdown(result: dict) -> str:
    ref, base = result["reference"], result["baseline"]
    has_share = any("share" in e for e in result["methods"].values())
    has_ratio = any("final_ratio" in e for e in result["methods"].values())
    header = ["method", "tasks", "success [95 %]", "final distance (px)", "improvement (px)", "plan gap (px)"]
    header += [f"share of {ref}'s improvement"] if has_share else []
    header += [f"final × {base}'s"] if has_ratio else []
    against = result.get("against")
    has_paired = any("paired" in e for e in result["methods"].values())
    header += [f"final − {against}'s (px)"] if has_paired else []
    thresholds = sorted({t for e in result["methods"].values() for t in e.get("success", {}).get("threshold_px", [])})
    threshold = " / ".join(f"{t:g} px" for t in thresholds) or "as each episode recorded"
    note = ("Mean ± std (population) over each method's tasks (a group: over its members' episodes on the tasks "
            f"they all ran, pooled). Success: episodes that ended within the task's threshold ({threshold} in "
            "these episodes), with the Wilson 95 % interval over those episodes (a group's pools "
            "its members' episodes, which have their tasks in common, so its interval is narrower than the tasks "
            "warrant).")
    if has_share:
        note += (f" Share: the method's mean improvement over {ref}'s, on the tasks both ran (how many in "
                 "round brackets), with its 95 % interval from a bootstrap over those tasks [square brackets].")
    if has_ratio:
        note += f" Final ×: the method's mean final distance over {base}'s, on the tasks both ran."
    if has_paired:
        note += (f" Final − {against}'s: per task, the final distance minus {against}'s, mean ± standard "
                 "error over the tasks both ran, and on how many the method ended closer.")
    lines = [f"# {result['suite']}", "", note, "",
             "| " + " | ".join(header) + " |", "|" + "---|" * len(header)]

    def cell(entry, key):
        return f"{entry[key]['mean']:.2f} ± {entry[key]['std']:.2f}" if key in entry else "–"

    for method, e in result["methods"].items():
        row = [method, str(len(e["tasks"])), success_cell(e["success"]), cell(e, "final_distance_px"),
               cell(e, "improvement_px"),
               cell(e, "final_pixel_gap_px")]
        if has_share:
            row.append(_share_cell(e["share"]) if "share" in e else "–")
        if has_ratio:
            row.append(f"{e['final_ratio']['value']:.2f} ({e['final_ratio']['tasks']})"
                       if "final_ratio" in e else "–")
        if has_paired:
            p = e.get("paired")
            row.append(f"{p['mean']:+.2f} ± {p['se']:.2f} (closer on {p['closer']} of {p['tasks']})" if p else "–")
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines) + "\n"


def _share_cell(share: dict) -> str:
    low, high = share["ci95"]
    interval = f" [{100 * low:.1f}, {100 * high:.1f}]" if np.isfinite(low) and np.isfinite(high) else ""
    members = share.get("members")
    seeds = f"; members {', '.join(f'{100 * v:.1f}' for v in members)}" if members else ""
    return f"{100 * share['value']:.1f} %{interval} ({share['tasks']}{seeds})"
