"""The shipped checkpoints on held-out, scripted simulator episodes (issue 4's acceptance test).

The arm pushes straight through an object; a designated pixel on that object must end, in expectation,
closer to the object's true final position than the start pixel is. Seeds 9,000,000+ are in neither the
training data nor the benchmark suites. The probe is `vmpc probe follow`; this checks its verdict, not timing.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
import torch

from vmpc import checkpoint, registry
from vmpc.evaluation import probes

pytestmark = pytest.mark.integration

ROOT = Path(__file__).parents[2]


@pytest.fixture(scope="module")
def env():
    """The env the shipped SNA's data was collected with."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    env = probes.probe_env(checkpoint.load(ROOT / "checkpoints" / "sna-push64.pt"))
    yield env
    env.close()


@pytest.mark.parametrize("name", ["sna-push64.pt", "dna-push64.pt", "cdna-push64.pt",
                                  "sna-transformed-push64.pt", "sna-general-push64.pt"])
def test_pixel_maps_follow_a_pushed_object(name):
    os.environ.setdefault("MUJOCO_GL", "egl")
    torch.set_num_threads(1)
    predictor = checkpoint.load(ROOT / "checkpoints" / name)
    own_env = probes.probe_env(predictor)  # each in the scene version its data came from
    try:
        result = probes.follow(predictor, own_env, episodes=6)
    finally:
        own_env.close()
    assert result["used"] >= 4, result  # the scripted push moved the object in most scenes
    assert result["follows"], result  # mean predicted error < mean start-pixel error - 1 px


def test_an_untrained_predictor_does_not_follow(env):
    """The negative control: near-identity kernels leave the map where it started, and the verdict says so."""
    torch.manual_seed(0)
    predictor = registry.create("predictor", "dna", {}).eval()
    result = probes.follow(predictor, env, episodes=6)
    assert result["used"] >= 4 and not result["follows"], result


def test_occlusion_probe_records_a_hidden_pixel():
    """The scripted pass really hides the designated pixel in the true frames, after a visible context."""
    predictor = checkpoint.load(ROOT / "checkpoints" / "sna-push64.pt")
    single = probes.probe_env(predictor, single=True)
    try:
        result = probes.occlusion(predictor, single, episodes=1)
    finally:
        single.close()
    episode = result["episodes"][0]
    assert not all(episode["visible"]) and episode["object_moved_px"] < 1.0
    assert len(episode["probability"]) == len(episode["visible"]) == result["steps"] - 1
    assert all(0.0 <= p <= 1.0 + 1e-5 for p in episode["probability"])


def test_probe_keeps_two_checkpoints_that_share_a_file_name(tmp_path):
    """An old and a retrained `cdna-push64.pt` side by side: one result each, keyed by path."""
    import json
    import shutil

    from vmpc.cli.main import main

    os.environ.setdefault("MUJOCO_GL", "egl")
    paths = []
    for folder in ("old", "new"):
        (tmp_path / folder).mkdir()
        paths.append(tmp_path / folder / "cdna-push64.pt")
        shutil.copy(ROOT / "checkpoints" / "cdna-push64.pt", paths[-1])
    assert main(["probe", "follow", *map(str, paths), "--episodes", "1", "--out", str(tmp_path / "out")]) == 0
    results = json.loads((tmp_path / "out" / "follow.json").read_text())
    assert sorted(results) == sorted(map(str, paths))
    assert results[str(paths[0])]["episodes"] == results[str(paths[1])]["episodes"]  # the same weights


def test_stays_put_probe_runs_in_the_checkpoints_training_env(tmp_path):
    """`vmpc probe stays-put` end to end: the env is the one recorded in the checkpoint (one object per scene),
    the object really stays put, and both modes report finite drifts for every predicted step."""
    import json

    from vmpc.cli.main import main

    os.environ.setdefault("MUJOCO_GL", "egl")
    path = ROOT / "checkpoints" / "sna-push64.pt"
    assert main(["probe", "stays-put", str(path), "--episodes", "1", "--out", str(tmp_path)]) == 0
    result = json.loads((tmp_path / "stays-put.json").read_text())["sna-push64.pt"]
    trained = json.loads((ROOT / "checkpoints" / "sna-push64.pt.json").read_text())["metadata"]["training"]["env"]
    assert result["env"] == {**trained, "num_objects": [1, 1]}
    assert (tmp_path / "stays-put.png").stat().st_size > 0
    episode = result["episodes"][0]
    assert episode["seed"] >= probes.STAYS_PUT_SEED and episode["object_moved_mm"] < 1.0
    for mode in probes.STAYS_PUT_MODES:
        drift = episode[mode]["drift_px"]
        assert len(drift) == result["predicted_steps"] == 13
        assert all(np.isfinite(drift)) and max(drift) == episode[mode]["worst_px"] == result[mode]["worst_px"]
