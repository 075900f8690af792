"""Compiled 3x3 rotation arithmetic (numba), shared by the FK and IK kernels.

Products of 3x3 matrices and matrix-vector products written out in scalar
code, each entry summed over the inner index in order ``0, 1, 2``, so that
every kernel that uses them rounds alike. Outputs must not be inputs.
Compiled code is cached on disk next to this module.
"""

from __future__ import annotations

import numba


@numba.njit(cache=True, inline="always")
def multiply(a, b, out) -> None:
    """``out = a · b`` for (3, 3) matrices."""
    for i in range(3):
        for j in range(3):
            out[i, j] = a[i, 0] * b[0, j] + a[i, 1] * b[1, j] + a[i, 2] * b[2, j]


@numba.njit(cache=True, inline="always")
def multiply_transposed(a, b, out) -> None:
    """``out = a · b^T`` for (3, 3) matrices."""
    for i in range(3):
        for j in range(3):
            out[i, j] = a[i, 0] * b[j, 0] + a[i, 1] * b[j, 1] + a[i, 2] * b[j, 2]


@numba.njit(cache=True, inline="always")
def transform(matrix, vector):
    """``matrix · vector`` as three floats, for a (3, 3) matrix and a vector of 3."""
    return (
        matrix[0, 0] * vector[0] + matrix[0, 1] * vector[1] + matrix[0, 2] * vector[2],
        matrix[1, 0] * vector[0] + matrix[1, 1] * vector[1] + matrix[1, 2] * vector[2],
        matrix[2, 0] * vector[0] + matrix[2, 1] * vector[1] + matrix[2, 2] * vector[2],
    )
