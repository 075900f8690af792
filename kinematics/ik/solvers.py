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
(:func:`kinematics.ik.jacobian.orientation_rows`), their desired "displacement"
the orientation error as a rotation vector times the target's rotation
weight, so every rule works on them unchanged. Selectively damped least
squares takes each group of three rows, position or orientation, as one end
effector of Buss and Kim's method.

The pseudo-inverse, damped least squares and selectively damped least
squares share one decomposition (:func:`decompose`). J has few rows (3 per
target, 3 more per oriented one) and many columns, so the singular value
decomposition ``J_F = U S V^T`` of its free columns is taken from the smaller
symmetric Gram matrix: ``J_F J_F^T = U S^2 U^T``, or ``J_F^T J_F = V S^2 V^T``
when fewer dofs are free than there are rows (the later passes of
clamp-and-resolve, where most dofs sit on their limits). Up to three rows it
is diagonalised by cyclic Jacobi rotations (Golub and Van Loan, "Matrix
Computations", section 8.5), beyond by Householder tridiagonalisation and
the implicit QL method (section 8.3), half the work at six rows. Then
``J^+ d = J^T U S^-2 U^T d = V S^-2 V^T J^T d`` over the singular values kept,
and damped least squares replaces ``S^2`` by ``S^2 + lambda^2``. Singular
values down to about 1e-7 of the largest are resolved, well below the
``PINV_RCOND`` cut. With more than three rows ``pinv`` and ``dls`` first try
the Cholesky factor ``L L^T`` of the Gram matrix plus ``lambda^2 I``: when a
guaranteed bound on its condition number, ``trace · |L^-1|_F^2``, is below
``CHOLESKY_CONDITION``, no singular value falls under the cut and
``J^T (J J^T + lambda^2 I)^-1 d`` (or ``(J^T J + lambda^2 I)^-1 J^T d``) is
the same update (to rounding); otherwise the decomposition is used.
Clamp-and-resolve solves again each time it takes dofs out; a dof on its
limit that every step pushes out is taken out every iteration, so ``pinv``
and ``dls`` factor the matrix of the dofs not taken out last time once per
iteration and solve each pass from that factor, by a low-rank (Woodbury)
update for the taken-out dofs still free (:func:`held_update`). The
rules work in arrays allocated once per solve (:class:`Workspace`).

All kernels are compiled with numba (cached on disk) and never divide by zero.
"""

from __future__ import annotations

import math
from typing import NamedTuple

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

HELD_LIMIT = 3
"""Most dofs held on their limits that clamp-and-resolve solves around (:func:`held_update`)."""

HELD_CONDITION = 1e6
"""Largest condition bound of a matrix :func:`held_update` solves by a low-rank update, which
keeps its rounding within about 1e-10 of a direct solve's."""

_JACOBI_TOLERANCE = 1e-30
_JACOBI_SWEEPS = 30
_QL_ITERATIONS = 60
_EPSILON = float(np.finfo(np.float64).eps)
_NEGLIGIBLE_SQUARE = 1e-290
"""Below the subdiagonal, a column of squared norm under this (entries under 1e-145 of the
largest) is left as it is by the Householder reduction: its reflection would overflow."""


_GRAM, _BASIS, _LOWER = 0, 1, 2
_VALUES, _SPARE, _RIGHT, _SOLUTION, _LEFT, _COLUMN = 0, 1, 2, 3, 4, 5
_NORMS, _TERM, _TOTAL, _PACKED = 0, 1, 2, 3


class Workspace(NamedTuple):
    """Arrays the Jacobian rules work in, allocated once per solve (:func:`workspace`).

    For M rows and D dofs: ``matrices`` (3, M, M) holds the Gram matrix, its
    eigenvectors and a Cholesky factor; ``vectors`` (6, M) the eigenvalues,
    right-hand sides and solutions; ``per_dof`` (3 + M, D) values of the
    free dofs, three per dof and then the free columns of J side by side
    (selectively damped least squares reads them there); ``columns`` (D,)
    the free columns' indices. Decompositions of
    S < M columns use the leading S x S blocks. The kernels index these
    arrays in place (no views), which keeps reference counting out of the loop.
    """

    matrices: np.ndarray
    vectors: np.ndarray
    per_dof: np.ndarray
    columns: np.ndarray


@numba.njit(cache=True)
def workspace(rows, dofs):
    """A :class:`Workspace` for a Jacobian of shape (rows, dofs)."""
    return Workspace(
        np.zeros((3, rows, rows)),
        np.zeros((6, rows)),
        np.zeros((3 + rows, dofs)),
        np.zeros(dofs, dtype=np.int64),
    )


@numba.njit(cache=True, inline="always")
def gram_matrix(jacobian, free, matrices, columns) -> int:
    """The smaller Gram matrix of the free columns ``J_F`` of J, in ``matrices[_GRAM]``.

    Parameters
    ----------
    jacobian : ndarray, shape (M, D)
    free : ndarray of bool, shape (D,)
    matrices : ndarray, shape (3, M, M)
        Output in the leading S x S block of ``matrices[_GRAM]``:
        ``J_F J_F^T`` when ``F >= M`` (S = M), else ``J_F^T J_F`` (S = F,
        rows and columns in ``columns`` order).
    columns : ndarray of int, shape (D,)
        Output when F < M: its first F entries are the free columns, in order.

    Returns
    -------
    size : int
        S; the decomposition is by columns when S < M.
    """
    m, n = jacobian.shape
    count = 0
    for j in range(n):
        if free[j]:
            count += 1
    if count >= m:
        for i in range(m):
            for k in range(i + 1):
                total = 0.0
                for j in range(n):
                    if free[j]:
                        total += jacobian[i, j] * jacobian[k, j]
                matrices[_GRAM, i, k] = total
                matrices[_GRAM, k, i] = total
        return m
    count = 0
    for j in range(n):
        if free[j]:
            columns[count] = j
            count += 1
    for a in range(count):
        for b in range(a + 1):
            total = 0.0
            for i in range(m):
                total += jacobian[i, columns[a]] * jacobian[i, columns[b]]
            matrices[_GRAM, a, b] = total
            matrices[_GRAM, b, a] = total
    return count


@numba.njit(cache=True, error_model="numpy")
def symmetric_eigen(matrices, vectors, size) -> None:
    """Eigen-decomposition ``G = Q diag(eigenvalues) Q^T`` by cyclic Jacobi rotations.

    Golub and Van Loan, section 8.5, on the leading ``size`` x ``size``
    block G of ``matrices[_GRAM]`` (overwritten); Q goes to
    ``matrices[_BASIS]`` (eigenvectors in columns), the eigenvalues
    (unsorted) to ``vectors[_VALUES]``. The sweeps stop when the sum of
    squares off the diagonal is below ``1e-30`` times that on it.
    """
    for i in range(size):
        for k in range(size):
            matrices[_BASIS, i, k] = 1.0 if i == k else 0.0
    for _ in range(_JACOBI_SWEEPS):
        off = 0.0
        scale = 0.0
        for i in range(size):
            scale += matrices[_GRAM, i, i] * matrices[_GRAM, i, i]
            for k in range(i + 1, size):
                off += matrices[_GRAM, i, k] * matrices[_GRAM, i, k]
        if off <= _JACOBI_TOLERANCE * scale:
            break
        for i in range(size - 1):
            for k in range(i + 1, size):
                gamma = matrices[_GRAM, i, k]
                if gamma == 0.0:
                    continue
                zeta = (matrices[_GRAM, k, k] - matrices[_GRAM, i, i]) / (2.0 * gamma)
                t = 1.0 / (abs(zeta) + np.sqrt(1.0 + zeta * zeta))
                if zeta < 0.0:
                    t = -t
                c = 1.0 / np.sqrt(1.0 + t * t)
                s = c * t
                for j in range(size):
                    a, b = matrices[_GRAM, i, j], matrices[_GRAM, k, j]
                    matrices[_GRAM, i, j] = c * a - s * b
                    matrices[_GRAM, k, j] = s * a + c * b
                for j in range(size):
                    a, b = matrices[_GRAM, j, i], matrices[_GRAM, j, k]
                    matrices[_GRAM, j, i] = c * a - s * b
                    matrices[_GRAM, j, k] = s * a + c * b
                    a, b = matrices[_BASIS, j, i], matrices[_BASIS, j, k]
                    matrices[_BASIS, j, i] = c * a - s * b
                    matrices[_BASIS, j, k] = s * a + c * b
    for i in range(size):
        vectors[_VALUES, i] = matrices[_GRAM, i, i]


@numba.njit(cache=True, error_model="numpy")
def tridiagonal_eigen(matrices, vectors, size) -> None:
    """Eigen-decomposition ``G = Q diag(values) Q^T`` of a symmetric matrix, by the QL method.

    Householder reduction to tridiagonal form ``G = Q T Q^T`` (Golub and
    Van Loan, algorithm 8.3.1, Q accumulated backwards) from the last row
    up, as EISPACK's ``tred2`` (the QL method deflates from the first row;
    reduced from the other end, the IK's Gram matrices took up to a quarter
    more QL iterations), then the QL algorithm with implicit shifts on T,
    its rotations applied to Q (``tql2``, as in the public domain JAMA
    library; section 8.3): for more than three rows about half the work of
    cyclic Jacobi. G is the leading ``size`` x ``size`` block of ``matrices[_GRAM]`` (not
    modified; the reduction works in ``matrices[_LOWER]`` on G scaled by a
    power of two, so any scale works alike); Q goes to
    ``matrices[_BASIS]`` (eigenvectors in columns), the eigenvalues
    (unsorted) to ``vectors[_VALUES]``; ``vectors[_SPARE]``,
    ``vectors[_SOLUTION]`` and ``vectors[_COLUMN]`` are work space.
    """
    n = size
    if n == 0:
        return
    # rows and columns in reverse order, scaled by a power of two (exactly) to a
    # largest entry in [0.5, 1)
    largest = 0.0
    for i in range(n):
        for j in range(n):
            largest = max(largest, abs(matrices[_GRAM, i, j]))
    exponent = math.frexp(largest)[1] if largest > 0.0 else 0
    factor = math.ldexp(1.0, -exponent)
    for i in range(n):
        for j in range(n):
            matrices[_LOWER, i, j] = matrices[_GRAM, n - 1 - i, n - 1 - j] * factor
    # Householder: H_k = I - beta v v^T zeroes A[k+2:, k]; v kept in A[k+1:, k]
    for k in range(n - 2):
        tail = 0.0
        for r in range(k + 2, n):
            tail += matrices[_LOWER, r, k] * matrices[_LOWER, r, k]
        head = matrices[_LOWER, k + 1, k]
        if tail == 0.0 or head * head + tail < _NEGLIGIBLE_SQUARE:
            vectors[_SPARE, k] = head
            vectors[_COLUMN, k] = 0.0
            continue
        alpha = np.sqrt(head * head + tail)
        if head < 0.0:
            alpha = -alpha
        # v = x + alpha e_1, beta = 2 / v.v = 1 / (alpha (alpha + head))
        matrices[_LOWER, k + 1, k] = head + alpha
        beta = 1.0 / (alpha * (alpha + head))
        vectors[_SPARE, k] = -alpha
        vectors[_COLUMN, k] = beta
        # p = beta A v, then w = p - (beta p.v / 2) v
        dot = 0.0
        for r in range(k + 1, n):
            value = 0.0
            for c in range(k + 1, n):
                value += matrices[_LOWER, r, c] * matrices[_LOWER, c, k]
            value *= beta
            vectors[_SOLUTION, r] = value
            dot += value * matrices[_LOWER, r, k]
        half = 0.5 * beta * dot
        for r in range(k + 1, n):
            vectors[_SOLUTION, r] -= half * matrices[_LOWER, r, k]
        for r in range(k + 1, n):
            vr, wr = matrices[_LOWER, r, k], vectors[_SOLUTION, r]
            for c in range(k + 1, r + 1):
                value = (
                    matrices[_LOWER, r, c]
                    - vr * vectors[_SOLUTION, c]
                    - wr * matrices[_LOWER, c, k]
                )
                matrices[_LOWER, r, c] = value
                matrices[_LOWER, c, r] = value
    for i in range(n):
        vectors[_VALUES, i] = matrices[_LOWER, i, i]
    if n > 1:
        vectors[_SPARE, n - 2] = matrices[_LOWER, n - 1, n - 2]
    vectors[_SPARE, n - 1] = 0.0
    # Q = H_0 H_1 ... H_{n-3}, accumulated backwards
    for i in range(n):
        for j in range(n):
            matrices[_BASIS, i, j] = 1.0 if i == j else 0.0
    for k in range(n - 3, -1, -1):
        beta = vectors[_COLUMN, k]
        if beta == 0.0:
            continue
        for j in range(k + 1, n):
            value = 0.0
            for r in range(k + 1, n):
                value += matrices[_LOWER, r, k] * matrices[_BASIS, r, j]
            value *= beta
            for r in range(k + 1, n):
                matrices[_BASIS, r, j] -= value * matrices[_LOWER, r, k]
    # the rows and columns back in order (T and Q turned end for end)
    for i in range(n // 2):
        k = n - 1 - i
        vectors[_VALUES, i], vectors[_VALUES, k] = vectors[_VALUES, k], vectors[_VALUES, i]
    for i in range((n - 1) // 2):
        k = n - 2 - i
        vectors[_SPARE, i], vectors[_SPARE, k] = vectors[_SPARE, k], vectors[_SPARE, i]
    for flat in range(n * n // 2):
        i, j = flat // n, flat % n
        k, m = n - 1 - i, n - 1 - j
        matrices[_BASIS, i, j], matrices[_BASIS, k, m] = (
            matrices[_BASIS, k, m],
            matrices[_BASIS, i, j],
        )
    # tql2: the QL iterations on the tridiagonal d (diagonal), e (off-diagonal)
    f = 0.0
    norm = 0.0
    for low in range(n):
        norm = max(norm, abs(vectors[_VALUES, low]) + abs(vectors[_SPARE, low]))
        high = low
        while high < n - 1:
            if abs(vectors[_SPARE, high]) <= _EPSILON * norm:
                break
            high += 1
        if high > low:
            for _ in range(_QL_ITERATIONS):
                g = vectors[_VALUES, low]
                p = (vectors[_VALUES, low + 1] - g) / (2.0 * vectors[_SPARE, low])
                r = np.sqrt(p * p + 1.0)
                if p < 0:
                    r = -r
                vectors[_VALUES, low] = vectors[_SPARE, low] / (p + r)
                vectors[_VALUES, low + 1] = vectors[_SPARE, low] * (p + r)
                dl1 = vectors[_VALUES, low + 1]
                h = g - vectors[_VALUES, low]
                for i in range(low + 2, n):
                    vectors[_VALUES, i] -= h
                f += h
                p = vectors[_VALUES, high]
                c = 1.0
                c2 = c
                c3 = c
                el1 = vectors[_SPARE, low + 1]
                s = 0.0
                s2 = 0.0
                for i in range(high - 1, low - 1, -1):
                    c3 = c2
                    c2 = c
                    s2 = s
                    g = c * vectors[_SPARE, i]
                    h = c * p
                    r = np.sqrt(p * p + vectors[_SPARE, i] * vectors[_SPARE, i])
                    vectors[_SPARE, i + 1] = s * r
                    # c d_i - s g with the division by r last, off the square root's path
                    after = (p * vectors[_VALUES, i] - vectors[_SPARE, i] * g) / r
                    s = vectors[_SPARE, i] / r
                    c = p / r
                    p = after
                    vectors[_VALUES, i + 1] = h + s * (c * g + s * vectors[_VALUES, i])
                    for k in range(n):
                        h = matrices[_BASIS, k, i + 1]
                        matrices[_BASIS, k, i + 1] = s * matrices[_BASIS, k, i] + c * h
                        matrices[_BASIS, k, i] = c * matrices[_BASIS, k, i] - s * h
                p = -s * s2 * c3 * el1 * vectors[_SPARE, low] / dl1
                vectors[_SPARE, low] = s * p
                vectors[_VALUES, low] = c * p
                if not abs(vectors[_SPARE, low]) > _EPSILON * norm:
                    break
        vectors[_VALUES, low] = vectors[_VALUES, low] + f
        vectors[_SPARE, low] = 0.0
    for i in range(n):
        vectors[_VALUES, i] = math.ldexp(vectors[_VALUES, i], exponent)


@numba.njit(cache=True, inline="always")
def decompose(jacobian, free, matrices, vectors, columns):
    """Singular values and vectors of the free columns ``J_F``, from their smaller Gram matrix.

    The Gram matrix (:func:`gram_matrix`) is diagonalised by cyclic Jacobi
    (:func:`symmetric_eigen`) up to three rows and by the QL method
    (:func:`tridiagonal_eigen`) beyond; ``vectors[_VALUES]`` then holds the
    squared singular values (unsorted) and ``matrices[_BASIS]`` the vectors:
    U of ``J_F J_F^T = U S^2 U^T``, or V of ``J_F^T J_F = V S^2 V^T`` (rows
    in ``columns`` order) when there are fewer free columns than rows.

    Returns
    -------
    size : int
        The number of singular values S, min(M, F); by columns when S < M.
    largest : float
        The largest squared singular value.
    """
    size = gram_matrix(jacobian, free, matrices, columns)
    return size, _diagonalise(matrices, vectors, size)


@numba.njit(cache=True, inline="always")
def _diagonalise(matrices, vectors, size) -> float:
    """The eigen-decomposition of :func:`decompose`; returns the largest eigenvalue."""
    if size > 3:
        tridiagonal_eigen(matrices, vectors, size)
    else:
        symmetric_eigen(matrices, vectors, size)
    largest = 0.0
    for i in range(size):
        largest = max(largest, vectors[_VALUES, i])
    return largest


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
    _right_side(jacobian, columns, size, displacement, vectors)
    solved = m > 3 and cholesky_solve(matrices, vectors, size, damping)
    largest = 0.0 if solved else _diagonalise(matrices, vectors, size)
    if not solved:
        for j in range(size):
            vectors[_SOLUTION, j] = 0.0
        for i in range(size):
            squared = vectors[_VALUES, i]
            if damping == 0.0:
                if not squared > PINV_RCOND * PINV_RCOND * largest:
                    continue
            else:
                squared = max(squared, 0.0) + damping * damping
            projection = 0.0
            for j in range(size):
                projection += matrices[_BASIS, j, i] * vectors[_RIGHT, j]
            for j in range(size):
                vectors[_SOLUTION, j] += matrices[_BASIS, j, i] * projection / squared
    if size < m:
        out[:] = 0.0
        for a in range(size):
            out[columns[a]] = vectors[_SOLUTION, a]
        return
    transpose_times(jacobian, free, vectors, _SOLUTION, out)


@numba.njit(cache=True, inline="always")
def transpose_times(jacobian, free, vectors, row, out) -> None:
    """``out = J_F^T x``: ``J[:, j] . x`` for the free dofs j, 0 for the others.

    x is ``vectors[row]`` (shape (M,)), ``out`` has shape (D,).
    """
    m, n = jacobian.shape
    for j in range(n):
        value = 0.0
        if free[j]:
            for i in range(m):
                value += jacobian[i, j] * vectors[row, i]
        out[j] = value


@numba.njit(cache=True, inline="always")
def _right_side(jacobian, columns, size, displacement, vectors) -> None:
    """``vectors[_RIGHT]``: d, or ``J_F^T d`` over the first ``size`` ``columns`` when size < M."""
    m = jacobian.shape[0]
    if size < m:
        for a in range(size):
            value = 0.0
            for i in range(m):
                value += jacobian[i, columns[a]] * displacement[i]
            vectors[_RIGHT, a] = value
    else:
        for i in range(m):
            vectors[_RIGHT, i] = displacement[i]


@numba.njit(cache=True, inline="always")
def cholesky_solve(matrices, vectors, size, damping) -> bool:
    """``x = (G + damping^2 I)^-1 r`` by Cholesky, when that is well conditioned.

    G is the leading ``size`` block of ``matrices[_GRAM]`` (symmetric positive
    semi-definite, not modified), r ``vectors[_RIGHT]``; x goes to
    ``vectors[_SOLUTION]``, the factor L to ``matrices[_LOWER]``. Returns
    False, leaving x undefined, when the factorisation fails or its condition
    bound ``trace · |L^-1|_F^2`` (at least the condition number of
    ``G + damping^2 I``) exceeds :data:`CHOLESKY_CONDITION`.
    """
    trace, inverse_norm = cholesky_factor(matrices, vectors, size, damping)
    if not trace * inverse_norm <= CHOLESKY_CONDITION:
        return False
    cholesky_substitute(matrices, _LOWER, vectors, _RIGHT, _SOLUTION, size)
    return True


@numba.njit(cache=True, inline="always")
def cholesky_factor(matrices, vectors, size, damping):
    """The Cholesky factor L of ``G + damping^2 I`` (as :func:`cholesky_solve`).

    Returns
    -------
    trace : float
        The trace of ``G + damping^2 I``.
    inverse_norm : float
        ``|L^-1|_F^2``, the trace of ``(G + damping^2 I)^-1``; infinite when
        the factorisation fails (the matrix is not positive definite).
    """
    lower = _LOWER
    trace = 0.0
    for i in range(size):
        trace += matrices[_GRAM, i, i] + damping * damping
        for k in range(i + 1):
            value = matrices[_GRAM, i, k] + (damping * damping if i == k else 0.0)
            for j in range(k):
                value -= matrices[lower, i, j] * matrices[lower, k, j]
            if i == k:
                if not value > 0.0:
                    return trace, np.inf
                matrices[lower, i, i] = np.sqrt(value)
            else:
                matrices[lower, i, k] = value / matrices[lower, k, k]
    # |L^-1|_F^2, column by column of the inverse
    inverse_norm = 0.0
    for c in range(size):
        for i in range(c, size):
            value = 1.0 if i == c else 0.0
            for j in range(c, i):
                value -= matrices[lower, i, j] * vectors[_COLUMN, j]
            vectors[_COLUMN, i] = value / matrices[lower, i, i]
            inverse_norm += vectors[_COLUMN, i] * vectors[_COLUMN, i]
    return trace, inverse_norm


@numba.njit(cache=True, inline="always")
def cholesky_substitute(matrices, factor, vectors, right, solution, size) -> None:
    """``x = (L L^T)^-1 r`` by forward and back substitution.

    L is the lower triangle of the leading ``size`` block of
    ``matrices[factor]`` (from :func:`cholesky_factor`: ``_LOWER``), r is
    ``vectors[right]``, x goes to ``vectors[solution]`` (which may be r).
    """
    for i in range(size):
        value = vectors[right, i]
        for j in range(i):
            value -= matrices[factor, i, j] * vectors[solution, j]
        vectors[solution, i] = value / matrices[factor, i, i]
    for i in range(size - 1, -1, -1):
        value = vectors[solution, i]
        for j in range(i + 1, size):
            value -= matrices[factor, j, i] * vectors[solution, j]
        vectors[solution, i] = value / matrices[factor, i, i]


@numba.njit(cache=True, inline="always")
def held_update(
    jacobian, free, held, residual, trace, inverse_norm, matrices, vectors, per_dof, columns, out
) -> bool:
    """Least squares angle changes of the free dofs from the factor of the dofs not held.

    Clamp-and-resolve (:func:`kinematics.ik.kernel._clamp_and_resolve`) solves
    ``(J_F J_F^T + lambda^2 I) x = r`` for shrinking free sets F. When the
    dofs it took out in the last iteration (``held``) are taken out again,
    every F holds all dofs not held (R), and one Cholesky factor of
    ``A = J_R J_R^T + lambda^2 I`` (:func:`cholesky_factor`, with its
    ``trace`` and ``inverse_norm``, in ``matrices[_LOWER]``) serves every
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
        vectors[_RIGHT, i] = residual[i]
    cholesky_substitute(matrices, _LOWER, vectors, _RIGHT, _SOLUTION, m)
    for i in range(m):
        vectors[_LEFT, i] = vectors[_SOLUTION, i]
    if size > 0:
        # Y = A^-1 C, side by side in per_dof[_PACKED:]
        for a in range(size):
            for i in range(m):
                vectors[_RIGHT, i] = jacobian[i, columns[a]]
            cholesky_substitute(matrices, _LOWER, vectors, _RIGHT, _SOLUTION, m)
            for i in range(m):
                per_dof[_PACKED + i, a] = vectors[_SOLUTION, i]
        # K = I + C^T Y (S x S, eigenvalues >= 1) factored in place in matrices[_BASIS],
        # then w = K^-1 C^T z in vectors[_SPARE]
        for a in range(size):
            for b in range(a + 1):
                value = 1.0 if a == b else 0.0
                for i in range(m):
                    value += jacobian[i, columns[a]] * per_dof[_PACKED + i, b]
                for k in range(b):
                    value -= matrices[_BASIS, a, k] * matrices[_BASIS, b, k]
                if a == b:
                    matrices[_BASIS, a, a] = np.sqrt(value)
                else:
                    matrices[_BASIS, a, b] = value / matrices[_BASIS, b, b]
        for a in range(size):
            value = 0.0
            for i in range(m):
                value += jacobian[i, columns[a]] * vectors[_LEFT, i]
            vectors[_SPARE, a] = value
        cholesky_substitute(matrices, _BASIS, vectors, _SPARE, _SPARE, size)
        for i in range(m):
            value = vectors[_LEFT, i]
            for a in range(size):
                value -= per_dof[_PACKED + i, a] * vectors[_SPARE, a]
            vectors[_LEFT, i] = value
    transpose_times(jacobian, free, vectors, _LEFT, out)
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
    columns are first copied side by side into ``per_dof[_PACKED:]``, which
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
            per_dof[_PACKED + r, a] = jacobian[r, columns[a]]
    if count >= m:
        for i in range(m):
            for k in range(i + 1):
                total = 0.0
                for a in range(count):
                    total += per_dof[_PACKED + i, a] * per_dof[_PACKED + k, a]
                matrices[_GRAM, i, k] = total
                matrices[_GRAM, k, i] = total
        size = m
        largest = _diagonalise(matrices, vectors, m)
    else:
        size, largest = decompose(jacobian, free, matrices, vectors, columns)
    by_columns = size < m
    for a in range(count):
        value = 0.0
        for t in range(m // 3):
            value += np.sqrt(
                per_dof[_PACKED + 3 * t, a] ** 2
                + per_dof[_PACKED + 3 * t + 1, a] ** 2
                + per_dof[_PACKED + 3 * t + 2, a] ** 2
            )
        per_dof[_NORMS, a] = value
        per_dof[_TOTAL, a] = 0.0
    for i in range(size):
        squared = vectors[_VALUES, i]
        if not squared > PINV_RCOND * PINV_RCOND * largest:
            continue
        sigma = np.sqrt(squared)
        # u_i in vectors[_LEFT]
        for r in range(m):
            if by_columns:
                value = 0.0
                for a in range(count):
                    value += per_dof[_PACKED + r, a] * matrices[_BASIS, a, i]
                vectors[_LEFT, r] = value / sigma
            else:
                vectors[_LEFT, r] = matrices[_BASIS, r, i]
        projection = 0.0
        for r in range(m):
            projection += vectors[_LEFT, r] * displacement[r]
        spread = 0.0
        for t in range(m // 3):
            spread += np.sqrt(
                vectors[_LEFT, 3 * t] ** 2
                + vectors[_LEFT, 3 * t + 1] ** 2
                + vectors[_LEFT, 3 * t + 2] ** 2
            )
        # v_i in per_dof[_TERM]: (u_i . J[:, j]) / sigma_i, a row at a time
        for a in range(count):
            per_dof[_TERM, a] = matrices[_BASIS, a, i] if by_columns else 0.0
        if not by_columns:
            for r in range(m):
                weight = vectors[_LEFT, r]
                for a in range(count):
                    per_dof[_TERM, a] += weight * per_dof[_PACKED + r, a]
            for a in range(count):
                per_dof[_TERM, a] /= sigma
        motion = 0.0
        biggest = 0.0
        for a in range(count):
            value = per_dof[_TERM, a]
            motion += abs(value) * per_dof[_NORMS, a]
            per_dof[_TERM, a] = projection * value / sigma
            biggest = max(biggest, abs(per_dof[_TERM, a]))
        motion /= sigma
        bound = SDLS_MAX_ANGLE * min(1.0, spread / motion) if motion > 0.0 else SDLS_MAX_ANGLE
        shrink = bound / biggest if biggest > bound else 1.0
        for a in range(count):
            per_dof[_TOTAL, a] += shrink * per_dof[_TERM, a]
    biggest = 0.0
    for a in range(count):
        biggest = max(biggest, abs(per_dof[_TOTAL, a]))
    scale = SDLS_MAX_ANGLE / biggest if biggest > SDLS_MAX_ANGLE else 1.0
    out[:] = 0.0
    for a in range(count):
        out[columns[a]] = per_dof[_TOTAL, a] * scale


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

    Each dof k turns by a fraction of the angle ``phi`` about its axis a_k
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
    ``phi = atan2(sum f a.(u x w), sum f u_perp . w_perp)``. The fraction
    is ``step`` for the position terms and 1 for the orientation terms,
    blended by their pulls on the dof (the lengths ``P`` and ``O`` of the
    (sine, cosine) sums of each kind): ``step + (1 - step) O / (P + O)``.
    So position-only targets turn by ``step · phi``, and a dof that mostly
    turns an oriented effector (its own bones, short lever arms) takes
    nearly its whole best angle: at a small step a fixed fraction of a
    compromise between position and orientation crawls (CCD reached 9 of
    40 oriented targets in 1000 iterations at step 0.1 that way, all 40
    with the blend). The new angle is clamped to ``[lower, upper]`` and the
    moved points and rotations are turned by the angle actually applied
    (Rodrigues' formula).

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
        :data:`kinematics.ik.target.KEEP_CODES` codes, or ``FREE``.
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
        Fraction of the best angle taken for the position terms (above).
    """
    count = points.shape[0]
    u = np.empty(3)
    w = np.empty(3)
    turn = np.empty(3)
    for k in sweep_order:
        ax, ay, az = axes[k, 0], axes[k, 1], axes[k, 2]
        sine = 0.0
        cosine = 0.0
        turn_sine = 0.0
        turn_cosine = 0.0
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
                turn_sine += more_sine
                turn_cosine += more_cosine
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
                turn_sine += more_sine
                turn_cosine += more_cosine
        # the orientation terms' share of the pull on this dof is taken whole
        position_pull = np.sqrt(sine * sine + cosine * cosine)
        turn_pull = np.sqrt(turn_sine * turn_sine + turn_cosine * turn_cosine)
        sine += turn_sine
        cosine += turn_cosine
        if sine == 0.0 and cosine == 0.0:
            continue
        fraction = step
        if turn_pull > 0.0:
            fraction += (1.0 - step) * turn_pull / (position_pull + turn_pull)
        new = min(max(theta[k] + fraction * np.arctan2(sine, cosine), lower[k]), upper[k])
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
