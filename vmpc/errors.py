"""User-facing errors. The CLI prints their one-line message and exits with status 2; bugs stay tracebacks.

A message shows a value the user wrote through `shown` (a repr) or `clipped` (a key or name as written): a
value of any size, a self-containing list or a control character never makes the line long or unreadable."""

import difflib
import reprlib

SHOWN_CHARS = 80  # the most of one user value an error line carries


def clipped(text: str, limit: int = SHOWN_CHARS) -> str:
    """`text` with control characters escaped (no terminal codes in an error line), cut to `limit` chars."""
    if not isinstance(text, str):  # a key YAML read as a number, a list...
        return shown(text, limit)
    text = "".join(c if c.isprintable() else repr(c)[1:-1] for c in text[:limit + 1])
    return text if len(text) <= limit else text[:limit - 3] + "..."


_REPR = reprlib.Repr()  # (keyword arguments only from Python 3.12)
_REPR.maxlevel, _REPR.maxdict, _REPR.maxlist, _REPR.maxtuple, _REPR.maxset = 3, 4, 6, 6, 6
_REPR.maxstring = _REPR.maxlong = _REPR.maxother = SHOWN_CHARS


def shown(value, limit: int = SHOWN_CHARS) -> str:
    """repr(value) for an error line: nested containers, long strings and huge ints abbreviated, at most
    `limit` characters; never builds the full repr of a big value."""
    if isinstance(value, int) and value.bit_length() > 4 * limit:  # repr itself refuses past 4300 digits
        return f"an integer of about {int(value.bit_length() * 0.30103) + 1} digits"
    return clipped(_REPR.repr(value), limit)


def did_you_mean(word, choices, otherwise: str | None = None) -> str:
    """" (did you mean 'CHOICE'?)" for the choice closest to `word`; where none is close, `otherwise`
    (by default "; valid: CHOICE, ...")."""
    choices = [str(c) for c in choices]
    close = difflib.get_close_matches(str(word), choices, n=1)
    if close:
        return f" (did you mean '{close[0]}'?)"
    return f"; valid: {', '.join(choices)}" if otherwise is None else otherwise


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


class PredictionError(VmpcError):
    """A predictor whose chosen plan's prediction is not finite (NaN or inf weights, say): planning stops
    before that plan is executed; `episode` is the record of what ran until then, for the run folder."""

    def __init__(self, message: str, episode=None):
        super().__init__(message)
        self.episode = episode


class WorkerLost(VmpcError):
    """A worker process died (killed, out of memory); what finished before it is kept."""
