"""Restarts of stalled descents, and the correctness targets they make reachable."""

from __future__ import annotations

import numpy as np
import pytest
from ik_helpers import (
    SOLVERS,
    assert_within_limits,
    correctness_targets,
    effector_end,
    random_posture,
)

from kinematics import solve_ik
from kinematics.ik.chain import Chain
from kinematics.ik.restarts import restart_angles, roberts_spacing

# --- restarts ---------------------------------------------------------------------------------


def test_restart_angles_lie_within_the_limits_and_halfway_to_the_centre():
    start = np.array([0.2, -1.0, 3.0, 0.0])
    lower = np.array([-1.0, -1.0, -np.inf, 0.0])
    upper = np.array([1.0, 0.0, np.inf, 0.0])
    theta = np.empty(4)
    restart_angles(start, lower, upper, roberts_spacing(4), 1, theta)
    np.testing.assert_allclose(theta, [0.1, -0.75, 3.0, 0.0])  # unlimited: start +- pi
    seen = []
    for attempt in range(2, 40):
        restart_angles(start, lower, upper, roberts_spacing(4), attempt, theta)
        assert np.all(theta >= np.maximum(lower, start - np.pi))
        assert np.all(theta <= np.minimum(upper, start + np.pi))
        seen.append(theta.copy())
    # The points spread: every limited range is visited on both sides of its centre.
    seen = np.array(seen)
    assert np.all(seen[:, :3].min(axis=0) < [0.1, -0.75, 3.0])
    assert np.all(seen[:, :3].max(axis=0) > [0.1, -0.75, 3.0])


def test_roberts_spacing_solves_its_equation():
    for count in (1, 2, 5, 19):
        spacing = roberts_spacing(count)
        phi = 1.0 / spacing[0]
        assert phi ** (count + 1) == pytest.approx(phi + 1.0)
        np.testing.assert_allclose(spacing, phi ** -np.arange(1.0, count + 1))
    assert roberts_spacing(1)[0] == pytest.approx(2.0 / (1.0 + 5.0**0.5))  # the golden ratio
    assert roberts_spacing(0).shape == (0,)


@pytest.mark.parametrize("solver", SOLVERS)
def test_unreachable_target_uses_every_restart_within_the_budget(synthetic, solver):
    skeleton, posture = synthetic
    chain = Chain(skeleton, "spine", "hand")
    for restarts in (0, 1, 4):
        result = solve_ik(
            skeleton,
            posture,
            [(chain, [30.0, 10.0, -5.0])],
            solver=solver,
            max_iterations=200,
            restarts=restarts,
        )
        assert not result.converged and result.restarts == restarts
        assert result.iterations == 200 and result.errors.shape == (201,)
        np.testing.assert_array_equal(result.posture.angles, posture.angles)  # reverted


def test_restarts_do_not_touch_a_converging_descent(synthetic):
    skeleton, posture = synthetic
    chain = Chain(skeleton, "spine", "hand")
    target = effector_end(
        skeleton, random_posture(skeleton, posture, chain, np.random.default_rng(7)), chain
    )
    plain = solve_ik(skeleton, posture, [(chain, target)], restarts=0)
    restarting = solve_ik(skeleton, posture, [(chain, target)])
    assert plain.converged and restarting.converged and restarting.restarts == 0
    np.testing.assert_array_equal(plain.errors, restarting.errors)
    np.testing.assert_array_equal(plain.posture.angles, restarting.posture.angles)


# --- the correctness targets ------------------------------------------------------------------
#
# The exact counts asserted below (target 83 alone without restarts; 4 of 100 stuck with the
# plain clamp and one descent, 0 with restarts) are what the deterministic solver gives on the
# 100 targets of ik_helpers.correctness_targets (random_seed 2024, 25 per chain of
# SAMPLE_CHAINS, each chain dof turned up to 30 degrees within its limits). They were found by
# running these very loops and printing the failures; to re-derive them after a deliberate
# change to the solver, run `pytest tests/test_restarts.py -s` (the plain-clamp test prints
# its counts) and, for the one-descent case, print `failed` in the test, then update the
# numbers here and the figures of benchmarks/bench_ik_targets.py in the README.


@pytest.mark.parametrize("solver", ["dls", "pinv"])
def test_correctness_targets_reached_with_clamp_and_resolve(sample, solver):
    skeleton, posture = sample
    failed = []
    for chain, target in correctness_targets(skeleton, posture):
        result = solve_ik(skeleton, posture, [(chain, target)], solver=solver)
        if result.converged:
            assert_within_limits(skeleton, result.posture, chain)
            assert np.linalg.norm(effector_end(skeleton, result.posture, chain) - target) < 1e-3
        else:
            failed.append((str(chain), round(result.error, 3)))
    assert failed == []


def test_without_restarts_pinv_settles_in_a_constrained_local_minimum(sample):
    """The course method's single descent: target 83 (lhumerus:lwrist) drives lhumerus ry and rz
    onto their +90 degree limits, where the gradient points out of the range."""
    skeleton, posture = sample
    failed = []
    for number, (chain, target) in enumerate(correctness_targets(skeleton, posture)):
        result = solve_ik(skeleton, posture, [(chain, target)], restarts=0, on_failure="keep")
        if not result.converged:
            failed.append(number)
            lhumerus = skeleton.bone_index("lhumerus")
            np.testing.assert_allclose(result.posture.angles[lhumerus, 1:], [90.0, 90.0])
    assert failed == [83]
    with_restarts = solve_ik(skeleton, posture, [list(correctness_targets(skeleton, posture))[83]])
    assert with_restarts.converged and with_restarts.restarts >= 1


def test_plain_clamp_sticks_on_some_correctness_targets(sample):
    skeleton, posture = sample
    stuck = {
        (solver, restarts): sum(
            not solve_ik(
                skeleton,
                posture,
                [(chain, target)],
                solver=solver,
                limits="clamp",
                restarts=restarts,
            ).converged
            for chain, target in correctness_targets(skeleton, posture)
        )
        for solver in ("pinv", "dls")
        for restarts in (0, 4)
    }
    print(f"plain clamp: targets stuck out of 100, by (solver, restarts): {stuck}")
    # The course method (plain clamp, one descent) sticks on some; restarts free them.
    assert stuck[("pinv", 0)] == 4 and stuck[("dls", 0)] == 4
    assert stuck[("pinv", 4)] == 0 and stuck[("dls", 4)] == 0
