"""What a command says, and where it is kept: `-q` / `-v` (how much it prints) and the log.txt of the folder
it writes (everything it printed on stdout and stderr, a progress bar by its final state).

`vmpc.cli.main` opens one `CommandLog` around every command; `vmpc.outputs.claim`, the one place a command
makes its folder, tells it the folder (`folder_claimed`), and from then on the log is written there, the
lines printed before it first. A command that fails leaves no folder it created itself and wrote nothing
into but recipe.yaml and this log: a failed start leaves nothing behind.
"""

from __future__ import annotations

import logging
import os
import shutil
import sys
import time
from pathlib import Path

LOG_FILE = "log.txt"
QUIET, NORMAL, VERBOSE = -1, 0, 1
# what a command writes into its folder before its first result: a folder holding no more is removed on failure
START_FILES = frozenset({"recipe.yaml", LOG_FILE})

_current: CommandLog | None = None


def verbosity() -> int:
    """QUIET, NORMAL or VERBOSE: the running command's (NORMAL outside a command, e.g. in a library call)."""
    return NORMAL if _current is None else _current.verbosity


def show_progress() -> bool:
    """Whether progress bars are drawn: not with -q."""
    return verbosity() > QUIET


def folder_claimed(folder: Path, created: list[Path], resume: bool) -> None:
    """`folder` is the running command's output folder (`created`: the folders made for it, outermost first;
    `resume`: a log.txt already there is continued, not replaced)."""
    if _current is not None:
        _current.attach(Path(folder), created, resume)


class _Lines:
    """A stream's text cut into lines as a terminal would show them: a carriage return starts the line
    again, so a progress bar's line is kept in its last state."""

    def __init__(self):
        self.lines: list[str] = []
        self.partial = ""
        self.file = None

    def write(self, text: str) -> None:
        *complete, self.partial = (self.partial + text).split("\n")
        for line in complete:
            self._keep(line)

    def _keep(self, line: str) -> None:
        line = line.rsplit("\r", 1)[-1].rstrip()
        if self.file is None:
            self.lines.append(line)
        else:
            self.file.write(line + "\n")
            self.file.flush()

    def open(self, path: Path, append: bool) -> None:
        self.file = open(path, "a" if append else "w", encoding="utf-8")  # noqa: SIM115 (closed by close())
        for line in self.lines:
            self.file.write(line + "\n")
        self.file.flush()
        self.lines = []

    def close(self) -> None:
        if self.partial.rsplit("\r", 1)[-1].strip():
            self._keep(self.partial)
        self.partial = ""
        if self.file is not None:
            self.file.close()
            self.file = None


class _Tee:
    """A text stream (sys.stdout, sys.stderr) that also hands what it is given to `lines`; everything else
    (isatty, fileno, encoding) is the stream's own, so progress bars draw as before."""

    def __init__(self, stream, lines: _Lines):
        self._stream, self._lines = stream, lines

    def write(self, text: str) -> int:
        self._lines.write(text)
        return self._stream.write(text)

    def __getattr__(self, name):
        return getattr(self._stream, name)


class _Handler(logging.Handler):
    """The `vmpc` loggers' lines on the current stderr, above a progress bar being drawn."""

    def emit(self, record: logging.LogRecord) -> None:
        from tqdm import tqdm  # lazy: `vmpc --help` needs no tqdm

        prefix = "warning: " if record.levelno >= logging.WARNING else ""
        tqdm.write(prefix + self.format(record), file=sys.stderr)


class CommandLog:
    """One command's output: its verbosity (-q: no progress bars and no progress lines, the results,
    warnings and errors only; -v: debug lines too, e.g. every plan's timing) and its folder's log.txt."""

    def __init__(self, verbosity: int = NORMAL, header: str = ""):
        self.verbosity = verbosity
        self.header = header
        self.lines = _Lines()
        self.folder: Path | None = None
        self.created: list[Path] = []
        self._saved = None

    def __enter__(self) -> CommandLog:
        global _current
        if self.header:
            self.lines.write(f"# {self.header}  ({time.strftime('%Y-%m-%d %H:%M:%S')})\n")
        logger = logging.getLogger("vmpc")
        handler = _Handler()
        self._saved = (_current, sys.stdout, sys.stderr, logger.level, logger.propagate, handler)
        sys.stdout, sys.stderr = _Tee(sys.stdout, self.lines), _Tee(sys.stderr, self.lines)
        logger.addHandler(handler)
        logger.setLevel({QUIET: logging.WARNING, VERBOSE: logging.DEBUG}.get(self.verbosity, logging.INFO))
        logger.propagate = False
        _current = self
        return self

    def attach(self, folder: Path, created: list[Path], resume: bool) -> None:
        if self.folder is not None:  # one log a command: in the first folder it claims
            return
        self.folder, self.created, self._append = folder, created, resume
        self._claimed_at = time.time()
        if created:  # a folder of its own: the log is written as it goes
            self.lines.open(folder / LOG_FILE, append=resume)
        # a folder that was there (resumed, or --force): the log is added when the command ends, and not at all
        # when it fails before writing anything there, so a refused command leaves the folder as it was

    def _wrote_into_folder(self) -> bool:
        return any(path.name != LOG_FILE and path.stat().st_mtime >= self._claimed_at
                   for path in self.folder.rglob("*") if path.is_file())

    def close(self, failed: bool) -> None:
        """Restore the streams; after a failure remove the folder this command made and wrote no result into."""
        global _current
        if self._saved is None:
            return
        previous, sys.stdout, sys.stderr, level, propagate, handler = self._saved
        self._saved = None
        _current = previous
        logger = logging.getLogger("vmpc")
        logger.removeHandler(handler)
        logger.setLevel(level)
        logger.propagate = propagate
        if self.folder is not None and not self.created and self.folder.is_dir() \
                and (not failed or self._wrote_into_folder()):
            self.lines.open(self.folder / LOG_FILE, append=self._append)
        self.lines.close()
        if failed and self.created and self.folder is not None and self.folder.is_dir() \
                and {p.name for p in self.folder.iterdir()} <= START_FILES:
            shutil.rmtree(self.folder)
            for parent in reversed(self.created[:-1]):  # the parents made for it, if nothing else is there
                if parent.is_dir() and not any(parent.iterdir()):
                    os.rmdir(parent)

    def __exit__(self, kind, error, traceback) -> None:
        self.close(failed=kind is not None)
