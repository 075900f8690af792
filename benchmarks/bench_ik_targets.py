"""How often each IK method reaches seeded reachable targets: the issue's correctness figure.

From ``ik_pose.amc`` of ``../shared/mocap/``, for the chains lowerback->rfingers,
lclavicle->lhand, rfemur->rfoot and lhumerus->lwrist, targets are the
effector's end after turning every chain dof by up to ±30 degrees within its
limits (:func:`kinematics.study.sweep.study_targets`, 25 per chain and random seed). Every
target is reachable, so every miss is a descent that stuck. Prints, per
method, the misses, the median iterations and the median time of a solve;
the course method's defaults otherwise (step 0.1, epsilon 1e-3, 1000 iterations).

Run: ``.venv/bin/python benchmarks/bench_ik_targets.py [--random-seeds N]``
(``KINEMATICS_SAMPLE_DATA`` overrides the sample folder).
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
from multiprocessing import Pool
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from timing import SAMPLE_DATA  # noqa: E402

from kinematics import read_amc, read_asf  # noqa: E402
from kinematics.ik.chain import Chain  # noqa: E402
from kinematics.ik.solve import solve_ik  # noqa: E402
from kinematics.study.sweep import study_targets  # noqa: E402

CHAINS = ("lowerback:rfingers", "lclavicle:lhand", "rfemur:rfoot", "lhumerus:lwrist")
PER_CHAIN = 25
METHODS = {
    # label: (solver, limits, restarts)
    "pinv, clamp and resolve, restarts (default)": ("pinv", True, 4),
    "dls, clamp and resolve, restarts": ("dls", True, 4),
    "pinv, clamp and resolve, one descent": ("pinv", True, 0),
    "dls, clamp and resolve, one descent": ("dls", True, 0),
    "pinv, plain clamp, one descent (course method)": ("pinv", "clamp", 0),
    "dls, plain clamp, one descent": ("dls", "clamp", 0),
    "pinv, plain clamp, restarts": ("pinv", "clamp", 4),
    "dls, plain clamp, restarts": ("dls", "clamp", 4),
}


def solve_random_seed(seed: int) -> dict[str, list[tuple[bool, int, float, str]]]:
    """Per method, ``(converged, iterations, seconds, target name)`` of every target of one seed."""
    skeleton = read_asf(SAMPLE_DATA / "skeleton.asf")
    posture = read_amc(SAMPLE_DATA / "ik_pose.amc", skeleton).posture(0)
    outcomes: dict[str, list] = {label: [] for label in METHODS}
    for number, text in enumerate(CHAINS):
        chain = Chain.parse(skeleton, text)
        targets, _ = study_targets(
            skeleton, posture, chain, PER_CHAIN, 0, random_seed=1000 * seed + number
        )
        for index, target in enumerate(targets):
            for label, (solver, limits, restarts) in METHODS.items():
                result = solve_ik(
                    skeleton,
                    posture,
                    [(chain, target)],
                    solver=solver,
                    limits=limits,
                    restarts=restarts,
                )
                name = f"random seed {seed} {text} #{index}"
                outcomes[label].append((result.converged, result.iterations, result.seconds, name))
    return outcomes


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--random-seeds", type=int, default=80, help="random seeds, 100 targets each"
    )
    args = parser.parse_args()
    if not (SAMPLE_DATA / "ik_pose.amc").exists():
        print(f"skipped: no sample data in {SAMPLE_DATA}")
        return 0
    with Pool(os.cpu_count()) as pool:
        per_seed = pool.map(solve_random_seed, range(args.random_seeds))
    total = args.random_seeds * len(CHAINS) * PER_CHAIN
    shape = f"{args.random_seeds} random seeds x {len(CHAINS)} chains x {PER_CHAIN}"
    print(f"{total} reachable targets ({shape})")
    print(f"{'method':<46} {'misses':>7} {'med_it':>7} {'med_ms':>7}")
    for label in METHODS:
        outcomes = [outcome for seed in per_seed for outcome in seed[label]]
        misses = [name for converged, _, _, name in outcomes if not converged]
        iterations = statistics.median(it for ok, it, _, _ in outcomes if ok)
        milliseconds = 1e3 * statistics.median(seconds for _, _, seconds, _ in outcomes)
        print(f"{label:<46} {len(misses):>7} {iterations:>7.0f} {milliseconds:>7.3f}")
        if misses and "restarts" in label and "resolve" in label:
            print("    missed: " + "; ".join(misses))
    return 0


if __name__ == "__main__":
    sys.exit(main())
