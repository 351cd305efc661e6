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
    line = re.search(r"task: \{.*\}", text).group(0)
    task = yaml.safe_load(line)["task"]
    assert task["designated"] == task["goals"] == [[round(o["row"]), round(o["col"])]
                                                    for o in record["objects"].values()]
    picture = iio.imread(out / "scene.png")
    assert picture.shape == (28 + 64 * 8, 28 + 64 * 8, 3)  # 8x, with a margin for the grid numbers

    # The printed task line plans without a complaint about its pixels: they are on their objects.
    recipe = load_recipe(ROOT / "recipes" / "expert.yaml", [f"task={json.dumps(task)}"])
    from vmpc.planning.task import resolve_task

    env = recipe.build("env")
    try:
        resolved = resolve_task(recipe.config("task"), env)
        env.reset(seed=resolved.seed, task=resolved)
        check_designated(env, resolved)
    finally:
        env.close()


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
