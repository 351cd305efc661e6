"""sawyer-push without the simulator: light imports, config validation, seeded layouts, fingerprints."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from vmpc_envs.layout import sample_layout
from vmpc_envs.objects import CATALOGUE, SEEN, UNSEEN, VARIED, model_objects

import vmpc.registry
from vmpc.errors import ConfigError, VmpcError


def _config(**params):
    return vmpc.registry.validate_params("env", "sawyer-push", params)


def test_listing_and_validating_import_neither_robosuite_nor_mujoco():
    code = ("import sys, vmpc.registry, vmpc_envs\n"
            "assert 'sawyer-push' in vmpc.registry.names('env')\n"
            "vmpc.registry.create('env', 'sawyer-push', {'objects': ['cube']}).config_fingerprint()\n"
            "print(sorted(m for m in ('robosuite', 'mujoco') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[]"


def test_defaults_and_attributes():
    env = vmpc.registry.create("env", "sawyer-push", {})
    assert env.config.image_size == 64 and env.max_step_m == 0.035 and env.lift_values == 4
    (x0, x1), (y0, y1) = env.workspace_xy
    assert x0 < x1 and y0 < y1


def test_the_varied_training_set_is_held_only_by_envs_that_draw_from_it_and_is_unlike_the_unseen_set():
    assert model_objects("seen") == model_objects("unseen") == model_objects("seen", ["cube"]) == SEEN + UNSEEN
    assert model_objects("varied") == model_objects("seen", ["flat-box"]) == SEEN + UNSEEN + VARIED
    assert {spec.shape for spec in VARIED} <= {spec.shape for spec in SEEN}  # boxes and cylinders only
    for spec in VARIED:
        if spec.shape == "box":  # no long box: at most twice as long as wide
            assert max(spec.size_m[:2]) <= 2 * min(spec.size_m[:2])
        else:  # no flat disk: radius at most twice the half-length
            assert spec.size_m[0] <= 2 * spec.size_m[1]
    assert len(CATALOGUE) == len(SEEN) + len(UNSEEN) + len(VARIED)  # names are unique
    plain = vmpc.registry.create("env", "sawyer-push", {})
    assert plain.object_names() == [spec.name for spec in SEEN + UNSEEN]
    varied = vmpc.registry.create("env", "sawyer-push", {"object_set": "varied"})
    assert varied.object_names() == [spec.name for spec in SEEN + UNSEEN + VARIED]
    names = {spec.name for spec in VARIED}
    assert all(set(varied.scene_objects(seed)) <= names for seed in range(20))
    assert set(varied.config_fingerprint()["objects"]) == names


def test_a_task_naming_a_varied_object_in_an_env_without_them_is_refused_before_simulating():
    from vmpc.planning.task import TaskConfig
    from vmpc.planning.validation import check_task_names

    task = TaskConfig(seed=1, objects=["flat-box"], designated=[[30, 30]], goals=[[30, 40]])
    with pytest.raises(ConfigError) as info:
        check_task_names(task, vmpc.registry.create("env", "sawyer-push", {}))
    assert info.value.key == "task.objects" and "flat-box" in str(info.value)
    check_task_names(task, vmpc.registry.create("env", "sawyer-push", {"object_set": "varied"}))


def test_unknown_object_is_a_config_error_listing_the_choices():
    with pytest.raises(ConfigError) as info:
        _config(objects=["cube", "teapot"])
    assert info.value.key == "objects"
    assert "unknown object 'teapot'" in str(info.value)
    assert all(name in str(info.value) for name in CATALOGUE)


@pytest.mark.parametrize("params, key", [
    ({"objects": []}, "objects"),
    ({"objects": ["cube", "cube"]}, "objects"),
    ({"num_objects": [2, 1]}, "num_objects"),
    ({"num_objects": [1, 4]}, "num_objects"),
    ({"object_set": "all"}, "object_set"),
    ({"workspace_xy": [[0.1, -0.1], [-0.1, 0.1]]}, "workspace_xy"),
    ({"lift_height_m": 0.06, "push_height_m": 0.08}, ""),
    ({"image_sise": 64}, "image_sise"),
])
def test_bad_config_names_the_key(params, key):
    with pytest.raises(ConfigError) as info:
        _config(**params)
    assert info.value.key == key


def test_seen_and_unseen_sets_differ_in_names_and_colours():
    assert not {s.name for s in SEEN} & {s.name for s in UNSEEN}
    assert not {s.rgba for s in SEEN} & {s.rgba for s in UNSEEN}
    for spec in SEEN + UNSEEN:  # nothing close to the Sawyer's red, its black, or the white table
        r, g, b = spec.rgba[:3]
        assert not (r > 0.7 and g < 0.3 and b < 0.3) and max(r, g, b) > 0.5 and min(r, g, b) < 0.7


def test_scene_objects_come_from_the_configured_set():
    env = vmpc.registry.create("env", "sawyer-push", {"object_set": "unseen", "num_objects": [2, 3]})
    scenes = [env.scene_objects(seed) for seed in range(50)]
    assert all(2 <= len(s) <= 3 and set(s) <= {o.name for o in UNSEEN} for s in scenes)
    assert {len(s) for s in scenes} == {2, 3}
    assert scenes == [env.scene_objects(seed) for seed in range(50)]
    fixed = vmpc.registry.create("env", "sawyer-push", {"objects": ["ball", "cube"]})
    assert fixed.scene_objects(7) == ["ball", "cube"]


def test_layouts_are_seeded_inside_the_workspace_and_do_not_overlap():
    workspace = ((-0.15, 0.15), (-0.17, 0.17))
    names = ["cube", "block", "long-box"]
    for seed in range(200):
        layout = sample_layout(seed, names, workspace)
        again = sample_layout(seed, names, workspace)
        assert all(np.array_equal(layout.xy[n], again.xy[n]) for n in names)
        for i, a in enumerate(names):
            ra = CATALOGUE[a].footprint_radius_m
            assert workspace[0][0] + ra <= layout.xy[a][0] <= workspace[0][1] - ra
            assert workspace[1][0] + ra <= layout.xy[a][1] <= workspace[1][1] - ra
            for b in names[i + 1:]:
                assert np.linalg.norm(layout.xy[a] - layout.xy[b]) > ra + CATALOGUE[b].footprint_radius_m
    assert not np.array_equal(sample_layout(1, names, workspace).ee_xy, sample_layout(2, names, workspace).ee_xy)


def test_fingerprint_is_json_and_tracks_what_shapes_the_data():
    base = vmpc.registry.create("env", "sawyer-push", {"objects": ["cube"]}).config_fingerprint()
    assert json.loads(json.dumps(base)) == base
    assert base["objects"]["cube"]["size_m"] == list(CATALOGUE["cube"].size_m)
    bigger = vmpc.registry.create("env", "sawyer-push", {"objects": ["cube"], "image_size": 96})
    assert bigger.config_fingerprint() != base


def test_unknown_suite_lists_the_valid_ones_without_building_the_simulator(monkeypatch):
    from vmpc_envs import env as sawyer

    built = []
    monkeypatch.setattr(sawyer, "make_robosuite_task", lambda config: built.append(config))
    env = vmpc.registry.create("env", "sawyer-push", {})
    with pytest.raises(VmpcError, match="unknown task suite 'push'; valid suites: push-seen, push-unseen"):
        env.tasks("push")
    assert built == []


def test_seed_ranges_are_disjoint_and_hold_the_cores_defaults():
    from vmpc_envs.tasks import SEED_RANGES, SEEDS_PER_TASK, SUITES

    from vmpc.data.collect import CollectConfig
    from vmpc.evaluation.probes import HELD_OUT_SEED, STAYS_PUT_SEED

    spans = sorted(SEED_RANGES.values())
    assert all(first < last <= following for (first, last), (following, _) in zip(spans, spans[1:], strict=False))
    low, high = SEED_RANGES["benchmark suites"]
    assert all(low <= first and first + count * SEEDS_PER_TASK <= high for first, _, count, _ in SUITES.values())
    assert SEED_RANGES["random training data (collect.base_seed)"][0] == CollectConfig().base_seed
    probes_low, probes_high = SEED_RANGES["predictor probes (vmpc probe)"]
    assert probes_low == HELD_OUT_SEED and STAYS_PUT_SEED + 1000 <= probes_high
