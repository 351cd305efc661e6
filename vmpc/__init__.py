"""vmpc: visual model-predictive control with action-conditioned video prediction."""

from vmpc.errors import CheckpointError, ConfigError, DataError, PluginError, RecipeError, VmpcError

API_VERSION = 1
__version__ = "0.1.0"

__all__ = ["API_VERSION", "CheckpointError", "ConfigError", "DataError", "PluginError", "RecipeError",
           "VmpcError", "__version__"]
