"""The layers of kinematics: no import cycle between its modules, no package importing upwards.

Every import counts, at the top of a module, inside a function or under
``TYPE_CHECKING``: core < formats < ik < edit, study < cli.
"""

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
LAYERS = {"core": 0, "formats": 1, "ik": 2, "edit": 3, "study": 3, "cli": 4}


def module_imports() -> dict[str, set[str]]:
    """Each kinematics module's name, and the kinematics modules it imports."""
    files = {}
    for path in (ROOT / "kinematics").rglob("*.py"):
        parts = path.relative_to(ROOT).with_suffix("").parts
        files[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    graph = {}
    for name, path in files.items():
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        imported = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                imported.update(alias.name for alias in node.names)
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    above = package.split(".")[: len(package.split(".")) - node.level + 1]
                    base = ".".join([*above, *([node.module] if node.module else [])])
                imported.add(base)
                imported.update(f"{base}.{alias.name}" for alias in node.names)
        graph[name] = {other for other in imported if other in files and other != name}
    return graph


def test_no_import_cycle_between_modules():
    graph = module_imports()
    done, path = set(), []

    def visit(name):
        if name in path:
            raise AssertionError(f"import cycle: {' -> '.join(path[path.index(name) :] + [name])}")
        if name in done:
            return
        path.append(name)
        for other in sorted(graph[name]):
            visit(other)
        path.pop()
        done.add(name)

    for name in sorted(graph):
        visit(name)


def test_packages_import_only_packages_below_them():
    wrong = []
    for name, imported in module_imports().items():
        layer = name.split(".")[1] if name.count(".") >= 2 else None
        for other in imported:
            below = other.split(".")[1] if other.count(".") >= 2 else None
            if layer and below and below != layer and LAYERS[below] >= LAYERS[layer]:
                wrong.append(f"{name} imports {other}")
    assert not wrong
