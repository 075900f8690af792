"""The IK solvers: convergence, joint limits, failure policy, degenerate cases, several targets."""

from __future__ import annotations

import re

import numpy as np
import pytest
from conftest import SYNTHETIC_ASF
from hypothesis import given, settings
from hypothesis import strategies as st
from ik_helpers import (
    SAMPLE_CHAINS,
    SOLVERS,
    assert_within_limits,
    assert_within_limits_exactly,
    effector_end,
    random_posture,
    straight_posture,
)

from kinematics import Posture, forward_kinematics, read_asf, solve_ik
from kinematics.ik.chain import Chain

# --- solvers --------------------------------------------------------------------------------


@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize("limits", [True, "clamp", False])
def test_solvers_converge_on_reachable_targets(synthetic, solver, limits):
    skeleton, posture = synthetic
    chain = Chain(skeleton, "spine", "hand")
    rng = np.random.default_rng(3)
    for _ in range(5):
        target = effector_end(skeleton, random_posture(skeleton, posture, chain, rng, 20.0), chain)
        result = solve_ik(skeleton, posture, [(chain, target)], solver=solver, limits=limits)
        assert result.converged, (solver, limits, result.error)
        assert result.error < 1e-3
        assert np.linalg.norm(effector_end(skeleton, result.posture, chain) - target) < 1e-3
        np.testing.assert_allclose(
            result.effectors[0], effector_end(skeleton, result.posture, chain)
        )
        assert result.errors.shape == (result.iterations + 1,)
        assert result.errors[-1] == result.error


@pytest.mark.parametrize("solver", SOLVERS)
def test_solvers_converge_on_sample_chain(sample, solver):
    skeleton, posture = sample
    chain = Chain(skeleton, "lowerback", "rfingers")
    target = effector_end(skeleton, posture, chain) + np.array([1.0, -1.0, 1.0])
    result = solve_ik(skeleton, posture, [(chain, target)], solver=solver)
    assert result.converged and result.error < 1e-3


def test_already_on_target_takes_no_iteration(synthetic):
    skeleton, posture = synthetic
    chain = Chain(skeleton, "spine", "hand")
    result = solve_ik(skeleton, posture, [(chain, effector_end(skeleton, posture, chain))])
    assert result.converged and result.iterations == 0 and result.error == 0.0
    np.testing.assert_array_equal(result.posture.angles, posture.angles)


def test_input_posture_is_not_modified(synthetic):
    skeleton, posture = synthetic
    before = posture.copy()
    chain = Chain(skeleton, "spine", "hand")
    for on_failure in ("revert", "keep"):
        for target in ([2.0, 2.0, 0.5], [50.0, 0.0, 0.0]):
            result = solve_ik(skeleton, posture, [(chain, target)], on_failure=on_failure)
            assert result.posture is not posture
            np.testing.assert_array_equal(posture.angles, before.angles)
            np.testing.assert_array_equal(posture.translation, before.translation)


def test_radians_posture_gives_the_same_solution(synthetic):
    skeleton, posture = synthetic
    chain = Chain(skeleton, "spine", "hand")
    in_radians = Posture(
        np.radians(posture.angles), posture.translation.copy(), posture.stretch.copy(), False
    )
    target = [1.5, 2.5, 0.5]
    degrees = solve_ik(skeleton, posture, [(chain, target)])
    radians = solve_ik(skeleton, in_radians, [(chain, target)])
    assert degrees.iterations == radians.iterations
    np.testing.assert_allclose(
        np.radians(degrees.posture.angles), radians.posture.angles, atol=1e-12
    )


def test_only_chain_dofs_move(synthetic):
    skeleton, posture = synthetic
    chain = Chain(skeleton, "arm", "hand")
    result = solve_ik(skeleton, posture, [(chain, [1.0, 2.5, 1.0])], on_failure="keep")
    moved = np.argwhere(result.posture.angles != posture.angles)
    allowed = set(zip(chain.dof_bone.tolist(), chain.dof_axis.tolist(), strict=True))
    assert moved.size and all((b, a) in allowed for b, a in moved.tolist())


def test_sdls_bounds_each_step_by_gamma_max(synthetic):
    skeleton, posture = synthetic
    chain = Chain(skeleton, "spine", "hand")
    far = [0.0, -30.0, 0.0]
    result = solve_ik(
        skeleton,
        posture,
        [(chain, far)],
        solver="sdls",
        step=1.0,
        max_iterations=1,
        limits=False,
        on_failure="keep",
    )
    change = np.radians(result.posture.angles - posture.angles)
    assert 0.0 < np.abs(change).max() <= np.pi / 4 + 1e-12


# --- joint limits ---------------------------------------------------------------------------


@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize("limits", [True, "clamp"])
def test_limits_never_violated(synthetic, solver, limits):
    skeleton, posture = synthetic
    chain = Chain(skeleton, "spine", "hand")
    rng = np.random.default_rng(5)
    for _ in range(8):
        target = rng.uniform(-5, 5, 3)
        result = solve_ik(
            skeleton, posture, [(chain, target)], solver=solver, limits=limits, on_failure="keep"
        )
        assert_within_limits(skeleton, result.posture, chain)


def test_start_outside_limits_is_clamped(synthetic):
    skeleton, posture = synthetic
    chain = Chain(skeleton, "arm", "forearm")
    outside = posture.copy()
    outside.angles[skeleton.bone_index("forearm"), 2] = 170.0  # limit 150
    result = solve_ik(skeleton, outside, [(chain, [0.5, 2.5, 0.5])], on_failure="keep")
    assert_within_limits(skeleton, result.posture, chain)


def test_limits_off_may_leave_the_range(synthetic):
    skeleton, posture = synthetic
    chain = Chain(skeleton, "forearm", "forearm")
    # Only the forearm turns; a target behind it needs rz far beyond its 150 degree limit.
    start = forward_kinematics(skeleton, posture).start[skeleton.bone_index("forearm")]
    end = effector_end(skeleton, posture, chain)
    behind = start - (end - start)
    free = solve_ik(
        skeleton, posture, [(chain, behind)], limits=False, solver="ccd", on_failure="keep"
    )
    bounded = solve_ik(skeleton, posture, [(chain, behind)], solver="ccd", on_failure="keep")
    assert_within_limits(skeleton, bounded.posture, chain)
    assert free.error < bounded.error


# --- failure policy --------------------------------------------------------------------------


@pytest.mark.parametrize("solver", SOLVERS)
def test_revert_returns_the_input_posture(synthetic, solver):
    skeleton, posture = synthetic
    chain = Chain(skeleton, "spine", "hand")
    far = [30.0, 10.0, -5.0]
    result = solve_ik(skeleton, posture, [(chain, far)], solver=solver, max_iterations=200)
    assert not result.converged and result.iterations == 200
    np.testing.assert_array_equal(result.posture.angles, posture.angles)
    np.testing.assert_allclose(result.effectors[0], effector_end(skeleton, posture, chain))
    assert result.errors.min() <= result.error < result.errors[0]


@pytest.mark.parametrize("solver", SOLVERS)
def test_keep_returns_the_closest_pose_deterministically(synthetic, solver):
    skeleton, posture = synthetic
    chain = Chain(skeleton, "spine", "hand")
    far = [30.0, 10.0, -5.0]
    first = solve_ik(
        skeleton, posture, [(chain, far)], solver=solver, on_failure="keep", max_iterations=300
    )
    second = solve_ik(
        skeleton, posture, [(chain, far)], solver=solver, on_failure="keep", max_iterations=300
    )
    assert not first.converged
    np.testing.assert_array_equal(first.posture.angles, second.posture.angles)
    reached = np.linalg.norm(effector_end(skeleton, first.posture, chain) - far)
    assert reached == pytest.approx(first.error) and first.error <= first.errors.min() + 1e-6
    # Fed back (as the viewer does every frame), the error never grows and the posture settles.
    previous = first
    for _ in range(4):
        again = solve_ik(
            skeleton,
            previous.posture,
            [(chain, far)],
            solver=solver,
            on_failure="keep",
            max_iterations=300,
        )
        assert again.error <= previous.error + 1e-12
        if np.allclose(again.posture.angles, previous.posture.angles, atol=1e-3):
            break
        previous = again
    else:
        pytest.fail(f"{solver}: the kept posture still moves after four calls")


# --- degenerate cases ------------------------------------------------------------------------


@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize("limits", [True, "clamp", False])
def test_singular_cases_never_give_nan(synthetic, solver, limits):
    skeleton, _ = synthetic
    posture = straight_posture(skeleton)
    pose = forward_kinematics(skeleton, posture)
    arm = Chain(skeleton, "arm", "forearm")
    start, end = pose.start[skeleton.bone_index("arm")], pose.end[arm.effector_index]
    line = (end - start) / np.linalg.norm(end - start)
    cases = [
        (arm, end + 3.0 * line),  # fully stretched, target beyond reach on the line
        (arm, start + 0.5 * line),  # target on the chain's line, inside
        (arm, start),  # target at the base
        (Chain(skeleton, "joint", "joint"), end + 1.0),  # zero-length bone
        (Chain(skeleton, "stub", "stub"), [0.0, 5.0, 0.0]),  # no dof at all
    ]
    for chain, target in cases:
        for on_failure in ("revert", "keep"):
            result = solve_ik(
                skeleton,
                posture,
                [(chain, target)],
                solver=solver,
                limits=limits,
                on_failure=on_failure,
                max_iterations=100,
            )
            assert np.isfinite(result.posture.angles).all()
            assert np.isfinite(result.errors).all() and np.isfinite(result.effectors).all()


@pytest.mark.parametrize("scale", [1e-100, 1e90])
def test_skeletons_of_extreme_units_solve_without_error(tmp_path, scale):
    """Bone lengths of 1e-100 or 1e90: the Gram matrix of two stacked targets (six rows,
    the QL decomposition) is near 1e-200 or 1e180, where an unscaled Householder
    reduction divided by zero or overflowed. Every solver returns finite angles; the
    pseudo-inverse methods converge to an epsilon of the same scale."""
    text = re.sub(
        r"(\n    length )([0-9.]+)", lambda m: f"{m[1]}{float(m[2]) * scale!r}", SYNTHETIC_ASF
    )
    path = tmp_path / "scaled.asf"
    path.write_text(text)
    skeleton = read_asf(path)
    posture = Posture.rest(skeleton)
    posture.angles[skeleton.dof_mask] = 10.0
    arm, leg = Chain(skeleton, "spine", "hand"), Chain(skeleton, "leg", "shin")
    moved = random_posture(skeleton, posture, arm, np.random.default_rng(5), 20.0)
    moved = random_posture(skeleton, moved, leg, np.random.default_rng(6), 20.0)
    targets = [(arm, effector_end(skeleton, moved, arm)), (leg, effector_end(skeleton, moved, leg))]
    for solver in SOLVERS:
        result = solve_ik(skeleton, posture, targets, solver=solver, epsilon=1e-3 * scale)
        assert np.isfinite(result.posture.angles).all() and np.isfinite(result.errors).all()
        if solver in ("pinv", "sdls"):
            assert result.converged, (solver, result.error)


def test_no_dof_chain_on_target_converges(synthetic):
    skeleton, posture = synthetic
    chain = Chain(skeleton, "stub", "stub")
    result = solve_ik(skeleton, posture, [(chain, effector_end(skeleton, posture, chain))])
    assert result.converged and result.iterations == 0


@settings(max_examples=40, deadline=None)
@given(
    angles=st.lists(st.floats(-180, 180), min_size=15, max_size=15),
    target=st.tuples(*[st.floats(-20, 20)] * 3),
    solver=st.sampled_from(SOLVERS),
    limits=st.sampled_from([True, "clamp", False]),
)
def test_property_finite_and_within_limits(synthetic, angles, target, solver, limits):
    skeleton, posture = synthetic
    start = posture.copy()
    start.angles[skeleton.dof_mask] = angles
    chain = Chain(skeleton, "root", "hand")
    result = solve_ik(
        skeleton,
        start,
        [(chain, target)],
        solver=solver,
        limits=limits,
        on_failure="keep",
        max_iterations=50,
    )
    assert np.isfinite(result.posture.angles).all() and np.isfinite(result.error)
    assert result.error <= result.errors[0]
    if limits:
        assert_within_limits(skeleton, result.posture, chain)


# --- several targets -------------------------------------------------------------------------


@pytest.mark.parametrize("solver", SOLVERS)
def test_hand_moves_while_both_feet_stay_pinned(sample, solver):
    skeleton, posture = sample
    hand = Chain(skeleton, "lowerback", "rfingers")
    feet = [Chain(skeleton, "rfemur", "rfoot"), Chain(skeleton, "lfemur", "lfoot")]
    pinned = [effector_end(skeleton, posture, foot) for foot in feet]
    target = effector_end(skeleton, posture, hand) + np.array([1.0, -1.5, 1.0])
    pairs = [(hand, target)] + list(zip(feet, pinned, strict=True))
    result = solve_ik(skeleton, posture, pairs, solver=solver)
    assert result.converged
    assert np.linalg.norm(effector_end(skeleton, result.posture, hand) - target) < 1e-3
    for foot, point in zip(feet, pinned, strict=True):
        assert np.linalg.norm(effector_end(skeleton, result.posture, foot) - point) < 1e-3


@pytest.mark.parametrize(
    "solver, epsilon", [("pinv", 1e-3), ("dls", 1e-3), ("transpose", 1e-3), ("ccd", 2e-2)]
)
def test_chains_sharing_bones(synthetic, solver, epsilon):
    skeleton, posture = synthetic
    # root:hand and leg:shin share the root; spine:forearm shares spine..forearm with root:hand.
    hand, leg, elbow = (
        Chain(skeleton, "root", "hand"),
        Chain(skeleton, "leg", "shin"),
        Chain(skeleton, "spine", "forearm"),
    )
    rng = np.random.default_rng(9)
    goal = posture.copy()
    for chain in (hand, leg):
        goal = random_posture(skeleton, goal, chain, rng, 15.0)
    pairs = [(chain, effector_end(skeleton, goal, chain)) for chain in (hand, leg, elbow)]
    # Coupled targets are slow for the first-order methods (CCD most of all): allow more iterations.
    result = solve_ik(
        skeleton, posture, pairs, solver=solver, epsilon=epsilon, max_iterations=10000, damping=0.3
    )
    assert result.converged, result.error
    assert result.effectors.shape == (3, 3)
    for chain, target in pairs:
        assert np.linalg.norm(effector_end(skeleton, result.posture, chain) - target) < epsilon


def test_shared_bones_move_other_effectors_exactly(sample):
    skeleton, posture = sample
    # thorax:lhand hangs below lowerback:rfingers's bones; the stacked Jacobian sees that.
    right, left = Chain(skeleton, "lowerback", "rfingers"), Chain(skeleton, "thorax", "lhand")
    left_point = effector_end(skeleton, posture, left)
    target = effector_end(skeleton, posture, right) + np.array([-1.0, 1.0, 1.5])
    result = solve_ik(skeleton, posture, [(right, target), (left, left_point)], solver="dls")
    assert result.converged
    assert np.linalg.norm(effector_end(skeleton, result.posture, left) - left_point) < 1e-3


# --- the limit promise ------------------------------------------------------------------------


@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize("limits", [True, "clamp"])
def test_limits_kept_exactly_in_the_postures_unit(sample, solver, limits):
    # Far targets push dofs onto their limits; radians converted back to degrees could land
    # a rounding step outside (90.00000000000001 against 90); the result must not, exactly.
    skeleton, posture = sample
    rng = np.random.default_rng(13)
    for base, effector in SAMPLE_CHAINS:
        chain = Chain(skeleton, base, effector)
        reach = effector_end(skeleton, posture, chain)
        for _ in range(6):
            target = reach + rng.normal(0.0, 15.0, 3)
            for start in (posture, random_posture(skeleton, posture, chain, rng)):
                result = solve_ik(
                    skeleton,
                    start,
                    [(chain, target)],
                    solver=solver,
                    limits=limits,
                    on_failure="keep",
                    max_iterations=60,
                    restarts=1,
                )
                assert_within_limits_exactly(skeleton, result.posture, chain)


def test_revert_returns_the_start_posture_exactly_as_given(sample):
    # ik_pose.amc has dofs outside their limits; a reverted solve gives them back untouched.
    skeleton, posture = sample
    chain = Chain(skeleton, "root", "rfingers")
    limits = np.degrees(skeleton.limits[chain.dof_bone, chain.dof_axis])
    angles = posture.angles[chain.dof_bone, chain.dof_axis]
    assert ((angles < limits[:, 0]) | (angles > limits[:, 1])).sum() > 0
    far = effector_end(skeleton, posture, chain) + [500.0, 0.0, 0.0]
    result = solve_ik(skeleton, posture, [(chain, far)], max_iterations=30)
    assert not result.converged
    np.testing.assert_array_equal(result.posture.angles, posture.angles)
    np.testing.assert_array_equal(result.posture.translation, posture.translation)
    np.testing.assert_array_equal(result.posture.stretch, posture.stretch)
    kept = solve_ik(skeleton, posture, [(chain, far)], max_iterations=30, on_failure="keep")
    assert_within_limits_exactly(skeleton, kept.posture, chain)


@pytest.mark.parametrize("solver", SOLVERS)
def test_no_dof_chain_off_target_returns_at_once(synthetic, solver):
    skeleton, posture = synthetic
    chain = Chain(skeleton, "stub", "stub")
    for on_failure in ("revert", "keep"):
        result = solve_ik(
            skeleton, posture, [(chain, [0.0, 5.0, 0.0])], solver=solver, on_failure=on_failure
        )
        assert not result.converged and result.iterations == 0 and result.restarts == 0
        assert len(result.errors) == 1 and result.error == result.errors[0] > 0.0
        np.testing.assert_array_equal(result.posture.angles, posture.angles)
