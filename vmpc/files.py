"""Crash-safe file writes, the one way the project writes a file that must never be left half-written.

A file is written under a temporary name beside its final one ("<final name>.<pid>.tmp", git-ignored by the
repository's *.tmp rule), flushed to disk, renamed over the final name in one atomic step, and the rename
itself made durable (the folder fsynced). A crash leaves the old file or the new one, plus at most a
temporary file that a later run may remove (`vmpc.data.shards.remove_temp_files` for dataset folders).
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable
from pathlib import Path
from typing import BinaryIO

TEMP_SUFFIX = ".tmp"


def temp_path(final: Path) -> Path:
    """The temporary name `final` is written under by this process."""
    final = Path(final)
    return final.with_name(f"{final.name}.{os.getpid()}{TEMP_SUFFIX}")


def fsync_dir(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def commit(temp: Path, final: Path) -> None:
    """Make a fully written temporary file durable, then give it its final name in one atomic step."""
    fd = os.open(temp, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)
    os.replace(temp, final)
    fsync_dir(Path(final).parent)


def write_atomic(path: Path, write: Callable[[BinaryIO], object]) -> Path:
    """Write `path` with write(f) on a binary file object, atomically (see the module docstring); the
    folder is created if needed. On an error the temporary file is removed and the old file kept."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    temp = temp_path(path)
    try:
        with open(temp, "wb") as f:
            write(f)
        commit(temp, path)
    except BaseException:
        temp.unlink(missing_ok=True)
        raise
    return path


def write_text_atomic(path: Path, text: str) -> Path:
    return write_atomic(path, lambda f: f.write(text.encode()))


def write_json_atomic(path: Path, value, indent: int = 1, sort_keys: bool = False) -> Path:
    """`value` as JSON (and a final newline), atomically."""
    return write_text_atomic(path, json.dumps(value, indent=indent, sort_keys=sort_keys) + "\n")
