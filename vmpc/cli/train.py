"""`vmpc train RECIPE`: train a predictor on a dataset folder, resumable, into a checkpoint."""

from __future__ import annotations

from pathlib import Path

from vmpc.errors import CheckpointError, RecipeError, VmpcError
from vmpc.outputs import check
from vmpc.recipe import section_params, with_options
from vmpc.runtime.compiling import compile_by_default
from vmpc.training.state import STATE_FILE, Distributed
from vmpc.training.train import FINAL_FILE, train


def main_train(recipe, args) -> int:
    """`vmpc train`: returns 0 when training completed, 128 + signal number when stopped by SIGTERM/SIGINT
    (after writing a resumable state)."""
    if "predictor" not in recipe.data:
        raise RecipeError(f"{recipe.path}: predictor: section missing (e.g. `predictor: {{type: sna}}`)")
    recipe = with_options(recipe, "train", args, ("iterations",), paths=("data",))
    cfg = recipe.config("train")
    resume = bool(getattr(args, "resume", False))
    force = bool(getattr(args, "force", False))
    out = _checked_out(recipe, getattr(args, "out", None), resume)
    if out is not None:  # before any work; the folder itself is made once the inputs are checked

        check(out, "train", force=force, resume=resume)
    # --force is the one way to replace a checkpoint: training on for longer (--resume) included
    target = Path(cfg.output) if cfg.output else (Path(out) / FINAL_FILE if out is not None else None)
    if target is not None and target.exists() and not force:
        key = "train.output" if cfg.output else "--out"
        raise CheckpointError(f"{recipe.path}: {key}: {target} already exists (add --force to overwrite it, "
                              "or choose another path)")
    predictor_type = recipe.data["predictor"]["type"]
    try:
        dist = Distributed(str(recipe.data.get("device", "auto")))
    except VmpcError as exc:
        raise RecipeError(f"{recipe.path}: {exc}") from None
    try:
        with compile_by_default(True):  # the validation passes' roll-outs, one compile a run
            return train(cfg, lambda: recipe.build("predictor"), predictor_type,
                         section_params(recipe, "predictor"), lambda: _run_dir(recipe, out, resume, force, dist),
                         seed=recipe.seed, resume=resume, dist=dist)
    finally:
        dist.close()


def _checked_out(recipe, out, resume: bool) -> Path | None:
    """The run folder --out names (with --resume and no --out: the newest run of this recipe that left a
    training state), refusing a resume without a state and a fresh start over one; None: a new folder."""
    if resume and out is None:
        states = sorted(Path("runs").glob(f"{recipe.name}-*/{STATE_FILE}"), key=lambda p: p.stat().st_mtime)
        if not states:
            raise CheckpointError(f"runs/{recipe.name}-*/{STATE_FILE}: no training state to resume "
                                  "(pass --out RUN_DIR)")
        out = states[-1].parent
    if resume and not (Path(out) / STATE_FILE).exists():
        raise CheckpointError(f"{Path(out) / STATE_FILE}: no training state to resume")
    if not resume and out is not None and (Path(out) / STATE_FILE).exists():  # never overwrite progress
        raise CheckpointError(f"{Path(out) / STATE_FILE}: a training run is already here "
                              "(add --resume to continue it, or choose another --out)")
    return None if out is None else Path(out)


def _run_dir(recipe, out, resume: bool, force: bool, dist: Distributed) -> Path:
    if dist.is_main:
        return recipe.run_dir(out, command="train", force=force, resume=resume)
    return Path(out or ".")  # other ranks never write; they read the state on resume, when `out` is known
