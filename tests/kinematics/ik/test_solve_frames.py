"""Solving IK over the frames of a motion (the viewer's bake), and warm starts."""

from __future__ import annotations

import numpy as np
import pytest

from kinematics import (
    Chain,
    IKOptions,
    Target,
    forward_kinematics,
    read_amc,
    read_asf,
    solve_frames,
    solve_ik,
    warm_start,
)
from kinematics.ik.reference import (
    character_frame,
    character_frames,
    from_character,
    to_character,
)


@pytest.fixture(scope="module")
def walk(assets):
    skeleton = read_asf(assets / "skeleton.asf")
    return skeleton, read_amc(assets / "walk.amc", skeleton)


def test_only_the_range_changes_and_every_frame_reaches_the_target(walk):
    skeleton, motion = walk
    chain = Chain(skeleton, "lclavicle", "lhand")
    target = forward_kinematics(skeleton, motion.posture(4)).end[chain.effector_index] + [0, 1, 0]
    result = solve_frames(skeleton, motion, [(chain, target)], 2, 6)
    assert result.frames.tolist() == [2, 3, 4, 5, 6] and result.converged.all()
    assert result.failed == 0 and (result.iterations > 0).all()
    assert (result.errors < IKOptions().epsilon).all()
    changed = [
        f for f in range(10) if not np.array_equal(result.motion.angles[f], motion.angles[f])
    ]
    assert changed == [2, 3, 4, 5, 6]
    ends = forward_kinematics(skeleton, result.motion).end[2:7, chain.effector_index]
    assert (np.linalg.norm(ends - target, axis=1) < IKOptions().epsilon).all()
    others = np.ones(skeleton.num_bones, dtype=bool)
    others[chain.bones] = False
    np.testing.assert_array_equal(result.motion.angles[:, others], motion.angles[:, others])


def test_each_frame_starts_from_the_previous_solution(walk):
    skeleton, motion = walk
    chain = Chain(skeleton, "lhumerus", "lhand")
    target = forward_kinematics(skeleton, motion.posture(0)).end[chain.effector_index] + [0.5, 1, 0]
    result = solve_frames(skeleton, motion, [(chain, target)], 0, 3)
    previous = result.motion.posture(0)
    for frame in range(1, 4):
        direct = solve_ik(
            skeleton, warm_start(motion.posture(frame), previous, [chain]), [(chain, target)]
        )
        np.testing.assert_array_equal(result.motion.angles[frame], direct.posture.angles)
        previous = direct.posture
    np.testing.assert_array_equal(result.solution.angles, result.motion.angles[3])


def test_unreached_frames_stay_as_they_were_under_revert_and_change_under_keep(walk):
    skeleton, motion = walk
    chain = Chain(skeleton, "lhumerus", "lhand")
    far = np.array([0.0, 500.0, 0.0])
    reverted = solve_frames(skeleton, motion, [(chain, far)], 0, 2, IKOptions(max_iterations=50))
    assert reverted.failed == 3 and reverted.solution is None
    np.testing.assert_array_equal(reverted.motion.angles, motion.angles)
    kept = solve_frames(
        skeleton, motion, [(chain, far)], 0, 2, IKOptions(max_iterations=50, on_failure="keep")
    )
    assert kept.failed == 3
    assert not np.array_equal(kept.motion.angles[:3], motion.angles[:3])


def test_range_is_clamped_and_ordered_and_the_input_untouched(walk):
    skeleton, motion = walk
    before = motion.angles.copy()
    chain = Chain(skeleton, "lhumerus", "lhand")
    target = forward_kinematics(skeleton, motion.posture(0)).end[chain.effector_index]
    result = solve_frames(skeleton, motion, [(chain, target)], motion.num_frames + 5, -3)
    assert result.frames[0] == 0 and result.frames[-1] == motion.num_frames - 1
    np.testing.assert_array_equal(motion.angles, before)


def test_warm_start_takes_only_the_chains_dofs(walk):
    skeleton, motion = walk
    chain = Chain(skeleton, "lhumerus", "lhand")
    frame, previous = motion.posture(5), motion.posture(0)
    start = warm_start(frame, previous, [chain])
    np.testing.assert_array_equal(
        start.angles[chain.dof_bone, chain.dof_axis],
        previous.angles[chain.dof_bone, chain.dof_axis],
    )
    rest = np.ones(skeleton.num_bones, dtype=bool)
    rest[chain.bones] = False
    np.testing.assert_array_equal(start.angles[rest], frame.angles[rest])
    assert warm_start(frame, None, [chain]).angles.tolist() == frame.angles.tolist()
    radians = previous.copy()
    radians.degrees = False
    assert warm_start(frame, radians, [chain]).angles.tolist() == frame.angles.tolist()


def test_a_target_following_the_character_moves_and_turns_with_it(walk):
    skeleton, motion = walk
    chain = Chain(skeleton, "lclavicle", "lhand")
    placed = forward_kinematics(skeleton, motion.posture(0)).end[chain.effector_index] + [0, 1, 0]
    result = solve_frames(
        skeleton, motion, [(chain, placed)], 0, 40, references=["character"], placed_at=0
    )
    assert result.converged.all()
    start = character_frame(skeleton, motion.posture(0))
    anchor = to_character(placed, start)
    ends = forward_kinematics(skeleton, result.motion).end[:41, chain.effector_index]
    for frame in range(41):
        expected = from_character(anchor, character_frame(skeleton, motion.posture(frame)))
        assert np.linalg.norm(ends[frame] - expected) < IKOptions().epsilon
    assert np.linalg.norm(ends[40] - ends[0]) > 1.0, "the hand went along with the walk"
    with pytest.raises(ValueError, match="frame of reference"):
        solve_frames(skeleton, motion, [(chain, placed)], 0, 1, references=["hips"])


def test_character_frame_is_the_root_heading_about_the_vertical(walk):
    skeleton, motion = walk
    posture = motion.posture(0)
    heading, origin = character_frame(skeleton, posture)
    np.testing.assert_allclose(heading @ heading.T, np.eye(3), atol=1e-12)
    np.testing.assert_allclose(heading[1], [0, 1, 0])
    np.testing.assert_allclose(heading[:, 1], [0, 1, 0])
    np.testing.assert_array_equal(origin, posture.translation[0])
    turned = posture.copy()
    assert skeleton.dof_mask[0, 1], "the root turns about y"
    turned.angles[0, 1] += 30.0
    again, _ = character_frame(skeleton, turned)
    angle = np.degrees(
        np.arctan2(again[0, 2], again[2, 2]) - np.arctan2(heading[0, 2], heading[2, 2])
    )
    assert abs((angle + 180) % 360 - 180) > 1.0, "turning the root turns the heading"
    point = np.array([1.0, 2.0, 3.0])
    np.testing.assert_allclose(
        from_character(to_character(point, (heading, origin)), (heading, origin)), point
    )


def test_targets_may_follow_a_path_and_be_switched_per_frame(walk):
    skeleton, motion = walk
    chain = Chain(skeleton, "lhumerus", "lhand")
    ends = forward_kinematics(skeleton, motion).end[:10, chain.effector_index]
    path = ends + [0.0, 0.5, 0.0]
    active = np.ones((10, 1), dtype=bool)
    active[3:5] = False
    result = solve_frames(skeleton, motion, [(chain, path)], 0, 9, active=active)
    assert result.converged.all() and result.iterations[3:5].tolist() == [0, 0]
    solved = forward_kinematics(skeleton, result.motion).end[:10, chain.effector_index]
    on = active[:, 0]
    assert (np.linalg.norm(solved[on] - path[on], axis=1) < IKOptions().epsilon).all()
    np.testing.assert_array_equal(result.motion.angles[3:5], motion.angles[3:5])
    with pytest.raises(ValueError, match="path must have shape"):
        solve_frames(skeleton, motion, [(chain, path[:5])], 0, 9)
    with pytest.raises(ValueError, match="active must be"):
        solve_frames(skeleton, motion, [(chain, path)], 0, 9, active=active[:5])
    with pytest.raises(ValueError, match="not the character"):
        solve_frames(skeleton, motion, [(chain, path)], 0, 9, references=["character"])
    holed = path.copy()
    holed[5, 1] = np.nan
    with pytest.raises(ValueError, match="non-finite"):
        solve_frames(skeleton, motion, [(chain, holed)], 0, 9)


@pytest.mark.parametrize("warm", ["solution", "change", "frame"])
def test_every_warm_start_reaches_the_targets(walk, warm):
    skeleton, motion = walk
    chain = Chain(skeleton, "lfemur", "lfoot")
    pinned = forward_kinematics(skeleton, motion.posture(20)).end[chain.effector_index]
    result = solve_frames(skeleton, motion, [(chain, pinned)], 20, 26, warm=warm)
    assert result.converged.all()
    ends = forward_kinematics(skeleton, result.motion).end[20:27, chain.effector_index]
    assert (np.linalg.norm(ends - pinned, axis=1) < IKOptions().epsilon).all()
    with pytest.raises(ValueError, match="warm must be"):
        solve_frames(skeleton, motion, [(chain, pinned)], 0, 1, warm="hot")


def test_the_change_warm_start_keeps_the_motion_of_the_other_dofs(walk):
    skeleton, motion = walk
    chain = Chain(skeleton, "lfemur", "lfoot")
    pinned = forward_kinematics(skeleton, motion.posture(20)).end[chain.effector_index]
    options = IKOptions(solver="dls", step=1.0)
    held = solve_frames(skeleton, motion, [(chain, pinned)], 20, 40, options, warm="solution")
    carried = solve_frames(skeleton, motion, [(chain, pinned)], 20, 40, options, warm="change")
    assert held.converged.all() and carried.converged.all()

    def departure(result):
        change = result.motion.angles[20:41] - motion.angles[20:41]
        return np.abs(change[:, chain.dof_bone, chain.dof_axis]).max()

    assert departure(carried) < departure(held)


def test_progress_is_reported_and_can_stop_the_solve(walk):
    skeleton, motion = walk
    chain = Chain(skeleton, "lhumerus", "lhand")
    target = forward_kinematics(skeleton, motion.posture(0)).end[chain.effector_index]
    calls = []

    def progress(done, total):
        calls.append((done, total))
        return done < 3

    result = solve_frames(skeleton, motion, [(chain, target)], 0, 9, progress=progress)
    assert calls == [(1, 10), (2, 10), (3, 10)]
    assert result.frames.tolist() == [0, 1, 2] and len(result.converged) == 3
    np.testing.assert_array_equal(result.motion.angles[3:], motion.angles[3:])


def test_the_heading_of_a_z_up_character_turns_about_z(walk):
    skeleton, motion = walk
    posture = motion.posture(0)
    heading, _ = character_frame(skeleton, posture, up="z")
    np.testing.assert_allclose(heading[2], [0, 0, 1], atol=1e-12)
    np.testing.assert_allclose(heading[:, 2], [0, 0, 1], atol=1e-12)
    rotation = forward_kinematics(skeleton, posture).rotation[0]
    forward = rotation[:, 1] * [1, 1, 0]
    turned = heading @ [0, 1, 0]
    assert np.cross(turned, forward / np.linalg.norm(forward))[2] == pytest.approx(0, abs=1e-9)
    assert turned @ forward > 0, "the heading points the rest y axis where the root's y is"
    with pytest.raises(ValueError, match="y or z"):
        character_frame(skeleton, posture, up="x")


def test_oriented_targets_over_frames_hold_the_foot(walk):
    from kinematics import hold_orientation

    skeleton, motion = walk
    leg = Chain(skeleton, "lfemur", "lfoot")
    held = hold_orientation(skeleton, motion.posture(0), leg)
    result = solve_frames(skeleton, motion, [(leg, held)], 0, 5)
    assert result.converged.all()
    foot = leg.effector_index
    pose = forward_kinematics(skeleton, result.motion)
    for frame in range(6):
        np.testing.assert_allclose(pose.end[frame, foot], held.position, atol=IKOptions().epsilon)
        turn = pose.rotation[frame, foot] @ held.rotation.T
        angle = np.degrees(np.arccos(np.clip((np.trace(turn) - 1) / 2, -1, 1)))
        assert angle <= IKOptions().angle_tolerance


@pytest.fixture(scope="module")
def cmu(mocap):
    skeleton = read_asf(mocap / "01.asf")
    return skeleton, read_amc(mocap / "01_01.amc", skeleton)


def solve_each_frame(skeleton, motion, feet, hand, first, last, options, warm, active):
    """What solve_frames does, the plain way: solve_ik on each frame with the same warm starts.

    ``feet``: (chain, path of the range) pinned in the world; ``hand``: (chain, Target)
    following the character from frame ``first``. Returns the motion, the iterations and
    the errors.
    """
    chains = [chain for chain, _ in feet] + [hand[0]]
    dofs = np.zeros(motion.angles.shape[1:], dtype=bool)
    for chain in chains:
        dofs[chain.dof_bone, chain.dof_axis] = True
    placed = character_frame(skeleton, motion.posture(first))
    goal = hand[1]
    anchor = to_character(goal.position, placed)
    held = Target(goal.position, rotation=placed[0].T @ goal.rotation, keep=goal.keep).rotation
    solved, iterations, errors = motion.copy(), [], []
    solution = original = None
    for row, frame in enumerate(range(first, last + 1)):
        posture = motion.posture(frame)
        on = np.flatnonzero(active[row])
        if len(on) == 0:
            solution = original = None
            iterations.append(0)
            errors.append(0.0)
            continue
        if warm == "frame" or solution is None:
            start = posture
        elif warm == "solution" or original is None:
            start = warm_start(posture, solution, chains)
        else:
            start = posture.copy()
            start.angles[dofs] += solution.angles[dofs] - original.angles[dofs]
        here = character_frame(skeleton, posture)
        pairs = [(chain, path[row]) for chain, path in feet]
        pairs.append(
            (
                hand[0],
                Target(from_character(anchor, here), rotation=here[0] @ held, keep=goal.keep),
            )
        )
        result = solve_ik(skeleton, start, [pairs[t] for t in on], **options.arguments())
        iterations.append(result.iterations)
        errors.append(result.error)
        if result.converged or options.on_failure == "keep":
            solved.set_posture(frame, result.posture)
            solution, original = result.posture, posture
    return solved, np.array(iterations), np.array(errors)


@pytest.mark.parametrize(
    "options, warm",
    [
        (IKOptions(), "solution"),
        (IKOptions(), "frame"),
        (IKOptions(solver="dls", step=1.0), "change"),
        (IKOptions(max_iterations=20, on_failure="keep", limits="clamp"), "solution"),
    ],
)
def test_a_range_solves_exactly_as_solve_ik_on_each_frame(cmu, options, warm):
    """The range's prepared solve gives the very numbers of solve_ik per frame (01_01.amc)."""
    skeleton, motion = cmu
    first, last = 300, 419
    pose = forward_kinematics(skeleton, motion)
    feet = [
        (chain, pose.end[first : last + 1, chain.effector_index])
        for chain in (Chain(skeleton, "root", "lfoot"), Chain(skeleton, "root", "rfoot"))
    ]
    arm = Chain(skeleton, "lowerback", "lhand")
    hand = (
        arm,
        Target(
            pose.end[first, arm.effector_index] + [0.0, 3.0, 0.0],
            rotation=pose.rotation[first, arm.effector_index],
            keep="direction",
        ),
    )
    active = np.ones((last - first + 1, 3), dtype=bool)
    active[20:35, 0] = False
    active[60:70] = False
    result = solve_frames(
        skeleton,
        motion,
        [*feet, hand],
        first,
        last,
        options,
        references=["world", "world", "character"],
        active=active,
        warm=warm,
    )
    expected, iterations, errors = solve_each_frame(
        skeleton, motion, feet, hand, first, last, options, warm, active
    )
    assert (result.iterations > 0).sum() > 50, "the frames were solved"
    assert not np.array_equal(result.motion.angles, motion.angles)
    np.testing.assert_array_equal(result.iterations, iterations)
    np.testing.assert_array_equal(result.errors, errors)
    np.testing.assert_array_equal(result.motion.angles, expected.angles)
    np.testing.assert_array_equal(result.motion.translation, expected.translation)
    np.testing.assert_array_equal(result.solution.angles, expected.angles[last])


def test_the_range_checks_each_frame_as_solve_ik_does(walk):
    skeleton, motion = walk
    chain = Chain(skeleton, "lhumerus", "lhand")
    target = forward_kinematics(skeleton, motion.posture(0)).end[chain.effector_index]
    holed = motion.copy()
    holed.translation[4, 0, 1] = np.inf
    calls = []
    with pytest.raises(ValueError, match="posture.translation holds non-finite values"):
        solve_frames(skeleton, holed, [(chain, target)], 0, 9, progress=lambda *a: calls.append(a))
    assert len(calls) == 4, "the frames before the bad one were solved"
    with pytest.raises(ValueError, match="farther than"):
        solve_frames(skeleton, motion, [(chain, target + [0.0, 1e9, 0.0])], 0, 9)


def test_the_character_frames_of_a_range_are_those_of_each_frame(walk):
    skeleton, motion = walk
    headings, origins = character_frames(skeleton, motion, 3, 30, up="z")
    assert headings.shape == (28, 3, 3) and origins.shape == (28, 3)
    for row, frame in enumerate(range(3, 31)):
        heading, origin = character_frame(skeleton, motion.posture(frame), up="z")
        np.testing.assert_array_equal(headings[row], heading)
        np.testing.assert_array_equal(origins[row], origin)
