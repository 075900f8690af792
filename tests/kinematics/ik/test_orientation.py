"""IK targets with orientation: Target, every solver, weights, partial orientation, parts."""

from __future__ import annotations

import numpy as np
import pytest
from ik_helpers import SAMPLE_CHAINS, SOLVERS, random_posture
from test_ik_spread import same

from kinematics import IKOptions, IKSolve, Target, forward_kinematics, hold_orientation, solve_ik
from kinematics.core.rotations import (
    axis_rotation,
    euler_rotation,
    matrix_to_quaternion,
    quaternion_to_matrix,
)
from kinematics.ik.chain import Chain
from kinematics.ik.target import orientation_angles

TOLERANCE = IKOptions().angle_tolerance
EPSILON = IKOptions().epsilon


def oriented_target(skeleton, posture, chain, keep="rotation") -> Target:
    pose = forward_kinematics(skeleton, posture)
    bone = chain.effector_index
    return Target(pose.end[bone], pose.rotation[bone], keep=keep)


def within_limits(skeleton, posture, chain):
    """``posture`` with the chain's dofs clamped to their limits (ik_pose.amc has some outside)."""
    return random_posture(skeleton, posture, chain, np.random.default_rng(0), spread=0.0)


def effector_rotation(skeleton, posture, chain) -> np.ndarray:
    return forward_kinematics(skeleton, posture).rotation[chain.effector_index]


@pytest.mark.parametrize("solver", SOLVERS)
def test_targets_made_by_fk_are_reached_in_position_and_orientation(sample, solver):
    """10 postures per sample chain (40), default options: all reach all 40 but transpose, 39.

    CCD at its default step too: its blend takes the orientation terms' share of each
    dof's best angle whole (:func:`kinematics.ik.compiled.ccd.ccd_sweep`)."""
    skeleton, posture = sample
    rng = np.random.default_rng(16)
    reached = 0
    for base, effector in SAMPLE_CHAINS:
        chain = Chain(skeleton, base, effector)
        for _ in range(10):
            goal = oriented_target(skeleton, random_posture(skeleton, posture, chain, rng), chain)
            result = solve_ik(skeleton, posture, [(chain, goal)], solver=solver)
            if result.converged:
                assert result.position_errors[0] < EPSILON
                assert result.orientation_errors[0] < TOLERANCE
                turned = effector_rotation(skeleton, result.posture, chain)
                np.testing.assert_allclose(result.rotations[0], turned, atol=1e-12)
                angle = orientation_angles([1], goal.rotation[None], turned[None], np.zeros((1, 3)))
                np.testing.assert_allclose(result.orientation_errors, angle)
            reached += result.converged
    assert reached >= (39 if solver == "transpose" else 40)


@pytest.mark.parametrize("solver", SOLVERS)
def test_an_unreachable_orientation_reverts_to_the_input_exactly(sample, solver):
    skeleton, posture = sample
    chain = Chain(skeleton, "rfemur", "rfoot")
    held = hold_orientation(skeleton, posture, chain)
    # the foot turned upside down about the world x axis, where it is: out of the legs' limits
    goal = Target(held.position, axis_rotation(0, np.radians(170.0)) @ held.rotation)
    result = solve_ik(skeleton, posture, [(chain, goal)], solver=solver, max_iterations=200)
    assert not result.converged
    np.testing.assert_array_equal(result.posture.angles, posture.angles)
    assert result.posture is not posture
    assert result.orientation_errors[0] > 20.0
    # the errors are those of the returned (input) pose; ``error`` is the closest one's
    np.testing.assert_allclose(result.orientation_errors, 170.0)
    assert result.position_errors[0] == 0.0 and result.error > EPSILON


@pytest.mark.parametrize("solver", ["dls", "sdls", "transpose", "ccd"])
def test_a_heavier_rotation_weight_trades_position_for_orientation(sample, solver):
    """Point 30 units out (out of reach) and the hand turned: no pose satisfies both.

    Limits off: the rules settle where the arm is stretched, a singular pose,
    the only place where the weights of a full-rank system matter. Not
    ``pinv``: the undamped pseudo-inverse does not settle at that singular
    pose (its error after 200, 400 or 1000 iterations rises and falls, and on
    another processor's rounding it stops elsewhere), so the weights' trade
    shows in the rules that damp or descend."""
    skeleton, posture = sample
    chain = Chain(skeleton, "lowerback", "rfingers")
    held = hold_orientation(skeleton, posture, chain)
    point = held.position + [0.0, 30.0, 0.0]
    turned = axis_rotation(2, np.radians(60.0)) @ held.rotation
    errors = []
    for per_radian in (1.0, 100.0):
        goal = Target(point, turned, rotation_weight=per_radian)
        result = solve_ik(
            skeleton,
            posture,
            [(chain, goal)],
            solver=solver,
            on_failure="keep",
            restarts=0,
            max_iterations=300,
            limits="off",
        )
        assert not result.converged
        errors.append((result.position_errors[0], result.orientation_errors[0]))
    (light_distance, light_angle), (heavy_distance, heavy_angle) = errors
    assert heavy_angle < light_angle and heavy_distance > light_distance


def test_the_default_rotation_weight_is_the_chain_length(sample):
    skeleton, posture = sample
    chain = Chain(skeleton, "lowerback", "rfingers")
    moved = random_posture(skeleton, posture, chain, np.random.default_rng(3))
    point = forward_kinematics(skeleton, moved).end[chain.effector_index]
    rotation = effector_rotation(skeleton, moved, chain)
    length = float(skeleton.length[chain.bones].sum())
    assert length > 20.0
    default = solve_ik(skeleton, posture, [(chain, Target(point, rotation))])
    explicit = Target(point, rotation, rotation_weight=length)
    same(default, solve_ik(skeleton, posture, [(chain, explicit)]))
    other = solve_ik(skeleton, posture, [(chain, Target(point, rotation, rotation_weight=1.0))])
    assert not np.array_equal(other.posture.angles, default.posture.angles)


def test_weight_one_and_plain_points_solve_alike(sample):
    skeleton, posture = sample
    chain = Chain(skeleton, "lclavicle", "lhand")
    point = hold_orientation(skeleton, posture, chain).position + [1.0, -1.0, 0.5]
    plain = solve_ik(skeleton, posture, [(chain, point)])
    same(plain, solve_ik(skeleton, posture, [(chain, Target(point))]))
    assert np.isnan(plain.orientation_errors).all()
    np.testing.assert_array_equal(
        plain.position_errors, np.linalg.norm(plain.effectors - point, axis=1)
    )


def test_target_weights_trade_one_target_against_another(sample):
    """Both hands pulled apart beyond reach: the heavier target ends nearer its point (what
    the other gets depends on the closest pose kept, which weighs the worst distance)."""
    skeleton, posture = sample
    left, right = Chain(skeleton, "lowerback", "lhand"), Chain(skeleton, "lowerback", "rhand")
    points = [
        hold_orientation(skeleton, posture, chain).position + offset
        for chain, offset in ((left, [40.0, 0, 0]), (right, [-40.0, 0, 0]))
    ]
    distances = []
    for weights in ((1.0, 1.0), (5.0, 1.0)):
        result = solve_ik(
            skeleton,
            posture,
            [
                (chain, Target(point, weight=w))
                for chain, point, w in zip((left, right), points, weights, strict=True)
            ],
            on_failure="keep",
            restarts=0,
            max_iterations=200,
        )
        distances.append(result.position_errors)
    assert distances[1][0] < distances[0][0]


# --- partial orientation -------------------------------------------------------------------


def twisted(skeleton, posture, chain, degrees: float) -> np.ndarray:
    """The effector's rotation turned about its own bone direction."""
    rotation = effector_rotation(skeleton, posture, chain)
    axis = rotation @ skeleton.direction[chain.effector_index]
    angle = np.radians(degrees)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    turn = np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k
    return turn @ rotation


def test_direction_ignores_twist_and_twist_ignores_direction(sample):
    skeleton, posture = sample
    chain = Chain(skeleton, "lhumerus", "lwrist")
    posture = within_limits(skeleton, posture, chain)
    here = hold_orientation(skeleton, posture, chain)
    rolled = twisted(skeleton, posture, chain, 40.0)
    result = solve_ik(skeleton, posture, [(chain, Target(here.position, rolled, keep="direction"))])
    assert result.converged and result.iterations == 0
    assert result.orientation_errors[0] < 1e-6
    full = solve_ik(skeleton, posture, [(chain, Target(here.position, rolled))], on_failure="keep")
    assert full.iterations > 0
    # a swing of the whole forearm about a world axis normal to it keeps the twist
    pointing = here.rotation @ skeleton.direction[chain.effector_index]
    normal = np.cross(pointing, [0.0, 1.0, 0.0])
    normal /= np.linalg.norm(normal)
    k = np.array(
        [[0, -normal[2], normal[1]], [normal[2], 0, -normal[0]], [-normal[1], normal[0], 0]]
    )
    swung = (np.eye(3) + np.sin(0.5) * k + (1 - np.cos(0.5)) * k @ k) @ here.rotation
    result = solve_ik(skeleton, posture, [(chain, Target(here.position, swung, keep="twist"))])
    assert result.converged and result.iterations == 0


@pytest.mark.parametrize("keep", ["direction", "twist"])
@pytest.mark.parametrize("solver", SOLVERS)
def test_partial_orientation_targets_are_reached(sample, keep, solver):
    skeleton, posture = sample
    rng = np.random.default_rng(8)
    reached = 0
    for base, effector in SAMPLE_CHAINS[:2]:
        chain = Chain(skeleton, base, effector)
        for _ in range(4):
            moved = random_posture(skeleton, posture, chain, rng)
            goal = oriented_target(skeleton, moved, chain, keep)
            result = solve_ik(skeleton, posture, [(chain, goal)], solver=solver)
            if result.converged:
                assert result.orientation_errors[0] < TOLERANCE
            reached += result.converged
    assert reached >= 7


def test_a_partial_orientation_needs_a_bone_with_a_direction(sample):
    skeleton, posture = sample
    chain = Chain(skeleton, "root", "root")
    with pytest.raises(
        ValueError, match="keeps the direction of bone root, which has no direction"
    ):
        solve_ik(skeleton, posture, [(chain, Target([0, 0, 0], np.eye(3), keep="direction"))])


# --- in parts --------------------------------------------------------------------------------


@pytest.mark.parametrize("solver", SOLVERS)
def test_oriented_solves_in_parts_equal_one_call(sample, solver):
    skeleton, posture = sample
    arm = Chain(skeleton, "lowerback", "rfingers")
    leg = Chain(skeleton, "rfemur", "rfoot")
    goal = oriented_target(
        skeleton, random_posture(skeleton, posture, arm, np.random.default_rng(2)), arm
    )
    far = Target(goal.position + [0.0, 40.0, 0.0], goal.rotation)
    for pairs in ([(arm, goal)], [(arm, far), (leg, hold_orientation(skeleton, posture, leg))]):
        for on_failure in ("revert", "keep"):
            options = {"solver": solver, "on_failure": on_failure, "max_iterations": 150}
            direct = solve_ik(skeleton, posture, pairs, **options)
            for part in (1, 17):
                solve = IKSolve(skeleton, posture, pairs, IKOptions(**options))
                while not solve.advance(part):
                    assert np.isfinite(solve.best_posture().angles).all()
                result = solve.result()
                same(result, direct)
                np.testing.assert_array_equal(result.orientation_errors, direct.orientation_errors)
                np.testing.assert_array_equal(result.rotations, direct.rotations)


# --- Target, rotations ------------------------------------------------------------------------


def test_hold_orientation_is_already_reached(sample):
    skeleton, posture = sample
    chain = Chain(skeleton, "rfemur", "rfoot")
    posture = within_limits(skeleton, posture, chain)
    result = solve_ik(skeleton, posture, [(chain, hold_orientation(skeleton, posture, chain))])
    assert result.converged and result.iterations == 0
    assert result.orientation_errors[0] < 1e-6


def test_a_quaternion_and_its_matrix_make_the_same_target():
    rotation = euler_rotation([10.0, -20.0, 30.0])
    quaternion = matrix_to_quaternion(rotation)
    assert quaternion[0] >= 0 and np.isclose(np.linalg.norm(quaternion), 1.0)
    np.testing.assert_allclose(quaternion_to_matrix(quaternion), rotation, atol=1e-15)
    np.testing.assert_allclose(Target([0, 0, 0], 3.0 * quaternion).rotation, rotation, atol=1e-15)
    # Rz·Ry·Rx about the world axes, x first
    expected = (
        axis_rotation(2, np.radians(30))
        @ axis_rotation(1, np.radians(-20))
        @ axis_rotation(0, np.radians(10))
    )
    np.testing.assert_allclose(rotation, expected, atol=1e-15)
    for turned in (axis_rotation(0, 3.1), axis_rotation(1, np.pi), np.eye(3)):
        np.testing.assert_allclose(
            quaternion_to_matrix(matrix_to_quaternion(turned)), turned, atol=1e-12
        )


@pytest.mark.parametrize(
    "arguments, message",
    [
        (([0, 0], None), "position must be 3 finite numbers"),
        (([0, 0, np.nan], None), "position must be 3 finite numbers"),
        (([0, 0, 0], np.zeros(4)), "a quaternion .* must not be zero"),
        (([0, 0, 0], np.eye(3) * 2), "rotation must be a rotation matrix"),
        (([0, 0, 0], -np.eye(3)), "determinant"),
        (([0, 0, 0], [[1, 0], [0, 1]]), "rotation must be a 3x3 rotation matrix or a quaternion"),
        (([0, 0, 0], np.eye(3), 0.0), "weight must be finite and > 0"),
        (([0, 0, 0], np.eye(3), 1.0, -1.0), "rotation_weight must be finite and > 0"),
        (
            ([0, 0, 0], np.eye(3), 1.0, None, "swing"),
            "keep must be one of rotation, direction, twist",
        ),
    ],
)
def test_bad_targets_are_refused_with_the_reason(arguments, message):
    with pytest.raises(ValueError, match=message):
        Target(*arguments)


def test_a_nearly_orthonormal_matrix_is_made_exact():
    rotation = euler_rotation([5.0, 6.0, 7.0]) + 1e-8
    target = Target([0, 0, 0], rotation)
    np.testing.assert_allclose(target.rotation.T @ target.rotation, np.eye(3), atol=1e-15)


def test_the_angle_tolerance_decides_convergence(sample):
    skeleton, posture = sample
    chain = Chain(skeleton, "lowerback", "rfingers")
    posture = within_limits(skeleton, posture, chain)
    goal = hold_orientation(skeleton, posture, chain)
    slightly = Target(goal.position, axis_rotation(1, np.radians(0.3)) @ goal.rotation)
    assert solve_ik(skeleton, posture, [(chain, slightly)]).iterations == 0
    tight = solve_ik(skeleton, posture, [(chain, slightly)], angle_tolerance=0.01)
    assert tight.converged and 0 < tight.iterations and tight.orientation_errors[0] < 0.01
    with pytest.raises(ValueError, match="angle_tolerance must be finite and > 0"):
        IKOptions(angle_tolerance=0.0)
