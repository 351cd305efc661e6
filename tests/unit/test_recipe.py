"""Recipe validation: two stages, one-line errors naming file and key, exit status 2, nothing executed."""

import re
import time
from pathlib import Path
from types import SimpleNamespace

import pytest

from vmpc.errors import RecipeError
from vmpc.recipe import load_recipe, read_recipe, with_options

GOOD = """\
vmpc: 1
seed: 3
cost: {type: expected-distance}
sampler: {type: hybrid-lift, lift_values: 4}
optimizer: {type: cem, iterations: 3, samples: 200, elites: 10}
"""

# 9 levels of 9 aliases each: 446 bytes that PyYAML alone expands to 9**9 strings (issue 38, F1)
ALIAS_BOMB = "vmpc: 1\na: &a [lol, lol, lol, lol, lol, lol, lol, lol, lol]\n" + "".join(
    f"{b}: &{b} [{', '.join([f'*{a}'] * 9)}]\n" for a, b in zip("abcdefgh", "bcdefghi", strict=True)) + "name: *i\n"

# (recipe text, expected message after "<file>: ")
BAD = [
    ("vmpc: 2\n", "vmpc: unknown schema version 2"),
    ("seed: 1\n", "vmpc: missing schema version"),
    ("vmpc: 1\noptimzer: {type: cem}\n", "optimzer: unknown section (did you mean 'optimizer'?)"),
    ("vmpc: 1\noptimizer: {type: cme}\n", "optimizer.type: unknown optimizer 'cme' (did you mean 'cem'?)"),
    ("vmpc: 1\noptimizer: {iterations: 3}\n", "optimizer.type: missing"),
    ("vmpc: 1\noptimizer: {type: cem, elite: 5}\n", "optimizer.elite: unknown key (did you mean 'elites'?)"),
    ("vmpc: 1\noptimizer: {type: cem, samples: 100, elites: 300}\n",
     "optimizer.elites: must be <= samples (got 300)"),
    ("vmpc: 1\noptimizer: {type: cem, iterations: three}\n", "optimizer.iterations: input should be a valid integer"),
    ("vmpc: 1\noptimizer: {type: cem, samples: -4}\n", "optimizer.samples: input should be greater than"),
    ("vmpc: 1\nsampler: {type: hybrid-lift, lift_values: 0}\n", "sampler.lift_values: input should be greater"),
    ("vmpc: 1\nseed: [1]\n", "seed: must be int (got [1])"),
    ("vmpc: 1\ndevice: gpu\n", "device: must be auto, cpu, cuda or cuda:N (got 'gpu')"),
    ("vmpc: 1\ncost: expected-distance\n", "cost: must be a mapping with a `type:`"),
    ("vmpc: 1\ncost: {type: expected-distance\n", "malformed YAML"),
    ("vmpc: 1\ncost: !!python/object:os.system {}\n", "YAML tags are not allowed"),
    ("- just\n- a list\n", "a recipe must be a mapping of sections (got list)"),
    ("vmpc: 1\npredictor: {type: sna, checkpoint: checkpoints/no-such.pt}\n",
     "predictor.checkpoint: file not found: checkpoints/no-such.pt"),
    ("vmpc: 1\nextends: no-such-base.yaml\n", "extends: file not found: no-such-base.yaml"),
    ("vmpc: 1\nextends: [a.yaml]\n", "extends: must be the path of a recipe file"),
    ("vmpc: 1\nextends: bad.yaml\n", "extends: bad.yaml leads back to a recipe that extends it (a cycle)"),
    ("vmpc: 1\nextends: .\n", "extends: is a folder, not a recipe file: ."),
    ("extends: bad.yaml\n", "vmpc: missing schema version"),
    ("vmpc: 1\nextend: base.yaml\n", "extend: unknown section (did you mean 'extends'?)"),
    # issue 38: the YAML reader's bounds (F1, F2, duplicate keys) and short values in messages
    (ALIAS_BOMB, "line 6: expands to more than 20000 values (aliases expanded)"),
    ("vmpc: 1\nname: " + "[" * 600 + "]" * 600 + "\n", "line 2: nested more than 32 levels deep"),
    ("vmpc: 1\nname: &a [x, *a]\n", "line 2: an alias refers to the list or mapping that contains it"),
    ("vmpc: 1\nseed: 1\nname: x\nseed: 2\n", "line 4: duplicate key 'seed' (first on line 2)"),
    ("vmpc: 1\nseed: 2020-13-45\n", "a value YAML cannot convert (month must be in 1..12)"),
    ("vmpc: 1\nseed: " + "9" * 5000 + "\n", "a value YAML cannot convert (Exceeds the limit"),
    ("vmpc: 1\nseed: " + "x" * 100_000 + "\n", "seed: must be int (got 'xxxxxxxx"),
    ("vmpc: 1\n" + "x" * 1000 + ": 1\n", "xxxxxxxx...: unknown section"),
]


@pytest.mark.parametrize("text,message", BAD, ids=[m.split(":")[0] + f"-{i}" for i, (_, m) in enumerate(BAD)])
def test_bad_recipe_message(tmp_path, text, message):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(RecipeError) as info:
        load_recipe(path)
    msg = str(info.value)
    assert "\n" not in msg and len(msg) < len(str(path)) + 250, msg
    assert msg.startswith(f"{path}: "), msg
    assert message in msg, msg


def test_an_alias_bomb_is_refused_before_it_expands(tmp_path):
    path = tmp_path / "bomb.yaml"
    path.write_text(ALIAS_BOMB.replace("name: *i", "name: [*i, *i, *i]"))  # 3 * 9**9 strings
    start = time.perf_counter()
    with pytest.raises(RecipeError, match="expands to more than"):
        load_recipe(path)
    assert time.perf_counter() - start < 1.0


@pytest.mark.parametrize("item, message", [
    ("name=[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[x]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]", "nested more than 32 levels"),
    ("name={a: 1, a: 2}", "--set name: line 1: duplicate key 'a' (first on line 1)"),
    ("x" * 500 + "=1", "xxxxxxxx...: unknown section"),
    ("\x1b[31mred=1", "\\x1b[31mred: unknown section"),  # no terminal codes in an error line
    ("collect.out=" + "x" * 5000, "collect.out: cannot be a path: xxxxx"),  # found by the fuzzer
])
def test_set_values_are_read_by_the_same_bounded_reader(tmp_path, item, message):
    path = tmp_path / "good.yaml"
    path.write_text(GOOD)
    with pytest.raises(RecipeError) as info:
        load_recipe(path, [item])
    msg = str(info.value)
    assert "\n" not in msg and len(msg) < len(str(path)) + 250 and message in msg, msg


def test_extends_takes_the_base_sections_and_replaces_those_it_writes(tmp_path):
    (tmp_path / "base").mkdir()
    (tmp_path / "base" / "planner.yaml").write_text(GOOD + "mpc: {horizon: 15, steps: 15, execute_steps: 3}\n")
    (tmp_path / "mppi.yaml").write_text("vmpc: 1\nextends: base/planner.yaml\nname: m\nseed: 5\n"
                                        "optimizer: {type: mppi, samples: 50}\n")
    (tmp_path / "more.yaml").write_text("vmpc: 1\nextends: mppi.yaml\nsampler: {type: continuous}\n")
    base = load_recipe(tmp_path / "base" / "planner.yaml")
    child = load_recipe(tmp_path / "mppi.yaml")
    assert child.seed == 5 and child.name == "m" and child.data["cost"] == base.data["cost"]
    assert child.data["mpc"] == base.data["mpc"] and child.config("mpc").execute_steps == 3
    # the section written replaces the base's whole: no CEM `elites` left under MPPI
    assert child.data["optimizer"]["type"] == "mppi" and "elites" not in child.data["optimizer"]
    assert child.config("optimizer").samples == 50
    grandchild = load_recipe(tmp_path / "more.yaml", ["optimizer.iterations=2"])
    assert grandchild.data["sampler"]["type"] == "continuous" and grandchild.name == "m"
    assert grandchild.config("optimizer").iterations == 2
    # merged in the shipped files' order, whichever file set a key
    assert list(grandchild.data) == ["vmpc", "name", "seed", "cost", "sampler", "optimizer", "mpc"]
    # the run folder's recipe holds the merged result and loads on its own
    again = load_recipe(grandchild.run_dir(tmp_path / "run", command="run") / "recipe.yaml")
    assert again.data == grandchild.data


def test_a_bad_key_in_a_base_is_named_and_a_cycle_through_a_base_stops(tmp_path):
    base, child = tmp_path / "base.yaml", tmp_path / "a.yaml"
    base.write_text("vmpc: 1\noptimizer: {type: cem, elite: 5}\n")
    child.write_text("vmpc: 1\nextends: base.yaml\n")
    with pytest.raises(RecipeError) as info:
        load_recipe(child)
    message = str(info.value)
    assert message.startswith(f"{child}: optimizer.elite: unknown key (did you mean 'elites'?)"), message
    assert message.endswith(f" (set in {base})") and "\n" not in message
    # the same key set with --set is the command line's, not the base's
    with pytest.raises(RecipeError) as info:
        load_recipe(child, ["optimizer={type: cem, elite: 4}"])
    assert "set in" not in str(info.value)
    base.write_text("vmpc: 2\n")
    with pytest.raises(RecipeError, match=rf"^{re.escape(str(base))}: vmpc: unknown schema version 2"):
        load_recipe(child)
    base.write_text("vmpc: 1\ncost: {type: expected-distance\n")
    with pytest.raises(RecipeError, match=rf"^{re.escape(str(base))}: line \d+: malformed YAML"):
        load_recipe(child)
    base.write_text(GOOD)
    with pytest.raises(RecipeError, match=r"extends: only a recipe file can extend another"):
        load_recipe(child, ["extends=base.yaml"])
    base.write_text("vmpc: 1\nextends: a.yaml\n")
    with pytest.raises(RecipeError, match=r"base\.yaml: extends: a\.yaml leads back to a recipe that extends it"):
        load_recipe(child)


def test_bad_recipe_via_cli_exit_2_one_line_nothing_written(tmp_path, vmpc_cli):
    path = tmp_path / "x.yaml"
    path.write_text("vmpc: 1\noptimizer: {type: cem, samples: 100, elites: 300}\n")
    before = sorted(p.name for p in tmp_path.iterdir())
    for command in (["validate", path], ["run", path, "--out", tmp_path / "run"]):
        res = vmpc_cli(*command)
        assert res.returncode == 2, res.stderr
        lines = res.stderr.strip().splitlines()
        assert lines == [f"vmpc: error: {path}: optimizer.elites: must be <= samples (got 300)"]
        assert "Traceback" not in res.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == before


def test_missing_recipe_file(tmp_path, vmpc_cli):
    res = vmpc_cli("validate", tmp_path / "nope.yaml")
    assert res.returncode == 2
    assert res.stderr.strip() == f"vmpc: error: {tmp_path / 'nope.yaml'}: file not found"


def test_good_recipe_validates_and_fills_defaults(tmp_path):
    path = tmp_path / "good.yaml"
    path.write_text(GOOD)
    recipe = load_recipe(path)
    assert recipe.seed == 3
    assert recipe.config("optimizer").samples == 200
    assert recipe.data["optimizer"]["type"] == "cem"
    assert recipe.data["sampler"]["lift_values"] == 4
    opt = recipe.build("optimizer")
    assert opt.config.elites == 10


def test_set_overrides_are_typed_and_validated(tmp_path):
    path = tmp_path / "good.yaml"
    path.write_text(GOOD)
    recipe = load_recipe(path, ["optimizer.samples=50", "optimizer.elites=5", "seed=9"])
    assert recipe.config("optimizer").samples == 50 and recipe.seed == 9
    with pytest.raises(RecipeError, match=r"good.yaml: optimizer.elites: must be <= samples \(got 80\)"):
        load_recipe(path, ["optimizer.elites=80", "optimizer.samples=60"])
    with pytest.raises(RecipeError, match="expected key.path=value"):
        load_recipe(path, ["optimizer.samples"])
    with pytest.raises(RecipeError, match="optimizer.sample: unknown key"):
        load_recipe(path, ["optimizer.sample=3"])


def test_command_options_set_a_core_section_and_are_validated(tmp_path, monkeypatch):
    path = tmp_path / "c.yaml"
    path.write_text("vmpc: 1\ncollect: {episodes: 10, workers: 2}\n")
    monkeypatch.chdir(tmp_path)
    args = SimpleNamespace(episodes=3, workers=None, out="d: x")
    recipe = with_options(load_recipe(path), "collect", args, ("episodes", "workers"), paths=("out",))
    config = recipe.config("collect")
    assert (config.episodes, config.workers) == (3, 2)  # None: not given on the command line
    assert config.out == str(tmp_path / "d: x")  # a path option is absolute, and taken as it is (no YAML)
    assert with_options(load_recipe(path), "collect", SimpleNamespace(), ("episodes",)).config("collect").episodes == 10
    with pytest.raises(RecipeError, match=r"c.yaml: collect.episodes: .*greater than or equal to 1"):
        with_options(load_recipe(path), "collect", SimpleNamespace(episodes=0), ("episodes",))


def test_components_follow_the_top_level_device_unless_they_set_their_own(tmp_path):
    path = tmp_path / "d.yaml"
    path.write_text("vmpc: 1\ndevice: auto\npredictor: {type: sna}\ncost: {type: expected-distance}\n")
    assert load_recipe(path).config("predictor").device == "auto"
    assert load_recipe(path, ["predictor.device=cpu"]).config("predictor").device == "cpu"
    assert "device" not in load_recipe(path).data["cost"]


def test_relative_paths_resolve_against_recipe_folder_then_repo_root(tmp_path, root):
    (tmp_path / "weights.pt").write_bytes(b"x")
    path = tmp_path / "r.yaml"
    path.write_text("vmpc: 1\npredictor: {type: sna, checkpoint: weights.pt}\n")
    assert load_recipe(path).data["predictor"]["checkpoint"] == str(tmp_path / "weights.pt")
    path.write_text("vmpc: 1\npredictor: {type: sna, checkpoint: pyproject.toml}\n")
    assert load_recipe(path).data["predictor"]["checkpoint"] == str(root / "pyproject.toml")


# Checkpoints committed under checkpoints/ (the other predictors' recipes point at files training will add).
SHIPPED_CHECKPOINTS = ["sna-push64.pt", "dna-push64.pt", "cdna-push64.pt", "sna-transformed-push64.pt",
                       "sna-general-push64.pt"]


def test_shipped_checkpoints_are_there(root):
    for name in SHIPPED_CHECKPOINTS:
        assert (root / "checkpoints" / name).is_file(), name
        assert (root / "checkpoints" / f"{name}.json").is_file(), name


def test_every_shipped_recipe_validates(root, tmp_path):

    recipes = sorted((root / "recipes").rglob("*.yaml"))
    assert len(recipes) >= 5
    stand_in = tmp_path / "not-yet-trained.pt"
    stand_in.write_bytes(b"")
    for path in recipes:
        checkpoint = (read_recipe(path).get("predictor") or {}).get("checkpoint")  # bases merged in
        missing = checkpoint is not None and Path(checkpoint).name not in SHIPPED_CHECKPOINTS
        recipe = load_recipe(path, [f"predictor.checkpoint={stand_in}"] if missing else [])
        assert recipe.data["vmpc"] == 1


def test_run_folder_recipe_keeps_a_checkpoint_predictor_to_what_was_set(root, tmp_path):
    """The architecture of a checkpointed predictor comes from the file: the resolved recipe must not pin the
    preset's sizes, or the same recipe.yaml would refuse a paper-size checkpoint."""
    recipe = load_recipe(root / "recipes" / "sna_expdist.yaml")
    assert recipe.data["predictor"]["checkpoint"].endswith("sna-push64.pt")
    assert "widths" not in recipe.data["predictor"] and "dna_kernel" not in recipe.data["predictor"]
    again = load_recipe(recipe.run_dir(tmp_path / "run", command="run") / "recipe.yaml")
    assert again.data["predictor"] == recipe.data["predictor"]
    assert "widths" in load_recipe(root / "recipes" / "train_sna.yaml").data["predictor"]  # no checkpoint: all


@pytest.mark.parametrize(("override", "message"), [
    ("mpc.horizon=14", "sampler.repeat: must divide the planning horizon (got repeat 3, horizon 14)"),
    ("sampler.lift_values=6", "sampler.lift_values: is 6 but the env has only 4 lift values"),
    ("env.image_size=48", "env.image_size: is 48 but the predictor works on 64x64 images"),
    ("task={seed: 1, designated: [[70, 3]], goals: [[10, 10]], objects: [cube]}",
     "task.designated: pixel [70.0, 3.0] is outside the 64x64 image"),
])
def test_validate_checks_that_components_agree(root, vmpc_cli, override, message):
    """`vmpc validate` runs `vmpc run`'s cross-component checks (the predictor judged by its checkpoint's
    stored architecture), without a simulator: one line, exit 2."""
    path = root / "recipes" / "sna_expdist.yaml"
    res = vmpc_cli("validate", path, "--set", override)
    assert res.returncode == 2, res.stderr
    assert res.stderr.strip() == f"vmpc: error: {path}: {message}"


# ------------------------------------------------------------------- validate: what fails later at run time

def _validate(capsys, *argv) -> tuple[int, str]:
    from vmpc.cli.main import main

    code = main(["validate", *map(str, argv)])
    return code, capsys.readouterr().err.strip()


@pytest.mark.parametrize(("override", "message"), [
    ("task.suite=push-sen", "task.suite: unknown suite 'push-sen' (did you mean 'push-seen'?)"),
    ("task.index=25", "task.index: 25 is out of range: suite 'push-seen' has 20 tasks (0..19)"),
    ("task={seed: 3, objects: [teapot], designated: [[20, 20]], goals: [[30, 30]]}",
     "task.objects: unknown object 'teapot'; valid: cube, block, cylinder, small-cube, ball, capsule, disk, "
     "long-box"),
])
def test_validate_checks_the_task_against_what_the_env_declares(root, capsys, override, message):
    path = root / "recipes" / "random.yaml"
    assert _validate(capsys, path, "--set", override) == (2, f"vmpc: error: {path}: {message}")


def test_validate_checks_a_training_recipe_s_dataset(root, tmp_path, capsys):
    path = root / "recipes" / "train_sna.yaml"
    assert _validate(capsys, path, "--set", f"train.data={tmp_path / 'none'}") == (
        2, f"vmpc: error: {path}: train.data: dataset folder not found: {tmp_path / 'none'} "
           "(collect one with `vmpc collect`)")
    assert _validate(capsys, path, "--set", f"train.data={tmp_path}") == (
        2, f"vmpc: error: {path}: train.data: not a dataset folder (no manifest.json): {tmp_path} "
           "(collect one with `vmpc collect`)")


def test_validate_checks_a_suite_recipe_and_each_method_recursively(root, tmp_path, capsys):
    import shutil

    bench = tmp_path / "bench.yaml"
    shutil.copy(root / "recipes" / "random.yaml", tmp_path / "random.yaml")
    (tmp_path / "planner.yaml").write_text((root / "recipes" / "sna_expdist.yaml").read_text().replace(
        "checkpoints/sna-push64.pt", str(root / "checkpoints" / "sna-push64.pt")))

    def suite(text: str) -> Path:
        bench.write_text("vmpc: 1\nname: b\nbench:\n" + text)
        return bench

    ok = suite("  suite: push-seen\n  methods: {random: random.yaml, planner: planner.yaml}\n")
    assert _validate(capsys, ok) == (0, "")
    cases = [
        ("  suite: push-sen\n  methods: {random: random.yaml}\n",
         f"{bench}: bench.suite: unknown suite 'push-sen' (did you mean 'push-seen'?)"),
        ("  suite: push-seen\n  episodes: 30\n  methods: {random: random.yaml}\n",
         f"{bench}: bench.episodes: 30 is more than the 20 tasks of suite 'push-seen'"),
        ("  suite: push-seen\n  methods: {random: random.yaml, other: missing.yaml}\n",
         f"{bench}: bench.methods.other.recipe: file not found: missing.yaml"),
        ("  suite: push-seen\n  methods: {planner: {recipe: planner.yaml, overrides: "
         "['predictor.checkpoint=gone.pt']}}\n",
         f"{tmp_path / 'planner.yaml'}: predictor.checkpoint: file not found: gone.pt"),
        ("  suite: push-seen\n  methods: {planner: {recipe: planner.yaml, overrides: ['mpc.horizon=14']}}\n",
         f"{tmp_path / 'planner.yaml'}: sampler.repeat: must divide the planning horizon"),
    ]
    for text, message in cases:
        code, err = _validate(capsys, suite(text))
        assert code == 2 and err.startswith(f"vmpc: error: {message}"), (text, err)


def test_every_subcommand_has_a_description_and_an_example_of_its_own(capsys):
    from vmpc.cli.main import build_parser, main

    parser = build_parser()
    commands = parser._subparsers._group_actions[0].choices
    examples = set()
    for name, sub in commands.items():
        assert sub.description and len(sub.description) > len(name) + 20, name
        assert sub.epilog.startswith(f"Example: vmpc {name}"), name
        examples.add(sub.epilog)
        out = next((a for a in sub._actions if "--out" in a.option_strings), None)
        if out is not None:
            assert out.help and "folder" in out.help, name
    assert len(examples) == len(commands)
    assert "--out" not in " ".join(a for act in commands["validate"]._actions for a in act.option_strings)
    assert main(["data"]) == 2
    assert "usage: vmpc data" in capsys.readouterr().out  # the data commands, not the top-level help


@pytest.mark.parametrize(("argv", "error"), [
    (["run"], "the following arguments are required: recipe (see `vmpc run --help`)"),
    (["run", "r.yaml", "--threads", "x"], "argument --threads: invalid int value: 'x' (see `vmpc run --help`)"),
    (["data", "chek"], "argument DATA_COMMAND: invalid choice: 'chek' (choose from 'check') "
                       "(see `vmpc data --help`)"),
    (["data", "check"], "the following arguments are required: dir (see `vmpc data check --help`)"),
    (["list", "--bogus"], "unrecognized arguments: --bogus (see `vmpc --help`)"),
    (["probe", "follow", "--steps", "x" * 500], "argument --steps: invalid int value: 'xxxxx")])
def test_a_usage_error_is_one_line_and_exit_2_and_help_stays_argparse_s(argv, error, capsys):  # issue 38, M1
    from vmpc.cli.main import main

    with pytest.raises(SystemExit) as exit_:
        main(argv)
    captured = capsys.readouterr()
    assert exit_.value.code == 2 and captured.out == ""
    assert captured.err.startswith(f"vmpc: error: {error}") and captured.err.count("\n") == 1
    assert len(captured.err) < 300 and ("..." in captured.err) == (len(argv[-1]) > 100)
    hinted = captured.err.rsplit("(see `", 1)[1].split("`")[0].split()  # the hint works, and is argparse's
    with pytest.raises(SystemExit) as exit_:
        main(hinted[1:])
    assert exit_.value.code == 0 and capsys.readouterr().out.startswith(f"usage: {' '.join(hinted[:-1])} [-h]")


def test_validate_show_prints_the_merged_recipe(root, capsys):
    import yaml

    from vmpc.cli.main import main

    assert main(["validate", str(root / "recipes" / "sna_mppi.yaml"), "--show", "--set", "seed=4"]) == 0
    captured = capsys.readouterr()
    shown = yaml.safe_load(captured.out)  # the recipe alone: the ok line goes to stderr
    assert captured.err.startswith(f"{root / 'recipes' / 'sna_mppi.yaml'}: ok (")
    assert shown["name"] == "sna-mppi" and shown["seed"] == 4
    assert shown["optimizer"]["type"] == "mppi" and shown["predictor"]["type"] == "sna"
    assert shown["mpc"]["pixel_tracking"] == "appearance"  # from recipes/base/planner.yaml, two bases up


def test_what_validate_show_prints_validates_again(root, tmp_path, capsys):
    from vmpc.cli.main import main

    assert main(["validate", str(root / "recipes" / "sna_expdist.yaml"), "--show", "--set", "task.index=3"]) == 0
    shown = tmp_path / "shown.yaml"
    shown.write_text(capsys.readouterr().out)
    assert main(["validate", str(shown)]) == 0
    assert capsys.readouterr().out == f"{shown}: ok (env, predictor, cost, sampler, optimizer, mpc, task)\n"
    assert load_recipe(shown).data["task"]["index"] == 3


EXPLICIT = ["task.seed=3", "task.objects=[cube]", "task.designated=[[22, 29]]", "task.goals=[[22, 44]]"]


def test_setting_explicit_task_fields_replaces_a_suite_task(root):
    recipe = load_recipe(root / "recipes" / "random.yaml", EXPLICIT)
    task = recipe.data["task"]
    assert task["suite"] is None and task["index"] is None
    assert (task["seed"], task["objects"], task["designated"], task["goals"]) == (3, ["cube"], [[22, 29]], [[22, 44]])
    # and back: a suite set on the command line replaces the explicit task's fields
    back = load_recipe(root / "recipes" / "random.yaml", [*EXPLICIT, "task.suite=push-unseen"]).data["task"]
    assert back["suite"] == "push-unseen" and back["seed"] is back["designated"] is back["objects"] is None
    # a field set to null switches nothing: the suite task stays
    assert load_recipe(root / "recipes" / "random.yaml", ["task.seed=null"]).data["task"]["suite"] == "push-seen"


@pytest.mark.parametrize(("overrides", "message"), [
    (["task.seed=4242"], "task: needs suite (+ index) or all of seed, designated, goals, objects (missing "
                         "designated, goals, objects; `vmpc scene RECIPE --seed 4242` prints a task line with all "
                         "four)"),
    ([*EXPLICIT, "task.index=2"], "task: index needs a suite (set task.suite too)"),
])
def test_a_half_switched_task_says_what_is_missing(root, capsys, overrides, message):
    path = root / "recipes" / "random.yaml"
    assert _validate(capsys, path, *[a for item in overrides for a in ("--set", item)]) == (
        2, f"vmpc: error: {path}: {message}")


# issue 38: numbers a Config takes only if they make sense (F3, F4, F5, F7, F15, samples 1e12)
SHIPPED_SETS = [
    ("sna_expdist.yaml", "sampler.initial_lift_mean=.nan", "sampler.initial_lift_mean: input should be a finite"),
    ("sna_expdist.yaml", "sampler.initial_std_m=.inf", "sampler.initial_std_m: input should be a finite number"),
    ("sna_mppi.yaml", "optimizer.jitter=.inf", "optimizer.jitter: input should be a finite number (got inf)"),
    ("sna_expdist.yaml", "optimizer.momentum=.nan", "optimizer.momentum: input should be a finite number (got nan)"),
    ("sna_mppi.yaml", "optimizer.temperature=.inf", "optimizer.temperature: input should be a finite number"),
    ("dna_neglogprob.yaml", "cost.eps=.nan", "cost.eps: input should be a finite number (got nan)"),
    ("sna_expdist.yaml", "env.camera_pos_m=[.inf, 0, 1]", "env.camera_pos_m.0: input should be a finite number"),
    ("train_sna.yaml", "train.lr=.inf", "train.lr: input should be a finite number (got inf)"),
    ("sna_expdist.yaml", "seed=1180591620717411303424", "seed: must be >= 0 and < 2**63 (got 1180591620717411303424)"),
    ("sna_expdist.yaml", "seed=-1", "seed: must be >= 0 and < 2**63 (got -1)"),
    ("sna_expdist.yaml", "seed=" + "1" * 300, "seed: must be >= 0 and < 2**63 (got an integer of about 300 digits)"),
    ("collect_push.yaml", "collect.base_seed=" + "9" * 20, "collect.base_seed: must be >= 0 and < 2**63"),
    ("sna_expdist.yaml", "optimizer.iterations=true", "optimizer.iterations: must be a number, not true"),
    ("sna_expdist.yaml", "mpc.horizon=300000000", "mpc.horizon: input should be less than or equal to 1000"),
    ("sna_expdist.yaml", "optimizer.samples=1000000000000", "optimizer.samples: input should be less than or equal"),
]


@pytest.mark.parametrize("recipe, item, message", SHIPPED_SETS, ids=[s[1][:30] for s in SHIPPED_SETS])
def test_numbers_that_make_no_sense_are_refused_where_they_are_defined(root, recipe, item, message):
    with pytest.raises(RecipeError) as info:
        load_recipe(root / "recipes" / recipe, [item])
    assert str(info.value).startswith(f"{root / 'recipes' / recipe}: {message}"), str(info.value)


def test_a_bool_is_still_a_bool_and_finite_numbers_still_pass(root):
    recipe = load_recipe(root / "recipes" / "sna_expdist.yaml",
                         ["mpc.exploitation_gap=true", "optimizer.momentum=0.5", "seed=9223372036854775807"])
    assert recipe.config("mpc").exploitation_gap is True and recipe.config("optimizer").momentum == 0.5


def test_samples_times_horizon_times_image_size_has_a_memory_budget(root):
    from vmpc.planning.validation import check_recipe

    path = root / "recipes" / "sna_expdist.yaml"
    with pytest.raises(RecipeError) as info:
        check_recipe(load_recipe(path, ["optimizer.samples=900000"]))
    assert str(info.value) == (f"{path}: optimizer.samples: 900000 samples x mpc.horizon 15 x 64x64 images need "
                               "824 GiB per planning step (at most 64 GiB): lower samples or the horizon")
    check_recipe(load_recipe(path, ["optimizer.samples=20000"]))  # 19 GiB: allowed


@pytest.mark.parametrize(("available", "count", "device", "have"), [
    (False, 0, "cuda", "no CUDA device torch can use"),
    (True, 1, "cuda:1", "only 1 CUDA device (cuda:0..cuda:0)"),
])
def test_a_device_the_machine_lacks_is_refused_by_validate_and_run(root, tmp_path, capsys, monkeypatch, available,
                                                                   count, device, have):
    import torch

    from vmpc.cli.main import main

    monkeypatch.setattr(torch.cuda, "is_available", lambda: available)
    monkeypatch.setattr(torch.cuda, "device_count", lambda: count)
    path = root / "recipes" / "sna_expdist.yaml"
    message = f"vmpc: error: {path}: predictor.device: is {device} but this machine has {have}: use cpu or auto"
    assert _validate(capsys, path, "--set", f"predictor.device={device}") == (2, message)
    # the recipe's top-level device: reaches the predictor, and is refused under the predictor's key
    assert _validate(capsys, path, "--set", f"device={device}") == (2, message)
    out = tmp_path / "run"
    assert main(["run", str(path), "--set", f"predictor.device={device}", "--out", str(out)]) == 2
    assert capsys.readouterr().err.strip() == message and not out.exists()
