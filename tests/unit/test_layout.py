"""The core's layout: no import circle (imports inside functions included), no core module importing a
built-in plugin, no file over 400 lines, and every in-function import of the core's own modules explained."""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).parents[2]
CORE = ROOT / "vmpc"
PLUGINS = {path.name for path in (ROOT / "plugins").iterdir() if path.is_dir() and path.name.startswith("vmpc_")}
MAX_LINES = 400


def module_name(path: Path) -> str:
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imports(path: Path) -> list[tuple[str, ast.stmt, bool]]:
    """(imported module, statement, inside a function) for each import in `path`, `from a import b` read as
    a.b where a.b is a module."""
    tree = ast.parse(path.read_text())
    found = []

    def visit(node, in_function):
        for child in ast.iter_child_nodes(node):
            inner = in_function or isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef))
            if isinstance(child, ast.Import):
                found.extend((alias.name, child, in_function) for alias in child.names)
            elif isinstance(child, ast.ImportFrom) and child.module and child.level == 0:
                for alias in child.names:
                    full = f"{child.module}.{alias.name}"
                    found.append((full if module_path(full) else child.module, child, in_function))
            visit(child, inner)

    visit(tree, False)
    return found


def module_path(name: str) -> Path | None:
    base = ROOT.joinpath(*name.split("."))
    for candidate in (base.with_suffix(".py"), base / "__init__.py"):
        if candidate.is_file():
            return candidate
    return None


def core_modules() -> dict[str, Path]:
    return {module_name(path): path for path in sorted(CORE.rglob("*.py"))}


def graph() -> dict[str, set[str]]:
    modules = core_modules()
    return {name: {target for target, _, _ in imports(path) if target in modules and target != name}
            for name, path in modules.items()}


def cycle(edges: dict[str, set[str]]) -> list[str] | None:
    state, stack = {}, []

    def walk(node):
        state[node] = "open"
        stack.append(node)
        for target in sorted(edges.get(node, ())):
            if state.get(target) == "open":
                return stack[stack.index(target):] + [target]
            if target not in state:
                found = walk(target)
                if found:
                    return found
        state[node] = "done"
        stack.pop()
        return None

    for node in sorted(edges):
        if node not in state:
            found = walk(node)
            if found:
                return found
    return None


def test_the_cycle_finder_finds_one():
    assert cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert cycle({"a": {"b"}, "b": {"c"}, "c": set()}) is None


def test_the_graph_sees_imports_inside_functions():
    edges = graph()
    assert "vmpc.weights" in edges["vmpc.registry"]  # registry.create imports it where a predictor needs it


def test_no_import_circle_in_the_core():
    assert cycle(graph()) is None


def test_the_core_imports_no_built_in_plugin():
    offenders = [f"{module_name(path)} imports {target}" for path in CORE.rglob("*.py")
                 for target, _, _ in imports(path) if target.split(".")[0] in PLUGINS]
    assert offenders == []


def test_no_core_or_plugin_file_over_the_line_limit():
    files = [*CORE.rglob("*.py"), *(ROOT / "plugins").rglob("*.py")]
    long = [f"{path.relative_to(ROOT)}: {n}" for path in files if (n := len(path.read_text().splitlines())) > MAX_LINES]
    assert long == []


def test_an_import_inside_a_function_says_why_it_is_lazy():
    unexplained = []
    for path in CORE.rglob("*.py"):
        lines = path.read_text().splitlines()
        for target, statement, in_function in imports(path):
            if in_function and target.startswith("vmpc") and "# lazy" not in lines[statement.lineno - 1]:
                unexplained.append(f"{path.relative_to(ROOT)}:{statement.lineno} imports {target}")
    assert sorted(set(unexplained)) == []
