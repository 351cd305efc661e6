"""docs/tutorial.md, executed: its commands run as written, in order, in a fresh folder, on the real simulator
and the shipped SNA checkpoint (about a minute), and what the prose says they print is what they print."""

from __future__ import annotations

import os
import re
import shlex
from pathlib import Path

import pytest

from vmpc.cli.main import main

pytestmark = pytest.mark.integration

ROOT = Path(__file__).parents[2]
TUTORIAL = ROOT / "docs" / "tutorial.md"


def tutorial_commands() -> list[str]:
    """The `vmpc ...` lines of the tutorial's fenced code blocks, in order."""
    commands, in_block = [], False
    for line in TUTORIAL.read_text().splitlines():
        if line.startswith("```"):
            in_block = not in_block
        elif in_block and line.startswith("vmpc "):
            commands.append(line)
    return commands


def test_the_tutorial_runs_as_written(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("MUJOCO_GL", os.environ.get("MUJOCO_GL", "egl"))
    (tmp_path / "recipes").symlink_to(ROOT / "recipes")  # the commands name recipes from the repository root
    monkeypatch.chdir(tmp_path)
    scene, validate, show, run = tutorial_commands()
    text = TUTORIAL.read_text()

    assert main(shlex.split(scene)[1:]) == 0
    printed = capsys.readouterr().out
    assert "  cube  top centre (21.3, 44.0)  visible" in printed and "  cube  top centre (21.3, 44.0)  visible" in text
    assert (tmp_path / "runs" / "tutorial-scene" / "scene.png").is_file()
    line = re.search(r"^  --set '(task=\{.*\})'$", printed, re.M).group(1)  # the scene's own line validates too
    assert main(["validate", "recipes/sna_expdist.yaml", "--set", line]) == 0

    assert main(shlex.split(validate)[1:]) == 0
    assert capsys.readouterr().out.startswith("recipes/sna_expdist.yaml: ok (")
    # the refusal the tutorial shows for a goal off the table
    off = re.search(r"Try a goal off the table, `--set '(task\.goals=\[\[21, 60\]\])'`", text).group(1)
    documented = re.search(r"`(task\.goals: goal 0 \(21, 60\) is where the arm cannot push 'cube' to: )\.\.\.`",
                           text).group(1)
    assert main([*shlex.split(validate)[1:], "--set", off]) == 2
    assert capsys.readouterr().err.startswith(f"vmpc: error: recipes/sna_expdist.yaml: {documented}")

    assert main(shlex.split(show)[1:]) == 0
    shown = capsys.readouterr()
    assert shown.err.startswith("recipes/sna_expdist.yaml: ok (")
    (tmp_path / "mine.yaml").write_text(shown.out)  # what --show prints is a recipe that validates
    assert main(["validate", "mine.yaml"]) == 0

    assert main(shlex.split(run)[1:]) == 0
    printed = capsys.readouterr().out
    assert "report: runs/tutorial-run/index.html" in printed
    assert (tmp_path / "runs" / "tutorial-run" / "index.html").is_file()
    assert main(["report", "runs/tutorial-run"]) == 0  # the rebuild the tutorial offers
