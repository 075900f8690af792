"""One ``solve_ik`` call of each kind, timed as the fastest of many calls in one process.

Chain ``lowerback`` -> ``rfingers`` of ``../shared/mocap/skeleton.asf`` (19 dofs)
from ``ik_pose.amc``: a target 30 units away (unreachable: the whole budget of
1000 iterations) and one 1.75 units away (reachable), by each solver and
limit mode, a call whose effector is already on target (the fixed cost of a
call), and forward kinematics of the posture. The fastest of ``--repeats``
calls is the figure least moved by the machine's other work; the iterations
of each solve are printed too, so that two trees are seen to do the same work.

It uses only what ``import kinematics`` gives, so it runs on earlier trees as
well: ``.venv/bin/python benchmarks/compare_commits.py --baseline COMMIT --here
--rounds 10 bench_ik_calls.py`` runs this copy on both trees, in alternating processes.

Run: ``.venv/bin/python benchmarks/bench_ik_calls.py [--repeats N]``
(``KINEMATICS_SAMPLE_DATA`` overrides the sample folder). Asserts nothing.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from timing import SAMPLE_DATA  # noqa: E402

import kinematics as k  # noqa: E402

REACHABLE_OFFSET = (1.75, 0.0, 0.0)
UNREACHABLE_OFFSET = (30.0, 0.0, 0.0)


def fastest_microseconds(function, repeats: int) -> float:
    """The fastest of ``repeats`` calls of ``function()`` (after one more), microseconds."""
    function()
    fastest = float("inf")
    for _ in range(repeats):
        started = time.perf_counter()
        function()
        fastest = min(fastest, time.perf_counter() - started)
    return fastest * 1e6


def cases(skeleton, posture) -> dict:
    """The calls timed, by name: each returns an IKResult, or None for FK."""
    chain = k.Chain(skeleton, "lowerback", "rfingers")
    effector = k.forward_kinematics(skeleton, posture).end[chain.effector_index]
    near = [(chain, effector + REACHABLE_OFFSET)]
    far = [(chain, effector + UNREACHABLE_OFFSET)]
    solved = k.solve_ik(skeleton, posture, near).posture
    on = [(chain, k.forward_kinematics(skeleton, solved).end[chain.effector_index])]
    return {
        "plain clamp, unreachable": lambda: k.solve_ik(
            skeleton, posture, far, limits="clamp", restarts=0
        ),
        "clamp and resolve, unreachable": lambda: k.solve_ik(skeleton, posture, far),
        "plain clamp, reachable": lambda: k.solve_ik(
            skeleton, posture, near, limits="clamp", restarts=0
        ),
        "the defaults (pinv), reachable": lambda: k.solve_ik(skeleton, posture, near),
        "dls, reachable": lambda: k.solve_ik(skeleton, posture, near, solver="dls"),
        "transpose, reachable": lambda: k.solve_ik(skeleton, posture, near, solver="transpose"),
        "ccd, reachable": lambda: k.solve_ik(skeleton, posture, near, solver="ccd"),
        "sdls, reachable": lambda: k.solve_ik(skeleton, posture, near, solver="sdls"),
        "already on target": lambda: k.solve_ik(skeleton, solved, on),
        "forward kinematics of the posture": lambda: k.forward_kinematics(skeleton, posture),
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=60, help="calls per figure")
    options = parser.parse_args()
    asf, amc = SAMPLE_DATA / "skeleton.asf", SAMPLE_DATA / "ik_pose.amc"
    if not asf.exists() or not amc.exists():
        print(f"skipped: the sample files are not in {SAMPLE_DATA}")
        return 0
    skeleton = k.read_asf(asf)
    posture = k.read_amc(amc, skeleton).posture(0)
    for name, call in cases(skeleton, posture).items():
        result = call()
        iterations = getattr(result, "iterations", None)
        done = "" if iterations is None else f", {iterations} iterations"
        fastest = fastest_microseconds(call, options.repeats)
        print(f"{name}: {fastest:.1f} us (fastest of {options.repeats} calls){done}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
