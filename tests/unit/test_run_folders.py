"""What a command leaves in its folder: the scene seed named as such in metrics.json, the log beside the
results, nothing at all when it fails before its first step; and the CLI's -q / -v and help texts."""

import argparse
import json
import logging
import os
import shlex
import sys
from pathlib import Path

import pytest
from test_report import hand_made_episode
from tqdm import tqdm

from vmpc.cli.main import main
from vmpc.errors import VmpcError
from vmpc.planning.episode import save_episode
from vmpc.recipe import load_recipe
from vmpc.reporting import report
from vmpc.runtime import compiling
from vmpc.runtime.log import show_progress

ROOT = Path(__file__).parents[2]


def test_metrics_name_the_scene_seed_and_the_report_reads_old_records_too(tmp_path):
    save_episode(hand_made_episode(), tmp_path)  # its task's scene seed is 11
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert metrics["scene_seed"] == 11 and "seed" not in metrics  # the recipe's `seed` is the planner's
    assert "scene seed 11," in report.build_run_report(tmp_path).read_text()
    metrics["seed"] = metrics.pop("scene_seed") - 4  # a record written before the rename
    (tmp_path / "metrics.json").write_text(json.dumps(metrics))
    assert "scene seed 7," in report.build_run_report(tmp_path).read_text()


RANDOM = str(ROOT / "recipes" / "random.yaml")


def _fake_run(steps: int, fail: VmpcError | None = None):
    """A `vmpc run` handler that claims its folder as the real one does, draws a progress bar over `steps`
    steps, warns, and then fails with `fail` or prints its result line."""

    def main_run(recipe, args):
        folder = recipe.run_dir(args.out, command="run", force=args.force)
        for _ in tqdm(range(steps), desc="steps", file=sys.stderr, disable=not show_progress()):
            pass
        print("recipe.yaml: warning: a warning the log keeps", file=sys.stderr)  # as Planner warns
        logging.getLogger("vmpc.test").warning("a logged warning")
        logging.getLogger("vmpc.test").debug("a verbose line")
        if fail is not None:
            raise fail
        (folder / "episode.npz").write_bytes(b"")
        print("result: 1.00 px")

    return main_run


def test_a_commands_output_is_kept_in_its_folder(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr("vmpc.cli.run.main_run", _fake_run(steps=7))
    out = tmp_path / "run"
    assert main(["run", RANDOM, "--out", str(out)]) == 0
    printed = capsys.readouterr()
    log = (out / "log.txt").read_text().splitlines()
    assert log[0].startswith(f"# vmpc run {RANDOM} --out {out}  (")  # the command line, then what it printed
    assert [line for line in log if line.startswith("steps:")] == [next(
        line for line in printed.err.replace("\r", "\n").splitlines()[::-1] if line.startswith("steps:"))]
    assert "7/7" in next(line for line in log if line.startswith("steps:"))  # the bar's final state, once
    assert "recipe.yaml: warning: a warning the log keeps" in log and log[-1] == "result: 1.00 px"
    assert "warning: a logged warning" in log
    assert "a verbose line" not in printed.err + "".join(log)
    assert printed.out == "result: 1.00 px\n"


def test_quiet_draws_no_bar_and_verbose_adds_detail_before_or_after_the_command(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr("vmpc.cli.run.main_run", _fake_run(steps=3))
    assert main(["-q", "run", RANDOM, "--out", str(tmp_path / "q")]) == 0
    quiet = capsys.readouterr()
    assert "steps:" not in quiet.err and "a warning the log keeps" in quiet.err and quiet.out == "result: 1.00 px\n"
    assert main(["run", "-v", RANDOM, "--out", str(tmp_path / "v")]) == 0
    assert "a verbose line" in capsys.readouterr().err
    assert "a verbose line" in (tmp_path / "v" / "log.txt").read_text()
    with pytest.raises(SystemExit) as exit_status:  # one or the other
        main(["run", "-q", "-v", RANDOM])
    assert exit_status.value.code == 2
    assert "-v/--verbose: not allowed with argument -q/--quiet" in capsys.readouterr().err


@pytest.mark.parametrize("out", ["run", "new/parents/run"])
def test_a_command_that_fails_before_its_first_step_leaves_no_folder(tmp_path, monkeypatch, capsys, out):
    monkeypatch.setattr("vmpc.cli.run.main_run", _fake_run(steps=2, fail=VmpcError("env: the scene fell apart")))
    assert main(["run", RANDOM, "--out", str(tmp_path / out)]) == 2
    assert capsys.readouterr().err.endswith("vmpc: error: env: the scene fell apart\n")
    assert list(tmp_path.iterdir()) == []  # neither the run folder nor the parents made for it


def test_a_failure_removes_no_folder_the_command_did_not_make_nor_one_with_results(tmp_path, monkeypatch):
    (tmp_path / "mine").mkdir()  # the user's, empty
    monkeypatch.setattr("vmpc.cli.run.main_run", _fake_run(steps=1, fail=VmpcError("stopped")))
    assert main(["run", RANDOM, "--out", str(tmp_path / "mine")]) == 2
    assert sorted(p.name for p in (tmp_path / "mine").iterdir()) == ["log.txt", "recipe.yaml"]

    def fails_after_a_result(recipe, args):
        folder = recipe.run_dir(args.out, command="run")
        (folder / "episode.npz").write_bytes(b"")  # what ran is kept, e.g. for its report
        raise VmpcError("the second plan was not finite")

    monkeypatch.setattr("vmpc.cli.run.main_run", fails_after_a_result)
    assert main(["run", RANDOM, "--out", str(tmp_path / "partial")]) == 2
    log = (tmp_path / "partial" / "log.txt").read_text()
    assert log.endswith("vmpc: error: the second plan was not finite\n")


def test_a_non_empty_out_is_refused_in_one_line_and_left_as_it_was(tmp_path, capsys):
    (tmp_path / "episode.npz").write_bytes(b"earlier")
    assert main(["run", RANDOM, "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--out: holds an earlier `vmpc run` (episode.npz)" in err and "--force" in err
    assert [p.name for p in tmp_path.iterdir()] == ["episode.npz"]


def test_compile_is_the_commands_choice_unless_the_recipe_says(monkeypatch):
    monkeypatch.delenv(compiling.ENV_VAR, raising=False)
    assert compiling.compiles(None) is False  # outside a command (and in `vmpc run`): eager
    with compiling.compile_by_default(True):
        assert compiling.compiles(None) is True and compiling.compiles(False) is False
        with compiling.compile_by_default(False):
            assert compiling.compiles(None) is False and compiling.compiles(True) is True
        assert compiling.compiles(None) is True
    assert compiling.ENV_VAR not in os.environ  # what spawned workers inherit, and only while it runs


def test_a_checkpoints_stored_compile_does_not_decide(monkeypatch):
    """The shipped checkpoints store compile: true (the old default); a recipe that leaves it unset gets the
    command's choice, one that sets it gets its own."""
    from vmpc_predictors.config import Config

    from vmpc.weights import resolve_config

    stored = {**Config().model_dump(mode="json"), "compile": True, "inference_chunk": 20}
    ckpt = {"config": stored}
    unset = resolve_config(Config, Config(checkpoint="x.pt"), ckpt, "x.pt")
    assert unset.compile is None and unset.inference_chunk == 20  # other runtime fields: still the stored ones
    assert resolve_config(Config, Config(checkpoint="x.pt", compile=False), ckpt, "x.pt").compile is False


def test_collect_compiles_its_planner_by_default(tmp_path, monkeypatch, capsys):
    seen = []

    def collect(env, config, policy=None, progress=True):
        seen.append(compiling.compiles(None))
        return {}

    monkeypatch.setattr("vmpc.cli.collect.collect", collect)
    monkeypatch.setattr("vmpc.cli.collect.format_summary", lambda summary: "collected")
    assert main(["collect", str(ROOT / "recipes" / "collect_push.yaml"), "--out", str(tmp_path / "data")]) == 0
    assert seen == [True] and compiling.ENV_VAR not in os.environ


def _subcommands(parser):
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    for name, sub in action.choices.items():
        yield name, sub
        if any(isinstance(a, argparse._SubParsersAction) for a in sub._actions):
            yield from ((f"{name} {n}", s) for n, s in _subcommands(sub))


def test_every_help_states_exit_status_2_and_its_example_changes_something():
    from vmpc.cli.main import build_parser

    parser = build_parser()
    epilogs = {"vmpc": parser.epilog, **{name: sub.epilog for name, sub in _subcommands(parser)}}
    for name, epilog in epilogs.items():
        assert "Exit status: 0 done; 2 bad input" in " ".join(epilog.split()), name
        assert "-q, --quiet" in (parser if name == "vmpc" else dict(_subcommands(parser))[name]).format_help()
    example = shlex.split(epilogs["run"].splitlines()[0].removeprefix("Example: "))
    recipe = load_recipe(example[2])
    changed = load_recipe(example[2], [v for k, v in zip(example, example[1:], strict=False) if k == "--set"])
    assert changed.data["task"] != recipe.data["task"]  # not the recipe's own task again
    compare = shlex.split(epilogs["compare"].splitlines()[0].removeprefix("Example: "))
    folders = [w for w in compare[2:] if "/" in w]
    assert len(folders) == 3 and all((ROOT / f / "results.json").is_file() for f in folders)
    descriptions = {name: sub.description for name, sub in _subcommands(parser)}
    assert "Plans eager" in descriptions["run"] and "predictor.compile: true" in descriptions["run"]
    for name in ("bench", "collect", "train"):
        assert "compiled" in descriptions[name] and "predictor.compile: false" in descriptions[name], name


def test_the_compare_example_runs(monkeypatch, capsys):
    from vmpc.cli.main import build_parser

    monkeypatch.chdir(ROOT)
    epilog = dict(_subcommands(build_parser()))["compare"].epilog
    example = shlex.split(epilog.splitlines()[0].removeprefix("Example: "))
    assert main(example[1:]) == 0
    assert "| icem-seeds |" in capsys.readouterr().out


def test_a_refused_command_leaves_an_existing_folder_untouched(tmp_path):
    from vmpc.outputs import claim
    from vmpc.runtime.log import CommandLog

    folder = tmp_path / "earlier"
    folder.mkdir()
    (folder / "manifest.json").write_text("{}")  # an earlier collection's folder
    (folder / "log.txt").write_text("the earlier run's log\n")
    with pytest.raises(RuntimeError):
        with CommandLog(header="vmpc collect again"):
            claim(folder, "collect", resume=True)
            print("checking the folder")
            raise RuntimeError("refused")
    assert (folder / "log.txt").read_text() == "the earlier run's log\n"
    with CommandLog(header="vmpc collect again"):
        claim(folder, "collect", resume=True)
        print("resumed")
        (folder / "shard-00001.h5").write_bytes(b"")
    assert (folder / "log.txt").read_text().startswith("the earlier run's log\n# vmpc collect again")
    assert "resumed" in (folder / "log.txt").read_text()
