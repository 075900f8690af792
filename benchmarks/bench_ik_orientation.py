"""Cost of an oriented IK target against a position-only one, side by side.

Chain ``lowerback`` -> ``rfingers`` of ``../shared/mocap/skeleton.asf`` (19 dofs)
from ``ik_pose.amc``. Per iteration: an unreachable point (30 units away, all
1000 iterations run) with and without the effector's rotation of a random
posture; and a reachable target made by FK of a posture whose chain dofs turn
by up to 20 degrees, with and without that posture's rotation, per iteration
(the time of the whole solve less that of a one-iteration solve, over the
iterations after the first: the ~0.1 ms of checks and set-up of a call left
out) and per solve. Prints medians of runs taken in turn and the ratio
oriented / position-only; the issue asks for at most 1.5 per iteration.
Never asserts on time.

Run: ``.venv/bin/python benchmarks/bench_ik_orientation.py [--repeats N]``
(``KINEMATICS_SAMPLE_DATA`` overrides the sample folder).
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from timing import SAMPLE_DATA  # noqa: E402

from kinematics import Target, forward_kinematics, read_amc, read_asf, solve_ik  # noqa: E402
from kinematics.ik.chain import Chain  # noqa: E402
from kinematics.ik.codes import SOLVERS  # noqa: E402

UNREACHABLE_OFFSET = np.array([30.0, 0.0, 0.0])
SPREAD_DEGREES = 20.0


def alternate_medians(functions, repeats: int) -> list[float]:
    """Median seconds of each function, run in turn ``repeats`` times (load hits all alike)."""
    times = [[] for _ in functions]
    for _ in range(repeats):
        for function, spent in zip(functions, times, strict=True):
            started = time.perf_counter()
            function()
            spent.append(time.perf_counter() - started)
    return [statistics.median(spent) for spent in times]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=15, help="runs per figure (median)")
    repeats = parser.parse_args().repeats
    asf, amc = SAMPLE_DATA / "skeleton.asf", SAMPLE_DATA / "ik_pose.amc"
    if not asf.is_file() or not amc.is_file():
        print(
            f"sample data not found in {SAMPLE_DATA}; set KINEMATICS_SAMPLE_DATA", file=sys.stderr
        )
        return 2
    skeleton = read_asf(asf)
    posture = read_amc(amc, skeleton).posture(0)
    chain = Chain(skeleton, "lowerback", "rfingers")
    moved = posture.copy()
    rng = np.random.default_rng(1)
    moved.angles[chain.dof_bone, chain.dof_axis] += rng.uniform(
        -SPREAD_DEGREES, SPREAD_DEGREES, chain.num_dofs
    )
    pose = forward_kinematics(skeleton, moved)
    point, rotation = pose.end[chain.effector_index], pose.rotation[chain.effector_index]
    far = forward_kinematics(skeleton, posture).end[chain.effector_index] + UNREACHABLE_OFFSET
    print(
        f"chain {chain}, {chain.num_dofs} dofs; median of {repeats} runs; "
        f"{os.cpu_count()} cpus, load {os.getloadavg()[0]:.2f}"
    )
    print(f"{'figure':<66} {'position':>10} {'oriented':>10} {'ratio':>7}")
    cases = (
        (
            "per iteration, us [pinv, plain clamp, one descent]",
            far,
            {"limits": "clamp", "restarts": 0},
        ),
        ("per iteration, us [pinv, clamp-and-resolve, restarts]", far, {}),
        ("per iteration, us [dls]", far, {"solver": "dls"}),
        ("per iteration, us [sdls]", far, {"solver": "sdls"}),
        (
            "per iteration, us [sdls, plain clamp, one descent]",
            far,
            {"solver": "sdls", "limits": "clamp", "restarts": 0},
        ),
        ("per iteration, us [transpose]", far, {"solver": "transpose"}),
        ("per iteration, us [ccd]", far, {"solver": "ccd"}),
        ("reachable solve, ms [pinv, defaults]", point, {}),
        ("reachable solve, ms [dls]", point, {"solver": "dls"}),
    )
    for label, where, options in cases:
        goals = (Target(where), Target(where, rotation))
        results = [solve_ik(skeleton, posture, [(chain, goal)], **options) for goal in goals]
        seconds = alternate_medians(
            [
                lambda goal=goal, options=options: solve_ik(
                    skeleton, posture, [(chain, goal)], **options
                )
                for goal in goals
            ],
            repeats,
        )
        if "per iteration" in label:
            plain, oriented = (
                1e6 * t / r.iterations for t, r in zip(seconds, results, strict=True)
            )
        else:
            plain, oriented = (1e3 * t for t in seconds)
        iterations = f" ({results[0].iterations}/{results[1].iterations} it)"
        print(f"{label + iterations:<66} {plain:>10.3f} {oriented:>10.3f} {oriented / plain:>7.2f}")
    for solver in SOLVERS:
        goals = (Target(point), Target(point, rotation))
        counts = [
            solve_ik(skeleton, posture, [(chain, goal)], solver=solver).iterations for goal in goals
        ]
        whole_and_first = []
        for goal, count in zip(goals, counts, strict=True):
            for n in (count, 1):
                whole_and_first.append(
                    lambda goal=goal, n=n, solver=solver: solve_ik(
                        skeleton, posture, [(chain, goal)], solver=solver, max_iterations=n
                    )
                )
        seconds = alternate_medians(whole_and_first, repeats)
        plain, oriented = (
            1e6 * (seconds[2 * i] - seconds[2 * i + 1]) / max(counts[i] - 1, 1) for i in range(2)
        )
        label = f"per iteration, reachable, us [{solver}] ({counts[0]}/{counts[1]} it)"
        print(f"{label:<66} {plain:>10.3f} {oriented:>10.3f} {oriented / plain:>7.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
