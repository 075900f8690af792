"""Reading BVH, side by side with a plain line-by-line Python reader.

Run: ``.venv/bin/python benchmarks/bench_bvh.py`` (uses ``../shared/mocap`` or
``$KINEMATICS_SAMPLE_DATA``). The BVH is made here by converting the CMU
capture 01.asf + 01_01.amc (2751 frames) with ``write_bvh``. The baseline is
what one writes in plain Python: split the lines, walk the hierarchy token by
token, ``float`` over each row's tokens (``map``, the fastest plain form),
one array of all rows. The two readers run alternately, so load from other
processes on the machine weighs on both alike; figures are medians.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from timing import SAMPLE_DATA  # noqa: E402

from kinematics import read_amc, read_asf, read_bvh, write_bvh  # noqa: E402

DATA = SAMPLE_DATA
RUNS = 21


def alternate_ms(functions: list, runs: int) -> list[float]:
    """Median wall time of each function in milliseconds, the functions run in turn."""
    times = [[] for _ in functions]
    for _ in range(runs):
        for function, spent in zip(functions, times, strict=True):
            start = time.perf_counter()
            function()
            spent.append(time.perf_counter() - start)
    return [1e3 * float(np.median(spent)) for spent in times]


def plain_read_bvh(path: Path) -> tuple[list[dict], np.ndarray]:
    """Line-by-line reader: joints as dicts, frame rows as a float array."""
    with open(path) as stream:
        lines = stream.read().splitlines()
    joints, stack, index = [], [], 0
    while lines[index].strip().upper() != "MOTION":
        tokens = lines[index].split()
        index += 1
        if not tokens:
            continue
        word = tokens[0]
        if word in ("ROOT", "JOINT"):
            joints.append({"name": tokens[1], "parent": stack[-1] if stack else -1})
        elif word == "End":
            joints.append({"name": "end", "parent": stack[-1]})
        elif word == "{":
            stack.append(len(joints) - 1)
        elif word == "}":
            stack.pop()
        elif word == "OFFSET":
            joints[-1]["offset"] = [float(v) for v in tokens[1:4]]
        elif word == "CHANNELS":
            joints[-1]["channels"] = tokens[2 : 2 + int(tokens[1])]
    frames = int(lines[index + 1].split(":")[1])
    width = sum(len(joint.get("channels", ())) for joint in joints)
    rows = []
    for line in lines[index + 3 :]:
        tokens = line.split()
        if not tokens:
            continue
        if len(tokens) != width:
            raise ValueError(f"row has {len(tokens)} values, expected {width}")
        rows.append(list(map(float, tokens)))
    if len(rows) != frames:
        raise ValueError("Frames: disagrees with the rows")
    return joints, np.array(rows)


def main() -> None:
    if not (DATA / "01.asf").is_file():
        sys.exit(f"sample data not found in {DATA}; set KINEMATICS_SAMPLE_DATA")
    skeleton = read_asf(DATA / "01.asf")
    motion = read_amc(DATA / "01_01.amc", skeleton)
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "01_01.bvh"
        write_bvh(path, skeleton, motion)
        _, values = plain_read_bvh(path)
        _, bvh_motion = read_bvh(path)  # compiles the scanner (cached on disk)
        size = path.stat().st_size / 1e6
        plain, ours = alternate_ms([lambda: plain_read_bvh(path), lambda: read_bvh(path)], RUNS)
    print(
        f"BVH of 01_01: {bvh_motion.num_frames} frames x {values.shape[1]} channels, "
        f"{size:.1f} MB; medians of {RUNS} alternating runs"
    )
    print(f"{'read':<28} {'plain Python':>14} {'read_bvh':>10} {'speed-up':>9}")
    print(
        f"{'hierarchy + frames (ms)':<28} {plain:>14.1f} {ours:>10.1f} {plain / ours:>8.1f}x"
        "  (goal >= 5x)"
    )


if __name__ == "__main__":
    main()
