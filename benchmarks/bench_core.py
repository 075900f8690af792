"""Reading AMC and forward kinematics of a whole capture, side by side with plain Python.

Run: ``.venv/bin/python benchmarks/bench_core.py`` (uses ``../shared/mocap`` or
``$KINEMATICS_SAMPLE_DATA``). The baselines are written here the way
AMCParser (github.com/CalciferZh/AMCParser) does it: a line-by-line reader
building a dict per frame, and FK recursing over the joints of each frame
with 3x3 numpy products. Figures are medians of several runs on this machine.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from timing import SAMPLE_DATA, median_seconds  # noqa: E402

from kinematics import forward_kinematics, read_amc, read_asf  # noqa: E402

DATA = SAMPLE_DATA
CPP_FK_ALL_FRAMES_MS = 5.0  # the C++/Eigen course framework, frame by frame, as given in issue 2
AMCPARSER_READ_MS = 136.0  # AMCParser on the reference machine, as given in issue 2


def median_ms(function, runs: int) -> float:
    """Median wall time of ``function()`` over ``runs`` runs, in milliseconds."""
    return 1e3 * median_seconds(function, runs)


def plain_read_amc(path: Path) -> list[dict[str, list[float]]]:
    """Line-by-line reader: one dict of bone -> values per frame."""
    with open(path) as stream:
        content = stream.read().splitlines()
    for index, line in enumerate(content):
        if line.strip() == ":DEGREES":
            content = content[index + 1 :]
            break
    frames: list[dict[str, list[float]]] = []
    for line in content:
        tokens = line.split()
        if not tokens:
            continue
        if tokens[0].isnumeric():
            frames.append({})
        else:
            frames[-1][tokens[0]] = [float(value) for value in tokens[1:]]
    return frames


def euler_xyz(angles: np.ndarray) -> np.ndarray:
    """``Rz @ Ry @ Rx`` for angles (3,) in radians."""
    cx, cy, cz = np.cos(angles)
    sx, sy, sz = np.sin(angles)
    rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return rz @ ry @ rx


def plain_fk(skeleton, frames: list[dict[str, list[float]]]) -> np.ndarray:
    """Per-frame recursion over the joints, AMCParser style; bone ends (F, B, 3)."""
    children = [skeleton.children(b) for b in range(skeleton.num_bones)]
    inverse = [np.linalg.inv(c) for c in skeleton.axis]
    out = np.zeros((len(frames), skeleton.num_bones, 3))

    def visit(frame, b, matrix, coordinate, ends):
        name = skeleton.bone_names[b]
        rotation = np.zeros(3)
        values = iter(frame.get(name, [])[3:] if b == 0 else frame.get(name, []))
        for axis in range(3):
            if skeleton.dof_mask[b, axis]:
                rotation[axis] = next(values)
        local = skeleton.axis[b].dot(euler_xyz(np.deg2rad(rotation))).dot(inverse[b])
        if b == 0:
            matrix, coordinate = local, np.array(frame["root"][:3])
        else:
            matrix = matrix.dot(local)
            coordinate = coordinate + skeleton.length[b] * matrix.dot(skeleton.direction[b])
        ends[b] = coordinate
        for child in children[b]:
            visit(frame, child, matrix, coordinate, ends)

    for f, frame in enumerate(frames):
        visit(frame, 0, None, None, out[f])
    return out


def row(label: str, value: float, unit: str, note: str) -> None:
    """Print one aligned line of the report."""
    print(f"  {label:<28} {value:9.2f} {unit:<3} {note}")


def warm_up_seconds() -> dict[str, float]:
    """Import time and first calls in a fresh process (compiled code loaded from cache)."""
    code = (
        "import time; t=time.perf_counter(); import kinematics as k; t1=time.perf_counter();"
        f"s=k.read_asf({str(DATA / '01.asf')!r}); m=k.read_amc({str(DATA / '01_01.amc')!r}, s);"
        "t2=time.perf_counter(); k.forward_kinematics(s, m); t3=time.perf_counter();"
        "print(t1-t, t2-t1, t3-t2)"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT
    )
    values = [float(v) for v in out.stdout.split()]
    return dict(zip(["import", "first read", "first fk"], values, strict=True))


def main() -> None:
    if not (DATA / "01_01.amc").is_file():
        sys.exit(f"sample data not found in {DATA} (set KINEMATICS_SAMPLE_DATA)")
    asf, amc = DATA / "01.asf", DATA / "01_01.amc"
    skeleton = read_asf(asf)
    motion = read_amc(amc, skeleton)
    forward_kinematics(skeleton, motion)
    frames = plain_read_amc(amc)
    reference = plain_fk(skeleton, frames[:50])
    ours = forward_kinematics(skeleton, motion).end[:50]
    assert np.allclose(reference[:, 1:], ours[:, 1:], atol=1e-9), "baseline disagrees"

    size = amc.stat().st_size / 1e6
    print(f"data: {amc.name}, {motion.num_frames} frames, {size:.1f} MB; medians of repeated runs")
    plain_read = median_ms(lambda: plain_read_amc(amc), 7)
    fast_read = median_ms(lambda: read_amc(amc, skeleton), 21)
    print("\nAMC read")
    row(
        "plain line-by-line Python",
        plain_read,
        "ms",
        f"AMCParser ~{AMCPARSER_READ_MS:g} ms elsewhere",
    )
    row(
        "kinematics.read_amc", fast_read, "ms", f"{plain_read / fast_read:.1f}x faster (goal >= 5x)"
    )

    plain_all = median_ms(lambda: plain_fk(skeleton, frames), 3)
    fast_all = median_ms(lambda: forward_kinematics(skeleton, motion), 21)
    posture = motion.posture(100)
    single_us = 1e3 * median_ms(lambda: forward_kinematics(skeleton, posture), 2001)
    print("\nFK of all frames")
    per_frame = 1e3 * plain_all / motion.num_frames
    row("per-frame Python loop", plain_all, "ms", f"{per_frame:.0f} us per frame")
    row(
        "kinematics, all frames",
        fast_all,
        "ms",
        f"{plain_all / fast_all:.0f}x faster (goal >= 100x)",
    )
    row("C++/Eigen course framework", CPP_FK_ALL_FRAMES_MS, "ms", "as given; goal: under it")
    row("kinematics, one posture", single_us, "us", "")

    warm = warm_up_seconds()
    print("\nfresh process (compiled kernels loaded from the on-disk cache)")
    for name, seconds in warm.items():
        row(name, 1e3 * seconds, "ms", "")


if __name__ == "__main__":
    main()
