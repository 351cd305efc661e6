"""Write the predictor checkpoint of a committed training state, without its data.

    .venv/bin/python scripts/export_checkpoint.py checkpoints/training/sna-v2-practice

reads RUN/train_state.pt (the weights of its last iteration) and RUN/metrics.json (what the run's own
final checkpoint recorded as its training metadata) and writes RUN/<predictor>-push64.pt (+ .json) with
the same weights and metadata the run wrote when it finished: a run folder committed without its
checkpoint gives the file back, on a machine that has neither its dataset nor the time to resume it.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from vmpc import checkpoint, registry
from vmpc.errors import VmpcError
from vmpc.training.state import read_train_state


def export(run: Path, out: Path | None = None) -> Path:
    state_path, metrics_path = run / "train_state.pt", run / "metrics.json"
    if not metrics_path.is_file():
        raise VmpcError(f"{metrics_path}: not found (the metadata of the run's final checkpoint)")
    metrics = json.loads(metrics_path.read_text())
    if not state_path.is_file():
        raise VmpcError(f"{state_path}: no training state here")
    state = read_train_state(state_path)
    predictor_type, params = state["predictor"]["type"], dict(state["predictor"]["params"])
    if state["iteration"] != metrics.get("iterations"):
        raise VmpcError(f"{metrics_path}: iterations {metrics.get('iterations')} differ from the state's "
                        f"{state['iteration']} (the state went on after this metadata was written)")
    params.pop("checkpoint", None)
    model = registry.create("predictor", predictor_type, params)
    model.load_state_dict(state["model"], strict=True)
    size = params.get("image_size", 64)
    return checkpoint.save(model, out or run / f"{predictor_type}-push{size}.pt", {"training": metrics})


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", type=Path, help="folder holding train_state.pt and metrics.json")
    parser.add_argument("--out", type=Path, help="checkpoint path (default RUN/<predictor>-push<size>.pt)")
    args = parser.parse_args(argv)
    try:
        path = export(args.run, args.out)
    except VmpcError as exc:
        print(f"export_checkpoint: {exc}", file=sys.stderr)
        return 2
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
