"""YAML recipes → validated configuration, in two stages.

Stage one checks the top level (schema version, known sections, a `type` for every component section) and finds
each component in the registry; stage two lets the component's own pydantic `Config` validate its options, so an
unknown option is reported in the component's own terms. Every error is one line naming the file and key path:

    recipes/x.yaml: optimizer.elites: must be <= samples (got 300)

A recipe may start from another with `extends: FILE` (a path like any other: the recipe's folder, then the
repository root): the base's sections are taken, and every section the recipe writes replaces the base's section
whole (so its options never mix with another component's). Bases may extend bases; the run folder's recipe.yaml
holds the merged result.
"""

from __future__ import annotations

import copy
import re
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from vmpc import registry
from vmpc.config import check_seed, resolve_target, validate_config
from vmpc.errors import CheckpointError, ConfigError, PluginError, RecipeError, clipped, did_you_mean, shown
from vmpc.files import write_text_atomic
from vmpc.outputs import claim
from vmpc.safe_yaml import loads, read_mapping

SCHEMA_VERSION = 1
COMPONENT_SECTIONS = {"env": "env", "predictor": "predictor", "cost": "cost", "sampler": "sampler",
                      "optimizer": "optimizer"}
# Core sections are validated by models that live with the code that uses them (imported on demand).
CORE_SECTIONS = {
    "mpc": "vmpc.planning.config:MpcConfig",
    "task": "vmpc.planning.task:TaskConfig",
    "collect": "vmpc.data.collect:CollectConfig",
    "train": "vmpc.training.config:TrainConfig",
    "bench": "vmpc.evaluation.bench:BenchConfig",
}
SCALARS = {"vmpc": int, "name": str, "seed": int, "device": str, "description": str}
TOP_LEVEL = [*SCALARS, *COMPONENT_SECTIONS, *CORE_SECTIONS]


def repo_root() -> Path:
    """The checkout this package runs from (for an installed wheel: the current directory)."""
    here = Path(__file__).resolve().parents[1]
    return here if (here / "pyproject.toml").exists() else Path.cwd()


@dataclass
class Recipe:
    path: Path
    data: dict  # validated top level, component params validated and paths resolved
    configs: dict = field(default_factory=dict)  # section -> validated pydantic model
    command: str | None = None  # the command line that loaded it, written atop the run folder's recipe.yaml

    @property
    def seed(self) -> int:
        return int(self.data.get("seed", 0))

    @property
    def name(self) -> str:
        return str(self.data.get("name") or self.path.stem)

    def config(self, section: str):
        """The validated Config of a component or core section (core sections get their defaults if absent)."""
        if section not in self.configs:
            if section in CORE_SECTIONS:
                self.configs[section] = _validate_core(self.path, section, {})
            else:
                raise RecipeError(f"{self.path}: {section}: section missing")
        return self.configs[section]

    def build(self, section: str):
        """Instantiate the component of a section through the registry."""
        if section not in COMPONENT_SECTIONS:
            raise ValueError(f"{section} is not a component section")
        if section not in self.data:
            raise RecipeError(f"{self.path}: {section}: section missing (it needs at least a `type:`)")
        try:
            return registry.create(COMPONENT_SECTIONS[section], self.data[section]["type"], self.config(section))
        except CheckpointError as exc:  # the file a recipe's `checkpoint:` names: say which recipe and key
            raise RecipeError(f"{self.path}: {section}.checkpoint: {exc}") from None

    def with_overrides(self, overrides: list[str]) -> Recipe:
        """This recipe with `--set`-style overrides applied, validated again (same file, same command)."""
        data = copy.deepcopy(self.data)
        for item in overrides:
            apply_override(self.path, data, item)
        recipe = validate(self.path, data)
        recipe.command = self.command
        return recipe

    def run_dir(self, out: str | Path | None = None, name: str | None = None, *, command: str,
                force: bool = False, resume: bool = False) -> Path:
        """Create the run folder of `command` (default a new runs/<name>-<time>/; `out` only as
        vmpc.outputs.claim allows, with `force` and `resume`) and write the resolved recipe into it."""
        out = claim(new_run_folder(name or self.name) if out is None else out, command, force=force,
                    resume=resume)
        self.write_to(out)
        return out

    def write_to(self, folder: Path) -> None:
        """The resolved recipe as `folder`/recipe.yaml, headed by the command line that ran it."""
        header = f"# {clipped(self.command, 10_000)}\n" if self.command else ""
        write_text_atomic(Path(folder) / "recipe.yaml", header + yaml.safe_dump(self.data, sort_keys=False))


def new_run_folder(name: str) -> Path:
    """runs/<name>-<time>/, with -2, -3... when a run of the same second has it already."""
    base = Path("runs") / f"{name}-{time.strftime('%Y%m%d-%H%M%S')}"
    folder, n = base, 1
    while folder.exists():
        n += 1
        folder = base.with_name(f"{base.name}-{n}")
    return folder


def load_recipe(path: str | Path, overrides: list[str] | None = None) -> Recipe:
    """Read, override, and validate a recipe. Raises RecipeError with a one-line message."""
    path = Path(path)
    data, origin = _read_merged(path, ())
    for item in overrides or []:
        apply_override(path, data, item)
        origin.pop(item.partition("=")[0].strip().split(".")[0], None)  # set on the command line now
    try:
        return validate(path, data)
    except RecipeError as exc:  # a section that came from a base: say which file to edit
        section = str(exc).removeprefix(f"{path}: ").split(":")[0].split(".")[0]
        if origin.get(section, path) == path:
            raise
        raise RecipeError(f"{exc} (set in {origin[section]})") from None


def read_recipe(path: str | Path) -> dict:
    """A recipe file's mapping with its `extends:` bases merged in (a section written here replaces the base's)."""
    return _read_merged(Path(path), ())[0]


# the order of a merged recipe's keys (that of the shipped files), whichever file set each
_ORDER = {key: i for i, key in enumerate(dict.fromkeys(["vmpc", "name", "description", "seed", "device", *TOP_LEVEL]))}


def _read_merged(path: Path, chain: tuple[Path, ...]) -> tuple[dict, dict[str, Path]]:
    """(merged mapping, {top-level key: the file that set it})."""
    data = read_yaml(path)
    if chain or "extends" in data:  # each file of a chain is checked on its own, so its errors name it
        _check_version(path, data)
    if "extends" not in data:
        return data, {key: path for key in data}
    base = data.pop("extends")
    if not isinstance(base, str) or not base.strip():
        raise RecipeError(f"{path}: extends: must be the path of a recipe file (got {shown(base)})")
    base_path = resolve_path(path, base, "extends", must_exist=True)
    if not base_path.is_file():
        raise RecipeError(f"{path}: extends: is a folder, not a recipe file: {base}")
    chain = (*chain, path.resolve())
    if base_path.resolve() in chain:
        raise RecipeError(f"{path}: extends: {base} leads back to a recipe that extends it (a cycle)")
    merged, origin = _read_merged(base_path, chain)
    merged.update(data)
    origin.update({key: path for key in data})
    return dict(sorted(merged.items(), key=lambda item: _ORDER.get(item[0], len(_ORDER)))), origin


def _check_version(path: Path, data: dict) -> None:
    version = data.get("vmpc")
    if version is None:
        raise RecipeError(f"{path}: vmpc: missing schema version (add `vmpc: {SCHEMA_VERSION}` at the top)")
    if version != SCHEMA_VERSION or isinstance(version, bool):
        raise RecipeError(f"{path}: vmpc: unknown schema version {shown(version)} (this vmpc reads {SCHEMA_VERSION})")


def read_yaml(path: Path) -> dict:
    return read_mapping(path)


def with_options(recipe: Recipe, section: str, args, names=(), paths=()) -> Recipe:
    """`recipe` with a command's options set in `section` (`vmpc collect --episodes 5` sets
    collect.episodes) and validated again, so that the run folder's recipe.yaml says what ran: the one way
    `--episodes`, `--workers`, `--data`, `--iterations` and `--out` reach a recipe. Each of `names` and
    `paths` is read off `args` (absent or None: not given); a path is made absolute, against the current
    directory. Nothing given: `recipe` itself."""
    given = {}
    for name in (*names, *paths):
        value = getattr(args, name, None)
        if value is not None:
            given[name] = str(Path(value).resolve()) if name in paths else value
    if not given:
        return recipe
    data = copy.deepcopy(recipe.data)
    data[section] = {**(data.get(section) or {}), **given}
    changed = validate(recipe.path, data)
    changed.command = recipe.command
    return changed


def apply_override(path: Path, data: dict, item: str) -> None:
    """`--set optimizer.samples=100`: the value is parsed as YAML (safe), so numbers and lists keep their type."""
    key, sep, raw = item.partition("=")
    if not sep or not key.strip():
        raise RecipeError(f"{path}: --set {clipped(item)}: expected key.path=value")
    value = loads(raw, f"{path}: --set {clipped(key.strip())}") if raw.strip() else None
    parts = key.strip().split(".")
    node = data
    for i, part in enumerate(parts[:-1]):
        child = node.get(part)
        if child is None:
            child = node[part] = {}
        if not isinstance(child, dict):
            raise RecipeError(f"{path}: --set {clipped(key)}: {clipped('.'.join(parts[:i + 1]))} is not a section")
        node = child
    node[parts[-1]] = value
    # a core section may adjust its other fields to the one set, e.g. `task` switching between its two forms
    on_set = getattr(_core_class(path, parts[0]), "on_set", None) if len(parts) == 2 and parts[0] in CORE_SECTIONS \
        else None
    if on_set is not None and isinstance(data.get(parts[0]), dict):
        on_set(data[parts[0]], parts[1])


def validate(path: Path, data: dict) -> Recipe:
    data = copy.deepcopy(data)
    _check_version(path, data)
    for key in data:
        if key == "extends":
            raise RecipeError(f"{path}: extends: only a recipe file can extend another (not --set)")
        if key not in TOP_LEVEL:
            raise RecipeError(f"{path}: {clipped(key)}: unknown section{did_you_mean(key, [*TOP_LEVEL, 'extends'])}")
    for key, typ in SCALARS.items():
        if key in data and (not isinstance(data[key], typ) or isinstance(data[key], bool)):
            raise RecipeError(f"{path}: {key}: must be {typ.__name__} (got {shown(data[key])})")
    if "seed" in data:
        try:
            check_seed(data["seed"])
        except ValueError as exc:
            raise RecipeError(f"{path}: seed: {exc}") from None
    if "device" in data and not re.fullmatch(r"auto|cpu|cuda(:\d+)?", data["device"]):
        raise RecipeError(f"{path}: device: must be auto, cpu, cuda or cuda:N (got {shown(data['device'])})")

    recipe = Recipe(path=path, data=data)
    for section, kind in COMPONENT_SECTIONS.items():
        if section not in data:
            continue
        params = data[section]
        if not isinstance(params, dict):
            raise RecipeError(f"{path}: {section}: must be a mapping with a `type:` (got {shown(params)})")
        if "type" not in params:
            raise RecipeError(f"{path}: {section}.type: missing (available: {', '.join(registry.names(kind))})")
        params = dict(params)
        name = params.pop("type")
        try:
            entry = registry.registry().get(kind, str(name))
            cls = entry.load()
        except PluginError as exc:
            raise RecipeError(f"{path}: {section}.type: {exc}") from None
        # a component with a `device` option follows the recipe's top-level `device:` unless it sets its own
        if "device" in data and "device" not in params and "device" in cls.Config.model_fields:
            params["device"] = data["device"]
        resolve_paths(path, section, cls.Config, params)
        recipe.configs[section] = _validated(path, section, cls.Config, params)
        config = recipe.configs[section]
        # With a checkpoint the architecture comes from the file: keep only what the recipe set, so a run
        # folder's recipe.yaml does not pin preset sizes that another checkpoint would contradict.
        from_file = bool(getattr(config, "checkpoint", None))
        data[section] = {"type": name, **config.model_dump(mode="json", exclude_unset=from_file)}
    for section in CORE_SECTIONS:
        if section in data:
            params = data[section]
            if not isinstance(params, dict):
                raise RecipeError(f"{path}: {section}: must be a mapping (got {shown(params)})")
            recipe.configs[section] = _validate_core(path, section, params)
            data[section] = recipe.configs[section].model_dump(mode="json")
    return recipe


def _core_class(path: Path, section: str):
    try:
        return resolve_target(CORE_SECTIONS[section])
    except (ImportError, AttributeError) as exc:
        raise RecipeError(f"{path}: {section}: this installation cannot read it ({exc})") from None


def _validate_core(path: Path, section: str, params: dict):
    config_cls = _core_class(path, section)
    params = dict(params)
    resolve_paths(path, section, config_cls, params)
    return _validated(path, section, config_cls, params)


def _validated(path: Path, section: str, config_cls, params: dict):
    try:
        return validate_config(config_cls, params)
    except ConfigError as exc:
        key = f"{section}.{exc.key}" if exc.key else section
        raise RecipeError(f"{path}: {key}: {exc.message}") from None


def resolve_paths(path: Path, section: str, config_cls, params: dict) -> None:
    """Resolve the Config's path fields: relative to the recipe's folder first, then the repository root."""
    for key, info in config_cls.model_fields.items():
        extra = info.json_schema_extra if isinstance(info.json_schema_extra, dict) else {}
        kind = extra.get("vmpc_path")
        value = params.get(key)
        if kind and isinstance(value, list):  # a list of paths: each resolved, `section.key[i]` in errors
            params[key] = [str(resolve_path(path, item, f"{section}.{key}[{i}]", must_exist=(kind == "input")))
                           if isinstance(item, str) and item else item for i, item in enumerate(value)]
            continue
        if not kind or not isinstance(value, str) or not value:
            continue
        params[key] = str(resolve_path(path, value, f"{section}.{key}", must_exist=(kind == "input")))


def resolve_path(recipe_path: Path, value: str, key: str, must_exist: bool) -> Path:
    p = Path(value).expanduser()
    if p.is_absolute():
        candidates = [p]
    else:
        candidates = [recipe_path.parent.resolve() / p, repo_root() / p]
    for c in candidates:
        try:
            if c.exists():
                return c
        except OSError as exc:  # a name longer than the file system takes, ...
            raise RecipeError(f"{recipe_path}: {key}: cannot be a path: {clipped(value)} ({exc.strerror})") \
                from None
    if must_exist:
        raise RecipeError(f"{recipe_path}: {key}: file not found: {clipped(value)} "
                          f"(looked in {', '.join(str(c.parent) for c in candidates)})")
    # an output that does not exist yet: relative to the repository root (where `runs/`, `data/` live)
    return candidates[-1]


def section_params(recipe: Recipe, section: str) -> dict[str, Any]:
    """A component section's params without `type` (for building a component in another process)."""
    params = dict(recipe.data[section])
    params.pop("type", None)
    return params
