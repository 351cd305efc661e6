"""Plugin discovery through real entry points: built-ins, duplicates, broken plugins, disabling, laziness."""

import json
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from vmpc import registry
from vmpc.errors import PluginError
from vmpc.interfaces import KINDS

BUILTINS = {
    "predictor": {"dna", "cdna", "sna", "sna-general", "sna-transformed"},
    "cost": {"neg-log-prob", "expected-distance"},
    "sampler": {"continuous", "hybrid-lift"},
    "optimizer": {"cem", "mppi"},
    "env": {"sawyer-push"},
}


def make_dist(site, dist, module, body):
    """Install a tiny distribution into `site`: a dist-info with a `vmpc` entry point, and its module."""
    info = site / f"{dist.replace('-', '_')}-0.3.dist-info"
    info.mkdir(parents=True)
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {dist}\nVersion: 0.3\n")
    (info / "entry_points.txt").write_text(f"[vmpc]\nmain = {module}\n")
    (site / f"{module}.py").write_text(textwrap.dedent(body))


DUPLICATE = """
    from vmpc.hookspecs import ComponentSpec, hookimpl
    @hookimpl
    def vmpc_components():
        return [ComponentSpec("cost", "expected-distance", "vmpc_costs.expected_distance:ExpectedDistance", "dup")]
"""
BROKEN = "raise ImportError('libfoo.so: cannot open shared object file')\n"


def test_builtins_are_registered_through_entry_points():
    reg = registry.registry(refresh=True)
    assert not reg.failed, reg.failed
    for kind, expected in BUILTINS.items():
        assert expected <= set(registry.names(kind)), (kind, registry.names(kind))
        for name in expected:
            assert reg.get(kind, name).dist == "vmpc"


def test_unknown_name_suggests_the_closest():
    with pytest.raises(PluginError, match=r"unknown optimizer 'cme' \(did you mean 'cem'\?\)"):
        registry.registry().get("optimizer", "cme")


def test_create_validates_params():
    opt = registry.create("optimizer", "cem", {"samples": 50, "elites": 5})
    assert opt.config.samples == 50 and opt.config.elites == 5
    from vmpc.errors import ConfigError
    with pytest.raises(ConfigError, match="elites: must be <= samples"):
        registry.create("optimizer", "cem", {"samples": 5, "elites": 10})


def test_every_component_appears_in_vmpc_list_and_docs(vmpc_cli, root):
    out = vmpc_cli("list")
    assert out.returncode == 0, out.stderr
    docs = "\n".join(p.read_text() for p in (root / "docs").rglob("*.md"))
    reg = registry.registry(refresh=True)
    assert reg.entries
    for (kind, name), entry in reg.entries.items():
        line = next((ln for ln in out.stdout.splitlines() if ln.split()[:1] == [name]), None)
        assert line is not None, f"{kind} {name} missing from `vmpc list`"
        assert entry.dist in line and entry.description in line
        assert f"`{name}`" in docs, f"{kind} {name} is not documented in docs/"


def test_duplicate_names_both_distributions(tmp_path, vmpc_cli):
    make_dist(tmp_path, "vmpc-dup-costs", "vmpc_dup_costs", DUPLICATE)
    out = vmpc_cli("list", env={"PYTHONPATH": str(tmp_path)})
    assert out.returncode == 2
    assert "expected-distance" in out.stdout and "vmpc-dup-costs" in out.stdout and " vmpc " in out.stdout
    # and creating anything refuses while the conflict stands, naming both
    code = ("from vmpc import registry\n"
            "try:\n registry.create('cost', 'expected-distance', {})\n"
            "except Exception as e: print(type(e).__name__, e)")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env={"PYTHONPATH": str(tmp_path), "PATH": ""})
    assert "PluginError" in res.stdout and "vmpc-dup-costs" in res.stdout and "vmpc and" in res.stdout


def test_broken_plugin_is_listed_and_others_work(tmp_path, vmpc_cli):
    make_dist(tmp_path, "vmpc-broken", "vmpc_broken", BROKEN)
    out = vmpc_cli("list", env={"PYTHONPATH": str(tmp_path)})
    assert out.returncode == 0, out.stderr
    assert "failed to load" in out.stdout
    assert "vmpc-broken" in out.stdout and "libfoo.so" in out.stdout
    assert "cem" in out.stdout and "expected-distance" in out.stdout


def test_disable_plugins_skips_distributions(tmp_path, vmpc_cli):
    make_dist(tmp_path, "vmpc-broken", "vmpc_broken", BROKEN)
    make_dist(tmp_path, "vmpc-dup-costs", "vmpc_dup_costs", DUPLICATE)
    out = vmpc_cli("list", env={"PYTHONPATH": str(tmp_path),
                                "VMPC_DISABLE_PLUGINS": "vmpc-broken, vmpc-dup-costs"})
    assert out.returncode == 0, out.stdout + out.stderr
    assert "vmpc-broken" not in out.stdout and "vmpc-dup-costs" not in out.stdout


@pytest.mark.parametrize("argv", [["--help"], ["list"], ["validate", "recipes/sna_expdist.yaml"]])
def test_light_commands_import_neither_robosuite_nor_mujoco(argv, root):
    code = ("import sys, json\nfrom vmpc.cli.main import main\n"
            "try:\n    rc = main(%r)\nexcept SystemExit as e:\n    rc = e.code\n"
            "heavy = sorted(m for m in sys.modules if m.split('.')[0] in ('robosuite', 'mujoco'))\n"
            "print('RESULT', json.dumps({'rc': rc, 'heavy': heavy}))" % argv)
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=root)
    result = json.loads(res.stdout.split("RESULT", 1)[1])
    assert result["rc"] in (0, None), res.stdout + res.stderr
    assert result["heavy"] == []


@pytest.mark.parametrize("argv", [["--help"], ["list"]])
def test_help_and_list_do_not_even_import_torch(argv, root):
    code = ("import sys\nfrom vmpc.cli.main import main\n"
            "try:\n    main(%r)\nexcept SystemExit:\n    pass\n"
            "print('HEAVY', sorted(m for m in sys.modules if m.split('.')[0] == 'torch'))" % argv)
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=root)
    assert res.stdout.strip().endswith("HEAVY []"), res.stdout[-300:] + res.stderr[-300:]


def test_every_kind_has_built_ins_and_every_component_implements_its_kinds_interface():
    from vmpc import interfaces

    bases = {"predictor": interfaces.VideoPredictor, "cost": interfaces.PlanningCost,
             "sampler": interfaces.ActionSampler, "optimizer": interfaces.Optimizer, "env": interfaces.Env}
    assert sorted(KINDS) == sorted(bases)  # the design's five kinds, each with its interface
    entries = registry.registry().entries.values()
    assert {entry.kind for entry in entries if entry.dist == "vmpc"} == set(KINDS)  # a built-in of each
    for entry in entries:
        assert issubclass(entry.load(), bases[entry.kind]), f"{entry.kind} {entry.name}"


def test_offers_tells_an_implemented_optional_method_from_the_interface_default():
    from vmpc.interfaces import Env, offers

    class Plain(Env):
        name = "plain"

    class Probing(Plain):
        def probe_episode(self, script, seed, steps, context_frames):
            return None

    class Foreign:  # duck-typed, outside the interfaces
        def config_fingerprint(self):
            return {}

    assert not offers(Plain, "probe_episode") and not offers(Plain, "config_fingerprint")
    assert offers(Probing, "probe_episode") and offers(Probing(), "probe_episode")
    assert not offers(Probing, "config_fingerprint")  # inherited from Env: the default
    assert offers(Foreign, "config_fingerprint") and not offers(Foreign, "probe_episode")


def test_every_optional_attribute_the_docs_list_is_declared_on_its_interface():
    import re

    from vmpc import interfaces

    kinds = {"predictor": interfaces.VideoPredictor, "cost": interfaces.PlanningCost,
             "sampler": interfaces.ActionSampler, "optimizer": interfaces.Optimizer, "env": interfaces.Env}
    text = (Path(__file__).parents[2] / "docs" / "interfaces.md").read_text()
    table = text.split("## Attributes the core reads when present", 1)[1].split("\n## ", 1)[0]
    rows = [line.split("|")[1:3] for line in table.splitlines() if line.startswith("| `")]
    assert len(rows) > 20
    for names, on in rows:
        for name in re.findall(r"`([a-z_]+)", names):
            for kind in re.findall(r"[a-z]+", on):
                if kind in kinds:
                    assert name in dir(kinds[kind]), f"{kind} {name}"


class _NoConfig:  # a plugin component that forgot its Config (issue 38, F13)
    name = "bare"


def _with_entries(monkeypatch, *entries):
    """The live registry with `entries` added as if a plugin provided them (undone after the test)."""
    reg = registry.registry()
    for name in ("entries", "duplicates", "duplicated"):
        monkeypatch.setattr(reg, name, type(getattr(reg, name))(getattr(reg, name)))
    for entry in entries:
        reg.add(entry)
    return reg


def test_a_component_without_a_config_is_a_plugin_error_naming_it(monkeypatch, tmp_path):
    from vmpc.recipe import load_recipe

    _with_entries(monkeypatch, registry.Entry("cost", "bare", _NoConfig, "no Config", "bare-dist", "0.1"))
    path = tmp_path / "r.yaml"
    path.write_text("vmpc: 1\ncost: {type: bare}\n")
    with pytest.raises(Exception) as info:
        load_recipe(path)
    assert type(info.value).__name__ == "RecipeError"
    assert str(info.value) == (f"{path}: cost.type: cost 'bare' from bare-dist: {_NoConfig!s} has no pydantic "
                               "`Config` class (subclass vmpc.interfaces.ComponentConfig)")


def test_a_duplicate_is_blamed_on_its_own_section_only(monkeypatch, tmp_path):  # issue 38, M3
    from vmpc.errors import RecipeError
    from vmpc.recipe import load_recipe

    builtin = registry.registry().get("cost", "expected-distance")
    _with_entries(monkeypatch, registry.Entry("cost", "expected-distance", builtin.target, "dup", "other-dist", "1"))
    path = tmp_path / "r.yaml"
    path.write_text("vmpc: 1\nsampler: {type: continuous}\ncost: {type: expected-distance}\n")
    with pytest.raises(RecipeError) as info:
        load_recipe(path)
    assert str(info.value).startswith(f"{path}: cost.type: cost 'expected-distance' is provided by two "
                                      f"distributions: {builtin.dist} and other-dist")
    path.write_text("vmpc: 1\nsampler: {type: continuous}\n")
    assert load_recipe(path).config("sampler")  # a clash elsewhere does not break this recipe


def test_a_checkpoint_that_is_a_folder_names_recipe_and_key(tmp_path, root):  # issue 38, M2
    from vmpc.errors import RecipeError
    from vmpc.planning.validation import check_recipe
    from vmpc.recipe import load_recipe

    (tmp_path / "ckpt").mkdir()
    path = root / "recipes" / "sna_expdist.yaml"
    recipe = load_recipe(path, [f"predictor.checkpoint={tmp_path / 'ckpt'}"])
    for action in (check_recipe, lambda r: r.build("predictor")):
        with pytest.raises(RecipeError) as info:
            action(recipe)
        assert str(info.value) == (f"{path}: predictor.checkpoint: {tmp_path / 'ckpt'}: is a folder, not a "
                                   "checkpoint file")
