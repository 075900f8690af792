"""The architecture holds: layers import downwards only, no import cycle, readable sizes.

Read from the sources' import statements (every one, including those inside
functions and under ``TYPE_CHECKING``), so the rules of docs/architecture.md
stay true as the code grows.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
LAYERS = {
    "kinematics": {"core": 0, "formats": 1, "ik": 2, "edit": 3, "study": 3, "cli": 4},
    "viewer": {"model": 0, "edit": 1, "render": 1, "export": 2, "ui": 3},
}
"""Each package's subpackages by layer: a subpackage imports only lower layers (its own too).
A module at the top of the package (``kinematics/__init__.py``, ``viewer/window.py``) is above all,
and the top modules may import each other (no cycle, as everywhere)."""
TOP = 10
MODULE_LINES = 600
FUNCTION_LINES = 150
SCANNERS = {"kinematics/formats/amc_scan.py", "kinematics/formats/bvh_scan.py"}
"""The byte scanners: one compiled loop each, exempt from the function length."""


def modules() -> dict[str, Path]:
    """Dotted module name -> source file, for every module of kinematics and viewer."""
    found = {}
    for package in LAYERS:
        for path in sorted((ROOT / package).rglob("*.py")):
            parts = list(path.relative_to(ROOT).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            found[".".join(parts)] = path
    return found


def imports(name: str, path: Path, known: dict[str, Path]) -> set[str]:
    """The project modules that module ``name`` (file ``path``) imports, anywhere in it."""
    package = name.split(".") if path.name == "__init__.py" else name.split(".")[:-1]
    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - node.level + 1]
                module = ".".join(base + ([node.module] if node.module else []))
            else:
                module = node.module
            found.add(module)
            found.update(f"{module}.{alias.name}" for alias in node.names)
    return {module for module in found if module in known and module != name}


def graph() -> dict[str, set[str]]:
    known = modules()
    return {name: imports(name, path, known) for name, path in known.items()}


def layer(name: str) -> tuple[str, int]:
    """The package and layer of module ``name``."""
    parts = name.split(".")
    package = parts[0]
    if len(parts) > 2 or (len(parts) == 2 and parts[1] in LAYERS[package]):
        return package, LAYERS[package].get(parts[1], TOP)
    return package, TOP


def test_packages_import_only_the_layers_below_them():
    wrong = []
    for name, imported in graph().items():
        package, level = layer(name)
        home = name.split(".")[:2]
        for other in imported:
            other_package, other_level = layer(other)
            if other.split(".")[:2] == home:
                continue
            if package == "kinematics" and other_package == "viewer":
                wrong.append(f"{name} imports {other} (the library never imports the viewer)")
            elif package == other_package and other_level >= level and level != TOP:
                wrong.append(f"{name} imports {other}, a layer not below it")
    assert not wrong, "\n".join(sorted(wrong))


def test_no_import_cycle():
    edges = graph()
    cycles, state = [], {}

    def visit(name, path):
        state[name] = "open"
        for other in sorted(edges[name]):
            if state.get(other) == "open":
                cycles.append(" -> ".join([*path[path.index(other) :], other]))
            elif other not in state:
                visit(other, [*path, other])
        state[name] = "done"

    for name in sorted(edges):
        if name not in state:
            visit(name, [name])
    assert not cycles, "\n".join(cycles)


def test_layers_are_seen():
    """The rules above read real imports: the layers exist and import each other."""
    edges = graph()
    assert "kinematics.core.fk" in edges["kinematics.ik.jacobian"]
    assert any(module.startswith("viewer.model.") for module in edges["viewer.window"])


@pytest.mark.parametrize("name", sorted(modules()))
def test_modules_and_functions_stay_readable(name):
    path = modules()[name]
    text = path.read_text(encoding="utf-8")
    lines = text.count("\n")
    assert lines <= MODULE_LINES, (
        f"{path.relative_to(ROOT)}: {lines} lines (at most {MODULE_LINES})"
    )
    if str(path.relative_to(ROOT)) in SCANNERS:
        return
    long = []
    for node in ast.walk(ast.parse(text)):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            body = node.body
            if ast.get_docstring(node) is not None and len(body) > 1:
                body = body[1:]
            lines = node.end_lineno - body[0].lineno + 1
            if lines > FUNCTION_LINES:
                long.append(f"{node.name}: {lines} lines")
    assert not long, f"{path.relative_to(ROOT)}: " + ", ".join(long)
