"""Start-up time of ``kinematics --version`` against ``python -c "import numpy"``, same run.

Each command runs ``--repeats`` times alternately in fresh processes; prints
the medians and their ratio (the bar: at most 4x). Asserts nothing.

Run: ``.venv/bin/python benchmarks/bench_startup.py [--repeats N]``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

BIN = Path(sys.executable).parent


def seconds(command: list[str]) -> float:
    """Wall-clock seconds of one run of ``command``."""
    started = time.perf_counter()
    subprocess.run(command, check=True, capture_output=True)
    return time.perf_counter() - started


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=15)
    repeats = parser.parse_args().repeats
    commands = {
        "kinematics --version": [str(BIN / "kinematics"), "--version"],
        'python -c "import numpy"': [sys.executable, "-c", "import numpy"],
    }
    times = {name: [] for name in commands}
    for _ in range(repeats):
        for name, command in commands.items():
            times[name].append(seconds(command))
    medians = {name: statistics.median(values) for name, values in times.items()}
    print(f"start-up, median of {repeats} runs; load {os.getloadavg()[0]:.2f}")
    for name, value in medians.items():
        print(f"  {name:<28} {1e3 * value:8.1f} ms")
    ours, numpy_ = medians.values()
    print(f"  ratio {ours / numpy_:.2f}x (bar: at most 4x)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
