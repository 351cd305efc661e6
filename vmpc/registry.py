"""Plugin discovery and lookup by (kind, name).

Every component, built-in or third-party, arrives through the `vmpc` entry-point group: each entry point
names a module with a `vmpc_components` hook implementation. Component classes may be given lazily as
"module:Class" strings, so listing and validating import neither torch-heavy models nor robosuite.
"""

from __future__ import annotations

import importlib.metadata as md
import os
from dataclasses import dataclass, field
from typing import Any

import pluggy
from pydantic import BaseModel

from vmpc import hookspecs
from vmpc.config import KINDS, resolve_target, validate_config
from vmpc.errors import PluginError, clipped, did_you_mean

GROUP = "vmpc"


@dataclass
class Entry:
    kind: str
    name: str
    target: Any
    description: str
    dist: str
    version: str
    _cls: Any = None

    def load(self):
        """Import (once) and return the component class."""
        if self._cls is None:
            target = self.target
            if isinstance(target, str):
                try:
                    target = resolve_target(target)
                except Exception as exc:  # a broken plugin is the user's to fix, not a crash
                    raise PluginError(
                        f"{self.kind} '{self.name}' from {self.dist}: cannot import {self.target}: "
                        f"{type(exc).__name__}: {exc}") from exc
            config = getattr(target, "Config", None)
            if not (isinstance(config, type) and issubclass(config, BaseModel)):  # the contract: a pydantic Config
                raise PluginError(f"{self.kind} '{self.name}' from {self.dist}: {clipped(str(self.target))} has no "
                                  f"pydantic `Config` class (subclass vmpc.interfaces.ComponentConfig)")
            self._cls = target
        return self._cls


@dataclass
class Registry:
    entries: dict = field(default_factory=dict)  # (kind, name) -> Entry
    failed: list = field(default_factory=list)  # (distribution, entry point, error message)
    duplicates: list = field(default_factory=list)  # messages
    duplicated: dict = field(default_factory=dict)  # (kind, name) -> its message

    def get(self, kind: str, name: str) -> Entry:
        if (kind, name) in self.duplicated:  # only the name asked for: a clash elsewhere is not this key's
            raise PluginError(self.duplicated[(kind, name)])
        if kind not in KINDS:
            raise PluginError(f"unknown component kind '{kind}' (kinds: {', '.join(KINDS)})")
        try:
            return self.entries[(kind, name)]
        except KeyError:
            raise PluginError(unknown_name_message(kind, name, self.names(kind))) from None

    def names(self, kind: str) -> list[str]:
        return sorted(n for (k, n) in self.entries if k == kind)

    def add(self, entry: Entry) -> None:
        """Register `entry`, as discovery does each plugin's component. A (kind, name) that another
        distribution already provides is recorded in `duplicates`, and get() then refuses that key."""
        key = (entry.kind, entry.name)
        other = self.entries.get(key)
        if other is not None and other.dist != entry.dist:
            message = (f"{entry.kind} '{entry.name}' is provided by two distributions: {other.dist} and "
                       f"{entry.dist} (uninstall one, or set VMPC_DISABLE_PLUGINS={entry.dist})")
            self.duplicates.append(message)
            self.duplicated[key] = message
        self.entries[key] = entry


def unknown_name_message(kind: str, name: str, choices: list[str]) -> str:
    msg = f"unknown {kind} '{clipped(name)}'" + did_you_mean(name, choices, otherwise="")
    return msg + (f"; available: {', '.join(choices)}" if choices else "; none installed")


def _disabled() -> set[str]:
    return {d.strip().lower() for d in os.environ.get("VMPC_DISABLE_PLUGINS", "").split(",") if d.strip()}


def discover() -> Registry:
    """Load every entry point of the `vmpc` group (skipping disabled distributions) into a fresh registry.

    Each entry point is loaded and registered on its own, not through pluggy's load_setuptools_entrypoints:
    that stops at the first plugin that fails to import, where here a broken plugin is recorded in
    `failed` (shown by `vmpc list`) and every other plugin still loads."""
    reg = Registry()
    pm = pluggy.PluginManager(GROUP)
    pm.add_hookspecs(hookspecs)
    disabled = _disabled()
    seen_eps = set()
    for ep in sorted(md.entry_points(group=GROUP), key=lambda e: (e.dist.name if e.dist else "", e.name)):
        dist = ep.dist.name if ep.dist else "?"
        version = ep.dist.version if ep.dist else "?"
        if dist.lower() in disabled or (dist, ep.name) in seen_eps:
            continue
        seen_eps.add((dist, ep.name))
        try:
            module = ep.load()
            plugin_name = f"{dist}:{ep.name}"
            pm.register(module, name=plugin_name)  # pluggy checks the implementation against the hookspec
            impls = [i for i in pm.hook.vmpc_components.get_hookimpls() if i.plugin_name == plugin_name]
            specs = [spec for impl in impls for spec in impl.function()]
            for spec in specs:
                spec = hookspecs.ComponentSpec(*spec)
                if spec.kind not in KINDS:
                    raise PluginError(f"component '{spec.name}' has unknown kind '{spec.kind}'")
                reg.add(Entry(spec.kind, spec.name, spec.target, spec.description, dist, version))
        except Exception as exc:  # one broken plugin must not take the others down
            reg.failed.append((dist, ep.name, f"{type(exc).__name__}: {exc}"))
    return reg


_REGISTRY: Registry | None = None


def registry(refresh: bool = False) -> Registry:
    global _REGISTRY
    if _REGISTRY is None or refresh:
        _REGISTRY = discover()
    return _REGISTRY


def get_class(kind: str, name: str):
    return registry().get(kind, name).load()


def names(kind: str) -> list[str]:
    """The registered component names of one kind."""
    return registry().names(kind)


def validate_params(kind: str, name: str, params: dict | None):
    """Stage two of validation: the component's own pydantic Config. Raises ConfigError with the key path."""
    cls = get_class(kind, name)
    return validate_config(cls.Config, params or {})


def create(kind: str, name: str, params: dict | None = None):
    """Build a component from validated params: `create("optimizer", "cem", {"samples": 100})`."""
    cls = get_class(kind, name)
    config = params if isinstance(params, cls.Config) else validate_config(cls.Config, params or {})
    if kind == "predictor" and getattr(config, "checkpoint", None) is not None:
        from vmpc import weights  # lazy: torch, which listing and validating do without

        return weights.build(cls, config)  # the checkpoint's architecture and trained weights
    return cls(config)
