"""The Jacobian step rules against plain numpy references, and CCD's turn fraction.

The rules decompose the smaller Gram matrix of the free columns (by columns when fewer
dofs are free than there are rows), by Jacobi up to three rows and by the QL method
beyond, or solve by Cholesky: every path must give the textbook update to rounding.
"""

from __future__ import annotations

import numpy as np
import pytest

from kinematics import Target, forward_kinematics, solve_ik
from kinematics.ik.chain import Chain
from kinematics.ik.compiled import rules
from kinematics.ik.compiled.linalg import (
    CHOLESKY_CONDITION,
    cholesky_factor,
    decompose,
    gram_matrix,
    tridiagonal_eigen,
    workspace,
)
from kinematics.ik.compiled.rules import (
    DLS,
    HELD_CONDITION,
    HELD_LIMIT,
    PINV,
    PINV_RCOND,
    SDLS,
    SDLS_MAX_ANGLE,
    TRANSPOSE,
    held_update,
    jacobian_update,
)

DAMPING = 0.25


def update(rule, jacobian, free, displacement, damping=0.0) -> np.ndarray:
    out = np.full(jacobian.shape[1], np.nan)
    work = workspace(*jacobian.shape)
    jacobian_update(rule, jacobian, free, displacement, damping, *work, out)
    return out


def reference_pinv(jacobian, free, displacement) -> np.ndarray:
    out = np.zeros(jacobian.shape[1])
    if free.any():
        part = jacobian[:, free]
        u, s, vt = np.linalg.svd(part, full_matrices=False)
        kept = s > PINV_RCOND * s.max() if s.size else s > 0
        out[free] = vt[kept].T @ ((u[:, kept].T @ displacement) / s[kept])
    return out


def reference_dls(jacobian, free, displacement) -> np.ndarray:
    part = jacobian[:, free]
    out = np.zeros(jacobian.shape[1])
    gram = part @ part.T + DAMPING**2 * np.eye(len(displacement))
    out[free] = part.T @ np.linalg.solve(gram, displacement)
    return out


def clamp_max_abs(vector, bound) -> np.ndarray:
    biggest = np.abs(vector).max(initial=0.0)
    return vector * (bound / biggest) if biggest > bound else vector


def reference_sdls(jacobian, free, displacement) -> np.ndarray:
    """Buss and Kim 2005, from numpy's SVD, targets of three rows each."""
    part = jacobian[:, free]
    out = np.zeros(jacobian.shape[1])
    if not free.any():
        return out
    u, s, vt = np.linalg.svd(part, full_matrices=False)
    norms = np.linalg.norm(part.reshape(-1, 3, part.shape[1]), axis=1).sum(axis=0)
    total = np.zeros(part.shape[1])
    for i in np.flatnonzero(s > PINV_RCOND * s.max()):
        spread = np.linalg.norm(u[:, i].reshape(-1, 3), axis=1).sum()
        motion = (np.abs(vt[i]) * norms).sum() / s[i]
        bound = SDLS_MAX_ANGLE * min(1.0, spread / motion)
        total += clamp_max_abs((u[:, i] @ displacement) * vt[i] / s[i], bound)
    out[free] = clamp_max_abs(total, SDLS_MAX_ANGLE)
    return out


def cases(seed=7, count=60):
    """Random Jacobians of 1 to 3 targets (3 to 9 rows), 1 to 20 dofs, some rank
    deficient, with all, most, or few dofs free (fewer than rows included)."""
    rng = np.random.default_rng(seed)
    for _ in range(count):
        rows = 3 * int(rng.integers(1, 4))
        dofs = int(rng.integers(1, 21))
        jacobian = rng.normal(size=(rows, dofs)) * rng.choice([0.5, 10.0, 40.0])
        if rng.random() < 0.3 and dofs > 1:
            jacobian[:, 0] = 2.0 * jacobian[:, 1]
        free = rng.random(dofs) < rng.choice([0.2, 0.6, 1.0])
        yield jacobian, free, rng.normal(size=rows)


@pytest.mark.parametrize(
    "rule, reference", [(PINV, reference_pinv), (SDLS, reference_sdls), (DLS, reference_dls)]
)
def test_rules_match_their_numpy_references(rule, reference):
    for jacobian, free, displacement in cases():
        damping = DAMPING if rule == DLS else 0.0
        expected = reference(jacobian, free, displacement)
        got = update(rule, jacobian, free, displacement, damping)
        assert np.all(got[~free] == 0.0)
        scale = max(np.abs(expected).max(initial=0.0), 1e-12)
        np.testing.assert_allclose(got, expected, rtol=0, atol=1e-8 * scale)


def held_solve(rule, jacobian, free, held, displacement, damping=0.0):
    """:func:`held_update` from the factor of the dofs not held: (solved, out)."""
    work = workspace(*jacobian.shape)
    gram_matrix(jacobian, ~held, work.matrices, work.columns)
    trace, inverse_norm = cholesky_factor(
        work.matrices, work.vectors, jacobian.shape[0], damping if rule == DLS else 0.0
    )
    out = np.full(jacobian.shape[1], np.nan)
    solved = held_update(jacobian, free, held, displacement, trace, inverse_norm, *work, out)
    return solved, out


def held_cases(seed=9, count=80):
    """Random Jacobians of 2 or 3 targets with 1 to HELD_LIMIT dofs held and every dof
    not held free, some held dofs free too."""
    rng = np.random.default_rng(seed)
    for _ in range(count):
        rows = 3 * int(rng.integers(2, 4))
        dofs = int(rng.integers(rows + HELD_LIMIT, 24))
        jacobian = rng.normal(size=(rows, dofs)) * rng.choice([0.5, 10.0, 40.0])
        held = np.zeros(dofs, dtype=bool)
        held[rng.choice(dofs, int(rng.integers(1, HELD_LIMIT + 1)), replace=False)] = True
        free = ~held | (rng.random(dofs) < 0.5)
        yield jacobian, free, held, rng.normal(size=rows)


@pytest.mark.parametrize("rule", [PINV, DLS])
def test_held_update_is_the_least_squares_update(rule):
    """Solved from the factor of the dofs not held, by a low-rank update for the held ones
    that are free: the direct update to rounding, and the very same with none free."""
    damping = DAMPING if rule == DLS else 0.0
    updated = 0
    for jacobian, free, held, displacement in held_cases():
        solved, got = held_solve(rule, jacobian, free, held, displacement, damping)
        assert solved
        expected = update(rule, jacobian, free, displacement, damping)
        if not (free & held).any():
            np.testing.assert_array_equal(got, expected)
            continue
        updated += 1
        assert np.all(got[~free] == 0.0)
        np.testing.assert_allclose(got, expected, rtol=0, atol=1e-11 * np.abs(expected).max())
    assert updated > 20


def test_held_update_leaves_ill_conditioned_matrices_to_the_direct_update():
    rng = np.random.default_rng(3)
    jacobian = rng.normal(size=(6, 12))
    held = np.zeros(12, dtype=bool)
    held[[2, 7]] = True
    # the dofs not held move the sixth row a thousandth of the others
    jacobian[5, ~held] *= 1e-3
    free = np.ones(12, dtype=bool)
    solved, out = held_solve(PINV, jacobian, free, held, rng.normal(size=6))
    assert not solved and np.isnan(out).all()
    # with no held dof free the bound is the direct update's own
    work = workspace(6, 12)
    gram_matrix(jacobian, ~held, work.matrices, work.columns)
    trace, inverse_norm = cholesky_factor(work.matrices, work.vectors, 6, 0.0)
    assert HELD_CONDITION < trace * inverse_norm <= CHOLESKY_CONDITION
    solved, out = held_solve(PINV, jacobian, ~held, held, rng.normal(size=6))
    assert solved and np.all(out[held] == 0.0)


def clamp_and_resolve(rule, jacobian, displacement, theta, lower, upper, held):
    """The clamping loop's (delta, dofs taken out) from a prediction ``held`` (not changed)."""
    rows, dofs = jacobian.shape
    delta, taken = np.zeros(dofs), held.copy()
    rules.clamp_and_resolve(
        rule,
        jacobian,
        displacement,
        DAMPING if rule == DLS else 0.0,
        theta,
        lower,
        upper,
        np.ones(dofs, dtype=bool),
        np.zeros(rows),
        np.zeros(dofs),
        delta,
        workspace(rows, dofs),
        taken,
    )
    return delta, taken


@pytest.mark.parametrize("rule", [PINV, DLS])
def test_clamp_and_resolve_from_held_dofs_takes_the_same_dofs_out(rule):
    """Whatever the prediction of the dofs it will take out, right or wrong, the clamping
    loop takes the same dofs out and gives the same angle changes, to rounding."""
    rng = np.random.default_rng(11)
    predicted = 0
    for _ in range(80):
        rows = 3 * int(rng.integers(2, 4))
        dofs = int(rng.integers(rows + 2, 22))
        jacobian = rng.normal(size=(rows, dofs))
        theta = rng.uniform(-1.0, 1.0, dofs)
        lower, upper = theta - rng.uniform(0.0, 0.3, dofs), theta + rng.uniform(0.0, 0.3, dofs)
        on_limit = rng.random(dofs) < 0.2
        lower[on_limit] = theta[on_limit]
        displacement = 0.05 * rng.normal(size=rows)
        delta, taken = clamp_and_resolve(
            rule, jacobian, displacement, theta, lower, upper, np.zeros(dofs, dtype=bool)
        )
        guesses = [taken, rng.random(dofs) < 0.15]
        for guess in guesses:
            again, taken_again = clamp_and_resolve(
                rule, jacobian, displacement, theta, lower, upper, guess
            )
            np.testing.assert_array_equal(taken_again, taken)
            np.testing.assert_allclose(again, delta, rtol=0, atol=1e-10)
            assert np.all(theta + again >= lower) and np.all(theta + again <= upper)
        predicted += 0 < taken.sum() <= HELD_LIMIT
    assert predicted > 20


def test_transpose_rule_is_the_best_multiple_of_the_transpose():
    for jacobian, free, displacement in cases(seed=8):
        gradient = np.where(free, jacobian.T @ displacement, 0.0)
        moved = jacobian @ gradient
        alpha = (displacement @ moved) / (moved @ moved) if moved @ moved > 0 else 0.0
        np.testing.assert_allclose(
            update(TRANSPOSE, jacobian, free, displacement), alpha * gradient, atol=1e-10
        )


@pytest.mark.parametrize("rows, free_count", [(3, 19), (6, 19), (9, 12), (6, 4), (9, 2)])
def test_decomposition_of_the_smaller_gram_matrix(rows, free_count):
    """Squared singular values and orthonormal vectors, on the row side (M x M) or, with
    fewer free columns than rows, on the column side (F x F, in the free columns' order)."""
    rng = np.random.default_rng(rows * 100 + free_count)
    jacobian = rng.normal(size=(rows, 19)) * 5.0
    free = np.zeros(19, dtype=bool)
    free[rng.choice(19, free_count, replace=False)] = True
    work = workspace(rows, 19)
    matrices, vectors, _, columns = work
    size, largest = decompose(jacobian, free, matrices, vectors, columns)
    part = jacobian[:, free]
    assert size == min(rows, free_count)
    gram = part @ part.T if size == rows else part.T @ part
    values, basis = vectors[0, :size], matrices[1, :size, :size]
    if size < rows:
        np.testing.assert_array_equal(columns[:size], np.flatnonzero(free))
    np.testing.assert_allclose(basis.T @ basis, np.eye(size), atol=1e-12)
    np.testing.assert_allclose(basis @ np.diag(values) @ basis.T, gram, atol=1e-10 * largest)
    np.testing.assert_allclose(
        np.sort(values), np.linalg.eigvalsh(gram), rtol=0, atol=1e-12 * largest
    )
    assert largest == values.max()


def hard_spectra(size):
    """Symmetric matrices of ``size`` rows that corner a tridiagonal reduction: exact and
    near-repeated eigenvalues, rank-deficient Gram matrices, already diagonal or
    tridiagonal ones (reflections skipped), couplings of 1e-9 below the subdiagonal
    (too small to show in a squared norm), eigenvalues graded over 12 decades, and
    matrices of 1e-200 and 1e200 (their squares under- and overflow)."""
    rng = np.random.default_rng(size)
    basis, _ = np.linalg.qr(rng.normal(size=(size, size)))
    spread = rng.uniform(1.0, 2.0, size)
    yield basis @ np.diag(np.repeat(3.0, size)) @ basis.T
    yield basis @ np.diag(3.0 + 1e-12 * spread) @ basis.T
    yield basis @ np.diag(np.r_[np.repeat(2.0, size - 2), 50.0, 50.0 + 1e-9]) @ basis.T
    rank_two = rng.normal(size=(size, 2)) * 10.0
    yield rank_two @ rank_two.T
    yield np.diag(spread * 7.0)
    tridiagonal = np.diag(spread) + np.diag(spread[1:] * 0.5, 1) + np.diag(spread[1:] * 0.5, -1)
    yield tridiagonal
    coupled = np.diag(spread * 100.0) + np.diag(np.full(size - 1, 1.0), 1)
    coupled += 1e-9 * np.triu(rng.normal(size=(size, size)), 2)
    yield coupled + np.triu(coupled, 1).T
    yield basis @ np.diag(np.logspace(-8, 4, size)) @ basis.T
    yield 1e-200 * (rank_two @ rank_two.T + np.eye(size))
    yield 1e200 * (rank_two @ rank_two.T + np.eye(size))


@pytest.mark.parametrize("size", [4, 5, 6, 9])
def test_ql_decomposition_of_hard_spectra(size):
    """The Householder and QL decomposition (beyond three rows) against numpy's eigh:
    orthonormal vectors and the matrix rebuilt to rounding, on spectra where shortcuts
    (skipped reflections, deflated splits) break first."""
    for gram in hard_spectra(size):
        matrices, vectors, _, _ = workspace(size, 1)
        matrices[0] = gram
        tridiagonal_eigen(matrices, vectors, size)
        np.testing.assert_array_equal(matrices[0], gram)
        values, basis = vectors[0], matrices[1]
        scale = np.abs(gram).max()
        np.testing.assert_allclose(basis.T @ basis, np.eye(size), rtol=0, atol=1e-13)
        rebuilt = basis @ np.diag(values) @ basis.T
        np.testing.assert_allclose(rebuilt, gram, rtol=0, atol=1e-13 * scale)
        np.testing.assert_allclose(
            np.sort(values), np.linalg.eigvalsh(gram), rtol=0, atol=1e-13 * scale
        )


def test_ccd_turns_by_step_for_positions_and_more_for_orientations(sample):
    """One dof (rtibia's rx), one sweep: a position target turns it by exactly ``step``
    times its best angle (the turn at step 1); with the bone's rotation as well, by a
    larger fraction, below 1."""
    skeleton, posture = sample
    chain = Chain(skeleton, "rtibia", "rtibia")
    moved = posture.copy()
    moved.angles[chain.dof_bone, chain.dof_axis] += 40.0
    pose = forward_kinematics(skeleton, moved)
    bone = chain.effector_index
    start = posture.angles[chain.dof_bone, chain.dof_axis][0]

    def turn(goal, step):
        result = solve_ik(
            skeleton,
            posture,
            [(chain, goal)],
            solver="ccd",
            step=step,
            max_iterations=1,
            on_failure="keep",
            limits="off",
        )
        return result.posture.angles[chain.dof_bone, chain.dof_axis][0] - start

    point = Target(pose.end[bone] + [0.0, 0.0, 3.0])
    best = turn(point, 1.0)
    assert abs(best) > 1.0
    assert turn(point, 0.1) == pytest.approx(0.1 * best, rel=1e-12)
    oriented = Target(pose.end[bone] + [0.0, 0.0, 3.0], pose.rotation[bone])
    best = turn(oriented, 1.0)
    assert 0.1 * abs(best) < abs(turn(oriented, 0.1)) < abs(best)
