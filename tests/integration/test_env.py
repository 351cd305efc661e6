"""sawyer-push on the real simulator: image orientation, projection, action semantics, seeding, task suites."""

from __future__ import annotations

import numpy as np
import pytest
from vmpc_envs.layout import sample_layout
from vmpc_envs.objects import CATALOGUE, OBJECT_SETS
from vmpc_envs.tasks import build_suite

import vmpc.registry
from vmpc.errors import VmpcError
from vmpc.interfaces import Task

pytestmark = pytest.mark.integration

THREE = ["cube", "block", "cylinder"]


@pytest.fixture(scope="module")
def env():
    env = vmpc.registry.create("env", "sawyer-push", {"objects": THREE})
    yield env
    env.close()


def _top_centre(obs, name):
    return obs.objects[name] + (0.0, 0.0, CATALOGUE[name].half_height_m)


def _seed_with_clear_centre(names, workspace_xy):
    """A seed whose end-effector starts near the workspace centre with every object > 12 cm away."""
    for seed in range(10_000):
        layout = sample_layout(seed, names, workspace_xy)
        if np.linalg.norm(layout.ee_xy) < 0.05 and all(
                np.linalg.norm(layout.xy[n] - layout.ee_xy) > 0.12 for n in names):
            return seed
    raise AssertionError("no such seed")


def test_image_rows_start_at_the_top_and_projection_lands_on_objects(env):
    obs = env.reset(seed=3)
    assert obs.image.shape == (64, 64, 3) and obs.image.dtype == np.uint8
    assert obs.state.shape == (3,) and set(obs.objects) == set(THREE)
    masks = env.object_mask()
    for name in THREE:
        mask = masks[name]
        assert mask.sum() >= 20, f"{name} covers only {mask.sum()} px"
        row, col = np.rint(env.project(_top_centre(obs, name))).astype(int)
        assert mask[row, col], f"projection of {name} misses it"
        # The object's own colour dominates where it is drawn: the frame is not flipped against the mask.
        pixel = obs.image[row, col].astype(float) / 255
        distances = {n: np.abs(pixel - CATALOGUE[n].rgba[:3]).sum() for n in THREE}
        assert min(distances, key=distances.get) == name
        rows, cols = np.nonzero(mask)
        centre = env.project(obs.objects[name])
        assert abs(rows.mean() - centre[0]) < 2.5 and abs(cols.mean() - centre[1]) < 2.5
    # The camera faces the robot from +x: an object at larger x is nearer, so lower in the picture; +y is
    # to the right. Row 0 is the top, so the mask centroids must order like that.
    centroids = {n: np.argwhere(masks[n]).mean(axis=0) for n in THREE}
    by_x = sorted(THREE, key=lambda n: obs.objects[n][0])
    assert centroids[by_x[0]][0] < centroids[by_x[-1]][0]
    by_y = sorted(THREE, key=lambda n: obs.objects[n][1])
    assert centroids[by_y[0]][1] < centroids[by_y[-1]][1]


def test_frustum_culling_leaves_the_picture_unchanged(env):
    env.reset(seed=8)
    renderer = env.renderer
    for action in ([0.0, 0.0, 0], [0.06, -0.05, 0], [-0.07, 0.07, 2]):
        env.step(action)
        culled = renderer.render()
        renderer.cull = False
        try:
            full = renderer.render()
        finally:
            renderer.cull = True
        assert np.array_equal(culled, full)


def test_dx_dy_move_the_end_effector_by_about_that_much(env):
    seed = _seed_with_clear_centre(THREE, env.workspace_xy)
    obs = env.reset(seed=seed)
    table_z = env.sim_env.table_top_z
    assert abs(obs.state[2] - table_z - env.config.push_height_m) < 0.01
    for delta in ([0.03, 0.0], [0.0, -0.025], [-0.02, 0.02]):  # within max_step_m (0.035)
        before = obs.state
        obs = env.step([*delta, 0])
        np.testing.assert_allclose(obs.state[:2] - before[:2], delta, atol=0.01)
        assert abs(obs.state[2] - table_z - env.config.push_height_m) < 0.01
        assert env.unstable() is None
    before = obs.state
    obs = env.step([0.5, 0.0, 0])  # clipped to max_step_m
    assert env.max_step_m - 0.015 < obs.state[0] - before[0] < env.max_step_m + 0.01
    # A few pixels per step: a full step moves the end-effector visibly, within the predictors' kernels.
    moved_px = np.linalg.norm(env.project(obs.state) - env.project(before))
    assert 2 < moved_px < 6


@pytest.mark.parametrize("lift", [1, 3])
def test_lift_n_keeps_the_end_effector_up_for_n_steps(env, lift):
    env.reset(seed=_seed_with_clear_centre(THREE, env.workspace_xy))
    table_z = env.sim_env.table_top_z
    heights = [env.step([0.0, 0.0, lift]).state[2] - table_z]
    heights += [env.step([0.01, 0.0, 0]).state[2] - table_z for _ in range(lift + 1)]
    clear = 2 * max(CATALOGUE[n].half_height_m for n in THREE) + 0.02  # fingertips ~2 cm below the site
    assert all(h > clear for h in heights[:lift]), heights
    assert all(h < env.config.push_height_m + 0.01 for h in heights[lift + 1:]), heights
    assert heights[lift] < heights[lift - 1] - 0.03, heights  # coming down after n steps


def _cube_ahead_of_the_end_effector(env, ahead_m):
    obs = env.reset(seed=_seed_with_clear_centre(THREE, env.workspace_xy))
    x, y, _ = obs.state
    env.sim_env.set_object_pose("cube", (x + ahead_m, y, obs.objects["cube"][2]))
    for name in ("block", "cylinder"):  # out of the way, at the far corner
        env.sim_env.set_object_pose(name, (-0.12 if name == "block" else 0.12, -0.14, obs.objects[name][2]))
    return env.step([0.0, 0.0, 0]).objects["cube"]


def test_pushing_height_moves_objects_and_lift_height_clears_them(env):
    before = _cube_ahead_of_the_end_effector(env, 0.07)
    for _ in range(4):
        obs = env.step([0.035, 0.0, 0])
    assert obs.objects["cube"][0] - before[0] > 0.05  # pushed along +x
    before = _cube_ahead_of_the_end_effector(env, 0.07)
    env.step([0.0, 0.0, 3])  # up first, then over the cube while still lifted
    for _ in range(4):
        obs = env.step([0.035, 0.0, 3])
    for _ in range(2):
        obs = env.step([0.0, 0.0, 0])  # down, beyond it
    assert np.linalg.norm(obs.objects["cube"] - before) < 0.01
    assert obs.state[0] > before[0] + 0.03  # landed beyond it


def test_seeded_reset_is_reproducible(env):
    first = env.reset(seed=11)
    env.step([0.03, 0.02, 1])
    env.reset(seed=99)
    again = env.reset(seed=11)
    assert np.array_equal(first.image, again.image)
    np.testing.assert_array_equal(first.state, again.state)
    for name in THREE:
        np.testing.assert_array_equal(first.objects[name], again.objects[name])
    other = env.reset(seed=12)
    assert max(np.linalg.norm(other.objects[n] - first.objects[n]) for n in THREE) > 0.01


def test_unstable_is_none_on_normal_steps_and_flags_an_object_off_the_table(env):
    env.reset(seed=5)
    rng = np.random.default_rng(0)
    for _ in range(10):
        env.step([*rng.normal(0, 0.035, 2), rng.integers(0, env.lift_values)])
        assert env.unstable() is None
    env.sim_env.set_object_pose("cube", (0.0, 0.7, 0.9))  # beyond the table's edge
    env.step([0.0, 0.0, 0])
    assert "cube" in (env.unstable() or "")


def test_push_suites_are_deterministic_and_well_posed(env):
    for suite in ("push-seen", "push-unseen", "push-seen-anywhere", "push-unseen-anywhere"):
        tasks = env.tasks(suite)
        assert len(tasks) == 20
        assert len({t.seed for t in tasks}) == 20
        for task in tasks:
            distance = np.linalg.norm(task.goals - task.designated, axis=1)
            assert task.designated.shape == (1, 2) and np.all((10 <= distance) & (distance <= 25))
            assert np.all((task.goals >= 0) & (task.goals < 64))
        unseen_objects = {o for t in tasks for o in t.objects}
        assert suite.startswith("push-unseen") == unseen_objects.isdisjoint({"cube", "block", "cylinder",
                                                                            "small-cube"})
    # The -anywhere suites are the earlier push suites, seed for seed.
    assert [t.seed for t in env.tasks("push-seen-anywhere")[:10]] == [
        100000, 104000, 108000, 112000, 116000, 120000, 124000, 128000, 132000, 136006]
    # push-seen / push-unseen: the arm starts within 15 cm of the object, behind it as seen from the goal.
    for task in env.tasks("push-unseen")[:3]:
        obs = env.reset(seed=task.seed, task=task)
        arm, obj = np.asarray(obs.state[:2]), np.asarray(obs.objects[task.objects[0]][:2])
        assert np.linalg.norm(obj - arm) <= 0.15 + 0.005
        top = _top_centre(obs, task.objects[0])
        arm_px, obj_px = env.project([(*arm, top[2]), top])  # the camera's view keeps the angle below 90 degrees
        assert np.dot(obj_px - arm_px, task.goals[0] - task.designated[0]) > 0
    # Recreated from the task alone: the designated pixel is the object's projection and lies on it.
    for task in env.tasks("push-seen")[:3]:
        obs = env.reset(seed=task.seed, task=task)
        (name,) = task.objects
        np.testing.assert_allclose(env.project(_top_centre(obs, name)), task.designated[0], atol=0.5)
        assert env.object_mask()[name][tuple(task.designated[0])]


def test_practice_tasks_are_deterministic_pushes_of_the_object_set_on_seeds_of_their_own(env):
    tasks = [env.practice_task(seed) for seed in range(3_000_000, 3_000_004)]
    assert [t.objects for t in tasks] == [["cube"], ["block"], ["cylinder"], ["small-cube"]]  # the seen set, cycled
    suite_seeds = {t.seed for suite in env.suites() for t in env.tasks(suite)}
    for seed, task in zip(range(3_000_000, 3_000_004), tasks, strict=True):
        assert task.seed >= 2_000_000_000 and task.seed not in suite_seeds
        distance = np.linalg.norm(task.goals - task.designated, axis=1)
        assert task.designated.shape == (1, 2) and np.all((10 <= distance) & (distance <= 25))
        again = env.practice_task(seed)
        assert again.seed == task.seed and np.array_equal(again.goals, task.goals)
        obs = env.reset(seed=task.seed, task=task)
        arm, obj = np.asarray(obs.state[:2]), np.asarray(obs.objects[task.objects[0]][:2])
        assert np.linalg.norm(obj - arm) <= 0.15 + 0.005  # the arm starts near it, as in push-seen


def test_far_practice_tasks_are_long_pushes_of_their_own_and_an_unknown_kind_is_refused(env):
    suite_seeds = {t.seed for suite in env.suites() for t in env.tasks(suite)}
    for seed in range(3_100_000, 3_100_003):
        task = env.practice_task(seed, "push-far")
        assert task.name == f"practice-push-far/{seed}"
        assert task.objects == [["cube", "block", "cylinder", "small-cube"][seed % 4]]  # the seen set, cycled
        assert task.seed >= 2_000_000_000 and task.seed not in suite_seeds
        assert task.seed != env.practice_task(seed).seed  # its own layouts, not the push kind's
        distance = np.linalg.norm(task.goals - task.designated, axis=1)
        assert task.designated.shape == (1, 2) and np.all((20 <= distance) & (distance <= 35))
        again = env.practice_task(seed, "push-far")
        assert again.seed == task.seed and np.array_equal(again.goals, task.goals)
    assert env.practice_kinds == ("push", "push-far")
    with pytest.raises(VmpcError, match="unknown practice kind 'push-sideways'; valid kinds: push, push-far"):
        env.practice_task(3_100_000, "push-sideways")


def test_far_suites_pose_long_pushes_with_the_arm_anywhere(env):
    seen_objects = {spec.name for spec in OBJECT_SETS["seen"]}
    for suite in ("push-seen-far", "push-unseen-far"):
        tasks = env.tasks(suite)
        assert len(tasks) == 20
        distance = np.array([np.linalg.norm(t.goals[0] - t.designated[0]) for t in tasks])
        assert np.all((20 <= distance) & (distance <= 35)) and distance.mean() >= 25, distance
        assert all((t.objects[0] in seen_objects) == (suite == "push-seen-far") for t in tasks)
        arm_to_object = []
        for task in tasks[:6]:
            obs = env.reset(seed=task.seed, task=task)
            arm_to_object.append(np.linalg.norm(obs.state[:2] - obs.objects[task.objects[0]][:2]))
        assert max(arm_to_object) > 0.15  # not the near suites' arrangement


def test_stationary_and_lift_over_suites(env):
    for suite, count in (("stationary-seen", 8), ("stationary-unseen", 8), ("lift-over", 8)):
        tasks = env.tasks(suite)
        assert len(tasks) == count
        for task in tasks:
            assert task.stationary.tolist() == [False, True]  # object 0 moves, object 1 stays put
            moving = np.linalg.norm(task.goals[0] - task.designated[0])
            assert 10 <= moving <= 25
    before = env.tasks("stationary-seen")
    after = build_suite(env, "stationary-seen")  # rebuilt from scratch: the same tasks
    for a, b in zip(before, after, strict=True):
        assert (a.name, a.seed, a.objects) == (b.name, b.seed, b.objects)
        np.testing.assert_array_equal(a.designated, b.designated)
        np.testing.assert_array_equal(a.goals, b.goals)
    with pytest.raises(VmpcError, match="valid suites: push-seen"):
        env.tasks("push-everything")


def test_varied_objects_are_drawn_rendered_and_pushed_only_where_the_env_holds_them(env):
    from vmpc_envs.objects import SEEN, UNSEEN, VARIED

    assert list(env.sim_env.objects) == [spec.name for spec in SEEN + UNSEEN]  # the model of every other env
    varied = vmpc.registry.create("env", "sawyer-push", {"object_set": "varied"})
    try:
        assert list(varied.sim_env.objects) == [spec.name for spec in SEEN + UNSEEN + VARIED]
        seen_shapes = set()
        for seed in range(4):
            obs = varied.reset(seed=seed)
            scene = varied.scene_objects(seed)
            assert set(obs.objects) == set(scene) and set(scene) <= {spec.name for spec in VARIED}
            masks = varied.object_mask()
            shown = [name for name in scene if masks[name].sum() >= 15]  # (the arm may hide one)
            assert shown, f"seed {seed}: no object in view"
            for name in shown:
                row, col = np.rint(varied.project(_top_centre(obs, name))).astype(int)
                assert masks[name][row, col], f"projection of {name} misses it"
                seen_shapes.add(CATALOGUE[name].shape)
            for _ in range(3):
                obs = varied.step([0.02, 0.0, 0])
            assert varied.unstable() is None
        assert seen_shapes == {"box", "cylinder"}
    finally:
        varied.close()
    with pytest.raises(VmpcError, match="'flat-box' is a training-only object of the varied set"):
        env.reset(task=Task(name="flat", seed=1, designated=np.zeros((1, 2)), goals=np.zeros((1, 2)),
                            objects=["flat-box"]))
