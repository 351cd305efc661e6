"""What makes a training run resumable and stoppable: the state file (weights, optimizer, RNG streams)
written atomically, its checks on resumption, the torchrun process group, and the signals that stop a run
after a consistent step."""

from __future__ import annotations

import os
import random
import signal
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import torch

from vmpc import registry
from vmpc.errors import CheckpointError, VmpcError, shown
from vmpc.files import write_atomic
from vmpc.weights import runtime_fields

STATE_FILE = "train_state.pt"
STATE_FORMAT = "vmpc-train-state-1"


def atomic_torch_save(obj, path: Path) -> None:
    """torch.save through vmpc.files.write_atomic: a crash leaves the previous file, never half a file."""
    write_atomic(Path(path), lambda f: torch.save(obj, f))


def rng_states() -> dict:
    np_state = np.random.get_state()
    return {
        "torch": torch.get_rng_state(),
        "cuda": torch.cuda.get_rng_state_all() if torch.cuda.is_available() else [],
        "numpy": {"keys": torch.from_numpy(np_state[1].astype(np.int64)), "pos": int(np_state[2]),
                  "has_gauss": int(np_state[3]), "cached_gaussian": float(np_state[4])},
        "python": random.getstate(),
    }


def set_rng_states(states: dict) -> None:
    torch.set_rng_state(states["torch"])
    if states["cuda"] and torch.cuda.is_available():
        torch.cuda.set_rng_state_all(states["cuda"])
    n = states["numpy"]
    np.random.set_state(("MT19937", n["keys"].numpy().astype(np.uint32), n["pos"], n["has_gauss"],
                         n["cached_gaussian"]))
    version, internal, gauss = states["python"]
    random.setstate((version, tuple(internal), gauss))


def read_train_state(path: Path) -> dict:
    """Read a resumable training state (safely), refusing a file that is not one."""
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
    except FileNotFoundError:
        raise CheckpointError(f"{path}: no training state to resume (train without --resume first)") from None
    except Exception as exc:  # truncated or foreign file: the user's to fix
        raise CheckpointError(f"{path}: not a readable training state ({type(exc).__name__}: {exc})") from None
    if not isinstance(state, dict) or state.get("format") != STATE_FORMAT:
        raise CheckpointError(f"{path}: not a vmpc training state (format {shown(state.get('format'))})"
                              if isinstance(state, dict) else f"{path}: not a vmpc training state")
    saved = state.get("predictor")
    if not isinstance(saved, dict) or not {"type", "params"} <= set(saved):
        raise CheckpointError(f"{path}: predictor: missing from the training state (a damaged file)")
    return state


def load_train_state(path: Path, predictor_type: str, predictor_params: dict) -> dict:
    """Read a resumable training state, refusing one of another predictor or configuration."""
    state = read_train_state(path)
    saved = state["predictor"]
    if saved["type"] != predictor_type:
        raise CheckpointError(f"{path}: is a training state of predictor '{saved['type']}', "
                              f"but the recipe trains '{predictor_type}'")

    # options that may change between a run and its resumption: they do not shape the weights
    runtime = {*runtime_fields(registry.get_class("predictor", predictor_type).Config), "checkpoint"}
    changed = sorted(k for k in set(saved["params"]) | set(predictor_params)
                     if k not in runtime and saved["params"].get(k) != predictor_params.get(k))
    if changed:
        raise CheckpointError(f"{path}: predictor '{predictor_type}' was trained with other options "
                              f"({', '.join(f'predictor.{k}' for k in changed)} differ)")
    return state


# -------------------------------------------------------------------------------------------- distributed

class Distributed:
    """Rank/world size from torchrun's environment; a 1-process 'world' when not launched by it."""

    def __init__(self, device_pref: str):
        self.world_size = int(os.environ.get("WORLD_SIZE", "1"))
        self.rank = int(os.environ.get("RANK", "0"))
        self.local_rank = int(os.environ.get("LOCAL_RANK", "0"))
        cuda = torch.cuda.is_available() if device_pref == "auto" else device_pref.startswith("cuda")
        if cuda and not torch.cuda.is_available():
            raise VmpcError(f"device: {device_pref} requested but CUDA is not available")
        if cuda:
            self.device = torch.device("cuda", self.local_rank) if device_pref in ("auto", "cuda") \
                else torch.device(device_pref)
            torch.cuda.set_device(self.device)
        else:
            self.device = torch.device("cpu")
        self.enabled = self.world_size > 1
        if self.enabled and not torch.distributed.is_initialized():
            torch.distributed.init_process_group(backend="nccl" if cuda else "gloo")

    @property
    def is_main(self) -> bool:
        return self.rank == 0

    def any(self, flag: bool) -> bool:
        """True on every rank if `flag` is true on any: all ranks must stop at the same iteration."""
        if not self.enabled:
            return flag
        t = torch.tensor([1.0 if flag else 0.0], device=self.device)
        torch.distributed.all_reduce(t, op=torch.distributed.ReduceOp.MAX)
        return bool(t.item() > 0)

    def barrier(self) -> None:
        if self.enabled:
            torch.distributed.barrier()

    def close(self) -> None:
        if self.enabled and torch.distributed.is_initialized():
            torch.distributed.destroy_process_group()


@contextmanager
def stop_on_signals():
    """SIGTERM/SIGINT set a flag the loop checks after each step (so the checkpoint is consistent); a second
    SIGINT interrupts at once."""
    received: list[int] = []

    def handler(signum, frame):
        if received and signum == signal.SIGINT:
            raise KeyboardInterrupt
        received.append(signum)

    previous = {s: signal.signal(s, handler) for s in (signal.SIGTERM, signal.SIGINT)}
    try:
        yield received
    finally:
        for s, h in previous.items():
            signal.signal(s, h)


def ignore_signals_in_worker(worker_id: int) -> None:
    # A Ctrl-C or `kill -TERM -<pgid>` reaches the DataLoader workers too; let the main process decide when
    # to stop (it checkpoints first) instead of letting a dead worker abort the step.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
