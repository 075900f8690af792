"""Every external program the tests run is installed by ``.ci/run`` (or is part of any Debian).

The programs are found by reading the test sources: the first word of every
command list given to ``subprocess``, every ``shutil.which`` name, and the
programs piped to (`` | PROGRAM``) in shell command f-strings. A new program in a test fails
here until ``.ci/run`` installs it and it is listed in ``PACKAGES``.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

TESTS = Path(__file__).resolve().parents[1]
CI_RUN = TESTS.parent / ".ci" / "run"
PACKAGES = {"Xvfb": "xvfb", "xdotool": "xdotool", "blender": "blender", "node": "nodejs"}
"""Program -> the Debian package that provides it."""
ESSENTIAL = {"bash", "head"}
"""Programs of Debian's essential packages (bash, coreutils), on every machine."""
RUNNERS = {"run", "Popen", "check_output", "check_call", "call"}


def programs_called() -> dict[str, set[str]]:
    """Program name -> the test files that run it."""
    found: dict[str, set[str]] = {}
    for path in TESTS.rglob("*.py"):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            if not isinstance(node, ast.Call):
                continue
            name = getattr(node.func, "attr", getattr(node.func, "id", ""))
            first = node.args[0] if node.args else None
            words = []
            if name in RUNNERS and isinstance(first, ast.List) and first.elts:
                head = first.elts[0]
                if isinstance(head, ast.Constant) and isinstance(head.value, str):
                    words.append(head.value)
            if name == "which" and isinstance(first, ast.Constant):
                words.append(first.value)
            for word in words:
                found.setdefault(word, set()).add(path.name)
        for command in (n for n in ast.walk(tree) if isinstance(n, ast.JoinedStr)):
            text = "".join(part.value for part in command.values if isinstance(part, ast.Constant))
            for word in re.findall(r" \| ([A-Za-z][\w.-]*)", text):
                found.setdefault(word, set()).add(path.name)
    return found


def installed_by_ci() -> set[str]:
    """The Debian packages ``.ci/run`` installs when missing."""
    text = CI_RUN.read_text(encoding="utf-8")
    listed = re.search(r"packages=\(([^)]*)\)", text)
    assert listed, ".ci/run lists its packages as packages=(...)"
    return set(listed.group(1).split())


def test_every_program_the_tests_run_is_installed_by_ci():
    called = programs_called()
    assert {"Xvfb", "xdotool"} <= set(called), "the window tests are seen"
    packages = installed_by_ci()
    for program, files in sorted(called.items()):
        if program in ESSENTIAL:
            continue
        assert program in PACKAGES, f"{program} (run by {sorted(files)}) needs an entry here"
        assert PACKAGES[program] in packages, f".ci/run must install {PACKAGES[program]}"
