"""Retargeting: where the target's limbs point, how much its ankles slide, how long it takes.

CMU motions from ``../shared/mocap`` (``01_01.amc`` on ``01.asf``, ``walk.amc``
and ``running.amc`` on ``skeleton.asf``) are retargeted (feet locked, the
default) onto another CMU subject, onto a Mixamo-named rig in an A-pose
(centimetres) and onto an SMPL-named rig with z up (metres), the two rigs
written by ``tests/support/rigs.py``.

- Directions: per frame, the angle between each limb segment of the source
  and of the target (upper arm, forearm, thigh, shin on both sides, and the
  trunk from the root to the neck), pooled; goal median <= 5 degrees, 95th
  percentile <= 15. Baseline: the source's world rotations copied without
  the rest alignment, whose segments are off by the angle between the two
  rest poses' (45 degrees for an arm of the A-pose).
- Slide: on the source's contact frames (``detect_contacts``), the mean
  horizontal speed of each ankle (the foot bone's start), the target's over
  the source's times the scale (the ratio of leg lengths); goal <= 1.5.
  Baseline: the target's without locking its feet.
- Time: 10,000 frames (01_01 played forth and back) of the 31-bone CMU
  skeleton retargeted with its feet locked; goal <= 2 s. Baselines in the
  same run: without the feet, and ``lock_feet`` alone on the source.

Run: ``.venv/bin/python benchmarks/bench_retarget.py [--repeats N]``
(``KINEMATICS_SAMPLE_DATA`` overrides the sample folder). Figures are
medians; nothing is asserted on time.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from dataclasses import replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests" / "support"))

from rigs import angles_between, limb_segments, mixamo_rig, smpl_rig  # noqa: E402
from timing import SAMPLE_DATA, median_seconds  # noqa: E402

from kinematics import (  # noqa: E402
    detect_contacts,
    forward_kinematics,
    lock_feet,
    plan_locks,
    read_amc,
    read_asf,
    read_bvh,
    retarget,
)
from kinematics.core.fk import Pose  # noqa: E402
from kinematics.edit.retarget_plan import RetargetPlan  # noqa: E402

FRAMES = 10_000


def row(label: str, value: float, unit: str, note: str = "") -> None:
    """Print one aligned line of the report."""
    print(f"  {label:<46} {value:9.2f} {unit:<4} {note}")


def direction_errors(plan, source_pose, target_pose) -> np.ndarray:
    """Every segment's angle at every frame, degrees, pooled."""
    ours, theirs = limb_segments(plan.source, source_pose), limb_segments(plan.target, target_pose)
    return np.concatenate([angles_between(ours[name] @ plan.turn.T, theirs[name]) for name in ours])


def rest_errors(plan, frames: int) -> np.ndarray:
    """The baseline's angles: world rotations copied, each segment off by the rests' angle."""
    ours, theirs = (
        limb_segments(skeleton, Pose(*(a[None] for a in (rest.start, rest.end, rest.rotation))))
        for skeleton, rest in ((plan.source, plan.source_rest), (plan.target, plan.target_rest))
    )
    rest = [float(angles_between(ours[n][0] @ plan.turn.T, theirs[n][0])) for n in ours]
    return np.repeat(rest, frames)


def ankle_slide(skeleton, pose, mask: np.ndarray, ankle: int, up: np.ndarray) -> float:
    """Mean horizontal speed of ``ankle`` (a bone's start) between consecutive ``mask`` frames,
    file units per frame."""
    path = pose.start[:, ankle]
    steps = np.diff(path, axis=0)
    steps -= np.outer(steps @ up, up)
    both = mask[1:] & mask[:-1]
    return float(np.linalg.norm(steps[both], axis=1).mean()) if both.any() else 0.0


def slides(plan, motion, source_pose, result) -> float:
    """The target's ankle slide over the source's times the scale, both feet pooled."""
    contacts = detect_contacts(plan.source, motion, pose=source_pose, up=plan.source_up)
    target_pose = forward_kinematics(plan.target, result)
    ratios = []
    for side in ("left", "right"):
        source_foot = plan.source_parts[f"{side} foot"][0]
        target_foot = plan.target_parts[f"{side} foot"][0]
        foot = [f for f in contacts.feet if plan.source.bone_names[source_foot] in f][0]
        mask = np.any([contacts.mask(bone) for bone in foot], axis=0)
        source_up = plan.up @ plan.turn
        ours = ankle_slide(plan.source, source_pose, mask, source_foot, source_up)
        theirs = ankle_slide(plan.target, target_pose, mask, target_foot, plan.up)
        ratios.append(theirs / max(plan.scale * ours, 1e-12))
    return float(np.mean(ratios))


def bench_directions(cases) -> None:
    print("\nlimb segments (upper arm, forearm, thigh, shin, both sides, trunk) and ankles:")
    for label, source, motion, target in cases:
        plan = RetargetPlan(source, target)
        source_pose = forward_kinematics(source, motion)
        locked = retarget(source, motion, target)
        loose = retarget(source, motion, target, feet=False)
        errors = direction_errors(plan, source_pose, forward_kinematics(target, locked))
        unlocked = direction_errors(plan, source_pose, forward_kinematics(target, loose))
        copied = rest_errors(plan, motion.num_frames)
        print(f" {label} ({motion.num_frames} frames, scale {plan.scale:.4g}):")
        row("angle, median", float(np.median(errors)), "deg", "goal <= 5")
        row("angle, 95th percentile", float(np.percentile(errors, 95)), "deg", "goal <= 15")
        row("  feet not locked: median", float(np.median(unlocked)), "deg")
        row("  feet not locked: 95th percentile", float(np.percentile(unlocked, 95)), "deg")
        row("  baseline, rotations copied: median", float(np.median(copied)), "deg")
        row(
            "  baseline, rotations copied: 95th percentile", float(np.percentile(copied, 95)), "deg"
        )
        slide = slides(plan, motion, source_pose, locked)
        row("ankle slide over the source's, scaled", slide, "", "goal <= 1.5")
        row("  feet not locked", slides(plan, motion, source_pose, loose), "")


def back_and_forth(motion, frames: int):
    """``motion`` played forth, back and forth again until it has ``frames`` frames."""
    order = np.arange(motion.num_frames)
    order = np.resize(np.concatenate([order, order[::-1]]), frames)
    return replace(
        motion,
        angles=motion.angles[order],
        translation=motion.translation[order],
        stretch=motion.stretch[order],
    )


def bench_time(source, motion, targets, repeats: int) -> None:
    long = back_and_forth(motion, FRAMES)
    print(
        f"\n{FRAMES} frames of {len(source.visible_bones)} bones ({motion.num_frames} of 01_01 "
        "forth and back), seconds:"
    )
    seconds = median_seconds(
        lambda: lock_feet(source, long, plan_locks(source, long, detect_contacts(source, long))),
        repeats,
    )
    row("baseline: detect + plan + lock_feet on the source", seconds, "s")
    for label, target in targets:
        retarget(source, long, target)  # warm: the solver's kernels compiled, caches filled
        loose = median_seconds(
            lambda target=target: retarget(source, long, target, feet=False), repeats
        )
        locked = median_seconds(lambda target=target: retarget(source, long, target), repeats)
        row(f"onto {label}, feet not locked", loose, "s")
        row(f"onto {label}, feet locked", locked, "s", "goal <= 2 s")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    repeats = parser.parse_args().repeats
    if not (SAMPLE_DATA / "01_01.amc").is_file():
        sys.exit(f"sample data not found in {SAMPLE_DATA} (set KINEMATICS_SAMPLE_DATA)")
    subject = read_asf(SAMPLE_DATA / "01.asf")
    course = read_asf(SAMPLE_DATA / "skeleton.asf")
    capture = read_amc(SAMPLE_DATA / "01_01.amc", subject)
    walk = read_amc(SAMPLE_DATA / "walk.amc", course)
    run = read_amc(SAMPLE_DATA / "running.amc", course)
    with tempfile.TemporaryDirectory() as folder:
        mixamo, _ = read_bvh(mixamo_rig(Path(folder)))
        smpl, _ = read_bvh(smpl_rig(Path(folder)))
    print("medians of repeated runs; every figure from this run")
    bench_directions(
        [
            ("01_01 onto skeleton.asf", subject, capture, course),
            ("walk onto 01.asf", course, walk, subject),
            ("running onto 01.asf", course, run, subject),
            ("01_01 onto the Mixamo A-pose rig", subject, capture, mixamo),
            ("walk onto the Mixamo A-pose rig", course, walk, mixamo),
            ("01_01 onto the SMPL z-up rig", subject, capture, smpl),
            ("running onto the SMPL z-up rig", course, run, smpl),
        ]
    )
    bench_time(subject, capture, [("skeleton.asf", course), ("the Mixamo rig", mixamo)], repeats)


if __name__ == "__main__":
    main()
