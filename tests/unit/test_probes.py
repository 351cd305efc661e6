"""Probe logic without the simulator: drift math, open- and closed-loop predictions against a fake predictor that
moves every map by a known shift, seed skipping in `stays_put`, and the env a checkpoint is probed in."""

import json
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import torch
from fakes import AnalyticPredictor, FakeEnv
from vmpc_envs import probe_scripts

from vmpc.errors import CheckpointError, VmpcError
from vmpc.evaluation import probes
from vmpc.interfaces import ScriptedEpisode

ROOT = Path(__file__).parents[2]
SIZE = 32


class ShiftPredictor(AnalyticPredictor):
    """The shared analytic predictor, but moving P_0 `shift_px` columns right per predicted step whatever the
    actions; `seen_frames`: the first pixel of each context frame of every call."""

    def __init__(self, shift_px: int):
        super().__init__(image_size=SIZE)
        self.shift_px = shift_px

    def displacement_px(self, actions):  # (B, T, A) -> (B, T, 2)
        return torch.tensor([0.0, float(self.shift_px)]).expand(*actions.shape[:2], 2)

    def forward(self, images, states, actions, pixel_dists=None, **kwargs):  # images (1, C0, 3, H, W)
        assert images.shape[1] == states.shape[1] == self.context_frames
        return super().forward(images, states, actions, pixel_dists, **kwargs)

    @property
    def seen_frames(self):
        return [[round(float(v) * 255) for v in call.images[:, 0, 0, 0]] for call in self.calls]


def fake_episode(steps=6, designated=(10.0, 8.0)) -> ScriptedEpisode:
    """Frame t is filled with the value t, so a predictor can tell which real frames it was given."""
    frames = np.broadcast_to(np.arange(steps + 1, dtype=np.uint8)[:, None, None, None],
                             (steps + 1, SIZE, SIZE, 3)).copy()
    return ScriptedEpisode(
        seed=1, obj="cube", frames=frames, states=np.zeros((steps + 1, 3), np.float32),
        actions=np.zeros((steps, 3), np.float32), pixels=np.tile(np.asarray(designated), (steps + 1, 1)),
        visible=np.ones(steps + 1, bool), positions=np.zeros((steps + 1, 3)))


def test_drift_is_the_distance_of_the_expected_position():
    maps = np.zeros((2, SIZE, SIZE))
    maps[0, 10, 10] = 1.0
    maps[1, 10, 10], maps[1, 10, 14] = 0.75, 0.25  # expected position (10, 11)
    reference = np.array([[10.0, 10.0], [13.0, 15.0]])
    np.testing.assert_allclose(probes.drift_px(maps, reference), [0.0, 5.0])  # (3, 4) from (13, 15)


def test_open_loop_is_one_prediction_from_the_context():
    predictor, episode = ShiftPredictor(1), fake_episode(steps=6)
    maps = probes.predict_maps(predictor, episode, 2)
    assert maps.shape == (5, SIZE, SIZE)  # frames 2..6
    assert predictor.seen_frames == [[0, 1]]
    np.testing.assert_allclose(probes.drift_px(maps, episode.pixels[2:]), [1, 2, 3, 4, 5], atol=1e-6)


def test_closed_loop_carries_the_one_step_prediction_over():
    """Each step predicts from the latest two real frames; the map grows by one shift per step only because
    the previous step's prediction is its P_0 (a fresh one-hot each step would stay 1 px off)."""
    predictor, episode = ShiftPredictor(2), fake_episode(steps=6)
    maps = probes.closed_loop_maps(predictor, episode, 2)
    assert maps.shape == (5, SIZE, SIZE)
    assert predictor.seen_frames == [[0, 1], [1, 2], [2, 3], [3, 4], [4, 5]]
    np.testing.assert_allclose(probes.drift_px(maps, episode.pixels[2:]), [2, 4, 6, 8, 10], atol=1e-6)
    np.testing.assert_allclose(maps.sum((1, 2)), 1.0, atol=1e-6)


def test_closed_loop_tracked_keeps_the_map_on_an_object_the_model_moves_away():
    episode = fake_episode(steps=6)
    episode.frames[:] = (235, 235, 225)  # a plain table with a blue square on the designated pixel (10, 8)
    episode.frames[:, 8:13, 6:11] = (25, 75, 240)
    maps = probes.closed_loop_maps(ShiftPredictor(2), episode, 2, tracking="appearance")
    assert maps.shape == (5, SIZE, SIZE)
    # untracked: 2, 4, 6, ...; tracked: within the square's plain face, where every 3 x 3 patch matches
    np.testing.assert_allclose(probes.drift_px(maps, episode.pixels[2:]), 0.0, atol=1.0)
    np.testing.assert_allclose(maps.sum((1, 2)), 1.0, atol=1e-5)
    # the colour tracker puts it back at its offset from the square's centroid: where it started
    maps = probes.closed_loop_maps(ShiftPredictor(2), episode, 2, tracking="colour")
    np.testing.assert_allclose(probes.drift_px(maps, episode.pixels[2:]), 0.0, atol=0.5)
    with pytest.raises(VmpcError, match="--tracking: 'model' is not a camera tracker"):
        probes.closed_loop_maps(ShiftPredictor(2), episode, 2, tracking="model")


def test_drift_summary():
    rows = [{"seed": s, "m": {"worst_px": w, "drift_px": [w / 2, w]}} for s, w in ((5, 1.0), (6, 3.0), (7, 2.0))]
    summary = probes.drift_summary(rows, "m")
    assert summary == {"mean_worst_px": 2.0, "worst_px": 3.0, "worst_seed": 6, "mean_drift_px": [1.0, 2.0]}


CUBE_XY = np.array([-0.08, 0.06])  # pixel (10, 8)


class StillObjectEnv(FakeEnv):
    """The shared fake env with one cube at pixel (10, 8) that the arm never reaches and blank frames; seed % 3
    == 0: the cube creeps 2 mm per step anyway; seed % 3 == 1: the designated pixel shows something else."""

    def __init__(self):
        super().__init__(image_size=SIZE, carried=(), still={"cube": (*CUBE_XY, 0.02)})

    def probe_episode(self, script, seed, steps, context_frames):  # the built-in env's scripts
        return probe_scripts.SCRIPTS[script](self, seed, steps, context_frames)

    def step(self, action):
        if self.seed % 3 == 0:
            self.objects["cube"][0] += 0.002
        return super().step(action)

    def object_pixels(self):
        return {"cube": np.array([*self.project(self.objects["cube"]), float(self.seed % 3 != 1)])}

    def render(self):
        return np.zeros((SIZE, SIZE, 3), np.uint8)


def test_stays_put_skips_touched_and_hidden_objects(tmp_path):
    result = probes.stays_put(ShiftPredictor(1), StillObjectEnv(), episodes=2, steps=5, seed=30)
    probes.stays_put_plot({"shift": result}, tmp_path / "stays-put.png")
    assert (tmp_path / "stays-put.png").read_bytes()[:4] == b"\x89PNG"
    assert [r["seed"] for r in result["episodes"]] == [32, 35]
    assert result["skipped_seeds"] == [30, 31, 33, 34]
    assert result["predicted_steps"] == 4
    for mode in ("open_loop", "closed_loop"):  # (frames of one colour: nothing for tracking to match)
        assert result[mode]["mean_worst_px"] == pytest.approx(4.0)  # 1 px per step, worst at the last
        assert result[mode]["mean_drift_px"] == pytest.approx([1, 2, 3, 4])
    assert len(result["closed_loop_tracked"]["mean_drift_px"]) == 4 and result["tracking"] == "appearance"
    assert all(r["object_moved_mm"] < 1.0 and r["hidden_steps"] == 0 for r in result["episodes"])


def test_the_away_script_moves_the_arm_away_from_the_object():
    episode = probe_scripts.away_episode(StillObjectEnv(), 2, steps=5, context_frames=2)
    distance = np.linalg.norm(episode.states[:, :2] - CUBE_XY, axis=-1)
    assert np.all(episode.actions[0] == 0)  # the context step holds still
    assert np.all(np.diff(distance[1:]) > 0.03)  # then every step takes it 3.5 cm further away


def recorded(name="sna-push64.pt") -> dict:
    return json.loads((ROOT / "checkpoints" / f"{name}.json").read_text())["metadata"]


def test_a_checkpoint_is_probed_in_its_training_env_with_only_the_scene_changed():
    trained = recorded()["training"]["env"]
    predictor = SimpleNamespace(checkpoint_metadata=recorded())
    kind, params = probes.probe_env_config(predictor, single=True)
    assert kind == trained["type"]
    assert params == {**{k: v for k, v in trained.items() if k != "type"}, "num_objects": [1, 1]}
    kind, params = probes.probe_env_config(predictor, object_set="unseen")
    assert params["object_set"] == "unseen" and params["num_objects"] == trained["num_objects"]
    env = probes.make_env(kind, params)  # validates the config; nothing is simulated yet
    for key, value in trained.items():
        if key not in ("type", "object_set"):
            assert json.dumps(env.config.model_dump(mode="json")[key]) == json.dumps(value), key


def test_fixed_objects_become_one_or_a_drawn_set():
    params = {"objects": ["a", "b"], "camera_fovy_deg": 40.0}
    assert probe_scripts.probe_params(params, single=True) == {"objects": ["a"], "num_objects": [1, 1],
                                                               "camera_fovy_deg": 40.0}
    assert probe_scripts.probe_params(params, object_set="seen") == {"objects": None, "object_set": "seen",
                                                                     "camera_fovy_deg": 40.0}
    assert params == {"objects": ["a", "b"], "camera_fovy_deg": 40.0}  # the recorded config is left alone


def test_an_env_without_probe_scripts_is_a_user_error():
    from vmpc.errors import VmpcError

    with pytest.raises(VmpcError, match=r"^env 'object' has no scripted probe episodes \(probe_episode\)$"):
        probes.stays_put(ShiftPredictor(1), object(), episodes=1, steps=5, seed=30)


def test_without_a_recorded_env_nothing_is_probed():
    with pytest.raises(CheckpointError, match=r"^x\.pt: training\.env: missing"):
        probes.probe_env_config(SimpleNamespace(checkpoint_metadata=None), path="x.pt")


def test_a_bad_recorded_env_names_the_checkpoint_and_key():
    with pytest.raises(CheckpointError, match=r"x\.pt: training\.env\.camera_fovy_deg: "):
        probes.make_env("sawyer-push", {"camera_fovy_deg": 500.0}, "x.pt")
    with pytest.raises(CheckpointError, match=r"x\.pt: training\.env\.type: "):
        probes.probe_env_config(SimpleNamespace(checkpoint_metadata={"training": {"env": {"type": "no-such-env"}}}),
                                path="x.pt")


@pytest.mark.parametrize("options, message", [
    (["--steps", "1"], "--steps: must be > the predictors' 2 context frames, so that one step at least is "
                       "predicted (got 1)"),
    (["--steps", "2"], "--steps: must be > the predictors' 2 context frames, so that one step at least is "
                       "predicted (got 2)"),  # issue 38, F16: printed nan px (0/0 episodes), rc 0
    (["--threads", "0"], "--threads: must be >= 1 (got 0)"),  # issue 38, F14: a traceback
])
def test_bad_probe_options_are_one_line_user_errors(capsys, options, message):
    from vmpc.cli.main import main

    assert main(["probe", "follow", str(ROOT / "checkpoints" / "sna-push64.pt"), *options]) == 2
    assert capsys.readouterr().err == f"vmpc: error: {message}\n"


def test_follow_with_no_episode_to_judge_says_so_instead_of_nan(monkeypatch, capsys):
    from vmpc import checkpoint
    from vmpc.cli.main import main

    trained = recorded()["training"]["env"]
    monkeypatch.setattr(checkpoint, "load", lambda path: SimpleNamespace(
        context_frames=2, checkpoint_metadata={"training": {"env": trained}}))
    monkeypatch.setitem(probes.PROBES, "follow", lambda predictor, env, episodes, steps: {
        "episodes": [], "skipped_seeds": [], "used": 0, "min_motion_px": 2.0, "steps": steps, "margin_px": 1.0})
    assert main(["probe", "follow", "a.pt", "--steps", "3"]) == 2
    captured = capsys.readouterr()
    assert captured.out == "a.pt: no episode moved the object >= 2.0 px: nothing to judge\n"
    assert captured.err == ("vmpc: error: --steps: in no episode did the object move >= 2.0 px within 3 steps, so "
                            "a.pt cannot be judged (use more --steps or --episodes)\n")


def test_each_checkpoint_gets_the_env_of_its_own_training_data(monkeypatch, tmp_path, capsys):
    """Two checkpoints trained with different cameras, one with the first one's data: two envs, each probed
    with the checkpoints of its data, and every result records its env."""
    from vmpc import checkpoint
    from vmpc.cli.main import main

    trained = recorded()["training"]["env"]
    fovy = {"a.pt": 40.0, "b.pt": 30.0, "c.pt": 40.0}
    monkeypatch.setattr(checkpoint, "load", lambda path: SimpleNamespace(context_frames=2, checkpoint_metadata={
        "training": {"env": {**trained, "camera_fovy_deg": fovy[Path(path).name]}}}))
    seen = {}

    def fake_probe(predictor, env, episodes, steps, tracking):
        seen.setdefault(predictor.checkpoint_metadata["training"]["env"]["camera_fovy_deg"], set()).add(id(env))
        seen.setdefault("tracking", set()).add(tracking)
        return {"predicted_steps": 1, "tracking": tracking,
                **{m: {"mean_worst_px": 0.0, "worst_px": 0.0, "worst_seed": 0, "mean_drift_px": [0.0]}
                   for m in probes.STAYS_PUT_MODES}}

    monkeypatch.setitem(probes.PROBES, "stays-put", fake_probe)
    assert main(["probe", "stays-put", "a.pt", "b.pt", "c.pt", "--out", str(tmp_path)]) == 0
    assert len(seen[40.0]) == 1 and len(seen[30.0]) == 1 and seen[40.0] != seen[30.0]
    results = json.loads((tmp_path / "stays-put.json").read_text())
    assert {name: res["env"]["camera_fovy_deg"] for name, res in results.items()} == fovy
    assert all(res["env"]["num_objects"] == [1, 1] and res["env"]["type"] == trained["type"]
               for res in results.values())
    out = capsys.readouterr().out
    assert "a.pt: closed loop drift over 1 steps" in out and "closed loop tracked (appearance) drift" in out
    assert seen["tracking"] == {"appearance"}
    assert main(["probe", "stays-put", "a.pt", "--tracking", "colour"]) == 0
    assert seen["tracking"] == {"appearance", "colour"}
    assert "a.pt: closed loop tracked (colour) drift" in capsys.readouterr().out
    assert main(["probe", "follow", "a.pt", "--tracking", "colour"]) == 2  # only stays-put tracks
    assert "vmpc: error: --tracking: only stays-put tracks (not follow)" in capsys.readouterr().err
