"""The shipped checkpoints on held-out, scripted simulator episodes (issue 4's acceptance test).

The arm pushes straight through an object; a designated pixel on that object must end, in expectation,
closer to the object's true final position than the start pixel is. Seeds 9,000,000+ are in neither the
training data nor the benchmark suites. The probe is `vmpc probe follow`; this checks its verdict, not timing.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest
import torch

from vmpc import checkpoint, probes, registry

pytestmark = pytest.mark.integration

ROOT = Path(__file__).parents[2]


@pytest.fixture(scope="module")
def env():
    os.environ.setdefault("MUJOCO_GL", "egl")
    env = probes._env("seen", single=False)
    yield env
    env.close()


@pytest.mark.parametrize("name", ["sna-push64.pt", "dna-push64.pt", "cdna-push64.pt",
                                  "sna-transformed-push64.pt", "sna-general-push64.pt"])
def test_pixel_maps_follow_a_pushed_object(env, name):
    torch.set_num_threads(1)
    predictor = checkpoint.load(ROOT / "checkpoints" / name)
    result = probes.follow(predictor, env, episodes=6)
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
    single = probes._env("seen", single=True)
    try:
        predictor = checkpoint.load(ROOT / "checkpoints" / "sna-push64.pt")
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

    from vmpc.cli import main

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
