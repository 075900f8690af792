"""Full-body posing as a drag does it: the fixed cost of a prepared solve, and a 120-step drag.

On CMU subject 01 (``01.asf``, frame 500 of ``01_01.amc`` clamped to the
limits), both feet pinned (priority 0) and the left hand dragged (priority 1),
chains from the root with its translation, damped least squares at full step:

- the fixed cost of a call: a warm-started solve of a prepared problem
  (:class:`kinematics.ik.prepared.PreparedSolve`: aim, begin, advance,
  write the solution) whose targets are already met, so that it makes no
  iteration; beside it :func:`kinematics.solve_ik` on the same problem (which
  checks and sets up every time), and one iteration's time;
- a drag of 120 steps moving the hand 0.5 arm length, each step warm-started
  from the last one's solution through one prepared solve, against the same
  drag through ``solve_ik`` per step; the median time per step, the pins'
  worst drift (units and degrees) and the hand's worst error.

Run: ``.venv/bin/python benchmarks/bench_posing.py [--repeats N]``. Prints
medians; asserts nothing.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from timing import SAMPLE_DATA, median_seconds  # noqa: E402

import kinematics as k  # noqa: E402
from kinematics.ik.prepared import PreparedSolve  # noqa: E402
from kinematics.ik.target import check_target_pairs  # noqa: E402

FEET = ("lfoot", "rfoot")
ARM = ("lhumerus", "lradius", "lwrist", "lhand")
OPTIONS = k.IKOptions(solver="dls", step=1.0, on_failure="keep")
STEPS = 120


def problem(skeleton: k.Skeleton, posture: k.Posture, hand: np.ndarray) -> list[tuple]:
    """Both feet pinned where they are in ``posture``, the left hand's end at ``hand``."""
    pairs = [
        (k.Chain(skeleton, "root", f, translate=True), k.pin(skeleton, posture, f)) for f in FEET
    ]
    chain = k.Chain(skeleton, "root", "lhand", translate=True)
    return pairs + [(chain, k.Target(hand, priority=1))]


def clamped(skeleton: k.Skeleton, posture: k.Posture) -> k.Posture:
    """``posture`` with its angles inside the joint limits (degrees)."""
    posture = posture.copy()
    limits = np.degrees(skeleton.limits)
    posture.angles[:] = np.clip(posture.angles, limits[..., 0], limits[..., 1])
    return posture


class Drag:
    """One prepared solve that a drag re-aims and warm-starts every step."""

    def __init__(self, skeleton: k.Skeleton, posture: k.Posture, pairs: list[tuple]):
        self.solve = PreparedSolve(skeleton, *check_target_pairs(skeleton, pairs), OPTIONS)
        self.angles = posture.angles.astype(np.float64)
        self.translation = posture.translation.astype(np.float64)
        self.stretch = posture.stretch.astype(np.float64)
        self.points = self.solve.goal.points.copy()

    def step(self, hand: np.ndarray) -> int:
        """Solve with the hand at ``hand`` from the last solution; returns the iterations."""
        solve = self.solve
        self.points[-1] = hand
        solve.aim(self.points)
        solve.begin(self.angles, self.translation, self.stretch, np.pi / 180.0)
        solve.advance(OPTIONS.max_iterations + 1)
        solve.write_solution(self.angles, self.translation, True)
        return solve.iterations


def drag_path(skeleton: k.Skeleton, posture: k.Posture) -> np.ndarray:
    """The hand's 120 points (120, 3): 0.5 arm length out to the side and up."""
    start = k.forward_kinematics(skeleton, posture).end[skeleton.bone_index("lhand")]
    arm = sum(skeleton.length[skeleton.bone_index(b)] for b in ARM)
    direction = np.array([1.0, 1.0, 0.0]) / np.sqrt(2.0)
    return start + np.linspace(0.0, 0.5 * arm, STEPS + 1)[1:, None] * direction


def drifts(skeleton, start: k.Posture, angles, translation) -> tuple[float, float]:
    """The pins' worst distance (units) and turn (degrees) from where they were."""
    posed = k.Posture(angles, translation, start.stretch, start.degrees)
    before, after = k.forward_kinematics(skeleton, start), k.forward_kinematics(skeleton, posed)
    distance, turn = 0.0, 0.0
    for foot in FEET:
        b = skeleton.bone_index(foot)
        distance = max(distance, float(np.linalg.norm(after.end[b] - before.end[b])))
        cosine = (np.trace(before.rotation[b].T @ after.rotation[b]) - 1.0) / 2.0
        turn = max(turn, float(np.degrees(np.arccos(np.clip(cosine, -1.0, 1.0)))))
    return distance, turn


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=9, help="runs per figure (median)")
    repeats = parser.parse_args().repeats
    skeleton = k.read_asf(SAMPLE_DATA / "01.asf")
    posture = clamped(skeleton, k.read_amc(SAMPLE_DATA / "01_01.amc", skeleton).posture(499))
    hand = k.forward_kinematics(skeleton, posture).end[skeleton.bone_index("lhand")]
    pairs = problem(skeleton, posture, hand)
    on_target = Drag(skeleton, posture, pairs)
    assert on_target.step(hand) == 0, "the posture should already meet its targets"
    fixed = median_seconds(lambda: Drag.step(on_target, hand), 200 * repeats)
    one_call = median_seconds(
        lambda: k.solve_ik(skeleton, posture, pairs, **OPTIONS.arguments()), 20 * repeats
    )

    path = drag_path(skeleton, posture)
    prepared_steps, fresh_steps, worst = [], [], [0.0, 0.0, 0.0]
    iterations = []
    for _ in range(repeats):
        drag = Drag(skeleton, posture, pairs)
        for point in path:
            started = time.perf_counter()
            iterations.append(drag.step(point))
            prepared_steps.append(time.perf_counter() - started)
            distance, turn = drifts(skeleton, posture, drag.angles, drag.translation)
            hand_now = k.forward_kinematics(
                skeleton, k.Posture(drag.angles, drag.translation, posture.stretch, True)
            ).end[skeleton.bone_index("lhand")]
            worst = [
                max(worst[0], distance),
                max(worst[1], turn),
                max(worst[2], float(np.linalg.norm(hand_now - point))),
            ]
        current = posture
        for point in path:
            started = time.perf_counter()
            result = k.solve_ik(
                skeleton, current, problem(skeleton, posture, point), **OPTIONS.arguments()
            )
            fresh_steps.append(time.perf_counter() - started)
            current = result.posture
    per_iteration = statistics.median(
        t / n for t, n in zip(prepared_steps, iterations, strict=True) if n
    )
    size = float(skeleton.length.sum())
    print(
        f"CMU 01, frame 500 of 01_01, both feet pinned, the left hand dragged; "
        f"{skeleton.num_bones} bones, dls step 1; medians of {repeats} runs"
    )
    rows = [
        ("fixed cost of a warm prepared solve (no iteration), us", 1e6 * fixed),
        ("  solve_ik of the same problem (checks and set-up each call), us", 1e6 * one_call),
        ("  a drag step per iteration (fixed cost and polish included), us", 1e6 * per_iteration),
        (
            f"drag, {STEPS} steps over 0.5 arm length, prepared solve: ms per step",
            1e3 * statistics.median(prepared_steps),
        ),
        (
            "  the same drag through solve_ik per step: ms per step",
            1e3 * statistics.median(fresh_steps),
        ),
        ("  iterations per step (median)", statistics.median(iterations)),
        ("  pins' worst drift, fraction of the size", worst[0] / size),
        ("  pins' worst turn, degrees", worst[1]),
        ("  hand's worst distance from its point, units", worst[2]),
    ]
    for name, value in rows:
        print(f"{name:<72} {value:>10.4g}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
