"""A regular (non-editable) install ships the shaders and assets as package data."""

import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_non_editable_install_finds_data(tmp_path):
    # Install from a copy: setuptools' build folder in the checkout would keep removed files.
    source = tmp_path / "source"
    shutil.copytree(
        ROOT, source, ignore=shutil.ignore_patterns(".git", ".venv", "build", "*.egg-info")
    )
    target = tmp_path / "site"
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "install",
            "--quiet",
            "--no-deps",
            "--target",
            str(target),
            str(source),
        ],
        check=True,
        capture_output=True,
    )
    data = target / "kinematics_data"
    for name in ("assets/skeleton.asf", "assets/walk.amc", "assets/wave.amc", "assets/rest.amc"):
        assert (data / name).is_file(), name
    assert sorted(
        p.name for p in (data / "shaders").iterdir() if p.suffix in (".vert", ".frag")
    ) == sorted(p.name for p in (ROOT / "shaders").iterdir() if p.suffix in (".vert", ".frag"))
    code = (
        "import viewer.model.paths as p, kinematics.cli.main as c; "
        "print(p.data_directory('assets')); print(p.shader_directory()); "
        "raise SystemExit(c.main(['info', str(p.data_directory('assets') / 'skeleton.asf')]))"
    )
    run = subprocess.run(
        [sys.executable, "-c", code],
        cwd=tmp_path,
        env={"PYTHONPATH": str(target), "PATH": "/usr/bin:/bin"},
        capture_output=True,
        text=True,
    )
    assert run.returncode == 0, run.stderr
    lines = run.stdout.splitlines()
    assert lines[0] == str(data / "assets") and lines[1] == str(data / "shaders")
    assert "31 bones" in lines[2]
