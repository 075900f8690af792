"""Step rules of the IK solvers: how one iteration turns an error into angle changes.

Every Jacobian rule maps a desired displacement ``d`` of the stacked effector
points (shape (3 T,), file length units) to angle changes ``dtheta`` (shape
(D,), radians) using only the dofs marked free; the others get 0.

- pseudo-inverse: ``dtheta = J^+ d`` (Buss 2004, section 4), singular values
  below ``PINV_RCOND`` times the largest treated as zero;
- damped least squares: ``dtheta = J^T (J J^T + lambda^2 I)^-1 d``
  (Wampler 1986; Nakamura and Hanafusa 1986; Buss 2004, section 5);
- Jacobian transpose: ``dtheta = alpha J^T d`` with
  ``alpha = <d, J J^T d> / <J J^T d, J J^T d>`` (Buss 2004, section 3);
- selectively damped least squares: the pseudo-inverse term of each singular
  value clamped to an angle that shrinks as that singular direction asks
  for large joint motion per unit of effector motion (Buss and Kim 2005,
  "Selectively damped least squares for inverse kinematics").

Cyclic coordinate descent, the fifth solver, is no Jacobian rule
(:mod:`kinematics.ik.compiled.ccd`).

Oriented targets add three rows each below the position rows
(:func:`kinematics.ik.jacobian.orientation_rows`), their desired "displacement"
the orientation error as a rotation vector times the target's rotation
weight, so every rule works on them unchanged. Selectively damped least
squares takes each group of three rows, position or orientation, as one end
effector of Buss and Kim's method.

The pseudo-inverse, damped least squares and selectively damped least
squares share one decomposition of the free columns' smaller Gram matrix
(:func:`kinematics.ik.compiled.linalg.decompose`): with ``J_F J_F^T = U S^2 U^T`` (or
``J_F^T J_F = V S^2 V^T``), ``J^+ d = J^T U S^-2 U^T d = V S^-2 V^T J^T d``
over the singular values kept, and damped least squares replaces ``S^2`` by
``S^2 + lambda^2``. Singular values down to about 1e-7 of the largest are
resolved, well below the ``PINV_RCOND`` cut. With more than three rows
``pinv`` and ``dls`` first try the Cholesky factor ``L L^T`` of the Gram
matrix plus ``lambda^2 I``: when a guaranteed bound on its condition number,
``trace · |L^-1|_F^2``, is below ``CHOLESKY_CONDITION``, no singular value
falls under the cut and ``J^T (J J^T + lambda^2 I)^-1 d`` (or
``(J^T J + lambda^2 I)^-1 J^T d``) is the same update (to rounding);
otherwise the decomposition is used. Clamp-and-resolve solves again each
time it takes dofs out; a dof on its limit that every step pushes out is
taken out every iteration, so ``pinv`` and ``dls`` factor the matrix of the
dofs not taken out last time once per iteration and solve each pass from
that factor, by a low-rank (Woodbury) update for the taken-out dofs still
free (:func:`held_update`). The rules work in the arrays of a
:class:`kinematics.ik.compiled.linalg.Workspace`, allocated once per solve.

All kernels are compiled with numba (cached on disk) and never divide by zero.
"""

from __future__ import annotations

import numba
import numpy as np

from ..codes import DLS, PINV, SDLS, TRANSPOSE
from .linalg import (
    BASIS,
    CHOLESKY_CONDITION,
    GRAM,
    LEFT,
    LOWER,
    NORMS,
    PACKED,
    RIGHT,
    SOLUTION,
    SPARE,
    TERM,
    TOTAL,
    VALUES,
    cholesky_factor,
    cholesky_solve,
    cholesky_substitute,
    decompose,
    diagonalise,
    gram_matrix,
    right_side,
    transpose_times,
)

PINV_RCOND = 1e-6
"""Singular values below this fraction of the largest are treated as zero by ``pinv``."""

SDLS_MAX_ANGLE = np.pi / 4
"""gamma_max of selectively damped least squares: the largest angle change per step, radians."""

HELD_LIMIT = 3
"""Most dofs held on their limits that clamp-and-resolve solves around (:func:`held_update`)."""

HELD_CONDITION = 1e6
"""Largest condition bound of a matrix :func:`held_update` solves by a low-rank update, which
keeps its rounding within about 1e-10 of a direct solve's."""

# What held_update keeps in the workspace's slots:
_HELD_SOLUTION = LEFT
"""``vectors[_HELD_SOLUTION]``: z = A^-1 r, then the solution x."""
_CORRECTION = SPARE
"""``vectors[_CORRECTION]``: w = K^-1 C^T z."""
_CAPACITANCE = BASIS
"""``matrices[_CAPACITANCE]``: the Cholesky factor of K = I + C^T Y."""
_SOLVED_COLUMNS = PACKED
"""``per_dof[_SOLVED_COLUMNS:]``: the columns of Y = A^-1 C side by side."""
# and what sdls_update keeps there:
_SINGULAR_LEFT = LEFT
"""``vectors[_SINGULAR_LEFT]``: the left singular vector u_i."""
_FREE_COLUMNS = PACKED
"""``per_dof[_FREE_COLUMNS:]``: the free columns of J side by side."""


@numba.njit(cache=True, inline="always")
def least_squares_update(jacobian, free, displacement, damping, matrices, vectors, columns, out):
    """Pseudo-inverse (``damping == 0``) or damped least squares angle changes.

    With F free columns ``J_F`` the update is ``J_F^T (J_F J_F^T + lambda^2 I)^-1 d``;
    when F < M it is computed as the equal ``(J_F^T J_F + lambda^2 I)^-1 J_F^T d``
    from the smaller F x F matrix.

    Parameters
    ----------
    jacobian : ndarray, shape (M, D)
    free : ndarray of bool, shape (D,)
    displacement : ndarray, shape (M,)
        Desired effector displacement d, length units.
    damping : float
        lambda in length units; 0 selects the truncated pseudo-inverse.
    matrices, vectors, columns
        Arrays of a :class:`Workspace` of the Jacobian's shape.
    out : ndarray, shape (D,)
        Output angle changes in radians (0 for dofs not free).
    """
    m = jacobian.shape[0]
    size = gram_matrix(jacobian, free, matrices, columns)
    right_side(jacobian, columns, size, displacement, vectors)
    solved = m > 3 and cholesky_solve(matrices, vectors, size, damping)
    largest = 0.0 if solved else diagonalise(matrices, vectors, size)
    if not solved:
        for j in range(size):
            vectors[SOLUTION, j] = 0.0
        for i in range(size):
            squared = vectors[VALUES, i]
            if damping == 0.0:
                if not squared > PINV_RCOND * PINV_RCOND * largest:
                    continue
            else:
                squared = max(squared, 0.0) + damping * damping
            projection = 0.0
            for j in range(size):
                projection += matrices[BASIS, j, i] * vectors[RIGHT, j]
            for j in range(size):
                vectors[SOLUTION, j] += matrices[BASIS, j, i] * projection / squared
    if size < m:
        out[:] = 0.0
        for a in range(size):
            out[columns[a]] = vectors[SOLUTION, a]
        return
    transpose_times(jacobian, free, vectors, SOLUTION, out)


@numba.njit(cache=True, inline="always")
def held_update(
    jacobian, free, held, residual, trace, inverse_norm, matrices, vectors, per_dof, columns, out
) -> bool:
    """Least squares angle changes of the free dofs from the factor of the dofs not held.

    Clamp-and-resolve (:func:`kinematics.ik.compiled.kernel._clamp_and_resolve`) solves
    ``(J_F J_F^T + lambda^2 I) x = r`` for shrinking free sets F. When the
    dofs it took out in the last iteration (``held``) are taken out again,
    every F holds all dofs not held (R), and one Cholesky factor of
    ``A = J_R J_R^T + lambda^2 I`` (:func:`cholesky_factor`, with its
    ``trace`` and ``inverse_norm``, in ``matrices[LOWER]``) serves every
    pass: with the S free held columns ``C`` of F not in R (Woodbury)::

        (A + C C^T)^-1 r = z - Y (I + C^T Y)^-1 C^T z,  z = A^-1 r,  Y = A^-1 C

    and ``dtheta_j = J_j . x`` for free j, 0 for the others: the update of
    :func:`least_squares_update` to rounding, and the very same when S = 0.

    Parameters
    ----------
    jacobian : ndarray, shape (M, D)
    free, held : ndarray of bool, shape (D,)
        Every dof not held must be free.
    residual : ndarray, shape (M,)
    trace, inverse_norm : float
        Of A, from :func:`cholesky_factor`.
    matrices, vectors, per_dof, columns
        Arrays of a :class:`Workspace` of the Jacobian's shape.
    out : ndarray, shape (D,)
        Output angle changes in radians (0 for dofs not free).

    Returns
    -------
    solved : bool
        False, with nothing written to ``out``, when the condition bound
        ``trace(A + C C^T) · |L^-1|_F^2`` of ``A + C C^T`` exceeds
        :data:`CHOLESKY_CONDITION` (S = 0) or :data:`HELD_CONDITION`:
        then :func:`least_squares_update` must solve it.
    """
    m, n = jacobian.shape
    size = 0
    added = 0.0
    for j in range(n):
        if free[j] and held[j]:
            columns[size] = j
            size += 1
            for i in range(m):
                added += jacobian[i, j] * jacobian[i, j]
    bound = CHOLESKY_CONDITION if size == 0 else HELD_CONDITION
    if not (trace + added) * inverse_norm <= bound:
        return False
    for i in range(m):
        vectors[RIGHT, i] = residual[i]
    cholesky_substitute(matrices, LOWER, vectors, RIGHT, SOLUTION, m)
    for i in range(m):
        vectors[_HELD_SOLUTION, i] = vectors[SOLUTION, i]
    if size > 0:
        # Y = A^-1 C, side by side in per_dof[_SOLVED_COLUMNS:]
        for a in range(size):
            for i in range(m):
                vectors[RIGHT, i] = jacobian[i, columns[a]]
            cholesky_substitute(matrices, LOWER, vectors, RIGHT, SOLUTION, m)
            for i in range(m):
                per_dof[_SOLVED_COLUMNS + i, a] = vectors[SOLUTION, i]
        # K = I + C^T Y (S x S, eigenvalues >= 1) factored in place in matrices[_CAPACITANCE],
        # then w = K^-1 C^T z in vectors[_CORRECTION]
        for a in range(size):
            for b in range(a + 1):
                value = 1.0 if a == b else 0.0
                for i in range(m):
                    value += jacobian[i, columns[a]] * per_dof[_SOLVED_COLUMNS + i, b]
                for k in range(b):
                    value -= matrices[_CAPACITANCE, a, k] * matrices[_CAPACITANCE, b, k]
                if a == b:
                    matrices[_CAPACITANCE, a, a] = np.sqrt(value)
                else:
                    matrices[_CAPACITANCE, a, b] = value / matrices[_CAPACITANCE, b, b]
        for a in range(size):
            value = 0.0
            for i in range(m):
                value += jacobian[i, columns[a]] * vectors[_HELD_SOLUTION, i]
            vectors[_CORRECTION, a] = value
        cholesky_substitute(matrices, _CAPACITANCE, vectors, _CORRECTION, _CORRECTION, size)
        for i in range(m):
            value = vectors[_HELD_SOLUTION, i]
            for a in range(size):
                value -= per_dof[_SOLVED_COLUMNS + i, a] * vectors[_CORRECTION, a]
            vectors[_HELD_SOLUTION, i] = value
    transpose_times(jacobian, free, vectors, _HELD_SOLUTION, out)
    return True


@numba.njit(cache=True, inline="always")
def transpose_update(jacobian, free, displacement, out) -> None:
    """Jacobian-transpose angle changes ``alpha J^T d`` (Buss 2004, section 3).

    Shapes as :func:`least_squares_update`. ``alpha`` makes ``J dtheta`` the
    closest multiple of the J J^T d direction to d; 0 when J J^T d is zero.
    """
    m, n = jacobian.shape
    for j in range(n):
        value = 0.0
        if free[j]:
            for i in range(m):
                value += jacobian[i, j] * displacement[i]
        out[j] = value
    numerator = 0.0
    denominator = 0.0
    for i in range(m):
        value = 0.0
        for j in range(n):
            value += jacobian[i, j] * out[j]
        numerator += displacement[i] * value
        denominator += value * value
    alpha = numerator / denominator if denominator > 0.0 else 0.0
    for j in range(n):
        out[j] *= alpha


@numba.njit(cache=True, error_model="numpy")
def sdls_update(jacobian, free, displacement, matrices, vectors, per_dof, columns, out):
    """Selectively damped least squares angle changes (Buss and Kim 2005).

    Shapes as :func:`least_squares_update`. For each kept singular triple
    (sigma_i, u_i, v_i) of the free columns (:func:`decompose`; the other
    vector of each pair is ``v_i = J^T u_i / sigma_i`` or
    ``u_i = J v_i / sigma_i``), with targets t owning rows ``3t:3t+3``::

        N_i   = sum_t |u_i[t]|
        M_i   = sum_j |v_i[j]| sum_t |J[t, j]| / sigma_i
        phi_i = ClampMaxAbs((u_i . d) v_i / sigma_i, min(1, N_i / M_i) gamma_max)

    and ``dtheta = ClampMaxAbs(sum_i phi_i, gamma_max)``, where ClampMaxAbs
    scales a vector down so that no entry exceeds the bound. The free
    columns are first copied side by side into ``per_dof[_FREE_COLUMNS:]``, which
    the Gram matrix, the column norms and the v_i then read.
    """
    m = jacobian.shape[0]
    count = 0
    for j in range(free.shape[0]):
        if free[j]:
            columns[count] = j
            count += 1
    for r in range(m):
        for a in range(count):
            per_dof[_FREE_COLUMNS + r, a] = jacobian[r, columns[a]]
    if count >= m:
        for i in range(m):
            for k in range(i + 1):
                total = 0.0
                for a in range(count):
                    total += per_dof[_FREE_COLUMNS + i, a] * per_dof[_FREE_COLUMNS + k, a]
                matrices[GRAM, i, k] = total
                matrices[GRAM, k, i] = total
        size = m
        largest = diagonalise(matrices, vectors, m)
    else:
        size, largest = decompose(jacobian, free, matrices, vectors, columns)
    by_columns = size < m
    for a in range(count):
        value = 0.0
        for t in range(m // 3):
            value += np.sqrt(
                per_dof[_FREE_COLUMNS + 3 * t, a] ** 2
                + per_dof[_FREE_COLUMNS + 3 * t + 1, a] ** 2
                + per_dof[_FREE_COLUMNS + 3 * t + 2, a] ** 2
            )
        per_dof[NORMS, a] = value
        per_dof[TOTAL, a] = 0.0
    for i in range(size):
        squared = vectors[VALUES, i]
        if not squared > PINV_RCOND * PINV_RCOND * largest:
            continue
        sigma = np.sqrt(squared)
        # u_i in vectors[_SINGULAR_LEFT]
        for r in range(m):
            if by_columns:
                value = 0.0
                for a in range(count):
                    value += per_dof[_FREE_COLUMNS + r, a] * matrices[BASIS, a, i]
                vectors[_SINGULAR_LEFT, r] = value / sigma
            else:
                vectors[_SINGULAR_LEFT, r] = matrices[BASIS, r, i]
        projection = 0.0
        for r in range(m):
            projection += vectors[_SINGULAR_LEFT, r] * displacement[r]
        spread = 0.0
        for t in range(m // 3):
            spread += np.sqrt(
                vectors[_SINGULAR_LEFT, 3 * t] ** 2
                + vectors[_SINGULAR_LEFT, 3 * t + 1] ** 2
                + vectors[_SINGULAR_LEFT, 3 * t + 2] ** 2
            )
        # v_i in per_dof[TERM]: (u_i . J[:, j]) / sigma_i, a row at a time
        for a in range(count):
            per_dof[TERM, a] = matrices[BASIS, a, i] if by_columns else 0.0
        if not by_columns:
            for r in range(m):
                weight = vectors[_SINGULAR_LEFT, r]
                for a in range(count):
                    per_dof[TERM, a] += weight * per_dof[_FREE_COLUMNS + r, a]
            for a in range(count):
                per_dof[TERM, a] /= sigma
        motion = 0.0
        biggest = 0.0
        for a in range(count):
            value = per_dof[TERM, a]
            motion += abs(value) * per_dof[NORMS, a]
            per_dof[TERM, a] = projection * value / sigma
            biggest = max(biggest, abs(per_dof[TERM, a]))
        motion /= sigma
        bound = SDLS_MAX_ANGLE * min(1.0, spread / motion) if motion > 0.0 else SDLS_MAX_ANGLE
        shrink = bound / biggest if biggest > bound else 1.0
        for a in range(count):
            per_dof[TOTAL, a] += shrink * per_dof[TERM, a]
    biggest = 0.0
    for a in range(count):
        biggest = max(biggest, abs(per_dof[TOTAL, a]))
    scale = SDLS_MAX_ANGLE / biggest if biggest > SDLS_MAX_ANGLE else 1.0
    out[:] = 0.0
    for a in range(count):
        out[columns[a]] = per_dof[TOTAL, a] * scale


@numba.njit(cache=True)
def jacobian_update(
    solver, jacobian, free, displacement, damping, matrices, vectors, per_dof, columns, out
) -> None:
    """Angle changes by the rule ``solver`` (``PINV``, ``DLS``, ``TRANSPOSE`` or ``SDLS``).

    ``matrices``, ``vectors``, ``per_dof`` and ``columns`` are the arrays of a
    :func:`workspace` of the Jacobian's shape (passed one by one: a tuple of
    arrays costs reference counting on every call).
    """
    if solver == TRANSPOSE:
        transpose_update(jacobian, free, displacement, out)
    elif solver == SDLS:
        sdls_update(jacobian, free, displacement, matrices, vectors, per_dof, columns, out)
    elif solver == DLS:
        least_squares_update(jacobian, free, displacement, damping, matrices, vectors, columns, out)
    else:
        least_squares_update(jacobian, free, displacement, 0.0, matrices, vectors, columns, out)


@numba.njit(cache=True)
def clamp_and_resolve(
    solver,
    jacobian,
    displacement,
    damping,
    theta,
    lower,
    upper,
    free,
    residual,
    change,
    delta,
    work,
    held,
):
    """Angle changes ``delta`` that respect the limits, by the clamping loop.

    Solve for the free dofs; every free dof whose new angle would cross a
    limit is put on it and taken out; what the taken-out dofs achieve is
    subtracted from the displacement and the rest is solved again, until no
    free dof crosses (at most D + 1 solves). ``work`` is the rules'
    :class:`kinematics.ik.compiled.linalg.Workspace`; ``held`` (D,) holds the dofs the
    last call took out, and gets this call's.

    A dof on its limit that the step keeps pushing out costs a solve every
    iteration. So when up to :data:`HELD_LIMIT` dofs were
    held, ``pinv`` and ``dls`` (with more than three rows) factor the
    matrix of the others once and solve every pass that leaves them all
    free from that factor (:func:`held_update`): the
    same passes and result to rounding, and the very same result when the
    last pass frees exactly the dofs not held.
    """
    rows, dofs = jacobian.shape
    matrices, vectors, per_dof, columns = work
    count = 0
    for k in range(dofs):
        if held[k]:
            count += 1
    factored = False
    trace, inverse_norm = 0.0, np.inf
    least_squares = solver == PINV or solver == DLS
    if least_squares and rows > 3 and 0 < count <= HELD_LIMIT and dofs - count >= rows:
        for k in range(dofs):
            free[k] = not held[k]
        gram_matrix(jacobian, free, matrices, columns)
        trace, inverse_norm = cholesky_factor(
            matrices, vectors, rows, damping if solver == DLS else 0.0
        )
        factored = True
    free[:] = True
    delta[:] = 0.0
    for _ in range(dofs + 1):
        for i in range(rows):
            value = displacement[i]
            for k in range(dofs):
                if not free[k]:
                    value -= jacobian[i, k] * delta[k]
            residual[i] = value
        if factored:
            for k in range(dofs):
                if not free[k] and not held[k]:
                    factored = False
            factored = factored and held_update(
                jacobian,
                free,
                held,
                residual,
                trace,
                inverse_norm,
                matrices,
                vectors,
                per_dof,
                columns,
                change,
            )
        if not factored:
            jacobian_update(
                solver,
                jacobian,
                free,
                residual,
                damping,
                matrices,
                vectors,
                per_dof,
                columns,
                change,
            )
        if not hold_crossing(theta, change, lower, upper, free, delta):
            break
    for k in range(dofs):
        held[k] = not free[k]


@numba.njit(cache=True, inline="always")
def hold_crossing(theta, change, lower, upper, free, delta) -> bool:
    """One pass of the clamping loop: put the free dofs whose change crosses a limit on it.

    ``delta`` (D,) gets each free dof's ``change`` (D,), or the change that
    brings it onto the limit it would cross, radians; such a dof is no
    longer ``free``. Returns whether any crossed.
    """
    crossed = False
    for k in range(theta.shape[0]):
        if not free[k]:
            continue
        value = theta[k] + change[k]
        if value < lower[k]:
            delta[k] = lower[k] - theta[k]
        elif value > upper[k]:
            delta[k] = upper[k] - theta[k]
        else:
            delta[k] = change[k]
            continue
        free[k] = False
        crossed = True
    return crossed
