"""The ``kinematics`` command line: one module per command."""

from __future__ import annotations

import sys


def main(argv: list[str] | None = None) -> int:
    """Run the CLI on ``argv`` (default ``sys.argv[1:]``) and return the exit status.

    ``kinematics --version`` answers from the installed metadata alone; every
    other command line goes to :func:`kinematics.cli.main.main`, whose
    commands import the readers and the compiled kernels they use.
    """
    words = sys.argv[1:] if argv is None else argv
    if list(words) == ["--version"]:
        from .options import version

        print(f"kinematics {version()}")
        return 0
    from .main import main as run

    return run(argv)
