"""Editing motions: displacement keys, solving over frames, locking feet, the edit history.

On ``01_01.amc`` (2751 frames, ``01.asf``) and the course's ``walk.amc`` and
``running.amc`` (``skeleton.asf``) from ``../shared/mocap``. Prints medians
side by side with a baseline and the issue's goal; never asserts on time.

Run: ``.venv/bin/python benchmarks/bench_edit.py [--repeats N]``
(``KINEMATICS_SAMPLE_DATA`` overrides the sample folder).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from timing import SAMPLE_DATA, median_seconds  # noqa: E402

from kinematics import (  # noqa: E402
    Chain,
    IKOptions,
    forward_kinematics,
    read_amc,
    read_asf,
    solve_frames,
    solve_ik,
    warm_start,
)
from kinematics.edit.contacts import detect_contacts  # noqa: E402
from kinematics.edit.edits import Edits  # noqa: E402
from kinematics.edit.feet import lock_feet, plan_locks  # noqa: E402
from kinematics.edit.history import History  # noqa: E402
from kinematics.edit.warp import DisplacementKeys, Key, apply_keys, ease, key_weights  # noqa: E402
from kinematics.ik.reference import character_frame, from_character, to_character  # noqa: E402

FRAME_OPTIONS = IKOptions(solver="dls", step=1.0)
"""Options for a solve that moves a little from frame to frame: damped least squares, full step."""


def row(label: str, value: float, unit: str, note: str = "") -> None:
    """Print one aligned line of the report."""
    print(f"  {label:<44} {value:10.3f} {unit:<4} {note}")


def plain_apply_keys(motion, keys: DisplacementKeys):
    """Baseline: the same warp as :func:`apply_keys`, frame by frame and key by key in Python."""
    warped = motion.copy()
    listed = list(keys)
    for t in range(motion.num_frames):
        total_angles, total_root, touched = np.zeros(motion.angles.shape[1:]), np.zeros(3), False
        for k, key in enumerate(listed):
            weight = 0.0
            before = listed[k - 1] if k > 0 else None
            after = listed[k + 1] if k + 1 < len(listed) else None
            if t == key.frame:
                weight = 1.0
            elif t > key.frame:
                if after is not None and after.frame - key.frame <= key.falloff + after.falloff:
                    if t < after.frame:
                        weight = 1.0 - float(ease((t - key.frame) / (after.frame - key.frame)))
                elif t - key.frame <= key.falloff:
                    weight = float(ease(1.0 - (t - key.frame) / (key.falloff + 1.0)))
            else:
                if before is not None and key.frame - before.frame <= key.falloff + before.falloff:
                    if t > before.frame:
                        weight = float(ease((t - before.frame) / (key.frame - before.frame)))
                elif key.frame - t <= key.falloff:
                    weight = float(ease(1.0 - (key.frame - t) / (key.falloff + 1.0)))
            if weight:
                total_angles += weight * key.angles
                total_root += weight * key.root
                touched = True
        if touched:
            warped.angles[t] += total_angles
            warped.translation[t, 0] += total_root
    return warped


def ten_keys(skeleton, motion, falloff: int = 60) -> DisplacementKeys:
    """Ten seeded keys spread over the motion, every dof displaced."""
    rng = np.random.default_rng(0)
    frames = np.linspace(100, motion.num_frames - 150, 10).astype(int)
    return DisplacementKeys(
        tuple(
            Key(
                int(f),
                5.0 * rng.normal(size=skeleton.dof_mask.shape) * skeleton.dof_mask,
                rng.normal(size=3),
                falloff,
            )
            for f in frames
        )
    )


def bench_keys(skeleton, motion, repeats: int) -> None:
    keys = ten_keys(skeleton, motion)
    fast, plain = apply_keys(motion, keys), plain_apply_keys(motion, keys)
    assert np.allclose(fast.angles, plain.angles, atol=1e-9), "baseline disagrees"
    rows, _ = key_weights(keys, motion.num_frames)
    print(f"\n10 keys (falloff 60 frames) on all {motion.num_frames} frames ({len(rows)} reached)")
    slow = median_seconds(lambda: plain_apply_keys(motion, keys), max(repeats // 4, 1))
    quick = median_seconds(lambda: apply_keys(motion, keys), 10 * repeats)
    row("per-frame Python loop", 1e3 * slow, "ms")
    row(
        "kinematics.edit.warp.apply_keys",
        1e3 * quick,
        "ms",
        f"{slow / quick:.0f}x faster; goal < 5 ms",
    )


def per_frame_solve(skeleton, motion, targets, options):
    """Baseline: :func:`solve_frames`'s warm-started solve the plain way, ``solve_ik`` per frame.

    ``targets``: the feet's (chain, path) pinned in the world and the hand's (chain, point)
    following the character from frame 0.
    """
    *feet, (hand, point) = targets
    chains = [chain for chain, _ in targets]
    anchor = to_character(point, character_frame(skeleton, motion.posture(0)))
    solved, solution = motion.copy(), None
    for frame in range(motion.num_frames):
        posture = motion.posture(frame)
        here = character_frame(skeleton, posture)
        pairs = [(chain, path[frame]) for chain, path in feet]
        pairs.append((hand, from_character(anchor, here)))
        result = solve_ik(
            skeleton, warm_start(posture, solution, chains), pairs, **options.arguments()
        )
        if result.converged:
            solved.set_posture(frame, result.posture)
            solution = result.posture
    return solved


def bench_solve(skeleton, motion, repeats: int) -> None:
    """Both feet pinned where the capture has them, one hand held 3 units up with the character."""
    pose = forward_kinematics(skeleton, motion)
    feet = [Chain(skeleton, "root", "lfoot"), Chain(skeleton, "root", "rfoot")]
    hand = Chain(skeleton, "lowerback", "lhand")
    targets = [(chain, pose.end[:, chain.effector_index]) for chain in feet]
    targets.append((hand, pose.end[0, hand.effector_index] + [0.0, 3.0, 0.0]))
    references = ["world", "world", "character"]
    print(
        f"\nsolve over all {motion.num_frames} frames: root:lfoot and root:rfoot pinned on their "
        "captured path, lowerback:lhand 3 units up, following the character"
    )
    for label, options in (
        ("dls, step 1", FRAME_OPTIONS),
        ("course defaults (pinv, step 0.1)", IKOptions()),
    ):
        results: dict = {}

        def solve(warm, options=options, results=results):
            results[warm] = solve_frames(
                skeleton, motion, targets, options=options, references=references, warm=warm
            )

        cold = median_seconds(lambda: solve("frame"), max(repeats // 3, 1))
        warm = median_seconds(lambda: solve("solution"), max(repeats // 3, 1))
        change = median_seconds(lambda: solve("change"), max(repeats // 3, 1))
        plain = median_seconds(
            lambda options=options, results=results: results.update(
                plain=per_frame_solve(skeleton, motion, targets, options)
            ),
            max(repeats // 3, 1),
        )
        assert np.array_equal(results["plain"].angles, results["solution"].motion.angles), (
            "the per-frame baseline disagrees"
        )
        print(f" {label}:")
        row(
            "baseline: solve_ik per frame, warm-started",
            plain,
            "s",
            f"{plain / warm:.1f}x the time of solve_frames warm-started",
        )
        for name, seconds, kind in (
            ("cold: each frame from its own posture", cold, "frame"),
            ("warm-started from the previous solution", warm, "solution"),
            ("warm-started, the previous change carried", change, "change"),
        ):
            result = results[kind]
            note = f"{result.failed} failed, {np.mean(result.iterations):.1f} iterations per frame"
            if kind != "frame":
                note += f"; {cold / seconds:.1f}x the cold solve, goal <= 1.5 s"
            row(name, seconds, "s", note)


def bench_feet(repeats: int) -> None:
    print("\nlock feet (contacts detected with the default thresholds, default blend)")
    cases = (
        ("01.asf", "01_01.amc", repeats),
        ("skeleton.asf", "walk.amc", repeats),
        ("skeleton.asf", "running.amc", repeats),
        ("skeleton.asf", "01_01.amc", 1),
    )
    for asf, amc, count in cases:
        skeleton = read_asf(SAMPLE_DATA / asf)
        motion = read_amc(SAMPLE_DATA / amc, skeleton)
        results = []

        def lock(skeleton=skeleton, motion=motion, results=results):
            contacts = detect_contacts(skeleton, motion)
            results.append(lock_feet(skeleton, motion, plan_locks(skeleton, motion, contacts)))

        seconds = median_seconds(lock, max(count, 1))
        result = results[-1]
        missed = sum(len(frames) for frames in result.unreached.values())
        print(f" {amc} on {asf}, {motion.num_frames} frames, {len(result.locks)} contacts:")
        row("detect + plan + lock", seconds, "s", "goal <= 2 s on 01_01.amc")
        row("foot skate before", result.skate_before["all"], "u/s", "mean horizontal speed")
        row("foot skate after", result.skate_after["all"], "u/s", f"{missed} pinned frames missed")


def bench_history(skeleton, motion) -> None:
    """100 edits: keys added, 200-frame bakes of an arm, locks of the feet; bytes stored."""
    rng = np.random.default_rng(1)
    history = History()
    edits, current = Edits(), motion
    arm = Chain(skeleton, "lhumerus", "lhand")
    locked = lock_feet(
        skeleton, motion, plan_locks(skeleton, motion, detect_contacts(skeleton, motion))
    )
    for step in range(100):
        before, before_edits = current, edits
        if step % 10 == 0:
            current = locked.motion
            edits = Edits(edits.keys, locked.locks)
        elif step % 2:
            frame = int(rng.integers(0, motion.num_frames))
            angles = rng.normal(size=skeleton.dof_mask.shape) * skeleton.dof_mask
            edits = Edits(edits.keys.with_key(Key(frame, angles, np.zeros(3), 30)), edits.locks)
        else:
            current = current.copy()
            first = int(rng.integers(0, motion.num_frames - 200))
            current.angles[first : first + 200][:, arm.dof_bone, arm.dof_axis] += rng.normal()
        history.record(f"edit {step}", before, current, before_edits)
    whole = 100 * sum(getattr(motion, name).nbytes for name in ("angles", "translation", "stretch"))
    print(f"\nedit history: 100 edits on {motion.num_frames} frames (keys, arm bakes, feet locks)")
    row("whole motion copies", whole / 1e6, "MB")
    row("kinematics.edit.history.History", history.nbytes / 1e6, "MB", "goal < 50 MB")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=6)
    repeats = parser.parse_args().repeats
    if not (SAMPLE_DATA / "01_01.amc").is_file():
        sys.exit(f"sample data not found in {SAMPLE_DATA} (set KINEMATICS_SAMPLE_DATA)")
    skeleton = read_asf(SAMPLE_DATA / "01.asf")
    motion = read_amc(SAMPLE_DATA / "01_01.amc", skeleton)
    print(f"medians of repeated runs; 01_01.amc: {motion.num_frames} frames")
    bench_keys(skeleton, motion, repeats)
    bench_solve(skeleton, motion, repeats)
    bench_feet(repeats)
    bench_history(skeleton, motion)


if __name__ == "__main__":
    main()
