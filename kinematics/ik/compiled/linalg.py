"""Dense linear algebra of the Jacobian step rules: Gram matrices, eigen and Cholesky.

J has few rows (3 per target, 3 more per oriented one) and many columns, so
the singular value decomposition ``J_F = U S V^T`` of its free columns is
taken from the smaller symmetric Gram matrix (:func:`gram_matrix`):
``J_F J_F^T = U S^2 U^T``, or ``J_F^T J_F = V S^2 V^T`` when fewer dofs are
free than there are rows (the later passes of clamp-and-resolve, where most
dofs sit on their limits). Up to three rows it is diagonalised by cyclic
Jacobi rotations (Golub and Van Loan, "Matrix Computations", section 8.5,
:func:`symmetric_eigen`), beyond by Householder tridiagonalisation and the
implicit QL method (section 8.3, :func:`tridiagonal_eigen`), half the work
at six rows; :func:`decompose` does both steps. Singular values down to
about 1e-7 of the largest are resolved. Well-conditioned systems
``(G + lambda^2 I) x = r`` are solved by a Cholesky factor instead
(:func:`cholesky_solve`), with a guaranteed bound on the condition number,
``trace · |L^-1|_F^2``.

Everything works in the arrays of a :class:`Workspace`, allocated once per
solve; its slots are named below (:data:`GRAM` ...), and a function that
gives a slot another meaning names it too. All kernels are compiled with
numba (cached on disk) and never divide by zero.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba
import numpy as np

CHOLESKY_CONDITION = 1e10
"""Largest condition bound of ``J J^T + lambda^2 I`` solved by its Cholesky factor."""

_JACOBI_TOLERANCE = 1e-30
_JACOBI_SWEEPS = 30
_QL_ITERATIONS = 60
_EPSILON = float(np.finfo(np.float64).eps)
_NEGLIGIBLE_SQUARE = 1e-290
"""Below the subdiagonal, a column of squared norm under this (entries under 1e-145 of the
largest) is left as it is by the Householder reduction: its reflection would overflow."""

# The slots of a Workspace. matrices (3, M, M):
GRAM = 0
"""``matrices[GRAM]``: the Gram matrix G of the free columns (:func:`gram_matrix`)."""
BASIS = 1
"""``matrices[BASIS]``: the eigenvectors Q of G, in columns."""
LOWER = 2
"""``matrices[LOWER]``: a Cholesky factor L (:func:`cholesky_factor`)."""
# vectors (6, M):
VALUES = 0
"""``vectors[VALUES]``: the eigenvalues of G, unsorted."""
SPARE = 1
"""``vectors[SPARE]``: work space of the function at hand (it names its use)."""
RIGHT = 2
"""``vectors[RIGHT]``: the right-hand side r of a solve."""
SOLUTION = 3
"""``vectors[SOLUTION]``: the solution x of a solve."""
LEFT = 4
"""``vectors[LEFT]``: a vector of the rows kept across solves (a left singular vector,
or an intermediate solution)."""
COLUMN = 5
"""``vectors[COLUMN]``: work space of the function at hand (it names its use)."""
# per_dof (3 + M, D):
NORMS = 0
"""``per_dof[NORMS]``: a value per free dof (selectively damped least squares: column norms)."""
TERM = 1
"""``per_dof[TERM]``: a value per free dof (selectively damped least squares: one term)."""
TOTAL = 2
"""``per_dof[TOTAL]``: a value per free dof (selectively damped least squares: the sum)."""
PACKED = 3
"""``per_dof[PACKED + i]``, i < M: row i of M-row columns side by side, one per free dof."""

# What tridiagonal_eigen and cholesky_factor keep in the work slots:
_OFF_DIAGONAL = SPARE
"""The off-diagonal e of the tridiagonal T."""
_REFLECTED = SOLUTION
"""The vector ``w = p - (beta p.v / 2) v`` of a Householder step."""
_BETAS = COLUMN
"""The factors beta of the Householder reflections."""
_REDUCED = LOWER
"""The scaled, reversed copy of G the Householder reduction works on."""
_INVERSE_COLUMN = COLUMN
"""A column of ``L^-1`` (:func:`cholesky_factor`)."""


class Workspace(NamedTuple):
    """Arrays the Jacobian rules work in, allocated once per solve (:func:`workspace`).

    For M rows and D dofs: ``matrices`` (3, M, M) holds the Gram matrix, its
    eigenvectors and a Cholesky factor (slots :data:`GRAM`, :data:`BASIS`,
    :data:`LOWER`); ``vectors`` (6, M) the eigenvalues, right-hand sides and
    solutions (:data:`VALUES` to :data:`COLUMN`); ``per_dof`` (3 + M, D)
    values of the free dofs, three per dof (:data:`NORMS`, :data:`TERM`,
    :data:`TOTAL`) and then M-row columns side by side (:data:`PACKED`);
    ``columns`` (D,) the free columns' indices. Decompositions of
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
    """The smaller Gram matrix of the free columns ``J_F`` of J, in ``matrices[GRAM]``.

    Parameters
    ----------
    jacobian : ndarray, shape (M, D)
    free : ndarray of bool, shape (D,)
    matrices : ndarray, shape (3, M, M)
        Output in the leading S x S block of ``matrices[GRAM]``:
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
                matrices[GRAM, i, k] = total
                matrices[GRAM, k, i] = total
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
            matrices[GRAM, a, b] = total
            matrices[GRAM, b, a] = total
    return count


@numba.njit(cache=True, error_model="numpy")
def symmetric_eigen(matrices, vectors, size) -> None:
    """Eigen-decomposition ``G = Q diag(eigenvalues) Q^T`` by cyclic Jacobi rotations.

    Golub and Van Loan, section 8.5, on the leading ``size`` x ``size``
    block G of ``matrices[GRAM]`` (overwritten); Q goes to
    ``matrices[BASIS]`` (eigenvectors in columns), the eigenvalues
    (unsorted) to ``vectors[VALUES]``. The sweeps stop when the sum of
    squares off the diagonal is below ``1e-30`` times that on it.
    """
    for i in range(size):
        for k in range(size):
            matrices[BASIS, i, k] = 1.0 if i == k else 0.0
    for _ in range(_JACOBI_SWEEPS):
        off = 0.0
        scale = 0.0
        for i in range(size):
            scale += matrices[GRAM, i, i] * matrices[GRAM, i, i]
            for k in range(i + 1, size):
                off += matrices[GRAM, i, k] * matrices[GRAM, i, k]
        if off <= _JACOBI_TOLERANCE * scale:
            break
        for i in range(size - 1):
            for k in range(i + 1, size):
                gamma = matrices[GRAM, i, k]
                if gamma == 0.0:
                    continue
                zeta = (matrices[GRAM, k, k] - matrices[GRAM, i, i]) / (2.0 * gamma)
                t = 1.0 / (abs(zeta) + np.sqrt(1.0 + zeta * zeta))
                if zeta < 0.0:
                    t = -t
                c = 1.0 / np.sqrt(1.0 + t * t)
                s = c * t
                for j in range(size):
                    a, b = matrices[GRAM, i, j], matrices[GRAM, k, j]
                    matrices[GRAM, i, j] = c * a - s * b
                    matrices[GRAM, k, j] = s * a + c * b
                for j in range(size):
                    a, b = matrices[GRAM, j, i], matrices[GRAM, j, k]
                    matrices[GRAM, j, i] = c * a - s * b
                    matrices[GRAM, j, k] = s * a + c * b
                    a, b = matrices[BASIS, j, i], matrices[BASIS, j, k]
                    matrices[BASIS, j, i] = c * a - s * b
                    matrices[BASIS, j, k] = s * a + c * b
    for i in range(size):
        vectors[VALUES, i] = matrices[GRAM, i, i]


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
    cyclic Jacobi. G is the leading ``size`` x ``size`` block of ``matrices[GRAM]`` (not
    modified; the reduction works in ``matrices[_REDUCED]`` on G scaled by a
    power of two, so any scale works alike); Q goes to
    ``matrices[BASIS]`` (eigenvectors in columns), the eigenvalues
    (unsorted) to ``vectors[VALUES]``; ``vectors[_OFF_DIAGONAL]``,
    ``vectors[_REFLECTED]`` and ``vectors[_BETAS]`` are work space.
    """
    n = size
    if n == 0:
        return
    # rows and columns in reverse order, scaled by a power of two (exactly) to a
    # largest entry in [0.5, 1)
    largest = 0.0
    for i in range(n):
        for j in range(n):
            largest = max(largest, abs(matrices[GRAM, i, j]))
    exponent = math.frexp(largest)[1] if largest > 0.0 else 0
    factor = math.ldexp(1.0, -exponent)
    for i in range(n):
        for j in range(n):
            matrices[_REDUCED, i, j] = matrices[GRAM, n - 1 - i, n - 1 - j] * factor
    # Householder: H_k = I - beta v v^T zeroes A[k+2:, k]; v kept in A[k+1:, k]
    for k in range(n - 2):
        tail = 0.0
        for r in range(k + 2, n):
            tail += matrices[_REDUCED, r, k] * matrices[_REDUCED, r, k]
        head = matrices[_REDUCED, k + 1, k]
        if tail == 0.0 or head * head + tail < _NEGLIGIBLE_SQUARE:
            vectors[_OFF_DIAGONAL, k] = head
            vectors[_BETAS, k] = 0.0
            continue
        alpha = np.sqrt(head * head + tail)
        if head < 0.0:
            alpha = -alpha
        # v = x + alpha e_1, beta = 2 / v.v = 1 / (alpha (alpha + head))
        matrices[_REDUCED, k + 1, k] = head + alpha
        beta = 1.0 / (alpha * (alpha + head))
        vectors[_OFF_DIAGONAL, k] = -alpha
        vectors[_BETAS, k] = beta
        # p = beta A v, then w = p - (beta p.v / 2) v
        dot = 0.0
        for r in range(k + 1, n):
            value = 0.0
            for c in range(k + 1, n):
                value += matrices[_REDUCED, r, c] * matrices[_REDUCED, c, k]
            value *= beta
            vectors[_REFLECTED, r] = value
            dot += value * matrices[_REDUCED, r, k]
        half = 0.5 * beta * dot
        for r in range(k + 1, n):
            vectors[_REFLECTED, r] -= half * matrices[_REDUCED, r, k]
        for r in range(k + 1, n):
            vr, wr = matrices[_REDUCED, r, k], vectors[_REFLECTED, r]
            for c in range(k + 1, r + 1):
                value = (
                    matrices[_REDUCED, r, c]
                    - vr * vectors[_REFLECTED, c]
                    - wr * matrices[_REDUCED, c, k]
                )
                matrices[_REDUCED, r, c] = value
                matrices[_REDUCED, c, r] = value
    for i in range(n):
        vectors[VALUES, i] = matrices[_REDUCED, i, i]
    if n > 1:
        vectors[_OFF_DIAGONAL, n - 2] = matrices[_REDUCED, n - 1, n - 2]
    vectors[_OFF_DIAGONAL, n - 1] = 0.0
    # Q = H_0 H_1 ... H_{n-3}, accumulated backwards
    for i in range(n):
        for j in range(n):
            matrices[BASIS, i, j] = 1.0 if i == j else 0.0
    for k in range(n - 3, -1, -1):
        beta = vectors[_BETAS, k]
        if beta == 0.0:
            continue
        for j in range(k + 1, n):
            value = 0.0
            for r in range(k + 1, n):
                value += matrices[_REDUCED, r, k] * matrices[BASIS, r, j]
            value *= beta
            for r in range(k + 1, n):
                matrices[BASIS, r, j] -= value * matrices[_REDUCED, r, k]
    # the rows and columns back in order (T and Q turned end for end)
    for i in range(n // 2):
        k = n - 1 - i
        vectors[VALUES, i], vectors[VALUES, k] = vectors[VALUES, k], vectors[VALUES, i]
    for i in range((n - 1) // 2):
        k = n - 2 - i
        vectors[_OFF_DIAGONAL, i], vectors[_OFF_DIAGONAL, k] = (
            vectors[_OFF_DIAGONAL, k],
            vectors[_OFF_DIAGONAL, i],
        )
    for flat in range(n * n // 2):
        i, j = flat // n, flat % n
        k, m = n - 1 - i, n - 1 - j
        matrices[BASIS, i, j], matrices[BASIS, k, m] = (
            matrices[BASIS, k, m],
            matrices[BASIS, i, j],
        )
    # tql2: the QL iterations on the tridiagonal d (diagonal), e (off-diagonal)
    f = 0.0
    norm = 0.0
    for low in range(n):
        norm = max(norm, abs(vectors[VALUES, low]) + abs(vectors[_OFF_DIAGONAL, low]))
        high = low
        while high < n - 1:
            if abs(vectors[_OFF_DIAGONAL, high]) <= _EPSILON * norm:
                break
            high += 1
        if high > low:
            for _ in range(_QL_ITERATIONS):
                g = vectors[VALUES, low]
                p = (vectors[VALUES, low + 1] - g) / (2.0 * vectors[_OFF_DIAGONAL, low])
                r = np.sqrt(p * p + 1.0)
                if p < 0:
                    r = -r
                vectors[VALUES, low] = vectors[_OFF_DIAGONAL, low] / (p + r)
                vectors[VALUES, low + 1] = vectors[_OFF_DIAGONAL, low] * (p + r)
                dl1 = vectors[VALUES, low + 1]
                h = g - vectors[VALUES, low]
                for i in range(low + 2, n):
                    vectors[VALUES, i] -= h
                f += h
                p = vectors[VALUES, high]
                c = 1.0
                c2 = c
                c3 = c
                el1 = vectors[_OFF_DIAGONAL, low + 1]
                s = 0.0
                s2 = 0.0
                for i in range(high - 1, low - 1, -1):
                    c3 = c2
                    c2 = c
                    s2 = s
                    g = c * vectors[_OFF_DIAGONAL, i]
                    h = c * p
                    r = np.sqrt(p * p + vectors[_OFF_DIAGONAL, i] * vectors[_OFF_DIAGONAL, i])
                    vectors[_OFF_DIAGONAL, i + 1] = s * r
                    # c d_i - s g with the division by r last, off the square root's path
                    after = (p * vectors[VALUES, i] - vectors[_OFF_DIAGONAL, i] * g) / r
                    s = vectors[_OFF_DIAGONAL, i] / r
                    c = p / r
                    p = after
                    vectors[VALUES, i + 1] = h + s * (c * g + s * vectors[VALUES, i])
                    for k in range(n):
                        h = matrices[BASIS, k, i + 1]
                        matrices[BASIS, k, i + 1] = s * matrices[BASIS, k, i] + c * h
                        matrices[BASIS, k, i] = c * matrices[BASIS, k, i] - s * h
                p = -s * s2 * c3 * el1 * vectors[_OFF_DIAGONAL, low] / dl1
                vectors[_OFF_DIAGONAL, low] = s * p
                vectors[VALUES, low] = c * p
                if not abs(vectors[_OFF_DIAGONAL, low]) > _EPSILON * norm:
                    break
        vectors[VALUES, low] = vectors[VALUES, low] + f
        vectors[_OFF_DIAGONAL, low] = 0.0
    for i in range(n):
        vectors[VALUES, i] = math.ldexp(vectors[VALUES, i], exponent)


@numba.njit(cache=True, inline="always")
def decompose(jacobian, free, matrices, vectors, columns):
    """Singular values and vectors of the free columns ``J_F``, from their smaller Gram matrix.

    The Gram matrix (:func:`gram_matrix`) is diagonalised by cyclic Jacobi
    (:func:`symmetric_eigen`) up to three rows and by the QL method
    (:func:`tridiagonal_eigen`) beyond; ``vectors[VALUES]`` then holds the
    squared singular values (unsorted) and ``matrices[BASIS]`` the vectors:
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
    return size, diagonalise(matrices, vectors, size)


@numba.njit(cache=True, inline="always")
def diagonalise(matrices, vectors, size) -> float:
    """The eigen-decomposition of :func:`decompose`; returns the largest eigenvalue."""
    if size > 3:
        tridiagonal_eigen(matrices, vectors, size)
    else:
        symmetric_eigen(matrices, vectors, size)
    largest = 0.0
    for i in range(size):
        largest = max(largest, vectors[VALUES, i])
    return largest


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
def right_side(jacobian, columns, size, displacement, vectors) -> None:
    """``vectors[RIGHT]``: d, or ``J_F^T d`` over the first ``size`` ``columns`` when size < M."""
    m = jacobian.shape[0]
    if size < m:
        for a in range(size):
            value = 0.0
            for i in range(m):
                value += jacobian[i, columns[a]] * displacement[i]
            vectors[RIGHT, a] = value
    else:
        for i in range(m):
            vectors[RIGHT, i] = displacement[i]


@numba.njit(cache=True, inline="always")
def cholesky_solve(matrices, vectors, size, damping) -> bool:
    """``x = (G + damping^2 I)^-1 r`` by Cholesky, when that is well conditioned.

    G is the leading ``size`` block of ``matrices[GRAM]`` (symmetric positive
    semi-definite, not modified), r ``vectors[RIGHT]``; x goes to
    ``vectors[SOLUTION]``, the factor L to ``matrices[LOWER]``. Returns
    False, leaving x undefined, when the factorisation fails or its condition
    bound ``trace · |L^-1|_F^2`` (at least the condition number of
    ``G + damping^2 I``) exceeds :data:`CHOLESKY_CONDITION`.
    """
    trace, inverse_norm = cholesky_factor(matrices, vectors, size, damping)
    if not trace * inverse_norm <= CHOLESKY_CONDITION:
        return False
    cholesky_substitute(matrices, LOWER, vectors, RIGHT, SOLUTION, size)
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
    trace = 0.0
    for i in range(size):
        trace += matrices[GRAM, i, i] + damping * damping
        for k in range(i + 1):
            value = matrices[GRAM, i, k] + (damping * damping if i == k else 0.0)
            for j in range(k):
                value -= matrices[LOWER, i, j] * matrices[LOWER, k, j]
            if i == k:
                if not value > 0.0:
                    return trace, np.inf
                matrices[LOWER, i, i] = np.sqrt(value)
            else:
                matrices[LOWER, i, k] = value / matrices[LOWER, k, k]
    # |L^-1|_F^2, column by column of the inverse
    inverse_norm = 0.0
    for c in range(size):
        for i in range(c, size):
            value = 1.0 if i == c else 0.0
            for j in range(c, i):
                value -= matrices[LOWER, i, j] * vectors[_INVERSE_COLUMN, j]
            vectors[_INVERSE_COLUMN, i] = value / matrices[LOWER, i, i]
            inverse_norm += vectors[_INVERSE_COLUMN, i] * vectors[_INVERSE_COLUMN, i]
    return trace, inverse_norm


@numba.njit(cache=True, inline="always")
def cholesky_substitute(matrices, factor, vectors, right, solution, size) -> None:
    """``x = (L L^T)^-1 r`` by forward and back substitution.

    L is the lower triangle of the leading ``size`` block of
    ``matrices[factor]`` (from :func:`cholesky_factor`: ``LOWER``), r is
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
