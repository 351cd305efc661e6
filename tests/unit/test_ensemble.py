"""The `ensemble` predictor (the members' mean maps and frames, from recipes, one-line refusals) and
scripts/export_checkpoint.py (the checkpoint of a committed training state, such as an ensemble member's)."""

import pytest
import torch
import yaml

from vmpc import checkpoint, registry
from vmpc.errors import CheckpointError, RecipeError
from vmpc.recipe import load_recipe

SMALL = {"widths": [4, 8, 4], "image_size": 16, "lstm_stride": 2, "head_stride": 1, "dna_kernel": 3,
         "autocast": "none"}


def saved(tmp_path, name, seed, metadata=None, **changes):
    """A small predictor with random (not fresh) weights, saved; `changes` alter its architecture."""
    model = registry.create("predictor", name, {**SMALL, **changes})
    g = torch.Generator().manual_seed(seed)
    with torch.no_grad():
        for p in model.parameters():
            p.add_(torch.randn(p.shape, generator=g) * 0.3)
    env = {"type": "sawyer-push", "image_size": 16}
    return str(checkpoint.save(model, tmp_path / f"{name}-{seed}.pt", metadata or {"training": {"env": env}}))


def context(batch=1):
    g = torch.Generator().manual_seed(3)
    images, states = torch.rand(batch, 2, 3, 16, 16, generator=g), torch.rand(batch, 2, 3, generator=g)
    maps = torch.zeros(batch, 1, 16, 16)
    maps[:, 0, 5, 9] = 1.0
    return images, states, maps


def test_the_ensemble_is_the_mean_of_its_members(tmp_path):
    paths = [saved(tmp_path, "sna", 0), saved(tmp_path, "dna", 1)]
    ensemble = registry.create("predictor", "ensemble", {"checkpoints": paths})
    images, states, maps = context()
    actions = torch.rand(6, 5, 3, generator=torch.Generator().manual_seed(4))
    with torch.no_grad():
        mean = ensemble(images, states, actions, maps)
        alone = [checkpoint.load(path)(images, states, actions, maps) for path in paths]
        no_frames = ensemble(images, states, actions, maps, with_images=False)
    assert mean.pixel_dists.shape == (6, 4, 1, 16, 16) and mean.images.shape == (6, 4, 3, 16, 16)
    torch.testing.assert_close(mean.pixel_dists, (alone[0].pixel_dists + alone[1].pixel_dists) / 2)
    torch.testing.assert_close(mean.images, (alone[0].images + alone[1].images) / 2)
    torch.testing.assert_close(mean.pixel_dists.sum((-2, -1)), torch.ones(6, 4, 1))
    assert no_frames.images is None
    torch.testing.assert_close(no_frames.pixel_dists, mean.pixel_dists)
    # the members differ, so the mean is neither of them
    assert not torch.allclose(mean.pixel_dists, alone[0].pixel_dists, atol=1e-4)
    assert ensemble.context_frames == 2 and ensemble.image_size == 16
    assert ensemble.checkpoint_metadata["training"]["env"]["type"] == "sawyer-push"


def test_a_recipe_names_the_members_relative_to_the_repository_or_itself(tmp_path):
    paths = [saved(tmp_path, "sna", 0), saved(tmp_path, "sna", 1)]
    recipe_path = tmp_path / "ens.yaml"
    recipe_path.write_text(yaml.safe_dump({"vmpc": 1, "name": "ens", "predictor": {
        "type": "ensemble", "checkpoints": ["sna-0.pt", paths[1]]}}))
    recipe = load_recipe(recipe_path)
    assert recipe.data["predictor"]["checkpoints"] == paths
    recipe_path.write_text(yaml.safe_dump({"vmpc": 1, "name": "ens", "predictor": {
        "type": "ensemble", "checkpoints": ["sna-0.pt", "gone.pt"]}}))
    with pytest.raises(RecipeError, match=r"ens.yaml: predictor.checkpoints\[1\]: file not found: gone.pt"):
        load_recipe(recipe_path)


@pytest.mark.parametrize("checkpoints, message", [
    (["a"], "at least 2"),
    (["a", "a"], "each checkpoint once"),
])
def test_fewer_than_two_or_repeated_members_are_refused(tmp_path, checkpoints, message):
    (tmp_path / "a").write_bytes(b"")
    recipe_path = tmp_path / "ens.yaml"
    recipe_path.write_text(yaml.safe_dump({"vmpc": 1, "name": "ens", "predictor": {
        "type": "ensemble", "checkpoints": checkpoints}}))
    with pytest.raises(RecipeError, match=f"predictor.checkpoints: .*{message}"):
        load_recipe(recipe_path)


def test_members_that_disagree_are_refused_naming_the_file(tmp_path):
    first = saved(tmp_path, "sna", 0)
    other_size = saved(tmp_path, "dna", 2, image_size=32)
    with pytest.raises(CheckpointError, match=r"dna-2.pt: its image_size is 32, but .*sna-0.pt's is 16"):
        registry.create("predictor", "ensemble", {"checkpoints": [first, other_size]})
    other_env = saved(tmp_path, "dna", 3, metadata={"training": {"env": {"type": "sawyer-push", "image_size": 16,
                                                                         "max_step_m": 0.07}}})
    refused = r"dna-3.pt: trained on data of another env than .*sna-0.pt \(env.max_step_m 0.07 there, None here\)"
    with pytest.raises(CheckpointError, match=refused):
        registry.create("predictor", "ensemble", {"checkpoints": [first, other_env]})


def test_export_checkpoint_rebuilds_a_runs_final_checkpoint_from_its_state(tmp_path):
    import json
    import subprocess
    import sys

    from vmpc.training.state import STATE_FORMAT

    path = saved(tmp_path, "sna", 5)
    model = checkpoint.load(path)
    params = {**model.config.model_dump(mode="json"), "checkpoint": None}
    run = tmp_path / "run"
    run.mkdir()
    torch.save({"format": STATE_FORMAT, "iteration": 40, "model": model.state_dict(), "optimizer": {}, "rng": {},
                "val": None, "predictor": {"type": "sna", "params": params}, "init_from": None},
               run / "train_state.pt")
    metrics = {"predictor": "sna", "iterations": 40, "env": {"type": "sawyer-push", "image_size": 16}}
    (run / "metrics.json").write_text(json.dumps(metrics))
    from pathlib import Path

    script = [sys.executable, str(Path(__file__).parents[2] / "scripts" / "export_checkpoint.py"), str(run)]
    done = subprocess.run(script, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    exported = checkpoint.load(run / "sna-push16.pt", expect_name="sna")
    assert exported.checkpoint_metadata == {"training": metrics} and exported.config == model.config
    for name, tensor in model.state_dict().items():
        assert torch.equal(exported.state_dict()[name], tensor), name
    (run / "metrics.json").write_text(json.dumps({**metrics, "iterations": 30}))  # the state went on
    done = subprocess.run(script, capture_output=True, text=True)
    assert done.returncode == 2 and "iterations 30 differ from the state's 40" in done.stderr


def test_members_without_a_shared_context_get_one_copy_per_action_sequence(tmp_path):
    # the example plugin's predictor (installed by `make test`) takes B copies of the context
    paths = []
    for seed in (0, 1):
        model = registry.create("predictor", "global-kernel", {"image_size": 16})
        torch.manual_seed(seed)
        with torch.no_grad():
            for p in model.parameters():
                p.add_(torch.randn(p.shape) * 0.3)
        paths.append(str(checkpoint.save(model, tmp_path / f"gk-{seed}.pt", {})))
    ensemble = registry.create("predictor", "ensemble", {"checkpoints": paths})
    assert ensemble.context_frames == 1
    images, states, maps = context()
    images, states = images[:, -1:], states[:, -1:]
    actions = torch.rand(4, 3, 3, generator=torch.Generator().manual_seed(5))
    copies = [t.expand(4, *t.shape[1:]) for t in (images, states, maps)]
    with torch.no_grad():
        mean = ensemble(images, states, actions, maps)
        alone = [checkpoint.load(path)(copies[0], copies[1], actions, copies[2]) for path in paths]
    assert mean.pixel_dists.shape == (4, 3, 1, 16, 16)
    torch.testing.assert_close(mean.pixel_dists, (alone[0].pixel_dists + alone[1].pixel_dists) / 2)
