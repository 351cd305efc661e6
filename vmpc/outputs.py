"""The one rule for the folders commands write: a command writes only into a folder that is new, empty, or
one its own earlier run left that it resumes; anything else (a file, another command's folder, a folder of
the same command that does not resume, a folder of unknown content) is refused in one line unless `--force`
is given. A checkpoint is replaced only with `--force` too (vmpc.training.train: `--resume` included).

The commands that resume are `vmpc collect` and `vmpc bench` (always), `vmpc train --resume`, and `vmpc scene`
into its default folder (its content is a function of the seed alone).

A folder is known by what only its command writes (the patterns below), or by the command line atop its
recipe.yaml (a run that stopped before writing anything else).
"""

from __future__ import annotations

from pathlib import Path

from vmpc.errors import VmpcError, clipped
from vmpc.runtime.log import folder_claimed

# command -> the names (glob patterns) only that command writes at the top of its folder
SIGNATURES = {
    "run": ("episode.npz",),
    "train": ("train_state.pt", "log.jsonl"),
    "collect": ("manifest.json", "shard-*.h5"),
    "bench": ("results.json", "episodes"),
    "compare": ("compare.json",),
    "probe": ("follow.json", "occlusion.json", "stays-put.json"),
    "scene": ("scene.json",),
}


class OutputError(VmpcError):
    """An output folder a command must not write into (without --force)."""


def folder_command(folder: Path) -> tuple[str | None, str | None]:
    """(the command whose output `folder` holds, the file that says so), (None, None) when none says."""
    for command, patterns in SIGNATURES.items():
        for pattern in patterns:
            hit = next(iter(sorted(folder.glob(pattern))), None)
            if hit is not None:
                return command, hit.name
    header = folder / "recipe.yaml"
    if header.is_file():
        with open(header, "rb") as f:
            first = f.readline(200).decode("utf-8", "replace").split()
        if len(first) >= 3 and first[:2] == ["#", "vmpc"] and first[2] in SIGNATURES:
            return first[2], "recipe.yaml"
    return None, None


def claim(folder, command: str, *, force: bool = False, resume: bool = False, key: str = "--out") -> Path:
    """Check that `command` may write into `folder` (`check`), then create it; from here on the command's log
    goes into it too (vmpc.runtime.log). Returns the folder."""
    folder = check(folder, command, force=force, resume=resume, key=key)
    created = [p for p in (*reversed(folder.absolute().parents), folder.absolute()) if not p.exists()]
    folder.mkdir(parents=True, exist_ok=True)
    folder_claimed(folder, created, resume)
    return folder


def check(folder, command: str, *, force: bool = False, resume: bool = False, key: str = "--out") -> Path:
    """Refuse a `folder` the rule above does not let `command` write into (`resume`: this run continues the
    one its own earlier run left there), before any work; OutputError names the folder and `key`."""
    folder = Path(folder)
    try:
        folder.exists()
    except OSError as exc:  # a name longer than the file system takes, ...
        raise OutputError(f"{clipped(str(folder))}: {key}: cannot be a folder ({exc.strerror})") from None
    if folder.exists() and not folder.is_dir():
        raise OutputError(f"{folder}: {key}: is a file, not a folder (choose another {key})")
    if folder.is_dir() and any(folder.iterdir()) and not force:
        owner, evidence = folder_command(folder)
        if owner != command:
            what = f"holds the output of `vmpc {owner}` ({evidence})" if owner else "is not empty"
            raise OutputError(f"{folder}: {key}: {what}; `vmpc {command}` writes only into a new or empty folder"
                              f"{' or one of its own' if resume else ''} (add --force to write into it anyway, "
                              f"or choose another {key})")
        if not resume:
            raise OutputError(f"{folder}: {key}: holds an earlier `vmpc {command}` ({evidence}), which this "
                              f"command would overwrite (add --force to replace it, or choose another {key})")
    return folder
