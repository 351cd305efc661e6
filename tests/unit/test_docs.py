"""Every `vmpc` command line the README and docs/ show: it parses with the real command-line parser, its
recipe loads (every --set validated like the file), a run recipe passes `vmpc run`'s pre-simulation checks,
and the checkpoints and folders it reads are in the repository. Running them all would take hours (training,
benchmarks); what a reader copies must at least be a command that starts."""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest

ROOT = Path(__file__).parents[2]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
PROMPT = re.compile(r"^\s*(?:\$ )?(?:\.venv/bin/)?(vmpc [a-z].*)$")
# Argument placeholders of a usage line (RECIPE, RUN_DIR, N, ...) and output lines are not commands.
PLACEHOLDER = re.compile(r"\b[A-Z][A-Z_]{1,}\b|\.\.\.|\|")


def doc_commands() -> list[tuple[str, str, str | None]]:
    """(where, command, documented error or None) for each `vmpc ...` line of a fenced code block (a
    `vmpc: error: ...` line right after it is the error the docs say it prints) and each inline span."""
    found = []
    for path in DOCS:
        text = path.read_text()
        lines = text.splitlines()
        in_block, pending = False, ""
        for number, line in enumerate(lines, 1):
            if line.lstrip().startswith("```"):
                in_block, pending = not in_block, ""
                continue
            if not in_block:
                continue
            line = pending + line.split(" #", 1)[0].rstrip()  # trailing comments are prose
            if line.endswith("\\"):
                pending = line[:-1] + " "
                continue
            pending = ""
            match = PROMPT.match(line)
            if match and not match.group(1).startswith("vmpc train:"):  # a command's output line
                following = lines[number] if number < len(lines) else ""
                error = following.removeprefix("vmpc: error: ") if following.startswith("vmpc: error: ") else None
                found.append((f"{path.name}:{number}", match.group(1), error))
        for match in re.finditer(r"`((?:\.venv/bin/)?vmpc [a-z][^`]*)`", text):
            if "/" not in match.group(1):  # prose naming a command (`vmpc run`), not a command line
                continue
            number = text[:match.start()].count("\n") + 1
            found.append((f"{path.name}:{number}", match.group(1).removeprefix(".venv/bin/"), None))
    return [c for c in found if not PLACEHOLDER.search(c[1].replace("vmpc ", "", 1))]


COMMANDS = doc_commands()


def expand_braces(word: str) -> list[str]:
    match = re.search(r"\{([^{}]*)\}", word)
    if not match:
        return [word]
    return [w for part in match.group(1).split(",")
            for w in expand_braces(word[:match.start()] + part + word[match.end():])]


def test_the_docs_show_commands():
    assert len(COMMANDS) >= 30, COMMANDS  # the extraction itself works


@pytest.mark.parametrize(("where", "command", "error"), COMMANDS, ids=[c[0] for c in COMMANDS])
def test_a_documented_command_starts(where, command, error, monkeypatch, capsys):
    from vmpc.cli.main import build_parser, main
    from vmpc.recipe import load_recipe

    argv = shlex.split(command)[1:]
    if error is not None:  # the documented error, word for word, from the repository root
        monkeypatch.chdir(ROOT)
        assert main(argv) == 2, where
        assert capsys.readouterr().err.strip() == f"vmpc: error: {error}", where
        return
    try:
        args = build_parser().parse_args(argv)
    except SystemExit:
        pytest.fail(f"{where}: `{command}` does not parse")
    recipe_path = getattr(args, "recipe", None)
    if recipe_path is not None:
        recipe = load_recipe(ROOT / recipe_path, args.overrides)  # raises with file and key
        if args.command == "run":
            from vmpc.planning.validation import check_recipe

            check_recipe(recipe)
    for pattern in getattr(args, "checkpoints", None) or []:
        for checkpoint in expand_braces(pattern):  # what the shell makes of {a,b} and *
            assert list(ROOT.glob(checkpoint)), f"{where}: {checkpoint} is not in the repository"
    if args.command == "data":
        assert args.dir.startswith("data/"), where  # collected data, created by a documented collect
