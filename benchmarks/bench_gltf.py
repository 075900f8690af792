"""Writing and reading glTF (GLB), side by side with BVH, and the size of a GLB beside its AMC.

Run: ``.venv/bin/python benchmarks/bench_gltf.py`` (uses ``../shared/mocap`` or
``$KINEMATICS_SAMPLE_DATA``). The motion is CMU 01_01 (01.asf, 31 bones) repeated to
10,000 frames; each of the four steps (write GLB, read GLB, write BVH, read BVH) runs in
turn, so load from other processes weighs on all alike; figures are medians. Bars (issue
23): writing and reading the GLB each within 0.5 s; CMU 01_01 (2751 frames) as GLB no
larger than 1.5 times its AMC.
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

from kinematics import Motion, read_amc, read_asf, read_bvh, read_gltf, write_bvh, write_gltf  # noqa: E402

FRAMES = 10_000
RUNS = 7
BAR_SECONDS = 0.5
BAR_SIZE = 1.5


def repeated(motion: Motion, frames: int) -> Motion:
    """``motion`` played over and over to ``frames`` frames."""
    take = np.arange(frames) % motion.num_frames
    return Motion(
        motion.angles[take],
        motion.translation[take],
        motion.stretch[take],
        motion.degrees,
        motion.frame_rate,
        skeleton=motion.skeleton,
    )


def medians(steps: dict, runs: int) -> dict[str, float]:
    """Median wall time of each step, seconds, the steps run in turn ``runs`` times."""
    times = {name: [] for name in steps}
    for _ in range(runs):
        for name, step in steps.items():
            start = time.perf_counter()
            step()
            times[name].append(time.perf_counter() - start)
    return {name: float(np.median(spent)) for name, spent in times.items()}


def main() -> int:
    asf, amc = SAMPLE_DATA / "01.asf", SAMPLE_DATA / "01_01.amc"
    if not asf.is_file():
        print(f"sample data not found in {SAMPLE_DATA} (set KINEMATICS_SAMPLE_DATA)")
        return 1
    skeleton = read_asf(asf)
    capture = read_amc(amc, skeleton)
    motion = repeated(capture, FRAMES)
    with tempfile.TemporaryDirectory() as folder:
        glb, bvh = Path(folder) / "long.glb", Path(folder) / "long.bvh"
        write_gltf(glb, skeleton, motion)  # compile and warm the kernels once
        write_bvh(bvh, skeleton, motion)
        read_gltf(glb)
        read_bvh(bvh)
        figures = medians(
            {
                "write GLB": lambda: write_gltf(glb, skeleton, motion),
                "read GLB": lambda: read_gltf(glb),
                "write BVH": lambda: write_bvh(bvh, skeleton, motion),
                "read BVH": lambda: read_bvh(bvh),
            },
            RUNS,
        )
        print(
            f"{FRAMES} frames, {skeleton.num_bones} bones ({len(skeleton.joint_names)} joints "
            f"with the End Sites), medians of {RUNS} runs:"
        )
        for name, seconds in figures.items():
            bar = f"  (bar {BAR_SECONDS} s)" if "GLB" in name else ""
            print(f"  {name:<10} {seconds:6.3f} s{bar}")
        print(f"  GLB {glb.stat().st_size / 1e6:.2f} MB, BVH {bvh.stat().st_size / 1e6:.2f} MB")
        short = Path(folder) / "01_01.glb"
        write_gltf(short, skeleton, {"01_01": capture})
        ratio = short.stat().st_size / amc.stat().st_size
        print(
            f"CMU 01_01 ({capture.num_frames} frames): GLB {short.stat().st_size / 1e6:.2f} MB, "
            f"AMC {amc.stat().st_size / 1e6:.2f} MB: {ratio:.2f}x the AMC (bar {BAR_SIZE}x)"
        )
    within = ratio <= BAR_SIZE and all(
        seconds <= BAR_SECONDS for name, seconds in figures.items() if "GLB" in name
    )
    print("within the bars" if within else "OVER A BAR")
    return 0 if within else 1


if __name__ == "__main__":
    sys.exit(main())
