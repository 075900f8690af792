"""The exact IK Jacobian against finite differences."""

from __future__ import annotations

import numpy as np
import pytest
from ik_helpers import (
    SAMPLE_CHAINS,
    SYNTHETIC_CHAINS,
    finite_difference_jacobian,
)

from kinematics import Posture, forward_kinematics
from kinematics.ik.chain import Chain
from kinematics.ik.jacobian import chain_jacobian

# --- Jacobian -----------------------------------------------------------------------------


def check_against_finite_differences(skeleton, posture, chain, seed, spread, atol):
    """Five random postures, dofs turned up to ``spread`` degrees: exact = finite differences."""
    rng = np.random.default_rng(seed)
    for _ in range(5):
        moved = posture.copy()
        moved.angles = moved.angles + rng.uniform(-spread, spread, moved.angles.shape) * (
            skeleton.dof_mask
        )
        exact = chain_jacobian(skeleton, moved, chain)
        assert exact.shape == (3, chain.num_dofs)
        np.testing.assert_allclose(
            exact, finite_difference_jacobian(skeleton, moved, chain), atol=atol
        )


@pytest.mark.parametrize("base, effector", SYNTHETIC_CHAINS)
def test_jacobian_matches_finite_differences_synthetic(synthetic, base, effector):
    skeleton, posture = synthetic
    check_against_finite_differences(
        skeleton, posture, Chain(skeleton, base, effector), 7, 90, 1e-7
    )


@pytest.mark.parametrize("base, effector", SAMPLE_CHAINS + [("root", "lfoot")])
def test_jacobian_matches_finite_differences_sample(sample, base, effector):
    skeleton, posture = sample
    check_against_finite_differences(
        skeleton, posture, Chain(skeleton, base, effector), 11, 60, 1e-6
    )


def test_jacobian_radians_posture_matches_degrees(synthetic):
    skeleton, posture = synthetic
    chain = Chain(skeleton, "spine", "hand")
    in_radians = Posture(
        np.radians(posture.angles), posture.translation, posture.stretch, degrees=False
    )
    np.testing.assert_allclose(
        chain_jacobian(skeleton, in_radians, chain), chain_jacobian(skeleton, posture, chain)
    )


def test_jacobian_columns_of_no_dof_and_zero_length_bones(synthetic):
    skeleton, posture = synthetic
    assert chain_jacobian(skeleton, posture, Chain(skeleton, "stub", "stub")).shape == (3, 0)
    # The zero-length bone's dof turns what lies below it, so its column is not zero.
    column = chain_jacobian(skeleton, posture, Chain(skeleton, "joint", "forearm"))[:, 0]
    assert np.linalg.norm(column) > 0.1


# --- orientation rows ------------------------------------------------------------------------


def orientation_rows_by_finite_differences(skeleton, posture, chain, keep, h=1e-6):
    """Minus the derivative of the orientation error towards a target at ``posture``'s own
    rotation: the rows an exact Jacobian must have (the error shrinks along them)."""
    from kinematics.ik.codes import KEEP_CODES
    from kinematics.ik.target import orientation_error

    bone = chain.effector_index
    goal = forward_kinematics(skeleton, posture).rotation[bone]
    scratch, out = np.empty((3, 3)), np.empty(3)

    def error(moved):
        current = forward_kinematics(skeleton, moved).rotation[bone]
        orientation_error(KEEP_CODES[keep], goal, current, skeleton.direction[bone], scratch, out)
        return out.copy()

    columns = []
    for dof_bone, axis in zip(chain.dof_bone, chain.dof_axis, strict=True):
        plus, minus = posture.copy(), posture.copy()
        plus.angles[dof_bone, axis] += np.degrees(h)
        minus.angles[dof_bone, axis] -= np.degrees(h)
        columns.append(-(error(plus) - error(minus)) / (2 * h))
    return np.array(columns).T.reshape(3, -1)


@pytest.mark.parametrize("keep", ["rotation", "direction", "twist"])
@pytest.mark.parametrize("base, effector", SAMPLE_CHAINS)
def test_orientation_rows_match_finite_differences(sample, base, effector, keep):
    skeleton, posture = sample
    chain = Chain(skeleton, base, effector)
    rng = np.random.default_rng(5)
    for _ in range(3):
        moved = posture.copy()
        moved.angles = moved.angles + rng.uniform(-60, 60, moved.angles.shape) * skeleton.dof_mask
        exact = chain_jacobian(skeleton, moved, chain, keep=keep)
        assert exact.shape == (6, chain.num_dofs)
        np.testing.assert_array_equal(exact[:3], chain_jacobian(skeleton, moved, chain))
        np.testing.assert_allclose(
            exact[3:],
            orientation_rows_by_finite_differences(skeleton, moved, chain, keep),
            atol=1e-7,
        )


def test_orientation_rows_are_the_dof_axes_on_the_synthetic_arm(synthetic):
    skeleton, posture = synthetic
    chain = Chain(skeleton, "spine", "hand")
    rows = chain_jacobian(skeleton, posture, chain, keep="rotation")[3:]
    # every column is a unit world axis: a dof turns the hand about it, one radian per radian
    np.testing.assert_allclose(np.linalg.norm(rows, axis=0), 1.0)
    np.testing.assert_allclose(
        rows,
        orientation_rows_by_finite_differences(skeleton, posture, chain, "rotation"),
        atol=1e-7,
    )
