"""`vmpc scene` on the real simulator, the explicit-task example every planning recipe's comments give, and
`vmpc run` refusing a designated pixel that is not on its object."""

from __future__ import annotations

import json
import os
import re
from pathlib import Path

import imageio.v3 as iio
import numpy as np
import pytest
import yaml

from vmpc.cli.main import main
from vmpc.planning.validation import check_designated
from vmpc.recipe import load_recipe

pytestmark = pytest.mark.integration

ROOT = Path(__file__).parents[2]


@pytest.fixture(autouse=True)
def _offscreen_gl(monkeypatch):
    monkeypatch.setenv("MUJOCO_GL", os.environ.get("MUJOCO_GL", "egl"))


def test_scene_prints_where_the_objects_are_and_writes_a_gridded_picture(tmp_path, capsys):
    out = tmp_path / "scene"
    assert main(["scene", str(ROOT / "recipes" / "expert.yaml"), "--seed", "3", "--objects", "cube,cylinder",
                 "--out", str(out)]) == 0
    text = capsys.readouterr().out
    record = json.loads((out / "scene.json").read_text())
    assert record["seed"] == 3 and list(record["objects"]) == ["cube", "cylinder"]
    cube = record["objects"]["cube"]
    assert cube["visible"] and f"cube      top centre ({cube['row']:.1f}, {cube['col']:.1f})  visible" in text
    assert "the objects set the layout" in text and "this scene is `--seed 3 --objects cube,cylinder`" in text
    line = re.search(r"^  (task: \{.*\})$", text, re.M).group(1)
    task = yaml.safe_load(line)["task"]
    assert task["objects"] == ["cube", "cylinder"]
    assert task["designated"] == [[round(o["row"]), round(o["col"])] for o in record["objects"].values()]
    # the cube moves 12 px, the cylinder stays put
    assert np.linalg.norm(np.subtract(task["goals"][0], task["designated"][0])) == pytest.approx(12, abs=1)
    assert task["goals"][1] == task["designated"][1]
    picture = iio.imread(out / "scene.png")
    assert picture.shape == (28 + 64 * 8, 28 + 64 * 8, 3)  # 8x, with a margin for the grid numbers
    rows, cols = np.asarray(record["workspace"]).T  # the outlined region goals may be in, inside the image
    assert 0 < rows.min() < rows.max() < 64 and 0 < cols.min() < cols.max() < 64
    corner = np.rint((np.asarray(record["workspace"])[0] + 0.5) * 8).astype(int) + 28  # (row, col) in the picture
    window = picture[corner[0] - 3:corner[0] + 4, corner[1] - 3:corner[1] + 4].reshape(-1, 3)
    assert any(tuple(c) == (255, 120, 0) for c in window) or (window.min(1) == 0).any()  # the dashed outline

    # What it prints validates as printed, both the --set argument and the YAML line in a recipe
    set_arg = re.search(r"^  --set '(task=\{.*\})'$", text, re.M).group(1)
    assert main(["validate", str(ROOT / "recipes" / "expert.yaml"), "--set", set_arg]) == 0
    recipe = tmp_path / "mine.yaml"
    recipe.write_text(f"vmpc: 1\nextends: {ROOT / 'recipes' / 'expert.yaml'}\n{line}\n")
    assert main(["validate", str(recipe)]) == 0
    assert capsys.readouterr().err == ""


@pytest.mark.parametrize("name", sorted(p.name for p in (ROOT / "recipes").glob("*.yaml")
                                        if "# task:    {seed:" in p.read_text()))
def test_the_explicit_task_in_a_recipe_comment_designates_its_object(name):
    path = ROOT / "recipes" / name
    comment = re.search(r"^# task: +(\{.*\})$", path.read_text(), re.M).group(1)
    task_config = yaml.safe_load(comment)
    recipe = load_recipe(path, [f"task={json.dumps(task_config)}"])
    from vmpc.planning.task import resolve_task

    env = recipe.build("env")
    try:
        task = resolve_task(recipe.config("task"), env)
        env.reset(seed=task.seed, task=task)
        check_designated(env, task)  # raises if the pixel is on the arm or the table
        assert not np.all(task.designated == task.goals)
    finally:
        env.close()


@pytest.mark.parametrize(("task", "message"), [
    # seed 3 alone holds cube, cylinder and small-cube; a task naming the cylinder alone lays it out anew
    ("{seed: 3, objects: [cylinder], designated: [[28, 45]], goals: [[28, 35]]}",
     "task.designated: pixel 0 (28, 45) is not on 'cylinder' in the first image; its top centre is at (22, 28) "
     "(see it with `vmpc scene RECIPE --seed 3 --objects cylinder`: seed 3 alone holds cube, cylinder, "
     "small-cube, but a task's objects (cylinder), in their order, set the layout)"),
    ("{seed: 3, objects: [cube], designated: [[22, 29]], goals: [[50, 29]]}",
     "task.goals: goal 0 (50, 29) is where the arm cannot push 'cube' to: the table area it can reach spans rows "
     "14-42, columns 10-53 of the image (`vmpc scene RECIPE --seed 3 --objects cube` outlines it)"),
])
def test_validate_resets_an_explicit_task_s_scene_and_refuses_what_it_shows_wrong(capsys, task, message):
    path = ROOT / "recipes" / "sna_expdist.yaml"
    assert main(["validate", str(path), "--set", f"task={task}"]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err == f"vmpc: error: {path}: {message}\n"


def test_run_refuses_a_goal_the_arm_cannot_push_to_before_making_its_folder(tmp_path, capsys):
    path, out = ROOT / "recipes" / "random.yaml", tmp_path / "run"
    task = "{seed: 3, objects: [cube], designated: [[22, 29]], goals: [[50, 29]]}"
    assert main(["run", str(path), "--out", str(out), "--set", f"task={task}"]) == 2
    assert capsys.readouterr().err.startswith(f"vmpc: error: {path}: task.goals: goal 0 (50, 29) is where the arm "
                                              f"cannot push 'cube' to")
    assert not out.exists()


def test_run_refuses_a_designated_pixel_off_its_object(tmp_path, vmpc_cli):
    # Seed 3's cube is near (22, 29) in this scene; (60, 5) is table.
    task = "{seed: 3, objects: [cube], designated: [[60, 5]], goals: [[50, 5]]}"
    res = vmpc_cli("run", ROOT / "recipes" / "random.yaml", "--out", tmp_path / "run", "--set", f"task={task}",
                   timeout=300)
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(
        f"vmpc: error: {ROOT / 'recipes' / 'random.yaml'}: task.designated: pixel 0 (60, 5) is not on 'cube' in "
        "the first image; its top centre is at (22, 29)"), lines
    assert not (tmp_path / "run").exists()
