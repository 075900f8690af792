"""The viewer's structure: its packages import only those below them, without cycles,
and no module or function grows past what a newcomer reads whole."""

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
LAYERS = {"model": 0, "edit": 1, "render": 1, "export": 2, "ui": 3}
"""Subpackages of viewer by layer; the top-level modules are above them all."""
TOP = 4
MAX_MODULE_LINES = 600
MAX_FUNCTION_LINES = 150


def modules() -> dict[str, Path]:
    """Every module of viewer by dotted name."""
    found = {}
    for path in (ROOT / "viewer").rglob("*.py"):
        name = ".".join(path.relative_to(ROOT).with_suffix("").parts)
        found[name.removesuffix(".__init__")] = path
    return found


def imports(found: dict[str, Path]) -> dict[str, set[str]]:
    """The viewer modules each module imports, anywhere in it (TYPE_CHECKING blocks too)."""
    graph = {}
    for name, path in found.items():
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        graph[name] = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom):
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                module = (
                    ".".join(base + [node.module or ""]).strip(".") if node.level else node.module
                )
                for alias in node.names:
                    full = f"{module}.{alias.name}"
                    graph[name].add(full if full in found else module)
            elif isinstance(node, ast.Import):
                graph[name].update(alias.name for alias in node.names)
        graph[name] = {other for other in graph[name] if other in found and other != name}
    return graph


def layer(name: str) -> int:
    parts = name.split(".")
    return LAYERS.get(parts[1], TOP) if len(parts) > 2 else TOP


def test_viewer_packages_import_only_those_below_them():
    graph = imports(modules())
    broken = [
        f"{name} -> {other}"
        for name, others in graph.items()
        for other in others
        if layer(other) > layer(name)
        or (layer(other) == layer(name) < TOP and other.split(".")[1] != name.split(".")[1])
    ]
    assert not broken


def test_viewer_modules_import_each_other_without_cycles():
    graph = imports(modules())
    done, path = set(), []

    def visit(name: str) -> None:
        assert name not in path, " -> ".join(path[path.index(name) :] + [name])
        if name in done:
            return
        path.append(name)
        for other in sorted(graph[name]):
            visit(other)
        path.pop()
        done.add(name)

    for name in sorted(graph):
        visit(name)


def test_viewer_modules_and_functions_stay_readable():
    long = []
    for name, path in modules().items():
        text = path.read_text()
        if text.count("\n") > MAX_MODULE_LINES:
            long.append(f"{name}: {text.count(chr(10))} lines")
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                body = node.end_lineno - node.body[0].lineno + 1
                if body > MAX_FUNCTION_LINES:
                    long.append(f"{name}.{node.name}: {body} lines of body")
    assert not long
