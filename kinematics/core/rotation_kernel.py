"""Compiled rotation arithmetic (numba), shared by the FK and IK kernels.

Products of 3x3 matrices and matrix-vector products written out in scalar
code, each entry summed over the inner index in order ``0, 1, 2``, so that
every kernel that uses them rounds alike (outputs must not be inputs);
the log and exp maps between rotation matrices and rotation vectors; the
shortest turn of one direction onto another.
Compiled code is cached on disk next to this module.
"""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True)
def multiply(a, b, out) -> None:
    """``out = a · b`` for (3, 3) matrices."""
    for i in range(3):
        for j in range(3):
            out[i, j] = a[i, 0] * b[0, j] + a[i, 1] * b[1, j] + a[i, 2] * b[2, j]


@numba.njit(cache=True)
def multiply_transposed(a, b, out) -> None:
    """``out = a · b^T`` for (3, 3) matrices."""
    for i in range(3):
        for j in range(3):
            out[i, j] = a[i, 0] * b[j, 0] + a[i, 1] * b[j, 1] + a[i, 2] * b[j, 2]


@numba.njit(cache=True)
def transform(matrix, vector):
    """``matrix · vector`` as three floats, for a (3, 3) matrix and a vector of 3."""
    return (
        matrix[0, 0] * vector[0] + matrix[0, 1] * vector[1] + matrix[0, 2] * vector[2],
        matrix[1, 0] * vector[0] + matrix[1, 1] * vector[1] + matrix[1, 2] * vector[2],
        matrix[2, 0] * vector[0] + matrix[2, 1] * vector[1] + matrix[2, 2] * vector[2],
    )


@numba.njit(cache=True)
def log_map(matrix, out) -> float:
    """The rotation vector of a rotation matrix, ``out`` (3,), radians; returns its angle.

    ``matrix = exp([out]x)`` with the angle in ``[0, pi]``. Near pi the axis
    is taken from the symmetric part of the matrix (the antisymmetric part
    vanishes there).
    """
    trace = matrix[0, 0] + matrix[1, 1] + matrix[2, 2]
    x = matrix[2, 1] - matrix[1, 2]
    y = matrix[0, 2] - matrix[2, 0]
    z = matrix[1, 0] - matrix[0, 1]
    sine = 0.5 * np.sqrt(x * x + y * y + z * z)
    cosine = 0.5 * (trace - 1.0)
    angle = np.arctan2(sine, cosine)
    if sine > 1e-6 or cosine > 0.0:
        # angle / sin(angle), with its limit 1 at 0
        factor = 0.5 * angle / sine if sine > 1e-12 else 0.5
        out[0], out[1], out[2] = factor * x, factor * y, factor * z
        return angle
    # angle close to pi: R ~ 2 n n^T - I; take the largest diagonal's column
    i = 0
    for j in range(1, 3):
        if matrix[j, j] > matrix[i, i]:
            i = j
    norm = 0.0
    for j in range(3):
        value = matrix[j, i] + matrix[i, j] if j != i else 2.0 * matrix[i, i] + 1.0 - trace
        out[j] = value
        norm += value * value
    norm = np.sqrt(norm)
    sign = 1.0
    if x * out[0] + y * out[1] + z * out[2] < 0.0:
        sign = -1.0
    for j in range(3):
        out[j] = sign * angle * out[j] / norm
    return angle


@numba.njit(cache=True)
def swing(source, destination, out) -> float:
    """The rotation vector, ``out`` (3,), of the shortest turn of unit vector ``source``
    onto ``destination``; returns its angle, radians (about any axis normal to both at pi)."""
    cx = source[1] * destination[2] - source[2] * destination[1]
    cy = source[2] * destination[0] - source[0] * destination[2]
    cz = source[0] * destination[1] - source[1] * destination[0]
    sine = np.sqrt(cx * cx + cy * cy + cz * cz)
    cosine = source[0] * destination[0] + source[1] * destination[1] + source[2] * destination[2]
    angle = np.arctan2(sine, cosine)
    if sine > 1e-12:
        out[0], out[1], out[2] = angle * cx / sine, angle * cy / sine, angle * cz / sine
        return angle
    out[:] = 0.0
    if cosine < 0.0:  # opposite: turn about an axis normal to the source
        i = 0
        for j in range(1, 3):
            if abs(source[j]) < abs(source[i]):
                i = j
        e = np.zeros(3)
        e[i] = 1.0
        nx = source[1] * e[2] - source[2] * e[1]
        ny = source[2] * e[0] - source[0] * e[2]
        nz = source[0] * e[1] - source[1] * e[0]
        norm = np.sqrt(nx * nx + ny * ny + nz * nz)
        out[0], out[1], out[2] = angle * nx / norm, angle * ny / norm, angle * nz / norm
    return angle


@numba.njit(cache=True)
def exp_map(vector) -> np.ndarray:
    """The rotation matrix, shape (3, 3), of a rotation vector (Rodrigues' formula)."""
    angle = np.sqrt(vector[0] ** 2 + vector[1] ** 2 + vector[2] ** 2)
    result = np.eye(3)
    if angle == 0.0:
        return result
    x, y, z = vector[0] / angle, vector[1] / angle, vector[2] / angle
    c, s = np.cos(angle), np.sin(angle)
    t = 1.0 - c
    result[0, 0], result[0, 1], result[0, 2] = c + x * x * t, x * y * t - z * s, x * z * t + y * s
    result[1, 0], result[1, 1], result[1, 2] = y * x * t + z * s, c + y * y * t, y * z * t - x * s
    result[2, 0], result[2, 1], result[2, 2] = z * x * t - y * s, z * y * t + x * s, c + z * z * t
    return result
