"""`vmpc compare`: several benchmark folders of one suite read side by side, each method against a reference.

Runs of one suite are often made by separate commands (the references in one folder, each checkpoint in its
own, the slow oracle resumed over days). This merges their episode records (`episodes/<method>/NNN.json`,
as `vmpc bench` writes them) into one table, with two ratios per method computed over the tasks it shares
with the other method:

- share: the method's mean improvement divided by the reference's (default the `sim-oracle` method,
  `oracle-expdist`) on the same tasks, the fraction of what the task allows that the method reaches;
- × baseline: the method's mean final distance divided by the baseline's (default `random`) on the same tasks.

It writes compare.json, compare.md and compare.png (the bench plot of every method) into --out.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from vmpc.bench_results import results_plot, summarize
from vmpc.errors import VmpcError
from vmpc.files import write_json_atomic

DEFAULT_REFERENCE = "oracle-expdist"  # the method name of recipes/oracle_expdist.yaml in the suite recipes
DEFAULT_BASELINE = "random"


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
    """(suite, {method: {index: record}}) over the folders; a method in two folders or a second suite is an
    error naming the folder."""
    suite, merged, origin = None, {}, {}
    for folder in folders:
        for method, records in load_bench_folder(folder).items():
            if method in merged:
                raise VmpcError(f"{folder}: method '{method}' is also in {origin[method]} (each method once)")
            suites = {_suite(r) for r in records.values()}
            if suite is None:
                suite = sorted(suites)[0]
            if suites != {suite}:
                other = sorted(suites - {suite})[0]
                raise VmpcError(f"{folder}: episodes/{method} holds suite '{other}', the others '{suite}'")
            merged[method], origin[method] = records, folder
    return suite, merged


def _common_mean(a: dict, b: dict, key: str) -> tuple[float, float, int]:
    common = sorted(set(a) & set(b))
    if not common:
        return float("nan"), float("nan"), 0
    return (float(np.mean([a[i]["metrics"][key] for i in common])),
            float(np.mean([b[i]["metrics"][key] for i in common])), len(common))


def _in_task_order(methods: dict) -> dict:
    """{method: [record, ...]} in task order, the form vmpc.bench_results takes."""
    return {m: [recs[i] for i in sorted(recs)] for m, recs in methods.items()}


def compare(suite: str, methods: dict, reference: str | None, baseline: str | None) -> dict:
    """compare.json: the bench summary of every method plus, where the reference / baseline is present,
    `share` (mean improvement / the reference's) and `final_ratio` (mean final / the baseline's), each over
    the tasks the two have in common (`tasks` says how many)."""
    result = summarize(suite, _in_task_order(methods))
    result["reference"], result["baseline"] = reference, baseline
    for method, entry in result["methods"].items():
        entry["tasks"] = sorted(methods[method])
        if reference in methods:
            mine, theirs, n = _common_mean(methods[method], methods[reference], "improvement_px")
            entry["share"] = {"value": mine / theirs if theirs else float("nan"), "tasks": n}
        if baseline in methods:
            mine, theirs, n = _common_mean(methods[method], methods[baseline], "final_distance_px")
            entry["final_ratio"] = {"value": mine / theirs if theirs else float("nan"), "tasks": n}
    return result


def compare_markdown(result: dict) -> str:
    ref, base = result["reference"], result["baseline"]
    has_share = any("share" in e for e in result["methods"].values())
    has_ratio = any("final_ratio" in e for e in result["methods"].values())
    header = ["method", "tasks", "final distance (px)", "improvement (px)", "plan gap (px)"]
    header += [f"share of {ref}'s improvement"] if has_share else []
    header += [f"final × {base}'s"] if has_ratio else []
    note = "Mean ± std (population) over each method's tasks."
    if has_share:
        note += f" Share: the method's mean improvement over {ref}'s, on the tasks both ran (how many in brackets)."
    if has_ratio:
        note += f" Final ×: the method's mean final distance over {base}'s, on the tasks both ran."
    lines = [f"# {result['suite']}", "", note, "",
             "| " + " | ".join(header) + " |", "|" + "---|" * len(header)]

    def cell(entry, key):
        return f"{entry[key]['mean']:.2f} ± {entry[key]['std']:.2f}" if key in entry else "–"

    for method, e in result["methods"].items():
        row = [method, str(e["episodes"]), cell(e, "final_distance_px"), cell(e, "improvement_px"),
               cell(e, "final_pixel_gap_px")]
        if has_share:
            row.append(f"{100 * e['share']['value']:.1f} % ({e['share']['tasks']})" if "share" in e else "–")
        if has_ratio:
            row.append(f"{e['final_ratio']['value']:.2f} ({e['final_ratio']['tasks']})"
                       if "final_ratio" in e else "–")
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines) + "\n"


def main_compare(args) -> int:
    """`vmpc compare DIR... [--reference METHOD] [--baseline METHOD] [--out DIR]`."""
    folders = [Path(f) for f in args.folders]
    suite, methods = merge_folders(folders)
    for flag, name in (("--reference", args.reference), ("--baseline", args.baseline)):
        if name is not None and name not in methods:  # named on the command line: it must be there
            raise VmpcError(f"{flag}: no method '{name}' in {', '.join(map(str, folders))} "
                            f"(methods: {', '.join(methods)})")
    result = compare(suite, methods, args.reference or DEFAULT_REFERENCE, args.baseline or DEFAULT_BASELINE)
    table = compare_markdown(result)
    print(table, end="")
    if args.out:
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        write_json_atomic(out / "compare.json", result, indent=2)
        (out / "compare.md").write_text(table)
        results_plot(result, _in_task_order(methods), out / "compare.png")
        print(f"compare: {out / 'compare.json'}")
    return 0
