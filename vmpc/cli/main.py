"""The `vmpc` console script.

Every subcommand imports its implementation on demand, so `vmpc --help`, `vmpc list` and `vmpc validate` stay
light (neither robosuite nor mujoco is imported by them, except to reset an explicit task's scene). User errors
(VmpcError) and usage errors print one line and exit 2. What a command prints is also kept in the folder it
writes (vmpc.runtime.log).
"""

from __future__ import annotations

import argparse
import shlex
import sys
import textwrap

from vmpc import __version__
from vmpc.config import KINDS, resolve_target
from vmpc.errors import VmpcError, clipped
from vmpc.recipe import load_recipe
from vmpc.registry import registry
from vmpc.runtime.log import QUIET, VERBOSE, CommandLog
from vmpc.runtime.malloc import keep_freed_memory

EXIT_USER_ERROR = 2
EXIT_STATUS = ("Exit status: 0 done; 2 bad input (a recipe key, an option, a folder), in one line naming the file "
               "and the key to change; 130 interrupted.")
HELP_WIDTH = 100  # the epilogs' text, wrapped (their examples are kept on one line, to copy)
USAGE_ERROR_CHARS = 240  # argparse's message names the option and repeats what was typed


class Parser(argparse.ArgumentParser):
    """argparse whose usage errors are one line, like every other vmpc error (argparse prints the usage
    block first); subcommand parsers are of this class too. --help is argparse's own."""

    def error(self, message: str):
        self.exit(EXIT_USER_ERROR, f"vmpc: error: {clipped(message, USAGE_ERROR_CHARS)} "
                                   f"(see `{self.prog} --help`)\n")


def _verbosity_args(p: argparse.ArgumentParser, default=0) -> None:
    """-q / -v, before the command or after it (a subcommand's are SUPPRESS: not given, the top level's stand)."""
    group = p.add_mutually_exclusive_group()
    group.add_argument("-q", "--quiet", dest="verbosity", action="store_const", const=QUIET, default=default,
                       help="no progress bars or progress lines: the results, warnings and errors only")
    group.add_argument("-v", "--verbose", dest="verbosity", action="store_const", const=VERBOSE, default=default,
                       help="more detail, e.g. every plan's timing")


def _epilog(example: str, exit_status: str = EXIT_STATUS) -> str:
    return f"Example: {example}\n\n{textwrap.fill(exit_status, HELP_WIDTH)}"


def _command(sub, name: str, summary: str, description: str, example: str,
             exit_status: str = EXIT_STATUS) -> argparse.ArgumentParser:
    """A subcommand with a one-line summary (in `vmpc --help`), a description, an example that changes something
    and its exit statuses."""
    p = sub.add_parser(name, help=summary, description=f"{summary[0].upper()}{summary[1:]}. {description}",
                       epilog=_epilog(example, exit_status),
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    _verbosity_args(p, argparse.SUPPRESS)
    return p


FORCE_HELP = ("write into --out even if it is not new, empty, or this command's own folder that it resumes "
              "(what is there may be replaced)")


def _out_args(p: argparse.ArgumentParser, out: str, force: str = FORCE_HELP) -> None:
    """--out (`out`: what the folder holds) and --force: the one rule of vmpc.outputs, on every command."""
    p.add_argument("--out", default=None, help=out)
    p.add_argument("--force", action="store_true", help=force)


def _recipe_args(p: argparse.ArgumentParser, example: str, out: str | None = None,
                 episodes: str | None = None, force: str = FORCE_HELP) -> None:
    """The options of a recipe command: the recipe (`example`), --out (`out`: what it means for this command,
    None: no --out) with --force (`force`: its help) and --set; `episodes` (its help text) adds
    --episodes/--workers."""
    p.add_argument("recipe", help=f"YAML recipe, e.g. {example}")
    if out:
        _out_args(p, out, force)
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY.PATH=VALUE",
                   help="override a recipe value (repeatable), validated like the file")
    if episodes:
        p.add_argument("--episodes", type=int, default=None, help=episodes)
        p.add_argument("--workers", type=int, default=None, help="worker processes (default: the recipe's)")


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(
        prog="vmpc", description="Visual model-predictive control with action-conditioned video prediction.",
        epilog=_epilog("vmpc -q run recipes/sna_expdist.yaml --set task.index=3",
                       f"-q and -v go before or after the command. {EXIT_STATUS}"),
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--version", action="version", version=f"vmpc {__version__}")
    _verbosity_args(parser)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")

    p = _command(sub, "list", "list installed components by kind, and plugins that failed to load",
                 "Every component the `vmpc` entry-point group provides: name, distribution, version, description.",
                 "vmpc list --kind predictor")
    p.add_argument("--kind", default=None, choices=KINDS, help="only this kind")
    p.set_defaults(func="vmpc.cli.main:cmd_list")

    p = _command(sub, "validate", "validate a recipe without running anything",
                 "Checks every section and option, that the components agree, the task's suite, index and "
                 "objects, an explicit task's scene (reset, nothing stepped: each designated pixel on its object, "
                 "each goal where the arm can push it), a training recipe's dataset folder, and a suite recipe's "
                 "methods (recursively, checkpoints included).", "vmpc validate recipes/bench/push-seen.yaml")
    _recipe_args(p, "recipes/sna_expdist.yaml")
    p.add_argument("--show", action="store_true",
                   help="print the recipe as it will run (`extends:` bases merged, overrides and defaults applied) on "
                        "stdout, and the ok line on stderr")
    p.set_defaults(func="vmpc.cli.main:cmd_validate")

    p = _command(sub, "collect", "collect random pushing episodes into HDF5 shards (resumable)",
                 "Kill it and run the same command again to continue where it stopped. With collect.planner, its "
                 "predictor's planning steps are compiled (many plans pay the compile back) unless the recipe "
                 "sets predictor.compile: false.",
                 "vmpc collect recipes/collect_push.yaml --episodes 200 --workers 2")
    _recipe_args(p, "recipes/collect_push.yaml", out="dataset folder (default: the recipe's collect.out)",
                 episodes="number of episodes (default: the recipe's)")
    p.set_defaults(func="vmpc.cli.collect:main_collect", needs_recipe=True)

    p = _command(sub, "data", "dataset tools", "Subcommands: check.", "vmpc data check data/push-seen")
    data_sub = p.add_subparsers(dest="data_command", metavar="DATA_COMMAND")
    q = data_sub.add_parser("check", help="verify a dataset folder and print its statistics",
                            description="Verify every shard of a dataset folder (checksums, shapes) and print "
                                        "its statistics.",
                            epilog=_epilog("vmpc data check data/push-seen"),
                            formatter_class=argparse.RawDescriptionHelpFormatter)
    _verbosity_args(q, argparse.SUPPRESS)
    q.add_argument("dir", help="dataset folder (with manifest.json)")
    q.set_defaults(func="vmpc.cli.collect:main_data_check")
    p.set_defaults(subparser=p)

    p = _command(sub, "train", "train a video predictor (also under torchrun)",
                 "The final checkpoint goes to the run folder's predictor.pt unless train.output names a path; "
                 "an existing checkpoint is overwritten only with --force. SIGTERM or Ctrl-C saves a resumable "
                 "state. The validation roll-outs are compiled unless the recipe sets predictor.compile: false.",
                 "vmpc train recipes/train_sna.yaml --iterations 3000 --set train.batch_size=16",
                 EXIT_STATUS.replace("; 130 interrupted.", "; 128 + the signal's number when SIGTERM or Ctrl-C "
                                                           "stopped it (its state saved: add --resume)."))
    _recipe_args(p, "recipes/train_sna.yaml",
                 out="run folder: logs, resumable state, GIFs (default runs/<name>-<time>/; with --resume: the "
                     "newest run of this recipe)", force="overwrite an existing final checkpoint (train.output or "
                     "the run folder's predictor.pt, with --resume too), and write into a folder that is not a "
                     "training run's")
    p.add_argument("--data", default=None, help="dataset folder (default: the recipe's train.data)")
    p.add_argument("--iterations", type=int, default=None, help="total training iterations")
    p.add_argument("--resume", action="store_true", help="continue from the last checkpoint in --out")
    p.set_defaults(func="vmpc.cli.train:main_train", needs_recipe=True)

    p = _command(sub, "run", "run visual MPC on one task and write a run folder with a report",
                 "Plans, executes and replans on the recipe's task, then writes metrics.json, an episode GIF, the "
                 "plans and index.html. Plans eager (one episode does not pay a compile back) unless the recipe "
                 "sets predictor.compile: true.",
                 "vmpc run recipes/sna_expdist.yaml --set task.index=3 --out runs/push-seen-03")
    _recipe_args(p, "recipes/sna_expdist.yaml", out="run folder (default runs/<name>-<time>/)")
    p.add_argument("--threads", type=int, default=None,
                   help="torch CPU threads (default: the cores other processes leave free, measured as it starts and "
                        "before every plan; at least 1)")
    p.set_defaults(func="vmpc.cli.run:main_run", needs_recipe=True)

    p = _command(sub, "bench", "run a benchmark suite for several methods (resumable)",
                 "Every method on every task of the suite; rerun the same command to resume. The predictors' "
                 "planning steps are compiled (many plans pay the compile back) unless a method's recipe sets "
                 "predictor.compile: false.",
                 "vmpc bench recipes/bench/push-seen.yaml --episodes 4 --workers 2")
    _recipe_args(p, "recipes/bench/push-seen.yaml",
                 out="results folder (default: the recipe's bench.out, or runs/<name>-<time>/)",
                 episodes="limit the number of tasks per method")
    p.set_defaults(func="vmpc.cli.bench:main_bench", needs_recipe=True)

    p = _command(sub, "compare", "read benchmark folders of one suite side by side, against a reference",
                 "Merges the episode records of several `vmpc bench` folders and prints, per method, its mean "
                 "final distance and improvement, its share of the reference's improvement and its final "
                 "distance over the baseline's, each over the tasks the two share.",
                 "vmpc compare docs/results/v2/push-seen-behind/refs docs/results/v2/push-seen-behind/oracle "
                 "docs/results/v2/push-seen-behind/icem --group icem-seeds=sna-icem,sna-icem-s100 --against random")
    p.add_argument("folders", nargs="+", help="benchmark folders (each with episodes/<method>/NNN.json)")
    p.add_argument("--reference", default=None,
                   help="method whose improvement the shares divide by (default: oracle-expdist, if present)")
    p.add_argument("--baseline", default=None,
                   help="method whose final distance the ratios divide by (default: random, if present)")
    p.add_argument("--group", action="append", metavar="NAME=METHOD,...",
                   help="pool methods (one planner under several seeds) into one more row: per task the mean "
                        "over its members (repeatable)")
    p.add_argument("--against", default=None, metavar="METHOD",
                   help="add a paired column: per task, each row's final distance minus this method's "
                        "(or group's)")
    _out_args(p, "folder for compare.json, compare.md and compare.png")
    p.set_defaults(func="vmpc.cli.compare:main_compare")

    p = _command(sub, "probe", "probe trained predictors on scripted held-out episodes",
                 "follow, occlusion and stays-put, each in the env the checkpoint's training data came from.",
                 "vmpc probe stays-put checkpoints/sna-push64.pt --episodes 4")
    p.add_argument("probe", choices=["follow", "occlusion", "stays-put"],
                   help="follow: does a pushed object's pixel distribution move with it; occlusion: does a "
                        "resting pixel's probability come back after the lifted arm passes over it; stays-put: "
                        "how far does an untouched object's pixel drift, open and closed loop")
    p.add_argument("checkpoints", nargs="+", help="predictor checkpoints (.pt), e.g. checkpoints/sna-push64.pt")
    p.add_argument("--episodes", type=int, default=8, help="scripted episodes (default 8)")
    p.add_argument("--steps", type=int, default=14,
                   help="recorded steps per episode (default 14: 13 predicted after 2 context frames)")
    p.add_argument("--object-set", default=None, choices=["seen", "unseen"],
                   help="objects of the scenes (default: those of the checkpoint's training data)")
    p.add_argument("--tracking", default=None, choices=["appearance", "colour"],
                   help="stays-put: the camera tracker of its tracked closed loop, as mpc.pixel_tracking "
                        "(default appearance)")
    p.add_argument("--threads", type=int, default=1, help="torch threads (default 1)")
    _out_args(p, "folder for <probe>.json (and <probe>.png for occlusion, stays-put)")
    p.set_defaults(func="vmpc.cli.probe:main_probe")

    p = _command(sub, "scene", "show a scene's first image with a pixel grid and where its objects are",
                 "To choose designated pixels and goals for an explicit task: prints each object's pixel and a "
                 "task line to paste, and writes scene.png and scene.json.",
                 "vmpc scene recipes/expert.yaml --seed 3 --objects cube,cylinder")
    _recipe_args(p, "recipes/expert.yaml (its env: section builds the scene)",
                 out="folder for scene.png and scene.json (default runs/scene-<seed>/)")
    p.add_argument("--seed", type=int, default=None, help="scene seed (default: the recipe's task)")
    p.add_argument("--objects", default=None, help="comma-separated objects of the scene, e.g. cube,cylinder "
                                                   "(default: the env's choice for the seed)")
    p.set_defaults(func="vmpc.cli.scene:main_scene", needs_recipe=True)

    p = _command(sub, "report", "(re)build the HTML report of a run folder",
                 "From its episode.npz and metrics.json; prints where index.html is and how to open it.",
                 "vmpc report runs/sna-expdist-20261216-120000")
    p.add_argument("run_dir", help="a folder written by `vmpc run`")
    p.set_defaults(func="vmpc.cli.report:main_report")
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        (getattr(args, "subparser", None) or parser).print_help()  # `vmpc data`: the data commands' help
        return EXIT_USER_ERROR if args.command else 0

    keep_freed_memory()  # planning, training and collection reuse their freed buffers (see vmpc/runtime/malloc.py)
    command_line = "vmpc " + shlex.join(sys.argv[1:] if argv is None else argv)
    with CommandLog(args.verbosity, command_line) as log:  # log.txt in the folder the command writes
        code = _dispatch(args, command_line)
        log.close(failed=code != 0)
        return code


def _dispatch(args, command_line: str) -> int:
    try:
        func = resolve_target(args.func)
        if getattr(args, "needs_recipe", False):
            recipe = load_recipe(args.recipe, args.overrides)
            recipe.command = command_line
            return int(func(recipe, args) or 0)
        return int(func(args) or 0)
    except VmpcError as exc:
        print(f"vmpc: error: {str(exc).splitlines()[0] if str(exc) else type(exc).__name__}", file=sys.stderr)
        return EXIT_USER_ERROR
    except KeyboardInterrupt:
        print("vmpc: interrupted", file=sys.stderr)
        return 130


def cmd_list(args) -> int:
    reg = registry()
    kinds = [args.kind] if args.kind else list(KINDS)
    for kind in kinds:
        entries = sorted((e for (k, _), e in reg.entries.items() if k == kind), key=lambda e: e.name)
        print(f"{kind}s:" if entries else f"{kind}s: (none)")
        width = max((len(e.name) for e in entries), default=0)
        origin_width = max((len(f"{e.dist} {e.version}") for e in entries), default=0)
        for e in entries:
            print(f"  {e.name:<{width}}  {e.dist + ' ' + e.version:<{origin_width}}  {e.description}")
    for msg in reg.duplicates:
        print(f"error: {msg}")
    if reg.failed:
        print("failed to load:")
        for dist, ep, err in reg.failed:
            print(f"  {dist} ({ep}): {err}")
    return EXIT_USER_ERROR if reg.duplicates else 0


def cmd_validate(args) -> int:
    recipe = load_recipe(args.recipe, args.overrides)
    if "task" in recipe.data or "mpc" in recipe.data:  # a `vmpc run` recipe: do its components agree?
        from vmpc.planning.validation import check_recipe  # lazy: torch

        check_recipe(recipe)
    if "bench" in recipe.data:  # a suite recipe: its suite and every method recipe, recursively
        from vmpc.evaluation.bench import check_bench_recipe  # lazy: torch

        check_bench_recipe(recipe)
    if "collect" in recipe.data:
        from vmpc.data.collect import check_collect_recipe  # lazy: torch

        check_collect_recipe(recipe)
    if "train" in recipe.data:
        from vmpc.training.train import check_train_recipe  # lazy: torch

        check_train_recipe(recipe)
    show = getattr(args, "show", False)
    if show:  # the recipe alone on stdout, so `> FILE` writes a recipe that validates and runs as shown
        import yaml

        print(yaml.safe_dump(recipe.data, sort_keys=False), end="")
    sections = [s for s in recipe.data if isinstance(recipe.data[s], dict)]
    print(f"{recipe.path}: ok ({', '.join(sections)})", file=sys.stderr if show else sys.stdout)
    return 0


if __name__ == "__main__":
    sys.exit(main())
