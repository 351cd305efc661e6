"""`vmpc report RUN_DIR`: (re)build a run folder's HTML page."""

from __future__ import annotations

from pathlib import Path

from vmpc.errors import VmpcError
from vmpc.reporting.report import build_run_report, run_recipe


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
