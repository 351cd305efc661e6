"""The vmpc-example plugin, reached only through the registry (it must be installed:
`.venv/bin/pip install -e plugins/vmpc-example`), its recipe, and the docs of every component here."""

import math
import re
from pathlib import Path

import pytest
import torch
import yaml

from vmpc import registry

ROOT = Path(__file__).resolve().parents[2]


def blob_path(centres_px, size=16):  # centres (B, T, 2) -> (B, T, 1, H, W) one-hot (integer centres)
    centres = torch.as_tensor(centres_px)
    maps = torch.zeros(*centres.shape[:2], 1, size, size)
    b, t = torch.meshgrid(torch.arange(centres.shape[0]), torch.arange(centres.shape[1]), indexing="ij")
    maps[b, t, 0, centres[..., 0], centres[..., 1]] = 1.0
    return maps


def test_plugin_is_registered_from_its_own_distribution():
    entry = registry.registry().get("cost", "smooth-expected-distance")
    assert entry.dist == "vmpc-example"
    assert "smooth-expected-distance" in registry.names("cost")


def test_smoothness_penalty_is_the_path_acceleration():
    cost = registry.create("cost", "smooth-expected-distance", {"smoothness_weight": 2.0, "spread_weight": 0.0})
    plain = registry.create("cost", "expected-distance", {})
    goals = torch.tensor([[8.0, 12.0]])
    steady = [[8, 2], [8, 4], [8, 6], [8, 8]]  # constant velocity: no acceleration
    jerky = [[8, 2], [8, 6], [8, 4], [8, 8]]  # forward, back, forward: |a| = 6 then 6 px
    maps = blob_path([steady, jerky])
    out, base = cost(maps, goals), plain(maps, goals)
    assert base[0].item() == pytest.approx(base[1].item())  # expected distance cannot tell them apart
    assert out[0].item() == pytest.approx(base[0].item(), abs=1e-4)
    assert out[1].item() == pytest.approx(base[1].item() + 2.0 * (6 + 6), abs=1e-4)


def test_spread_penalty_and_pixel_weights():
    cost = registry.create("cost", "smooth-expected-distance",
                           {"smoothness_weight": 0.0, "spread_weight": 0.5, "final_step_weight": 1.0})
    plain = registry.create("cost", "expected-distance", {"final_step_weight": 1.0})
    maps = torch.zeros(1, 2, 2, 16, 16)
    maps[0, :, 0, 5, 5] = 1.0  # pixel 0: sharp at (5, 5), spread 0
    maps[0, :, 1, 4, 10] = maps[0, :, 1, 10, 10] = 0.5  # pixel 1: two points 6 px apart, std 3 px in rows
    goals = torch.tensor([[5.0, 5.0], [7.0, 10.0]])
    weights = torch.tensor([1.0, 2.0])
    spread = 2 * 3.0  # summed over 2 steps (the spread term carries no final-step weight)
    assert cost(maps, goals, weights).item() == pytest.approx(
        plain(maps, goals, weights).item() + 0.5 * 2.0 * spread, abs=1e-4)
    assert plain(maps, goals, weights).item() == pytest.approx(2.0 * (3 + 2 * 3), abs=1e-4)


def test_defaults_and_validation():
    cost = registry.create("cost", "smooth-expected-distance", {})
    assert (cost.config.smoothness_weight, cost.config.spread_weight) == (0.5, 0.1)
    uniform = torch.full((1, 3, 1, 8, 8), 1 / 64)
    spread_uniform = math.sqrt(2 * (64 - 1) / 12)  # discrete uniform over 8 values per axis
    expected = registry.create("cost", "expected-distance", {})(uniform, [[0.0, 0.0]]).item()
    assert cost(uniform, [[0.0, 0.0]]).item() == pytest.approx(expected + 0.1 * 3 * spread_uniform, rel=1e-5)
    from vmpc.errors import ConfigError

    with pytest.raises(ConfigError) as err:
        registry.create("cost", "smooth-expected-distance", {"smoothnes_weight": 1.0})
    assert "did you mean 'smoothness_weight'" in str(err.value)


def test_example_recipe_builds_its_components():
    data = yaml.safe_load((ROOT / "recipes" / "example_smooth.yaml").read_text())
    assert data["cost"]["type"] == "smooth-expected-distance"
    for section in ("cost", "sampler", "optimizer"):
        params = dict(data[section])
        component = registry.create(section, params.pop("type"), params)
        for key, value in params.items():
            assert getattr(component.config, key) == value
    sampler = registry.create("sampler", data["sampler"]["type"], {})
    assert sampler.initial(data["mpc"]["horizon"])[0].numel() == 5 * 3  # 5 distinct (dx, dy, lift) steps


def docs_section(text: str, name: str) -> str:
    match = re.search(rf"^#+ `{re.escape(name)}`.*?(?=^#+ |\Z)", text, flags=re.M | re.S)
    assert match, f"no section for `{name}` in docs/components.md"
    return match.group(0)


@pytest.mark.parametrize("kind, name", [("cost", "expected-distance"), ("cost", "neg-log-prob"),
                                        ("cost", "smooth-expected-distance"), ("sampler", "continuous"),
                                        ("sampler", "hybrid-lift"), ("optimizer", "cem"), ("optimizer", "mppi")])
def test_every_option_is_documented(kind, name):
    section = docs_section((ROOT / "docs" / "components.md").read_text(), name)
    options = registry.get_class(kind, name).Config.model_fields
    missing = [key for key in options if f"`{key}`" not in section]
    assert not missing, f"docs/components.md section `{name}` lacks {missing}"


def test_the_example_predictor_moves_frames_and_maps_with_one_kernel_per_step():
    predictor = registry.create("predictor", "global-kernel", {"image_size": 16})
    images, states = torch.rand(2, 1, 3, 16, 16), torch.zeros(2, 1, 3)
    actions = torch.zeros(2, 4, 3)
    maps = torch.zeros(2, 1, 16, 16)
    maps[:, 0, 8, 8] = 1.0
    with torch.no_grad():
        out = predictor(images, states, actions, maps)
        no_maps = predictor(images, states, actions)  # a batch without designated pixels
    assert out.images.shape == (2, 4, 3, 16, 16) and out.pixel_dists.shape == (2, 4, 1, 16, 16)
    torch.testing.assert_close(out.pixel_dists.sum((-2, -1)), torch.ones(2, 4, 1))  # mass moved, not made
    assert no_maps.pixel_dists.shape == (2, 4, 0, 16, 16)
    torch.testing.assert_close(no_maps.images, out.images)
