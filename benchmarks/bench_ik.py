"""Inverse kinematics timings against the course framework's C++ figures and ikpy.

Chain ``lowerback`` -> ``rfingers`` of ``../shared/mocap/skeleton.asf`` (9 bones,
19 dofs) from ``ik_pose.amc``, the course method's defaults (pinv, step 0.1, epsilon 1e-3,
1000 iterations). Prints the median of several runs of each figure next to
the reference numbers given in the issue; never asserts on time.

Run: ``.venv/bin/python benchmarks/bench_ik.py [--repeats N]``
(``KINEMATICS_SAMPLE_DATA`` overrides the sample folder).
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from timing import SAMPLE_DATA, median_seconds  # noqa: E402

from kinematics import forward_kinematics, read_amc, read_asf  # noqa: E402
from kinematics.ik.chain import Chain  # noqa: E402
from kinematics.ik.solve import solve_ik  # noqa: E402

CPP_PER_ITERATION_US = 5.2
CPP_REACHABLE_MS = 0.53
CPP_UNREACHABLE_MS = 5.2
IKPY_REACHABLE_MS = (20.0, 29.0)
REACHABLE_OFFSET = np.array([1.75, 0.0, 0.0])  # about 1.75 units from the effector
UNREACHABLE_OFFSET = np.array([30.0, 0.0, 0.0])

FIRST_CALL = """
import sys, time
sys.path.insert(0, {root!r})
import numpy as np
started = time.perf_counter()
from kinematics import read_amc, read_asf
from kinematics.ik.chain import Chain
from kinematics.ik.solve import solve_ik
imported = time.perf_counter()
skeleton = read_asf({asf!r})
posture = read_amc({amc!r}, skeleton).posture(0)
chain = Chain(skeleton, "lowerback", "rfingers")
before = time.perf_counter()
solve_ik(skeleton, posture, [(chain, np.array({target!r}))])
print(imported - started, time.perf_counter() - before)
"""


def first_call(
    asf: Path, amc: Path, target: np.ndarray, cache_dir: str | None
) -> tuple[float, float]:
    """(import seconds, first solve seconds) in a fresh interpreter."""
    environment = dict(os.environ)
    if cache_dir is not None:
        environment["NUMBA_CACHE_DIR"] = cache_dir
    code = FIRST_CALL.format(root=str(ROOT), asf=str(asf), amc=str(amc), target=target.tolist())
    output = subprocess.run(
        [sys.executable, "-c", code], env=environment, capture_output=True, text=True, check=True
    ).stdout
    imported, solved = map(float, output.split())
    return imported, solved


def elementary_rotation(axis: int, angle: float) -> np.ndarray:
    """The (3, 3) rotation by ``angle`` radians about coordinate axis ``axis``."""
    c, s = math.cos(angle), math.sin(angle)
    if axis == 0:
        return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])
    if axis == 1:
        return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def numpy_iteration(skeleton, chain, angles, root, target, lower, upper, step):
    """One course-method iteration in plain numpy: FK of the chain, exact Jacobian, SVD pinv, clamp.

    ``angles`` (B, 3, radians) is updated in place; ``root`` (3,) is the root
    position. Matches one ``solve_ik(..., limits="clamp")`` iteration to 1e-16.
    """
    ancestors = sorted(skeleton.ancestors(chain.effector_index))
    rotation, start, end, axes = {}, {}, {}, {}
    for bone in ancestors:
        parent = skeleton.parent[bone]
        frame = skeleton.axis[bone] if parent < 0 else rotation[parent] @ skeleton.axis[bone]
        for position in (2, 1, 0):
            axis = skeleton.rotation_order[bone, position]
            if skeleton.dof_mask[bone, axis]:
                axes[bone, axis] = frame[:, axis]
                frame = frame @ elementary_rotation(axis, angles[bone, axis])
        rotation[bone] = frame @ skeleton.axis[bone].T
        start[bone] = root if parent < 0 else end[parent]
        end[bone] = start[bone] + rotation[bone] @ skeleton.direction[bone] * skeleton.length[bone]
    point = end[chain.effector_index]
    jacobian = np.array(
        [
            np.cross(axes[b, a], point - start[b])
            for b, a in zip(chain.dof_bone, chain.dof_axis, strict=True)
        ]
    ).T
    change = np.linalg.pinv(jacobian) @ (target - point)
    values = angles[chain.dof_bone, chain.dof_axis] + step * change
    angles[chain.dof_bone, chain.dof_axis] = np.clip(values, lower, upper)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=15, help="runs per figure (median)")
    repeats = parser.parse_args().repeats
    folder = SAMPLE_DATA
    asf, amc = folder / "skeleton.asf", folder / "ik_pose.amc"
    if not asf.is_file() or not amc.is_file():
        print(f"sample data not found in {folder}; set KINEMATICS_SAMPLE_DATA", file=sys.stderr)
        return 2
    skeleton = read_asf(asf)
    posture = read_amc(amc, skeleton).posture(0)
    chain = Chain(skeleton, "lowerback", "rfingers")
    effector = forward_kinematics(skeleton, posture).end[chain.effector_index]
    reachable, unreachable = effector + REACHABLE_OFFSET, effector + UNREACHABLE_OFFSET

    with tempfile.TemporaryDirectory() as empty_cache:
        cold_import, cold_solve = first_call(asf, amc, reachable, empty_cache)
    warm = [first_call(asf, amc, reachable, None) for _ in range(3)]
    warm_import = statistics.median(w[0] for w in warm)
    warm_solve = statistics.median(w[1] for w in warm)

    print(
        f"chain lowerback:rfingers, {chain.num_dofs} dofs, {len(chain.bones)} bones; "
        f"median of {repeats} runs; {os.cpu_count()} cpus, load {os.getloadavg()[0]:.2f}"
    )
    print(f"{'figure':<84} {'ours':>10} {'C++ -O3':>10} {'ikpy':>10}")
    rows = []
    methods = (
        ("clamp", 0, "plain clamp, one descent (course method)"),
        (True, 4, "clamp-and-resolve, restarts (default)"),
    )
    for limits, restarts, label in methods:

        def solve(target, limits=limits, restarts=restarts):
            return solve_ik(skeleton, posture, [(chain, target)], limits=limits, restarts=restarts)

        near, far = solve(reachable), solve(unreachable)
        near_ms = 1e3 * median_seconds(lambda: solve(reachable), repeats)
        far_ms = 1e3 * median_seconds(lambda: solve(unreachable), repeats)
        rows += [
            (
                f"per iteration, us [{label}]",
                1e3 * far_ms / far.iterations,
                CPP_PER_ITERATION_US,
                None,
            ),
            (
                f"reachable solve, ms ({near.iterations} it, 1.75 away) [{label}]",
                near_ms,
                CPP_REACHABLE_MS,
                IKPY_REACHABLE_MS,
            ),
            (
                f"unreachable solve, ms ({far.iterations} it, {far.restarts} restarts) [{label}]",
                far_ms,
                CPP_UNREACHABLE_MS,
                None,
            ),
        ]
    for solver in ("dls", "transpose", "ccd", "sdls"):
        near = solve_ik(skeleton, posture, [(chain, reachable)], solver=solver)
        near_ms = 1e3 * median_seconds(
            lambda solver=solver: solve_ik(skeleton, posture, [(chain, reachable)], solver=solver),
            repeats,
        )
        rows.append((f"reachable solve, ms ({near.iterations} it) [{solver}]", near_ms, None, None))
    solved = solve_ik(skeleton, posture, [(chain, reachable)])
    on_target = [(chain, forward_kinematics(skeleton, solved.posture).end[chain.effector_index])]
    assert solve_ik(skeleton, solved.posture, on_target).iterations == 0
    rows.append(
        (
            "effector already on target, us (0 it)",
            1e6
            * median_seconds(lambda: solve_ik(skeleton, solved.posture, on_target), 20 * repeats),
            None,
            None,
        )
    )

    angles = posture.radians().copy()
    lower = skeleton.limits[chain.dof_bone, chain.dof_axis, 0]
    upper = skeleton.limits[chain.dof_bone, chain.dof_axis, 1]
    numpy_us = 1e6 * median_seconds(
        lambda: numpy_iteration(
            skeleton, chain, angles, posture.translation[0], unreachable, lower, upper, 0.1
        ),
        10 * repeats,
    )
    rows.append(("plain numpy reference, per iteration, us", numpy_us, None, None))
    rows.append(
        ("first call in a new process, cached compiled code, ms", 1e3 * warm_solve, None, None)
    )
    rows.append(("  (import of kinematics in that process, ms)", 1e3 * warm_import, None, None))
    rows.append(("first call with an empty numba cache (compiles), s", cold_solve, None, None))

    for name, ours, cpp, ikpy in rows:
        cpp_text = "" if cpp is None else f"{cpp:g}"
        ikpy_text = "" if ikpy is None else f"{ikpy[0]:g}-{ikpy[1]:g}"
        print(f"{name:<84} {ours:>10.3f} {cpp_text:>10} {ikpy_text:>10}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
