"""vmpc.checkpoint: round trips, weights_only loading, and one-line errors for bad files."""

import json
import os
import pickle
import warnings

import pytest
import torch

import vmpc
from vmpc import checkpoint, registry, weights
from vmpc.errors import CheckpointError
from vmpc.interfaces import VideoPredictor

SMALL = {"widths": [4, 8, 4], "image_size": 16, "lstm_stride": 2, "head_stride": 1, "dna_kernel": 3,
         "autocast": "none"}


def trained_like(name="sna", seed=0):
    model = registry.create("predictor", name, SMALL)
    g = torch.Generator().manual_seed(seed)
    with torch.no_grad():
        for p in model.parameters():
            p.add_(torch.randn(p.shape, generator=g) * 0.3)
    return model.eval()


def predict(model):
    g = torch.Generator().manual_seed(1)
    images, states = torch.rand(2, 2, 3, 16, 16, generator=g), torch.rand(2, 2, 3, generator=g)
    actions = torch.rand(2, 4, 3, generator=g)
    maps = torch.zeros(2, 1, 16, 16)
    maps[:, 0, 8, 8] = 1.0
    with torch.no_grad():
        return model.forward_with_states(images, states, actions, maps)


@pytest.mark.parametrize("name", ["sna", "cdna", "sna-general"])
def test_round_trip_gives_the_same_predictions(tmp_path, name):
    model = trained_like(name)
    path = checkpoint.save(model, tmp_path / "m.pt", {"iteration": 7, "loss": 0.01})
    loaded = checkpoint.load(path, expect_name=name)
    assert type(loaded) is type(model) and loaded.config == model.config
    for a, b in zip(predict(model), predict(loaded), strict=True):
        assert torch.equal(a, b)
    assert loaded.checkpoint_metadata == {"iteration": 7, "loss": 0.01}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.pt", "m.pt.json"]  # no temp files left


def test_file_is_plain_data_for_weights_only(tmp_path):
    path = checkpoint.save(trained_like(), tmp_path / "m.pt", {"data": "data/seen"})
    payload = torch.load(path, weights_only=True)
    assert payload["api_version"] == vmpc.API_VERSION and payload["name"] == "sna"
    info = json.loads(payload["config_json"])
    assert info["config"]["widths"] == [4, 8, 4] and info["metadata"] == {"data": "data/seen"}
    assert all(isinstance(v, torch.Tensor) for v in payload["state_dict"].values())
    assert json.loads((tmp_path / "m.pt.json").read_text()) == info


def test_recipe_checkpoint_option_builds_the_stored_architecture(tmp_path):
    model = trained_like()
    path = checkpoint.save(model, tmp_path / "m.pt", {})
    # a recipe names only type + checkpoint (+ runtime fields); sizes come from the file
    built = registry.create("predictor", "sna", {"checkpoint": str(path), "autocast": "bf16"})
    assert built.config.widths == (4, 8, 4) and built.config.autocast == "bf16"
    assert torch.equal(built.state_dict()["head.weight"], model.state_dict()["head.weight"])
    with pytest.raises(CheckpointError, match="checkpoint has widths"):
        registry.create("predictor", "sna", {"checkpoint": str(path), "widths": [8, 8, 8]})
    with pytest.raises(CheckpointError, match="holds a 'sna' predictor, expected 'dna'"):
        registry.create("predictor", "dna", {"checkpoint": str(path)})


def one_line_error(path, **kwargs) -> str:
    """The CheckpointError loading `path` raises: one line naming the file, and no warning before it."""
    with warnings.catch_warnings(record=True) as seen, pytest.raises(CheckpointError) as info:
        warnings.simplefilter("always")
        checkpoint.load(path, **kwargs)
    message = str(info.value)
    assert str(path) in message and "\n" not in message
    assert [str(w.message) for w in seen] == []
    return message


class Planted:
    """Unpickled by a trusting loader, it makes the folder `target`."""

    def __init__(self, target):
        self.target = str(target)

    def __reduce__(self):
        return os.mkdir, (self.target,)


def test_a_malicious_plain_pickle_runs_nothing_and_torch_warns_nothing_before_the_line(tmp_path):  # M1
    raw = tmp_path / "raw.pt"
    raw.write_bytes(pickle.dumps({"format": weights.FORMAT, "x": Planted(tmp_path / "ran")}, protocol=4))
    assert "truncated or corrupt?): Weights only load failed" in one_line_error(raw)
    assert not (tmp_path / "ran").exists()


def test_warnings_of_loading_a_real_checkpoint_are_passed_on(tmp_path, monkeypatch):
    path = checkpoint.save(trained_like(), tmp_path / "m.pt", {})
    real_load = torch.load

    def warning_load(*args, **kwargs):
        warnings.warn("a torch deprecation", FutureWarning, stacklevel=2)
        return real_load(*args, **kwargs)

    monkeypatch.setattr(torch, "load", warning_load)
    with pytest.warns(FutureWarning, match="a torch deprecation"):
        assert weights.read(path)["name"] == "sna"


def test_bad_checkpoints_raise_one_line_errors(tmp_path):
    good = checkpoint.save(trained_like(), tmp_path / "good.pt", {})
    assert "not found" in one_line_error(tmp_path / "missing.pt")

    truncated = tmp_path / "truncated.pt"
    truncated.write_bytes(good.read_bytes()[: good.stat().st_size // 2])
    assert "truncated or corrupt" in one_line_error(truncated)

    garbage = tmp_path / "garbage.pt"
    garbage.write_bytes(b"\x00not a checkpoint" * 50)
    assert "truncated or corrupt" in one_line_error(garbage)

    payload = torch.load(good, weights_only=True)
    torch.save({**payload, "api_version": vmpc.API_VERSION + 1}, tmp_path / "future.pt")
    assert f"API version {vmpc.API_VERSION + 1}" in one_line_error(tmp_path / "future.pt")

    torch.save({"state_dict": payload["state_dict"]}, tmp_path / "bare.pt")
    assert "not a vmpc predictor checkpoint" in one_line_error(tmp_path / "bare.pt")

    assert "expected 'dna'" in one_line_error(good, expect_name="dna")
    assert "cannot override widths" in one_line_error(good, overrides={"widths": [8, 8, 8]})

    wrong = dict(payload["state_dict"])
    wrong["head.weight"] = torch.zeros(1)
    torch.save({**payload, "state_dict": wrong}, tmp_path / "wrong.pt")
    assert "weights do not fit" in one_line_error(tmp_path / "wrong.pt")


def test_save_replaces_atomically(tmp_path):
    path = tmp_path / "m.pt"
    checkpoint.save(trained_like(seed=0), path, {"iteration": 1})
    checkpoint.save(trained_like(seed=1), path, {"iteration": 2})
    assert weights.read(path)["metadata"] == {"iteration": 2}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.pt", "m.pt.json"]


def test_a_file_from_before_dna_dilation_keeps_undilated_kernels(tmp_path):
    """Fields added to the architecture later (`added_fields`) default to the old behaviour, the same way
    for checkpoint.load and for a recipe's `checkpoint:` (the compact preset's dilation 2 must not leak in)."""
    model = trained_like("dna")
    path = checkpoint.save(model, tmp_path / "old.pt")
    payload = torch.load(path, weights_only=True)
    info = json.loads(payload["config_json"])
    del info["config"]["dna_dilation"], info["config"]["size"]  # as written before the field existed
    info["config"]["size"] = "compact"
    payload["config_json"] = json.dumps(info)
    torch.save(payload, path)
    loaded = checkpoint.load(path)
    from_recipe = registry.create("predictor", "dna", {"checkpoint": str(path)})
    assert loaded.config.dna_dilation == from_recipe.config.dna_dilation == 1
    assert loaded.config.model_dump(exclude={"checkpoint"}) == from_recipe.config.model_dump(exclude={"checkpoint"})


def test_check_env_refuses_a_world_the_checkpoint_was_not_trained_in():
    from types import SimpleNamespace

    from vmpc_envs.env import SawyerPushEnv

    from vmpc.checkpoint import check_env
    from vmpc.errors import ConfigError

    trained = {"type": "sawyer-push", **SawyerPushEnv.Config(max_step_m=0.07).model_dump(mode="json")}
    predictor = SimpleNamespace(checkpoint_metadata={"training": {"env": trained}})

    def env(**config):
        return SimpleNamespace(name="sawyer-push", config=SawyerPushEnv.Config(**config))

    check_env(predictor, env(max_step_m=0.07))  # the same world
    check_env(predictor, env(max_step_m=0.07, object_set="unseen", objects=["ball"]))  # other scenes: fine
    with pytest.raises(ConfigError) as err:
        check_env(predictor, env())
    assert err.value.key == "env.max_step_m" and "0.07" in str(err.value)
    with pytest.raises(ConfigError) as err:
        check_env(predictor, SimpleNamespace(name="other-env", config=SawyerPushEnv.Config(max_step_m=0.07)))
    assert err.value.key == "env.type"
    check_env(VideoPredictor(), env())  # no recorded env (an untrained predictor): no check
    del trained["sliding_friction"]  # a field the checkpoint predates is not compared
    check_env(predictor, env(max_step_m=0.07, sliding_friction=0.9))


def test_a_stored_config_that_does_not_validate_names_the_field(root):  # issue 38, M3
    from vmpc import registry
    from vmpc.weights import resolve_config

    config_cls = registry.get_class("predictor", "sna").Config
    config = config_cls.model_validate({"checkpoint": str(root / "checkpoints" / "sna-push64.pt")})
    with pytest.raises(CheckpointError) as info:
        resolve_config(config_cls, config, {"config": {"image_size": 2}}, "x.pt")
    assert str(info.value) == "x.pt: stored config does not validate: image_size: input should be greater than or " \
                              "equal to 8 (got 2)"
