"""`vmpc compare`: bench folders side by side, paired against one method."""

from __future__ import annotations

from pathlib import Path

from vmpc.errors import VmpcError
from vmpc.evaluation.compare import (
    DEFAULT_BASELINE,
    DEFAULT_REFERENCE,
    compare,
    compare_markdown,
    in_task_order,
    merge_folders,
    parse_groups,
)
from vmpc.evaluation.results import results_plot
from vmpc.files import write_json_atomic
from vmpc.outputs import check, claim


def main_compare(args) -> int:
    """`vmpc compare DIR... [--reference METHOD] [--baseline METHOD] [--out DIR]`."""
    folders = [Path(f) for f in args.folders]
    out = check(args.out, "compare", force=getattr(args, "force", False)) if args.out else None
    suite, methods = merge_folders(folders)
    groups = parse_groups(args.group, methods)
    for flag, name in (("--reference", args.reference), ("--baseline", args.baseline), ("--against", args.against)):
        if name is not None and name not in methods and name not in groups:  # named: it must be there
            known = f"methods: {', '.join(methods)}" + (f"; groups: {', '.join(groups)}" if groups else "")
            raise VmpcError(f"{flag}: no method or group '{name}' in {', '.join(map(str, folders))} ({known})")
    result = compare(suite, methods, args.reference or DEFAULT_REFERENCE, args.baseline or DEFAULT_BASELINE,
                     groups, args.against)
    table = compare_markdown(result)
    print(table, end="")
    if out is not None:
        out = claim(out, "compare", force=getattr(args, "force", False))  # made now: nothing to write before
        write_json_atomic(out / "compare.json", result, indent=2)
        (out / "compare.md").write_text(table)
        results_plot(result, in_task_order(methods, groups), out / "compare.png")
        print(f"compare: {out / 'compare.json'}")
    return 0
