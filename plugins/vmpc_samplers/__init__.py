"""Built-in vmpc samplers."""

from vmpc.hookspecs import ComponentSpec, hookimpl


@hookimpl
def vmpc_components():
    return []
