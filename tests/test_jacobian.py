"""The exact IK Jacobian against finite differences."""

from __future__ import annotations

import numpy as np
import pytest
from ik_helpers import (
    SAMPLE_CHAINS,
    SYNTHETIC_CHAINS,
    finite_difference_jacobian,
)

from kinematics import Posture
from kinematics.chain import Chain
from kinematics.jacobian import chain_jacobian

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
