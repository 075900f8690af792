"""Benchmark scripts of this checkout and of an earlier commit, side by side in one run.

Each script named runs from this checkout and from the tree of ``--baseline``
(extracted with ``git archive``; each tree runs its own copy of the script),
alternately (the baseline first in every other round), ``--rounds`` times
after one warm-up round of each (which fills numba's cache). Every figure
of a line is the median over the rounds; a line whose words are the same
in both outputs is printed with the baseline's figures, this checkout's
and the ratio of the first figure (this / baseline).

With ``--here``, this checkout's copy of each script runs on both trees (a
script the baseline lacks, written against what both trees have, as
``bench_ik_calls.py``).

Run: ``.venv/bin/python benchmarks/compare_commits.py --baseline COMMIT bench_ik.py bench_edit.py``.
Prints medians; asserts nothing.
"""

from __future__ import annotations

import argparse
import io
import os
import re
import shutil
import statistics
import subprocess
import sys
import tarfile
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SAMPLE_DATA = Path(os.environ.get("KINEMATICS_SAMPLE_DATA", ROOT.parent / "shared" / "mocap"))
NUMBER = re.compile(r"-?\d+(?:\.\d+)?(?:e-?\d+)?")


def extract(commit: str, folder: Path) -> Path:
    """The tree of ``commit`` in ``folder``."""
    archive = subprocess.run(
        ["git", "-C", str(ROOT), "archive", commit], capture_output=True, check=True
    ).stdout
    with tarfile.open(fileobj=io.BytesIO(archive)) as tar:
        tar.extractall(folder, filter="data")
    return folder


def run(tree: Path, script: str, arguments: list[str]) -> list[str]:
    """The output lines of ``tree``'s ``benchmarks/SCRIPT`` run on ``tree``'s code."""
    environment = {
        **os.environ,
        "PYTHONPATH": str(tree),
        "KINEMATICS_SAMPLE_DATA": str(SAMPLE_DATA),
    }
    result = subprocess.run(
        [sys.executable, str(tree / "benchmarks" / script), *arguments],
        cwd=tree,
        env=environment,
        capture_output=True,
        text=True,
    )
    if result.returncode:
        sys.exit(f"{tree / 'benchmarks' / script} failed:\n{result.stderr[-2000:]}")
    return result.stdout.splitlines()


def medians(outputs: list[list[str]]) -> list[tuple[str, list[float]]]:
    """Per line: its words with the numbers blanked, and each number's median over the runs."""
    lines = []
    for rows in zip(*outputs, strict=True):
        shape = NUMBER.sub("#", rows[0])
        if any(NUMBER.sub("#", row) != shape for row in rows):
            lines.append((rows[-1], []))  # the words changed between runs: shown as last run
            continue
        figures = [[float(x) for x in NUMBER.findall(row)] for row in rows]
        lines.append((shape, [statistics.median(values) for values in zip(*figures, strict=True)]))
    return lines


def shown(figures: list[float]) -> str:
    return " ".join(f"{x:.4g}" for x in figures[:4])


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scripts", nargs="+", help="benchmark scripts in benchmarks/")
    parser.add_argument("--baseline", required=True, help="the commit to compare against")
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--repeats", type=int, default=None, help="passed to each script")
    parser.add_argument(
        "--here", action="store_true", help="run this checkout's copy of each script on both"
    )
    options = parser.parse_args()
    arguments = [] if options.repeats is None else ["--repeats", str(options.repeats)]
    with tempfile.TemporaryDirectory() as temporary:
        baseline = extract(options.baseline, Path(temporary))
        trees = {"baseline": baseline, "this": ROOT}
        for script in options.scripts:
            if options.here:
                shutil.copy(ROOT / "benchmarks" / script, baseline / "benchmarks" / script)
            outputs = {name: [] for name in trees}
            for round_ in range(options.rounds + 1):
                order = list(trees.items())
                for name, tree in order[::-1] if round_ % 2 else order:
                    lines = run(tree, script, arguments)
                    if round_:  # the first round warms up
                        outputs[name].append(lines)
            before, after = medians(outputs["baseline"]), medians(outputs["this"])
            print(f"== {script}: baseline {options.baseline} vs this checkout, ")
            print(f"   medians of {options.rounds} alternating runs; load {os.getloadavg()[0]:.2f}")
            for (shape, old), (same, new) in zip(before, after, strict=False):
                if shape != same or not old or not new:
                    continue
                ratio = f"{new[0] / old[0]:.3f}x" if old[0] else "-"
                print(f"{shape.strip()[:70]:<70} | {shown(old):>24} | {shown(new):>24} | {ratio}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
