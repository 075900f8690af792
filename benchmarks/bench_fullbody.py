"""Full-body posing on CMU subject 01, side by side with mink (the peer).

40 problems on ``01.asf``, each starting from a frame of ``01_01.amc`` (frames
spread through the motion, clamped to the joint limits), both feet held
where they are (the end point and orientation of ``lfoot`` and ``rfoot``):

- reachable (20): one hand (left and right in turn) dragged 0.3-0.8 arm
  length away from where it is, away from the body;
- out of reach (10): one hand 2 arm lengths away (out of the arm's and the
  spine's reach; a whole body that leans and moves its hips reaches some);
- crouch (10): the root 25% of the leg length lower.

The project solves each with :func:`solve_project`: the feet pinned at
priority 0, the hand or root after them, the root's translation free (and
once as before priorities: one level, weighted together). mink solves the same problems in
a separate environment (``benchmarks/peer_mink.py``, which turns the skeleton
into an MJCF model; mink is never a dependency of the project): the problems
go to ``out/fullbody-problems.json``, the peer's postures come back in
``out/fullbody-mink.json``. Both sides' final postures are measured here with
the project's forward kinematics and the same masses (de Leva 1996,
:func:`kinematics.segment_masses`): per category the median time per solve
(the median of ``--repeats`` solves of each problem), how far the pinned
feet moved (units and degrees, median and worst), the hand's (or root's)
distance from its target, how far the centre of mass moved horizontally,
and the fraction converged (hand or root within ``epsilon``, the feet within
``epsilon`` and ``angle_tolerance`` of where they were). Both sides stop at
convergence or after ``max_iterations`` (1000), mink also when no joint moves
more than 1e-7 radians in a step. Below the out-of-reach table, the issue's
bar for it: how near a spine-only chain (legs untouched) gets the hand.

Run: ``make bench-fullbody`` (which makes the peer's environment at
``out/peer-venv`` the first time: ``--install-peer``), or
``.venv/bin/python benchmarks/bench_fullbody.py [--repeats N] [--peer-python PATH]``;
without a peer environment only the project's side is shown.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from timing import SAMPLE_DATA  # noqa: E402

import kinematics as k  # noqa: E402
from kinematics.core.rotations import matrix_to_euler  # noqa: E402

OUT = ROOT / "out"
PEER_VENV = OUT / "peer-venv"
PEER_PACKAGES = ("mink", "mujoco", "daqp")
PEER_SCRIPT = Path(__file__).with_name("peer_mink.py")
CATEGORIES = {
    "reachable": "a hand 0.3-0.8 arm length away",
    "out of reach": "a hand 2 arm lengths away",
    "crouch": "the root 25% of the leg length lower",
}
COUNTS = {"reachable": 20, "out of reach": 10, "crouch": 10}
FEET = ("lfoot", "rfoot")
ARM = ("humerus", "radius", "wrist", "hand")  # shoulder to hand end, per side
LEG = ("femur", "tibia")  # hip to ankle
SIDES = {
    "before (one level)": {"levels": False, "solver": "dls", "step": 1.0, "on_failure": "keep"},
    "project pinv": {"on_failure": "keep"},
    "project dls": {"solver": "dls", "step": 1.0, "on_failure": "keep"},
    "project dls + balance": {
        "solver": "dls",
        "step": 1.0,
        "on_failure": "keep",
        "balance": True,
    },
}
"""The project's option sets: before priorities (every target weighted together, the root's
translation fixed), the course defaults (pinv, step 0.1) and damped least squares at full step,
without and with balance; all keep the closest pose when a target is out of reach."""
SEED = 22
SETTINGS = {"epsilon": 1e-3, "angle_tolerance": 0.5, "max_iterations": 1000, "up": 1}
"""The convergence test both sides are measured by (the project's defaults), and the up axis
(y, CMU's)."""


@dataclass
class Problem:
    """One full-body problem: a start posture, the feet to hold, a hand or the root to move."""

    name: str
    category: str
    frame: int
    posture: k.Posture
    feet: dict  # bone -> (position (3,), rotation (3, 3)) where the foot is at the start
    hand: str | None  # the dragged hand's bone, or None for a crouch
    target: np.ndarray  # where the hand's end (or the root) should go, file units


def solve_project(problem: Problem, skeleton: k.Skeleton, options: dict) -> k.IKResult:
    """The problem in strict priorities: the feet pinned at priority 0, the hand (or root) after.

    Chains run from the root and move its translation (``translate=True``);
    the feet are pins (``Target(position, rotation)`` at priority 0), the
    hand or the crouch's root a target at priority 1, or 2 under a balance at
    priority 1 (``options["balance"]``). ``options["levels"] = False`` solves
    the same targets the way the project did before priorities: one level,
    all weighted together, the root's translation not a dof.
    """
    options = dict(options)
    levels, balanced = options.pop("levels", True), options.pop("balance", False)
    pairs = [
        (k.Chain(skeleton, "root", foot, translate=levels), k.Target(position, rotation))
        for foot, (position, rotation) in problem.feet.items()
    ]
    effector = problem.hand if problem.hand is not None else "root"
    priority = (2 if balanced else 1) if levels else 0
    target = k.Target(problem.target, priority=priority)
    pairs.append((k.Chain(skeleton, "root", effector, translate=levels), target))
    balance = k.Balance(priority=1) if balanced else None
    return k.solve_ik(skeleton, problem.posture, pairs, **options, balance=balance)


def spine_only(problem: Problem, skeleton: k.Skeleton) -> float:
    """The out-of-reach problems' bar: the hand's error with a chain from the spine, legs untouched.

    The chain ``lowerback:lhand`` (or ``rhand``) with the course defaults,
    keeping the closest pose: the farthest reach that moves no foot.
    """
    chain = k.Chain(skeleton, "lowerback", problem.hand)
    result = k.solve_ik(skeleton, problem.posture, [(chain, problem.target)], on_failure="keep")
    return float(result.position_errors[0])


def clamped(skeleton: k.Skeleton, posture: k.Posture) -> k.Posture:
    """``posture`` with its angles inside the joint limits (degrees)."""
    posture = posture.copy()
    low, high = np.degrees(skeleton.limits[..., 0]), np.degrees(skeleton.limits[..., 1])
    posture.angles[:] = np.clip(posture.angles, low, high)
    return posture


def make_problems(skeleton: k.Skeleton, motion: k.Motion) -> list[Problem]:
    """The 40 problems, seeded: categories in turn over frames spread through the motion."""
    random = np.random.default_rng(SEED)
    order = ("reachable", "out of reach", "reachable", "crouch")
    total = sum(COUNTS.values())
    frames = np.linspace(0, motion.num_frames - 1, total).round().astype(int)
    up = SETTINGS["up"]
    problems, made = [], dict.fromkeys(COUNTS, 0)
    for index, frame in enumerate(frames):
        category = order[index % len(order)]
        made[category] += 1
        posture = clamped(skeleton, motion.posture(int(frame)))
        pose = k.forward_kinematics(skeleton, posture)
        feet = {}
        for foot in FEET:
            bone = skeleton.bone_index(foot)
            feet[foot] = (pose.end[bone].copy(), pose.rotation[bone].copy())
        side = "lr"[made[category] % 2]
        name = f"{category} {made[category]} (frame {frame + 1}"
        if category == "crouch":
            leg = sum(skeleton.length[skeleton.bone_index(f"l{part}")] for part in LEG)
            target = pose.start[0].copy()
            target[up] -= 0.25 * leg
            problems.append(Problem(name + ")", category, int(frame), posture, feet, None, target))
            continue
        hand = f"{side}hand"
        arm = sum(skeleton.length[skeleton.bone_index(f"{side}{part}")] for part in ARM)
        distance = arm * (random.uniform(0.3, 0.8) if category == "reachable" else 2.0)
        point = pose.end[skeleton.bone_index(hand)]
        outward = point - pose.end[skeleton.bone_index("thorax")]
        outward[up] = 0.0
        direction = random.normal(size=3)
        direction = direction / np.linalg.norm(direction) + outward / np.linalg.norm(outward)
        target = point + distance * direction / np.linalg.norm(direction)
        name += f", {'left' if side == 'l' else 'right'} hand)"
        problems.append(Problem(name, category, int(frame), posture, feet, hand, target))
    return problems


def problems_json(skeleton: k.Skeleton, problems: list[Problem], options: dict) -> dict:
    """What the peer needs: the skeleton, the masses, each problem's start and targets."""
    masses = k.segment_masses(skeleton)
    bones = []
    for b, name in enumerate(skeleton.bone_names):
        rotation_dofs = [int(a) for a in skeleton.rotation_order[b] if skeleton.dof_mask[b, a]]
        limits = [
            [float(v) for v in skeleton.limits[b, a]]
            if np.isfinite(skeleton.limits[b, a]).all()
            else None
            for a in range(3)
        ]
        if {"tx", "ty", "tz", "l"} & set(skeleton.dofs[b]) and b != 0:
            raise ValueError(f"bone {name}: the peer's model has rotational dofs only")
        bones.append(
            {
                "name": name,
                "parent": int(skeleton.parent[b]),
                "direction": skeleton.direction[b].tolist(),
                "length": float(skeleton.length[b]),
                "axis": skeleton.axis[b].tolist(),
                "rotation_dofs": rotation_dofs,
                "limits": limits,
                "mass": float(masses.mass[b]),
                "center": float(masses.center[b]),
            }
        )
    leg = float(sum(skeleton.length[skeleton.bone_index(f"l{part}")] for part in LEG))
    entries = []
    for problem in problems:
        rotation = k.forward_kinematics(skeleton, problem.posture).rotation[0]
        entries.append(
            {
                "name": problem.name,
                "start": {
                    "angles": problem.posture.radians().tolist(),
                    "root_position": problem.posture.translation[0].tolist(),
                    "root_rotation": rotation.tolist(),
                },
                "feet": [
                    {"bone": foot, "position": p.tolist(), "rotation": r.tolist()}
                    for foot, (p, r) in problem.feet.items()
                ],
                "hand": (
                    None
                    if problem.hand is None
                    else {"bone": problem.hand, "position": problem.target.tolist()}
                ),
                "root_target": problem.target.tolist() if problem.hand is None else None,
                "leg_length": leg,
            }
        )
    return {"skeleton": {"bones": bones}, "options": options, "problems": entries}


def posture_from_peer(skeleton: k.Skeleton, given: dict) -> k.Posture:
    """A peer's posture (hinge angles in radians by axis, the root's place) in degrees."""
    posture = k.Posture.rest(skeleton)
    angles = np.degrees(np.asarray(given["angles"]))
    frame = skeleton.axis[0]
    local = frame.T @ np.asarray(given["root_rotation"]) @ frame  # G_root = C M C^-1
    angles[0] = np.degrees(matrix_to_euler(local, tuple(skeleton.rotation_order[0])))
    posture.angles[:] = angles
    posture.translation[0] = given["root_position"]
    return posture


def measure(skeleton: k.Skeleton, problem: Problem, posture: k.Posture, options: dict) -> dict:
    """How a final posture does: foot drift, the hand's (root's) error, the CoM's drift."""
    pose = k.forward_kinematics(skeleton, posture)
    drift, turn = [], []
    for foot, (position, rotation) in problem.feet.items():
        bone = skeleton.bone_index(foot)
        drift.append(np.linalg.norm(pose.end[bone] - position))
        cosine = (np.trace(pose.rotation[bone] @ rotation.T) - 1) / 2
        turn.append(np.degrees(np.arccos(np.clip(cosine, -1.0, 1.0))))
    point = pose.end[skeleton.bone_index(problem.hand)] if problem.hand else pose.start[0]
    error = float(np.linalg.norm(point - problem.target))
    centers = k.center_of_mass(skeleton, k.Motion.from_postures([problem.posture, posture]))
    moved = centers[1] - centers[0]
    moved[options["up"]] = 0.0
    converged = (
        error < options["epsilon"]
        and max(drift) < options["epsilon"]
        and max(turn) < options["angle_tolerance"]
    )
    return {
        "foot drift": max(drift),
        "foot turn": max(turn),
        "error": error,
        "com drift": float(np.linalg.norm(moved)),
        "converged": converged,
    }


def run_project(skeleton, problems, options: dict, repeats: int) -> list[dict]:
    """Each problem solved ``repeats`` times with ``options``: the median time and the measures."""
    rows = []
    for problem in problems:
        seconds = []
        for _ in range(repeats):
            started = time.perf_counter()
            result = solve_project(problem, skeleton, options)
            seconds.append(time.perf_counter() - started)
        row = measure(skeleton, problem, result.posture, SETTINGS)
        row.update(seconds=statistics.median(seconds), iterations=result.iterations)
        rows.append(row)
    return rows


def install_peer(venv: Path) -> Path:
    """Make the peer's environment at ``venv`` (pip install mink mujoco daqp); its python."""
    python = venv / "bin" / "python"
    if not python.exists():
        print(f"making the peer's environment {venv} (pip install {' '.join(PEER_PACKAGES)})")
        subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
        pip = [str(python), "-m", "pip", "install", "--quiet"]
        subprocess.run([*pip, "--upgrade", "pip"], check=True)
        subprocess.run([*pip, *PEER_PACKAGES], check=True)
    return python


def run_peer(python: Path, skeleton, problems, repeats: int) -> tuple[dict, dict]:
    """The peer's rows by mode, and its versions; checks its model against the project's FK."""
    OUT.mkdir(exist_ok=True)
    given, answers = OUT / "fullbody-problems.json", OUT / "fullbody-mink.json"
    options = dict(SETTINGS, repeats=repeats)
    given.write_text(json.dumps(problems_json(skeleton, problems, options)))
    subprocess.run([str(python), str(PEER_SCRIPT), str(given), str(answers)], check=True)
    output = json.loads(answers.read_text())
    rows: dict[str, list[dict]] = {}
    mismatch = 0.0
    for problem, result in zip(problems, output["results"], strict=True):
        start = k.forward_kinematics(skeleton, problem.posture).end
        for bone, point in result["start_points"].items():
            mismatch = max(mismatch, float(np.abs(start[skeleton.bone_index(bone)] - point).max()))
        for mode, solved in result.items():
            if mode in ("name", "start_points"):
                continue
            posture = posture_from_peer(skeleton, solved["posture"])
            end = k.forward_kinematics(skeleton, posture).end
            for bone, point in solved["points"].items():
                gap = float(np.abs(end[skeleton.bone_index(bone)] - point).max())
                mismatch = max(mismatch, gap)
            row = measure(skeleton, problem, posture, SETTINGS)
            row.update(seconds=statistics.median(solved["seconds"]))
            row.update(iterations=solved["iterations"])
            rows.setdefault(mode, []).append(row)
    output["versions"]["model check"] = mismatch
    return rows, output["versions"]


def figure(values, kind: str) -> str:
    """A column's text: medians (and the worst, for drifts)."""
    if kind == "fraction":
        return f"{sum(values)}/{len(values)}"
    median = statistics.median(values)
    if kind == "ms":
        return f"{1e3 * median:.2f}"
    if kind == "count":
        return f"{median:.0f}"
    return f"{median:.2g} / {max(values):.2g}"


def report(skeleton: k.Skeleton, problems: list[Problem], sides: dict[str, list[dict]]) -> None:
    """One table per category: a row per figure, a column per side."""
    measures = (
        ("time per solve, ms (median)", "seconds", "ms"),
        ("iterations (median)", "iterations", "count"),
        ("foot drift, units (median / worst)", "foot drift", "spread"),
        ("foot turn, degrees (median / worst)", "foot turn", "spread"),
        ("hand or root error, units (median / worst)", "error", "spread"),
        ("CoM horizontal drift, units (median / worst)", "com drift", "spread"),
        ("converged", "converged", "fraction"),
    )
    names = list(sides)
    width = max(len(label) for label, _, _ in measures)
    for category, what in CATEGORIES.items():
        chosen = [i for i, p in enumerate(problems) if p.category == category]
        print(f"\n{category} ({len(chosen)} problems: {what}, both feet pinned)")
        print(f"{'':<{width}}  " + "  ".join(f"{name:>17}" for name in names))
        for label, key, kind in measures:
            cells = [figure([sides[n][i][key] for i in chosen], kind) for n in names]
            print(f"{label:<{width}}  " + "  ".join(f"{cell:>17}" for cell in cells))
        if category == "out of reach":
            errors = [spine_only(problems[i], skeleton) for i in chosen]
            print(
                f"the bar: a spine-only chain (lowerback:hand, legs untouched) ends "
                f"{figure(errors, 'spread')} units from the hand's target"
            )
    size = float(skeleton.length.sum())
    print(f"\nskeleton size (total bone length): {size:.1f} units; 1e-6 of it: {size * 1e-6:.1e}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3, help="solves of each problem timed")
    parser.add_argument("--peer-python", type=Path, help="python of an environment with mink")
    parser.add_argument(
        "--install-peer", action="store_true", help=f"make {PEER_VENV} when it is missing"
    )
    arguments = parser.parse_args()
    skeleton = k.read_asf(SAMPLE_DATA / "01.asf")
    motion = k.read_amc(SAMPLE_DATA / "01_01.amc", skeleton)
    problems = make_problems(skeleton, motion)
    for options in SIDES.values():  # the kernels compiled (or loaded) before any timing
        solve_project(problems[0], skeleton, options)
    sides = {
        name: run_project(skeleton, problems, options, arguments.repeats)
        for name, options in SIDES.items()
    }
    python = arguments.peer_python or PEER_VENV / "bin" / "python"
    if arguments.install_peer and arguments.peer_python is None:
        python = install_peer(PEER_VENV)
    if python.exists():
        peer, versions = run_peer(python, skeleton, problems, arguments.repeats)
        sides.update(peer)
        print(
            f"mink {versions['mink']}, mujoco {versions['mujoco']}, daqp {versions['daqp']}; "
            f"the MJCF model's points against the project's FK: "
            f"{versions['model check']:.1e} units at most"
        )
    else:
        print(f"no peer environment at {python}: run with --install-peer for mink's side")
    report(skeleton, problems, sides)


if __name__ == "__main__":
    main()
