"""User-facing errors. The CLI prints their one-line message and exits with status 2; bugs stay tracebacks."""


class VmpcError(Exception):
    """An error the user can cause and fix: bad recipe, missing file, corrupt shard, broken plugin."""


class RecipeError(VmpcError):
    """A recipe (or a --set override) that does not validate."""


class ConfigError(VmpcError):
    """Component parameters that do not validate; `key` is the dotted path inside the component."""

    def __init__(self, key: str, message: str):
        self.key = key
        self.message = message
        super().__init__(f"{key}: {message}" if key else message)

    def __reduce__(self):  # picklable, so an error raised in a worker process reaches the parent
        return (type(self), (self.key, self.message))


class PluginError(VmpcError):
    """Plugin discovery problems: duplicates, unknown names, import failures."""


class CheckpointError(VmpcError):
    """A checkpoint that is missing, truncated, or of another predictor / API version."""


class DataError(VmpcError):
    """A dataset that is missing, corrupt, or of another env configuration."""


class WorkerLost(VmpcError):
    """A worker process died (killed, out of memory); what finished before it is kept."""
