"""The one rule for output folders (vmpc.outputs): new, empty, or the command's own that it resumes; else a
one-line refusal unless --force; a checkpoint replaced only with --force (issue 38: F8, F9, F10)."""

import argparse

import pytest

from vmpc.cli.main import main
from vmpc.errors import CheckpointError
from vmpc.outputs import OutputError, check, claim, folder_command


def test_a_name_too_long_for_the_file_system_is_one_line(tmp_path):  # found by the fuzzer
    with pytest.raises(OutputError, match=r"--out: cannot be a folder \(File name too long\)"):
        claim(tmp_path / ("x" * 5000), "run")


def test_new_and_empty_folders_are_taken_and_created(tmp_path):
    assert claim(tmp_path / "a" / "b", "run").is_dir()
    (tmp_path / "empty").mkdir()
    assert claim(tmp_path / "empty", "compare") == tmp_path / "empty"


@pytest.mark.parametrize("command", ["run", "train", "collect", "bench", "compare", "probe", "scene"])
def test_a_file_is_never_an_output_folder(tmp_path, command):  # F8: was a FileExistsError traceback
    (tmp_path / "x").write_text("mine")
    with pytest.raises(OutputError) as info:
        claim(tmp_path / "x", command, force=True)
    assert str(info.value) == f"{tmp_path / 'x'}: --out: is a file, not a folder (choose another --out)"
    assert (tmp_path / "x").read_text() == "mine"


@pytest.mark.parametrize("files, command", [
    (["episode.npz", "metrics.json", "recipe.yaml"], "run"),
    (["train_state.pt", "metrics.json"], "train"),
    (["shard-00000.h5"], "collect"),
    (["results.json"], "bench"),
    (["occlusion.json"], "probe"),
    (["compare.json"], "compare"),
    (["scene.json"], "scene"),
    (["notes.txt"], None),
])
def test_a_folder_is_known_by_what_only_its_command_writes(tmp_path, files, command):
    for name in files:
        (tmp_path / name).write_text("")
    assert folder_command(tmp_path)[0] == command


def test_a_recipe_header_names_the_command_of_a_folder_that_stopped_early(tmp_path):
    (tmp_path / "recipe.yaml").write_text("# vmpc bench recipes/bench/push-seen.yaml --out x\nvmpc: 1\n")
    assert folder_command(tmp_path) == ("bench", "recipe.yaml")
    claim(tmp_path, "bench", resume=True)
    with pytest.raises(OutputError, match="holds the output of `vmpc bench` \\(recipe.yaml\\)"):
        claim(tmp_path, "run")


def test_another_commands_folder_is_refused_unless_forced(tmp_path):
    (tmp_path / "episode.npz").write_bytes(b"")
    with pytest.raises(OutputError) as info:
        check(tmp_path, "train", resume=True)
    assert str(info.value) == (f"{tmp_path}: --out: holds the output of `vmpc run` (episode.npz); `vmpc train` "
                               "writes only into a new or empty folder or one of its own (add --force to write "
                               "into it anyway, or choose another --out)")
    assert check(tmp_path, "train", force=True) == tmp_path


def test_the_same_command_rewrites_its_folder_only_when_it_resumes(tmp_path):
    (tmp_path / "compare.json").write_text("{}")
    with pytest.raises(OutputError, match="holds an earlier `vmpc compare` \\(compare.json\\), which this command "
                                          "would overwrite \\(add --force"):
        claim(tmp_path, "compare")
    assert claim(tmp_path, "compare", force=True) == tmp_path


def test_a_folder_of_unknown_content_is_refused_unless_forced(tmp_path):
    (tmp_path / "notes.txt").write_text("mine")
    with pytest.raises(OutputError) as info:
        check(tmp_path, "collect", resume=True, key="collect.out")
    assert str(info.value) == (f"{tmp_path}: collect.out: is not empty; `vmpc collect` writes only into a new or "
                               "empty folder or one of its own (add --force to write into it anyway, or choose "
                               "another collect.out)")
    assert check(tmp_path, "collect", force=True) == tmp_path


def test_cli_refuses_an_existing_file_as_out_in_one_line(tmp_path, capsys, root):  # F8, end to end
    (tmp_path / "x").write_text("mine")
    code = main(["compare", str(root / "docs" / "results" / "push-seen"), "--out", str(tmp_path / "x")])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1, err
    assert err == f"vmpc: error: {tmp_path / 'x'}: --out: is a file, not a folder (choose another --out)\n"
    assert (tmp_path / "x").read_text() == "mine"


def _train_recipe(tmp_path):
    (tmp_path / "data").mkdir()
    (tmp_path / "data" / "manifest.json").write_text("{}")
    path = tmp_path / "train.yaml"
    path.write_text("vmpc: 1\npredictor: {type: sna, size: compact}\ntrain: {data: data, iterations: 2}\n")
    from vmpc.recipe import load_recipe

    return load_recipe(path)


def _train_args(out, **flags):
    return argparse.Namespace(data=None, iterations=None, out=str(out), resume=flags.get("resume", False),
                              force=flags.get("force", False))


def test_train_refuses_a_run_folder_before_any_work(tmp_path):  # F9: metrics.json and recipe.yaml replaced
    from vmpc.cli.train import main_train

    run = tmp_path / "run"
    run.mkdir()
    for name in ("episode.npz", "metrics.json", "recipe.yaml"):
        (run / name).write_text(name)
    with pytest.raises(OutputError, match="holds the output of `vmpc run` \\(episode.npz\\)"):
        main_train(_train_recipe(tmp_path), _train_args(run))
    assert [(run / name).read_text() for name in ("metrics.json", "recipe.yaml")] == ["metrics.json", "recipe.yaml"]


def test_resume_does_not_replace_a_final_checkpoint_without_force(tmp_path):  # F10
    from vmpc.cli.train import main_train

    run = tmp_path / "run"
    run.mkdir()
    (run / "train_state.pt").write_bytes(b"state")
    (run / "predictor.pt").write_bytes(b"weights")
    recipe = _train_recipe(tmp_path)
    with pytest.raises(CheckpointError) as info:
        main_train(recipe, _train_args(run, resume=True))
    assert str(info.value) == (f"{recipe.path}: --out: {run / 'predictor.pt'} already exists (add --force to "
                               "overwrite it, or choose another path)")
    assert (run / "predictor.pt").read_bytes() == b"weights"
