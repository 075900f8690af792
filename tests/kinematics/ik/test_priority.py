"""Strict priorities, pins, the root's translation and balance, on the real CMU subject 01."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import sample_file

import kinematics as k
from kinematics.ik.compiled.priority import prioritized_update, priority_work
from kinematics.ik.jacobian import chain_jacobian

FEET = ("lfoot", "rfoot")
ARM = ("lhumerus", "lradius", "lwrist", "lhand")
LEG = ("lfemur", "ltibia", "lfoot")


@pytest.fixture(scope="module")
def subject():
    """CMU subject 01, its motion 01_01, and its size (total bone length)."""
    skeleton = k.read_asf(sample_file("01.asf"))
    motion = k.read_amc(sample_file("01_01.amc"), skeleton)
    return skeleton, motion, float(skeleton.length.sum())


def lengths(skeleton, bones) -> float:
    return float(sum(skeleton.length[skeleton.bone_index(b)] for b in bones))


def pinned_feet(skeleton, posture):
    return [
        (k.Chain(skeleton, "root", f, translate=True), k.pin(skeleton, posture, f)) for f in FEET
    ]


def angle_degrees(a, b) -> float:
    cosine = (np.trace(a.T @ b) - 1.0) / 2.0
    return float(np.degrees(np.arccos(np.clip(cosine, -1.0, 1.0))))


def assert_pins_exact(skeleton, start, solved, size, bones=FEET):
    before, after = k.forward_kinematics(skeleton, start), k.forward_kinematics(skeleton, solved)
    for name in bones:
        b = skeleton.bone_index(name)
        assert np.linalg.norm(after.end[b] - before.end[b]) <= 1e-6 * size, name
        assert angle_degrees(after.rotation[b], before.rotation[b]) <= 1e-3, name


def assert_within_limits(skeleton, posture):
    limits = skeleton.limits
    radians = posture.radians()
    assert np.all(radians >= limits[..., 0] - 1e-12) and np.all(radians <= limits[..., 1] + 1e-12)


def hand_far(skeleton, posture, lengths_away, direction=(1.0, 0.0, 0.0)):
    pose = k.forward_kinematics(skeleton, posture)
    hand = pose.end[skeleton.bone_index("lhand")]
    return hand + lengths_away * lengths(skeleton, ARM) * np.asarray(direction)


def start_posture(skeleton, motion, frame):
    """A frame of 01_01 with its angles clamped to the ASF's limits."""
    posture = motion.posture(frame)
    limits = np.degrees(skeleton.limits) if posture.degrees else skeleton.limits
    posture.angles[:] = np.clip(posture.angles, limits[..., 0], limits[..., 1])
    return posture


@pytest.mark.parametrize("solver", ["pinv", "dls"])
def test_pins_hold_exactly_when_a_hand_is_dragged_two_arm_lengths_away(subject, solver):
    skeleton, motion, size = subject
    posture = start_posture(skeleton, motion, 500)
    target = hand_far(skeleton, posture, 2.0)
    hand = (k.Chain(skeleton, "root", "lhand", translate=True), k.Target(target, priority=1))
    result = k.solve_ik(
        skeleton, posture, pinned_feet(skeleton, posture) + [hand], solver=solver, on_failure="keep"
    )
    assert not result.converged
    assert_pins_exact(skeleton, posture, result.posture, size)
    assert_within_limits(skeleton, result.posture)
    assert list(result.priorities) == [0, 1]
    assert result.level_errors[0] <= 1e-6 * size
    assert result.level_errors[1] == pytest.approx(result.position_errors[2])
    # no farther than a spine-only chain gets with the legs untouched
    spine = k.solve_ik(
        skeleton, posture, [(k.Chain(skeleton, "lowerback", "lhand"), target)], on_failure="keep"
    )
    assert result.position_errors[2] <= spine.position_errors[0]


def test_both_hands_at_priority_one_keep_the_pins(subject):
    skeleton, motion, size = subject
    posture = start_posture(skeleton, motion, 1200)
    pose = k.forward_kinematics(skeleton, posture)
    reach = 2.0 * lengths(skeleton, ARM)
    hands = [
        (
            k.Chain(skeleton, "root", name, translate=True),
            k.Target(pose.end[skeleton.bone_index(name)] + [0.0, reach, 0.0], priority=1),
        )
        for name in ("lhand", "rhand")
    ]
    result = k.solve_ik(
        skeleton, posture, pinned_feet(skeleton, posture) + hands, on_failure="keep"
    )
    assert_pins_exact(skeleton, posture, result.posture, size)
    assert_within_limits(skeleton, result.posture)
    # no farther than spine-only chains reaching for both hands get, the legs untouched
    spines = [(k.Chain(skeleton, "lowerback", c.effector), g.position) for c, g in hands]
    alone = k.solve_ik(skeleton, posture, spines, on_failure="keep")
    assert result.position_errors[2:].max() <= alone.position_errors.max() + 1e-9


def test_reachable_targets_converge_and_balance_keeps_the_centre_of_mass(subject):
    skeleton, motion, size = subject
    rng = np.random.default_rng(7)
    converged = 0
    frames = range(100, 2700, 260)
    for frame in frames:
        posture = start_posture(skeleton, motion, frame)
        direction = rng.normal(size=3)
        direction /= np.linalg.norm(direction)
        target = hand_far(skeleton, posture, rng.uniform(0.3, 0.8), direction)
        hand = (k.Chain(skeleton, "root", "lhand", translate=True), k.Target(target, priority=2))
        pairs = pinned_feet(skeleton, posture) + [hand]
        result = k.solve_ik(skeleton, posture, pairs, balance=k.Balance(priority=1))
        converged += result.converged
        if result.converged:
            assert_pins_exact(skeleton, posture, result.posture, size)
            moved = k.center_of_mass(skeleton, result.posture) - k.center_of_mass(skeleton, posture)
            assert np.hypot(moved[0], moved[2]) <= 1e-3 * size
            assert result.level_errors[1] <= 1e-3 * size
    assert converged >= 0.95 * len(frames)


def test_a_balance_at_the_targets_priority_is_solved_with_them(subject):
    """One level of a target and the balance together still counts the balance's rows."""
    skeleton, motion, size = subject
    posture = start_posture(skeleton, motion, 400)
    hand = k.Chain(skeleton, "root", "lhand", translate=True)
    target = k.Target(hand_far(skeleton, posture, 0.3), priority=1)
    result = k.solve_ik(skeleton, posture, [(hand, target)], balance=k.Balance(priority=1))
    assert result.converged and list(result.priorities) == [1]
    assert result.position_errors[0] <= k.IKOptions().epsilon
    moved = k.center_of_mass(skeleton, result.posture) - k.center_of_mass(skeleton, posture)
    assert np.hypot(moved[0], moved[2]) <= 1e-3 * size
    with pytest.raises(ValueError, match="solved by pinv or dls"):
        k.solve_ik(skeleton, posture, [(hand, target)], solver="transpose", balance=k.Balance())


def test_a_crouch_moves_the_hips_down_and_bends_the_knees(subject):
    skeleton, motion, size = subject
    posture = start_posture(skeleton, motion, 0)
    root = k.forward_kinematics(skeleton, posture).end[0]
    lower = root - [0.0, 0.25 * lengths(skeleton, LEG), 0.0]
    hips = (k.Chain(skeleton, "root", "root", translate=True), k.Target(lower, priority=1))
    result = k.solve_ik(skeleton, posture, pinned_feet(skeleton, posture) + [hips])
    assert result.converged
    assert_pins_exact(skeleton, posture, result.posture, size)
    knee = skeleton.bone_index("ltibia")
    bend = np.abs(result.posture.angles[knee] - posture.angles[knee]).max()
    assert bend > 10.0  # degrees, as the AMC writes them
    assert result.posture.translation[0, 1] < posture.translation[0, 1]


def test_one_level_of_any_priority_solves_as_the_weighted_solve(subject):
    skeleton, motion, _ = subject
    posture = start_posture(skeleton, motion, 300)
    chain = k.Chain(skeleton, "lowerback", "lhand")
    target = hand_far(skeleton, posture, 0.4)
    plain = k.solve_ik(skeleton, posture, [(chain, target)])
    raised = k.solve_ik(skeleton, posture, [(chain, k.Target(target, priority=4))])
    assert raised.iterations == plain.iterations
    np.testing.assert_array_equal(raised.posture.angles, plain.posture.angles)
    np.testing.assert_array_equal(raised.errors, plain.errors)
    assert list(raised.priorities) == [4] and raised.level_errors[0] == plain.error


def test_a_later_level_never_moves_an_earlier_one_to_first_order():
    rng = np.random.default_rng(3)
    rows, dofs = 9, 14
    jacobian, displacement = rng.normal(size=(rows, dofs)), rng.normal(size=rows)
    row_level = np.array([0] * 4 + [1] * 3 + [2] * 2, dtype=np.int64)
    work = priority_work(rows, dofs)
    free = np.ones(dofs, dtype=np.bool_)
    change = np.zeros(dofs)
    prioritized_update(jacobian, displacement, row_level, 3, free, 0.0, work, change)
    first = jacobian[:4]
    # the first level is met as its pseudo-inverse alone would meet it
    np.testing.assert_allclose(first @ change, displacement[:4], atol=1e-10)
    # the second in the first's null space: its least-squares best given the first
    null = np.eye(dofs) - np.linalg.pinv(first) @ first
    best = np.linalg.pinv(jacobian[4:7] @ null) @ (
        displacement[4:7] - jacobian[4:7] @ np.linalg.pinv(first) @ displacement[:4]
    )
    expected = np.linalg.pinv(first) @ displacement[:4] + null @ best
    np.testing.assert_allclose(jacobian[4:7] @ change, jacobian[4:7] @ expected, atol=1e-9)
    # only the first level, then one more: the first level's part does not change
    alone = np.zeros(dofs)
    prioritized_update(jacobian, displacement, row_level, 1, free, 0.0, work, alone)
    np.testing.assert_allclose(first @ alone, first @ change, atol=1e-10)


def test_a_translating_chain_has_the_root_translation_columns(subject):
    skeleton, motion, _ = subject
    posture = motion.posture(100)
    chain = k.Chain(skeleton, "root", "lhand", translate=True)
    assert chain.dof_names[:3] == ["root.tx", "root.ty", "root.tz"]
    assert chain.slides == 3 and chain.num_dofs == k.Chain(skeleton, "root", "lhand").num_dofs + 3
    jacobian = chain_jacobian(skeleton, posture, chain)
    np.testing.assert_array_equal(jacobian[:, :3], np.eye(3))
    h = 1e-6
    moved = posture.copy()
    moved.translation[0, 1] += h
    bone = chain.effector_index
    column = (
        k.forward_kinematics(skeleton, moved).end[bone]
        - k.forward_kinematics(skeleton, posture).end[bone]
    ) / h
    np.testing.assert_allclose(column, [0.0, 1.0, 0.0], atol=1e-6)
    with pytest.raises(ValueError, match="only a chain from the root"):
        k.Chain(skeleton, "lowerback", "lhand", translate=True)


def test_pins_and_priorities_are_checked(subject):
    skeleton, motion, _ = subject
    posture = motion.posture(0)
    pin = k.pin(skeleton, posture, "lfoot", priority=2)
    pose = k.forward_kinematics(skeleton, posture)
    bone = skeleton.bone_index("lfoot")
    np.testing.assert_array_equal(pin.position, pose.end[bone])
    np.testing.assert_allclose(pin.rotation, pose.rotation[bone], atol=1e-12)
    assert pin.priority == 2 and pin.keep == "rotation"
    with pytest.raises(ValueError, match="unknown bone 'nose' to pin"):
        k.pin(skeleton, posture, "nose")
    for bad in (-1, 1.5, True, "1"):
        with pytest.raises(ValueError, match="priority must be an integer >= 0"):
            k.Target([0.0, 0.0, 0.0], priority=bad)
    with pytest.raises(ValueError, match="balance point must be 3 finite numbers"):
        k.Balance(point=[0.0, np.nan, 0.0])
    pairs = pinned_feet(skeleton, posture) + [
        (k.Chain(skeleton, "root", "lhand"), k.Target(pose.end[0], priority=1))
    ]
    for solver in ("transpose", "ccd", "sdls"):
        with pytest.raises(ValueError, match="solved by pinv or dls"):
            k.solve_ik(skeleton, posture, pairs, solver=solver)
    translating = [(k.Chain(skeleton, "root", "lhand", translate=True), pose.end[0])]
    with pytest.raises(ValueError, match="turns joints only"):
        k.solve_ik(skeleton, posture, translating, solver="ccd")


def test_an_unreachable_level_reverts_to_the_start_unless_kept(subject):
    skeleton, motion, _ = subject
    posture = start_posture(skeleton, motion, 800)
    hand = (
        k.Chain(skeleton, "root", "lhand", translate=True),
        k.Target(hand_far(skeleton, posture, 3.0), priority=1),
    )
    pairs = pinned_feet(skeleton, posture) + [hand]
    reverted = k.solve_ik(skeleton, posture, pairs, max_iterations=50)
    assert not reverted.converged
    np.testing.assert_array_equal(reverted.posture.angles, posture.angles)
    np.testing.assert_array_equal(reverted.posture.translation, posture.translation)
    assert reverted.level_errors[0] <= 1e-12
    kept = k.solve_ik(skeleton, posture, pairs, max_iterations=50, on_failure="keep")
    assert kept.level_errors[1] < reverted.level_errors[1]


def test_solve_frames_crouches_a_range_with_the_feet_pinned(subject):
    skeleton, motion, size = subject
    first, last = 200, 204
    clamped = motion.copy()
    limits = np.degrees(skeleton.limits)
    clamped.angles[:] = np.clip(clamped.angles, limits[..., 0], limits[..., 1])
    pose = k.forward_kinematics(skeleton, clamped)
    drop = 0.2 * lengths(skeleton, LEG)
    root = k.Chain(skeleton, "root", "root", translate=True)
    feet = [k.Chain(skeleton, "root", f, translate=True) for f in FEET]
    paths = [pose.end[first : last + 1, c.effector_index] for c in feet]
    hips = pose.end[first : last + 1, 0] - [0.0, drop, 0.0]
    pairs = [(c, path) for c, path in zip(feet, paths, strict=True)] + [(root, hips)]
    done = k.solve_frames(
        skeleton, clamped, pairs, first, last, k.IKOptions(solver="dls", step=1.0)
    )
    assert done.converged.all()
    solved = k.forward_kinematics(skeleton, done.motion)
    frames = slice(first, last + 1)
    for c, path in zip(feet, paths, strict=True):
        assert np.abs(solved.end[frames, c.effector_index] - path).max() < 1e-3
    np.testing.assert_allclose(solved.end[frames, 0], hips, atol=1e-3)
    assert np.all(done.motion.translation[frames, 0, 1] < clamped.translation[frames, 0, 1])
    np.testing.assert_array_equal(done.motion.translation[:first], clamped.translation[:first])
