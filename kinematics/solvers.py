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
  "Selectively damped least squares for inverse kinematics");
- cyclic coordinate descent: one dof at a time, from the effectors towards
  the base, the angle that best turns the effectors towards their targets
  about that dof's axis (Wang and Chen 1991, "A combined optimization method
  for solving the inverse kinematics problem of mechanical manipulators"),
  positions and orientations weighted as the Jacobian rows are (:func:`ccd_sweep`).

Oriented targets add three rows each below the position rows
(:func:`kinematics.jacobian.orientation_rows`), their desired "displacement"
the orientation error as a rotation vector times the target's rotation
weight, so every rule works on them unchanged. Selectively damped least
squares takes each group of three rows, position or orientation, as one end
effector of Buss and Kim's method.

The pseudo-inverse and damped least squares share one decomposition. J has
few rows (3 per target) and many columns, so its singular value decomposition
``J = U S V^T`` is taken from the small symmetric matrix ``J J^T = U S^2 U^T``,
diagonalised by cyclic Jacobi rotations (Golub and Van Loan, "Matrix
Computations", section 8.5): then ``J^+ d = J^T U S^-2 U^T d`` over the
singular values kept, and damped least squares replaces ``S^2`` by
``S^2 + lambda^2``. Singular values down to about 1e-7 of the largest are
resolved, well below the ``PINV_RCOND`` cut. With more than three rows (an
oriented target, or several targets) the Jacobi rotations cost more than the
rest of an iteration, so there ``pinv`` and ``dls`` first try the Cholesky
factor ``L L^T`` of ``J J^T + lambda^2 I``: when a guaranteed bound on its
condition number, ``trace · |L^-1|_F^2``, is below ``CHOLESKY_CONDITION``, no
singular value falls under the cut and ``J^T (J J^T + lambda^2 I)^-1 d`` is
the same update (to rounding); otherwise the decomposition is used.

All kernels are compiled with numba (cached on disk) and never divide by zero.
"""

from __future__ import annotations

import numba
import numpy as np

from .target import FREE, KEEP_DIRECTION, KEEP_TWIST, exp_map, swing

PINV = 0
DLS = 1
TRANSPOSE = 2
CCD = 3
SDLS = 4
SOLVERS = {"pinv": PINV, "dls": DLS, "transpose": TRANSPOSE, "ccd": CCD, "sdls": SDLS}

PINV_RCOND = 1e-6
"""Singular values below this fraction of the largest are treated as zero by ``pinv``."""

SDLS_MAX_ANGLE = np.pi / 4
"""gamma_max of selectively damped least squares: the largest angle change per step, radians."""

CHOLESKY_CONDITION = 1e10
"""Largest condition bound of ``J J^T + lambda^2 I`` solved by its Cholesky factor."""

_JACOBI_TOLERANCE = 1e-30
_JACOBI_SWEEPS = 30


@numba.njit(cache=True)
def gram_eigen(jacobian, free, gram, basis) -> None:
    """Eigen-decomposition ``J J^T = Q diag(gram) Q^T`` over the free columns.

    Parameters
    ----------
    jacobian : ndarray, shape (M, D)
    free : ndarray of bool, shape (D,)
        Columns to keep; the others are taken as zero.
    gram : ndarray, shape (M, M)
        Output; on return its diagonal holds the eigenvalues (the squared
        singular values of J, unsorted) and the rest is close to zero.
    basis : ndarray, shape (M, M)
        Output orthogonal Q, eigenvectors in columns.
    """
    m, n = jacobian.shape
    for i in range(m):
        for k in range(i, m):
            total = 0.0
            for j in range(n):
                if free[j]:
                    total += jacobian[i, j] * jacobian[k, j]
            gram[i, k] = total
            gram[k, i] = total
        for k in range(m):
            basis[i, k] = 1.0 if i == k else 0.0
    for _ in range(_JACOBI_SWEEPS):
        off = 0.0
        scale = 0.0
        for i in range(m):
            scale += gram[i, i] * gram[i, i]
            for k in range(i + 1, m):
                off += gram[i, k] * gram[i, k]
        if off <= _JACOBI_TOLERANCE * scale:
            break
        for i in range(m - 1):
            for k in range(i + 1, m):
                gamma = gram[i, k]
                if gamma == 0.0:
                    continue
                zeta = (gram[k, k] - gram[i, i]) / (2.0 * gamma)
                t = 1.0 / (abs(zeta) + np.sqrt(1.0 + zeta * zeta))
                if zeta < 0.0:
                    t = -t
                c = 1.0 / np.sqrt(1.0 + t * t)
                s = c * t
                for j in range(m):
                    a, b = gram[i, j], gram[k, j]
                    gram[i, j] = c * a - s * b
                    gram[k, j] = s * a + c * b
                for j in range(m):
                    a, b = gram[j, i], gram[j, k]
                    gram[j, i] = c * a - s * b
                    gram[j, k] = s * a + c * b
                    a, b = basis[j, i], basis[j, k]
                    basis[j, i] = c * a - s * b
                    basis[j, k] = s * a + c * b


@numba.njit(cache=True)
def decompose(jacobian, free):
    """:func:`gram_eigen` of the free columns and the largest eigenvalue.

    Returns
    -------
    gram, basis : ndarray, shape (M, M)
        As :func:`gram_eigen` leaves them.
    largest : float
        The largest squared singular value.
    """
    m = jacobian.shape[0]
    gram = np.empty((m, m))
    basis = np.empty((m, m))
    gram_eigen(jacobian, free, gram, basis)
    largest = 0.0
    for i in range(m):
        largest = max(largest, gram[i, i])
    return gram, basis, largest


@numba.njit(cache=True)
def least_squares_update(jacobian, free, displacement, damping, out) -> None:
    """Pseudo-inverse (``damping == 0``) or damped least squares angle changes.

    Parameters
    ----------
    jacobian : ndarray, shape (M, D)
    free : ndarray of bool, shape (D,)
    displacement : ndarray, shape (M,)
        Desired effector displacement d, length units.
    damping : float
        lambda in length units; 0 selects the truncated pseudo-inverse.
    out : ndarray, shape (D,)
        Output angle changes in radians (0 for dofs not free).
    """
    m, n = jacobian.shape
    if m > 3 and cholesky_update(jacobian, free, displacement, damping, out):
        return
    gram, basis, largest = decompose(jacobian, free)
    weights = np.zeros(m)
    for i in range(m):
        squared = gram[i, i]
        if damping == 0.0:
            if not squared > PINV_RCOND * PINV_RCOND * largest:
                continue
        else:
            squared = max(squared, 0.0) + damping * damping
        projection = 0.0
        for j in range(m):
            projection += basis[j, i] * displacement[j]
        for j in range(m):
            weights[j] += basis[j, i] * projection / squared
    transpose_times(jacobian, free, weights, out)


@numba.njit(cache=True)
def cholesky_update(jacobian, free, displacement, damping, out) -> bool:
    """``out = J^T (J J^T + damping^2 I)^-1 d`` by Cholesky, when that is well conditioned.

    Shapes as :func:`least_squares_update`. Returns False, leaving ``out``
    undefined, when the factorisation fails or its condition bound
    ``trace(G) |L^-1|_F^2`` (at least the condition number of G) exceeds
    :data:`CHOLESKY_CONDITION`.
    """
    m, n = jacobian.shape
    lower = np.zeros((m, m))
    trace = 0.0
    for i in range(m):
        for k in range(i + 1):
            total = 0.0
            for j in range(n):
                if free[j]:
                    total += jacobian[i, j] * jacobian[k, j]
            lower[i, k] = total
        lower[i, i] += damping * damping
        trace += lower[i, i]
    for i in range(m):
        for k in range(i + 1):
            value = lower[i, k]
            for j in range(k):
                value -= lower[i, j] * lower[k, j]
            if i == k:
                if not value > 0.0:
                    return False
                lower[i, i] = np.sqrt(value)
            else:
                lower[i, k] = value / lower[k, k]
    # |L^-1|_F^2, column by column of the inverse
    inverse_norm = 0.0
    column = np.empty(m)
    for c in range(m):
        for i in range(m):
            value = 1.0 if i == c else 0.0
            for j in range(c, i):
                value -= lower[i, j] * column[j]
            column[i] = value / lower[i, i] if i >= c else 0.0
            inverse_norm += column[i] * column[i]
    if not trace * inverse_norm <= CHOLESKY_CONDITION:
        return False
    solution = np.empty(m)
    for i in range(m):
        value = displacement[i]
        for j in range(i):
            value -= lower[i, j] * solution[j]
        solution[i] = value / lower[i, i]
    for i in range(m - 1, -1, -1):
        value = solution[i]
        for j in range(i + 1, m):
            value -= lower[j, i] * solution[j]
        solution[i] = value / lower[i, i]
    transpose_times(jacobian, free, solution, out)
    return True


@numba.njit(cache=True)
def transpose_times(jacobian, free, vector, out) -> None:
    """``out = J^T vector`` over the free columns, 0 for the others; ``out`` shape (D,)."""
    m, n = jacobian.shape
    for j in range(n):
        value = 0.0
        if free[j]:
            for i in range(m):
                value += jacobian[i, j] * vector[i]
        out[j] = value


@numba.njit(cache=True)
def transpose_update(jacobian, free, displacement, out) -> None:
    """Jacobian-transpose angle changes ``alpha J^T d`` (Buss 2004, section 3).

    Shapes as :func:`least_squares_update`. ``alpha`` makes ``J dtheta`` the
    closest multiple of the J J^T d direction to d; 0 when J J^T d is zero.
    """
    m, n = jacobian.shape
    transpose_times(jacobian, free, displacement, out)
    moved = np.zeros(m)
    for i in range(m):
        for j in range(n):
            moved[i] += jacobian[i, j] * out[j]
    numerator = 0.0
    denominator = 0.0
    for i in range(m):
        numerator += displacement[i] * moved[i]
        denominator += moved[i] * moved[i]
    alpha = numerator / denominator if denominator > 0.0 else 0.0
    for j in range(n):
        out[j] *= alpha


@numba.njit(cache=True)
def sdls_update(jacobian, free, displacement, out) -> None:
    """Selectively damped least squares angle changes (Buss and Kim 2005).

    Shapes as :func:`least_squares_update`. For each kept singular triple
    (sigma_i, u_i, v_i), with targets t owning rows ``3t:3t+3``::

        N_i   = sum_t |u_i[t]|
        M_i   = sum_j |v_i[j]| sum_t |J[t, j]| / sigma_i
        phi_i = ClampMaxAbs((u_i . d) v_i / sigma_i, min(1, N_i / M_i) gamma_max)

    and ``dtheta = ClampMaxAbs(sum_i phi_i, gamma_max)``, where ClampMaxAbs
    scales a vector down so that no entry exceeds the bound.
    """
    m, n = jacobian.shape
    gram, basis, largest = decompose(jacobian, free)
    column_norms = np.zeros(n)
    for j in range(n):
        if free[j]:
            for t in range(m // 3):
                column_norms[j] += np.sqrt(
                    jacobian[3 * t, j] ** 2
                    + jacobian[3 * t + 1, j] ** 2
                    + jacobian[3 * t + 2, j] ** 2
                )
    term = np.empty(n)
    out[:] = 0.0
    for i in range(m):
        squared = gram[i, i]
        if not squared > PINV_RCOND * PINV_RCOND * largest:
            continue
        sigma = np.sqrt(squared)
        projection = 0.0
        spread = 0.0
        for r in range(m):
            projection += basis[r, i] * displacement[r]
        for t in range(m // 3):
            spread += np.sqrt(
                basis[3 * t, i] ** 2 + basis[3 * t + 1, i] ** 2 + basis[3 * t + 2, i] ** 2
            )
        motion = 0.0
        biggest = 0.0
        for j in range(n):
            # v_i[j] = (u_i . J[:, j]) / sigma_i
            value = 0.0
            if free[j]:
                for r in range(m):
                    value += basis[r, i] * jacobian[r, j]
            value /= sigma
            motion += abs(value) * column_norms[j] / sigma
            term[j] = projection * value / sigma
            biggest = max(biggest, abs(term[j]))
        bound = SDLS_MAX_ANGLE * min(1.0, spread / motion) if motion > 0.0 else SDLS_MAX_ANGLE
        shrink = bound / biggest if biggest > bound else 1.0
        for j in range(n):
            out[j] += shrink * term[j]
    biggest = 0.0
    for j in range(n):
        biggest = max(biggest, abs(out[j]))
    if biggest > SDLS_MAX_ANGLE:
        for j in range(n):
            out[j] *= SDLS_MAX_ANGLE / biggest


@numba.njit(cache=True)
def jacobian_update(solver, jacobian, free, displacement, damping, out) -> None:
    """Angle changes by the rule ``solver`` (``PINV``, ``DLS``, ``TRANSPOSE`` or ``SDLS``)."""
    if solver == TRANSPOSE:
        transpose_update(jacobian, free, displacement, out)
    elif solver == SDLS:
        sdls_update(jacobian, free, displacement, out)
    elif solver == DLS:
        least_squares_update(jacobian, free, displacement, damping, out)
    else:
        least_squares_update(jacobian, free, displacement, 0.0, out)


@numba.njit(cache=True)
def _offset(points, t, pivots, k):
    """``points[t] - pivots[k]`` as three floats."""
    return (
        points[t, 0] - pivots[k, 0],
        points[t, 1] - pivots[k, 1],
        points[t, 2] - pivots[k, 2],
    )


@numba.njit(cache=True)
def _turn_sums(ax, ay, az, u, w, factor):
    """``factor`` times the sine and cosine terms of turning vector ``u`` towards ``w`` about a."""
    ux, uy, uz = u
    wx, wy, wz = w
    sine = ax * (uy * wz - uz * wy) + ay * (uz * wx - ux * wz) + az * (ux * wy - uy * wx)
    cosine = (
        ux * wx + uy * wy + uz * wz - (ax * ux + ay * uy + az * uz) * (ax * wx + ay * wy + az * wz)
    )
    return factor * sine, factor * cosine


@numba.njit(cache=True)
def _rotate(ax, ay, az, c, s, x, y, z):
    """Vector (x, y, z) turned by the angle of cosine c and sine s about unit axis a."""
    along = (ax * x + ay * y + az * z) * (1.0 - c)
    return (
        x * c + (ay * z - az * y) * s + ax * along,
        y * c + (az * x - ax * z) * s + ay * along,
        z * c + (ax * y - ay * x) * s + az * along,
    )


@numba.njit(cache=True)
def ccd_sweep(
    axes,
    pivots,
    reach,
    sweep_order,
    points,
    targets,
    weights,
    keeps,
    currents,
    goals,
    directions,
    row_weights,
    theta,
    lower,
    upper,
    step,
) -> None:
    """One sweep of cyclic coordinate descent over all dofs, in place.

    Each dof k turns by ``step`` times the angle ``phi`` about its axis a_k
    through its pivot r_k that minimises the weighted sum of squares

        sum_t w_t^2 |p_t - target_t|^2 + sum_t (w_t c_t)^2 D_t

    over the targets it moves, ``c_t`` the target's ``rotation_weight`` and
    ``D_t`` its orientation error: for ``keep="rotation"`` half the squared
    chordal distance ``|R - R_target|_F^2 / 2`` of the rotations, for
    ``"direction"`` ``|u - u_target|^2`` of the bone's directions (both
    ``angle^2`` for small angles, so the weights mean what they mean for the
    Jacobian rules); for ``"twist"`` the chordal term of ``"rotation"``
    against ``S · R_target``, the target turned onto the bone's direction
    of the moment by the shortest turn S (so CCD also holds that direction;
    the Jacobian rules leave it free). Each term is a sum of vectors ``u``
    turned about a_k towards ``w`` (a point about the pivot, or a column of
    a rotation), so the minimum is exact:
    ``phi = atan2(sum f a.(u x w), sum f u_perp . w_perp)``. The new angle is
    clamped to ``[lower, upper]`` and the moved points and rotations are
    turned by the angle actually applied (Rodrigues' formula).

    Parameters
    ----------
    axes, pivots : ndarray, shape (D, 3)
        Dof axes and pivots at the start of the sweep; they stay exact during
        it when ``sweep_order`` goes from the leaves towards the root and,
        within a bone, from the first-applied rotation to the last.
    reach : ndarray of bool, shape (T, D)
    sweep_order : ndarray of int, shape (D,)
    points : ndarray, shape (T, 3)
        Effector points, updated.
    targets : ndarray, shape (T, 3)
    weights : ndarray, shape (T,)
        The targets' weights w_t.
    keeps : ndarray of int, shape (T,)
        :data:`kinematics.target.KEEP_CODES` codes, or ``FREE``.
    currents : ndarray, shape (T, 3, 3)
        The effector bones' global rotations, updated (rows of ``FREE``
        targets are ignored).
    goals : ndarray, shape (T, 3, 3)
        The targets' rotations.
    directions : ndarray, shape (T, 3)
        The effector bones' rest directions.
    row_weights : ndarray, shape (T,)
        ``w_t c_t``, length units per radian.
    theta : ndarray, shape (D,)
        Dof angles in radians, updated.
    lower, upper : ndarray, shape (D,)
        Limits in radians (-inf/inf for none).
    step : float
        Fraction of the best angle taken.
    """
    count = points.shape[0]
    u = np.empty(3)
    w = np.empty(3)
    turn = np.empty(3)
    for k in sweep_order:
        ax, ay, az = axes[k, 0], axes[k, 1], axes[k, 2]
        sine = 0.0
        cosine = 0.0
        for t in range(count):
            if not reach[t, k]:
                continue
            ux, uy, uz = _offset(points, t, pivots, k)
            wx, wy, wz = _offset(targets, t, pivots, k)
            factor = weights[t] * weights[t]
            sine += factor * (
                ax * (uy * wz - uz * wy) + ay * (uz * wx - ux * wz) + az * (ux * wy - uy * wx)
            )
            cosine += factor * (
                ux * wx
                + uy * wy
                + uz * wz
                - (ax * ux + ay * uy + az * uz) * (ax * wx + ay * wy + az * wz)
            )
            keep = keeps[t]
            if keep == FREE:
                continue
            factor = row_weights[t] * row_weights[t]
            current, goal, direction = currents[t], goals[t], directions[t]
            if keep == KEEP_DIRECTION:
                for i in range(3):
                    u[i] = current[i, 0] * direction[0] + current[i, 1] * direction[1]
                    u[i] += current[i, 2] * direction[2]
                    w[i] = goal[i, 0] * direction[0] + goal[i, 1] * direction[1]
                    w[i] += goal[i, 2] * direction[2]
                more_sine, more_cosine = _turn_sums(ax, ay, az, u, w, factor)
                sine += more_sine
                cosine += more_cosine
                continue
            shortest = np.eye(3)
            if keep == KEEP_TWIST:
                for i in range(3):
                    u[i] = current[i, 0] * direction[0] + current[i, 1] * direction[1]
                    u[i] += current[i, 2] * direction[2]
                    w[i] = goal[i, 0] * direction[0] + goal[i, 1] * direction[1]
                    w[i] += goal[i, 2] * direction[2]
                swing(w, u, turn)
                shortest = exp_map(turn)
            for j in range(3):
                for i in range(3):
                    u[i] = current[i, j]
                    w[i] = shortest[i, 0] * goal[0, j] + shortest[i, 1] * goal[1, j]
                    w[i] += shortest[i, 2] * goal[2, j]
                more_sine, more_cosine = _turn_sums(ax, ay, az, u, w, 0.5 * factor)
                sine += more_sine
                cosine += more_cosine
        if sine == 0.0 and cosine == 0.0:
            continue
        new = min(max(theta[k] + step * np.arctan2(sine, cosine), lower[k]), upper[k])
        angle = new - theta[k]
        theta[k] = new
        c, s = np.cos(angle), np.sin(angle)
        for t in range(count):
            if not reach[t, k]:
                continue
            ux, uy, uz = _offset(points, t, pivots, k)
            along = (ax * ux + ay * uy + az * uz) * (1.0 - c)
            points[t, 0] = pivots[k, 0] + ux * c + (ay * uz - az * uy) * s + ax * along
            points[t, 1] = pivots[k, 1] + uy * c + (az * ux - ax * uz) * s + ay * along
            points[t, 2] = pivots[k, 2] + uz * c + (ax * uy - ay * ux) * s + az * along
            if keeps[t] != FREE:
                current = currents[t]
                for j in range(3):
                    x, y, z = _rotate(ax, ay, az, c, s, current[0, j], current[1, j], current[2, j])
                    current[0, j], current[1, j], current[2, j] = x, y, z
