"""The pluggy hook specifications of vmpc: one hook, through which every plugin offers its components."""

from __future__ import annotations

from typing import NamedTuple

import pluggy

hookspec = pluggy.HookspecMarker("vmpc")
hookimpl = pluggy.HookimplMarker("vmpc")


class ComponentSpec(NamedTuple):
    kind: str  # predictor | cost | sampler | optimizer | env
    name: str  # what a recipe's `type:` names
    target: object  # the class, or a lazy "package.module:Class" string imported on first use
    description: str = ""  # one line for `vmpc list` (so listing imports nothing heavy)


@hookspec
def vmpc_components() -> list[ComponentSpec]:
    """Return the components this plugin provides."""
