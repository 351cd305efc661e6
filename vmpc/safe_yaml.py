"""The one YAML reader of recipes, `--set` values and run folders' recipe.yaml: `yaml.safe_load` within bounds.

Safe loading alone executes nothing, but it still lets a few hundred bytes ask for gigabytes: aliases that
expand into each other (a "billion laughs"), nesting deep enough to exhaust the interpreter's stack, an alias
inside its own anchor (a list that contains itself). Those are refused while the document is still a graph of
nodes, before a Python object is built; so are duplicate keys, which plain PyYAML resolves silently by keeping
the last. A recipe is small: the bounds are far above any real one and far below anything that hurts.
"""

from __future__ import annotations

from pathlib import Path

import yaml

from vmpc.errors import RecipeError, clipped, shown

MAX_BYTES = 1_000_000  # a recipe is a few kB
MAX_DEPTH = 32  # nested mappings and lists, aliases expanded (shipped recipes: 4)
MAX_NODES = 20_000  # scalars, lists and mappings of the document, aliases expanded (shipped recipes: < 200)

_MERGE_TAG = "tag:yaml.org,2002:merge"


class _Refused(yaml.YAMLError):
    def __init__(self, problem: str, at=None):  # at: the node or event it is about (for its line)
        super().__init__(problem)
        self.problem = problem
        self.problem_mark = getattr(at, "start_mark", None)


class _Loader(yaml.SafeLoader):
    """SafeLoader that checks the composed node graph (size, depth, cycles) and refuses duplicate keys."""

    def compose_node(self, parent, index):
        # PyYAML composes recursively: stop at MAX_DEPTH, long before Python's recursion limit
        self._depth = getattr(self, "_depth", 0) + 1
        try:
            if self._depth > MAX_DEPTH:
                raise _Refused(f"nested more than {MAX_DEPTH} levels deep", self.peek_event())
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def compose_document(self):
        node = super().compose_document()
        _check_graph(node)
        return node

    def construct_mapping(self, node, deep=False):
        if isinstance(node, yaml.MappingNode):
            first: dict = {}
            for key_node, _ in node.value:
                if key_node.tag == _MERGE_TAG or not isinstance(key_node, yaml.ScalarNode):
                    continue  # merged keys may be overridden; a non-scalar key is refused by PyYAML itself
                key = self.construct_object(key_node)
                if key in first:
                    raise _Refused(f"duplicate key {shown(key)} (first on line {first[key].start_mark.line + 1})",
                                   key_node)
                first[key] = key_node
        return super().construct_mapping(node, deep=deep)


def _check_graph(root: yaml.Node | None) -> None:
    """Refuse a node graph whose expansion (every alias replaced by its anchor's content) has more than
    MAX_NODES nodes or MAX_DEPTH levels, or never ends (an alias inside its own anchor). Each distinct node is
    visited once, so an alias bomb is measured without being expanded."""
    if root is None:
        return
    measured: dict[int, tuple[int, int]] = {}  # id(node) -> (expanded nodes, expanded depth)
    active: set[int] = set()

    def measure(node: yaml.Node, depth: int) -> tuple[int, int]:
        key = id(node)
        if key in active:
            raise _Refused("an alias refers to the list or mapping that contains it", node)
        if key not in measured:
            if depth > MAX_DEPTH:
                raise _Refused(f"nested more than {MAX_DEPTH} levels deep (aliases expanded)", node)
            if isinstance(node, yaml.ScalarNode):
                measured[key] = (1, 1)
            else:
                children = node.value if isinstance(node, yaml.SequenceNode) else \
                    [child for pair in node.value for child in pair]
                active.add(key)
                sizes = [measure(child, depth + 1) for child in children]
                active.discard(key)
                measured[key] = (1 + sum(s for s, _ in sizes), 1 + max((d for _, d in sizes), default=0))
        size, height = measured[key]
        if size > MAX_NODES:
            raise _Refused(f"expands to more than {MAX_NODES} values (aliases expanded)", node)
        if depth + height - 1 > MAX_DEPTH:
            raise _Refused(f"nested more than {MAX_DEPTH} levels deep (aliases expanded)", node)
        return size, height

    measure(root, 1)


def _line(exc) -> str:
    mark = getattr(exc, "problem_mark", None)
    return str(mark.line + 1) if mark is not None else "?"


def _too_big(source) -> RecipeError:
    return RecipeError(f"{source}: larger than {MAX_BYTES // 1000} kB; a recipe is a few kB")


def loads(text: str, source) -> object:
    """The YAML document `text` as Python values; `source` (a file, or `--set key=value`) heads the one-line
    RecipeError for malformed YAML, a tag, or a document past the bounds above."""
    if len(text) > MAX_BYTES:
        raise _too_big(source)
    try:
        return yaml.load(text, Loader=_Loader)  # _Loader is a SafeLoader: no tag constructs anything
    except _Refused as exc:
        raise RecipeError(f"{source}: line {_line(exc)}: {exc.problem}") from None
    except yaml.constructor.ConstructorError as exc:
        raise RecipeError(f"{source}: line {_line(exc)}: YAML tags are not allowed ({clipped(exc.problem)})") \
            from None
    except yaml.YAMLError as exc:
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise RecipeError(f"{source}: line {_line(exc)}: malformed YAML: {clipped(problem)}") from None
    except ValueError as exc:  # a scalar PyYAML resolves but Python refuses: 5000 digits, a 13th month
        raise RecipeError(f"{source}: a value YAML cannot convert ({clipped(str(exc))})") from None


def read_mapping(path: Path, what: str = "a recipe") -> dict:
    """The mapping a YAML file holds; RecipeError naming `path` for a file that is missing, a folder, too
    big, not UTF-8, malformed or past the bounds (see `loads`), or not a mapping."""
    path = Path(path)
    if not path.exists():
        raise RecipeError(f"{path}: file not found")
    if path.is_dir():
        raise RecipeError(f"{path}: is a folder, not {what} file")
    try:
        with open(path, "rb") as f:
            raw = f.read(MAX_BYTES + 1)
    except OSError as exc:
        raise RecipeError(f"{path}: cannot read: {exc.strerror or exc}") from None
    if len(raw) > MAX_BYTES:
        raise _too_big(path)
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise RecipeError(f"{path}: not UTF-8 text (byte {exc.start})") from None
    data = loads(text, path)
    if not isinstance(data, dict):
        raise RecipeError(f"{path}: {what} must be a mapping of sections (got {type(data).__name__})")
    return data
