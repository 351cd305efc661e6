"""Write the tables of docs/results.md from docs/results/<suite>/results.json, beside the paper's numbers.

    .venv/bin/python scripts/results_tables.py          # rewrites the block between the markers in docs/results.md

Only what a suite's results.json holds is printed; a suite that has not been run shows "not run".
"""

from __future__ import annotations

import json
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "docs" / "results"
DOC = ROOT / "docs" / "results.md"
BEGIN, END = "<!-- tables:begin (scripts/results_tables.py) -->", "<!-- tables:end -->"

# PAPER.md, Table 1 (real robot, 20 configurations per column): (distance, improvement) as "mean ± std"
PAPER_T1 = {
    "random": {"seen": ("29.4 ± 3.2", "−0.85 ± 2.3"), "unseen": ("–", "–")},
    "dna-neglogprob": {"seen": ("25.9 ± 12.2", "5.2 ± 13.7"), "unseen": ("24.6 ± 10.6", "2.1 ± 12.4")},
    "dna-expdist": {"seen": ("9.2 ± 7.4", "15.0 ± 11.5"), "unseen": ("17.5 ± 10.2", "8.3 ± 11.8")},
    "sna-expdist": {"seen": ("13.0 ± 5.6", "12.4 ± 8.8"), "unseen": ("18.18 ± 9.5", "7.7 ± 10.5")},
}
# Table 2 (8 configurations): (moved improvement, stationary improvement)
PAPER_T2 = {
    "dna-expdist": {"seen": ("3.5 ± 4.94", "−1.4 ± 0.39"), "unseen": ("0.83 ± 1.13", "−1.1 ± 0.9")},
    "sna-expdist": {"seen": ("8.16 ± 2.9", "−0.9 ± 0.7"), "unseen": ("10.6 ± 3.7", "−1.5 ± 0.9")},
}


def load(suite: str) -> dict | None:
    path = RESULTS / suite / "results.json"
    return json.loads(path.read_text()) if path.is_file() else None


def cell(entry: dict | None, key: str) -> str:
    if not entry or key not in entry:
        return "not run"
    return f"{entry[key]['mean']:.2f} ± {entry[key]['std']:.2f}"


def episodes(results: dict | None) -> str:
    if not results:
        return "not run"
    counts = sorted({m["episodes"] for m in results["methods"].values()})
    return "/".join(map(str, counts))


def paper_table(suites: tuple[str, str], totals: str, paper: dict, keys: tuple[str, str],
                columns: tuple[str, str]) -> list[str]:
    """Per method: our mean ± std of `keys` on the seen and unseen suite, each beside the paper's value."""
    results = [load(suite) for suite in suites]
    counts = ", ".join(f"{suite} {episodes(r)}" for suite, r in zip(suites, results, strict=True))
    header = [f"{c}, {kind} | paper" for kind in ("seen", "unseen") for c in columns]
    lines = [f"Tasks per method: {counts} (of {totals}).", "",
             "| method | " + " | ".join(header) + " |", "|---" * (1 + 2 * len(header)) + "|"]
    for method, values in paper.items():
        row = [method]
        for kind, result in zip(("seen", "unseen"), results, strict=True):
            entry = (result or {}).get("methods", {}).get(method)
            for key, paper_value in zip(keys, values[kind], strict=True):
                row += [cell(entry, key), paper_value]
        lines.append("| " + " | ".join(row) + " |")
    return lines


def table1() -> list[str]:
    return paper_table(("push-seen", "push-unseen"), "20", PAPER_T1, ("final_distance_px", "improvement_px"),
                       ("final dist", "improvement"))


def table2() -> list[str]:
    return paper_table(("stationary-seen", "stationary-unseen"), "4", PAPER_T2,
                       ("improvement_px", "stationary_improvement_px"), ("moved", "stationary"))


def lift_table() -> list[str]:
    results = load("lift-over")
    lines = [f"Tasks per method: {episodes(results)} (of 4).", "",
             "| method | final dist | improvement |", "|---|---|---|"]
    for method, entry in ((results or {}).get("methods") or {}).items():
        lines.append(f"| {method} | {cell(entry, 'final_distance_px')} | {cell(entry, 'improvement_px')} |")
    return lines


def main() -> int:
    block = ["### Table 1 analogue: single-object pushes (final distance and improvement, px)", "", *table1(), "",
             "### Table 2 analogue: push one object, keep another still (improvement, px)", "", *table2(), "",
             "### Lift ablation: `lift-over` (SNA + expected distance)", "", *lift_table()]
    text = DOC.read_text()
    start, stop = text.index(BEGIN) + len(BEGIN), text.index(END)
    DOC.write_text(text[:start] + "\n" + "\n".join(block) + "\n" + text[stop:])
    print("\n".join(block))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
