"""The external checkers of glTF files: the Khronos glTF-Validator (node) and Blender.

``.ci/run`` installs both (Debian's ``blender`` with ``python3-numpy``, and the npm
package ``gltf-validator`` pinned in ``tests/gltf_validator/``). Where one is missing a
test skips, saying how to install it; on CI (``CI`` set) it fails instead, since CI
installs them.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
from pathlib import Path

import pytest

SUPPORT = Path(__file__).resolve().parent
VALIDATOR = SUPPORT.parent / "gltf_validator"
BLENDER_SCRIPT = SUPPORT / "blender_gltf.py"
TIMEOUT = 300  # seconds; Blender's start and a few imports take some 5 s


def missing(what: str) -> None:
    """Skip (fail on CI) because ``what`` is not installed."""
    message = f"{what} (.ci/run installs it)"
    if os.environ.get("CI"):
        pytest.fail(f"CI must have {message}")
    pytest.skip(f"needs {message}")


def validate(paths: list[Path]) -> list[dict]:
    """The glTF-Validator's report of each file (its JSON report as a dict)."""
    if not shutil.which("node") or not (VALIDATOR / "node_modules" / "gltf-validator").is_dir():
        missing("node and the npm package gltf-validator (npm ci --prefix tests/gltf_validator)")
    done = subprocess.run(
        ["node", str(VALIDATOR / "validate.js"), *map(str, paths)],
        capture_output=True,
        text=True,
        timeout=TIMEOUT,
    )
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout)


def blender(spec: dict, folder: Path) -> dict:
    """Run :mod:`blender_gltf` on ``spec`` in Blender without a window; its result."""
    if not shutil.which("blender"):
        missing("Blender (apt-get install blender python3-numpy)")
    spec_path, out_path = folder / "blender-spec.json", folder / "blender-out.json"
    spec_path.write_text(json.dumps(spec), encoding="utf-8")
    done = subprocess.run(
        ["blender", "-b", "--factory-startup", "--python-exit-code", "3", "--python",
         str(BLENDER_SCRIPT), "--", str(spec_path), str(out_path)],
        capture_output=True,
        text=True,
        timeout=TIMEOUT,
    )  # fmt: skip
    assert done.returncode == 0 and out_path.is_file(), done.stdout[-3000:] + done.stderr[-3000:]
    return json.loads(out_path.read_text(encoding="utf-8"))
