"""Rotation matrices about coordinate axes and their Euler compositions.

Angles are in radians. Axes are indexed 0, 1, 2 for x, y, z. An *order* is a
permutation of the three axis indices listing the rotations in the order they
are applied, first applied first, so the order ``(0, 1, 2)`` (Acclaim ``XYZ``
or ``rx ry rz``) composes to ``R = Rz @ Ry @ Rx``.
"""

from __future__ import annotations

import math

import numpy as np

AXIS_LETTERS = "xyz"


def order_from_letters(letters: str) -> tuple[int, int, int]:
    """Parse an Acclaim axis order such as ``"XYZ"`` or ``"zyx"``.

    Parameters
    ----------
    letters : str
        Three distinct letters among x, y, z in either case.

    Returns
    -------
    order : tuple of 3 int
        Axis indices in the order the rotations are applied.
    """
    lowered = letters.lower()
    if len(lowered) != 3 or sorted(lowered) != ["x", "y", "z"]:
        raise ValueError(f"axis order must be a permutation of XYZ, got {letters!r}")
    return tuple(AXIS_LETTERS.index(c) for c in lowered)


def axis_rotation(axis: int, angle: np.ndarray | float) -> np.ndarray:
    """Rotation matrices about one coordinate axis.

    Parameters
    ----------
    axis : int
        0, 1 or 2 for x, y, z.
    angle : array_like, shape (...)
        Angles in radians.

    Returns
    -------
    rotation : ndarray, shape (..., 3, 3)
    """
    angle = np.asarray(angle, dtype=np.float64)
    c, s = np.cos(angle), np.sin(angle)
    rotation = np.zeros(angle.shape + (3, 3))
    i, j = (axis + 1) % 3, (axis + 2) % 3
    rotation[..., axis, axis] = 1.0
    rotation[..., i, i] = c
    rotation[..., j, j] = c
    rotation[..., i, j] = -s
    rotation[..., j, i] = s
    return rotation


def euler_to_matrix(angles: np.ndarray, order: np.ndarray) -> np.ndarray:
    """Compose Euler rotations, one order per item of the last batch axis.

    Parameters
    ----------
    angles : array_like, shape (..., B, 3)
        Rotation angle about x, y and z (indexed by axis, not by order), radians.
    order : array_like of int, shape (B, 3) or (3,)
        For each item, the axis indices in the order they are applied.

    Returns
    -------
    rotation : ndarray, shape (..., B, 3, 3)
        ``R[o2] @ R[o1] @ R[o0]`` for each item.
    """
    angles = np.asarray(angles, dtype=np.float64)
    order = np.broadcast_to(np.asarray(order, dtype=np.intp), angles.shape[-2:])
    items = np.arange(angles.shape[-2])
    per_axis = np.stack([axis_rotation(a, angles[..., a]) for a in range(3)], axis=-3)
    first = per_axis[..., items, order[:, 0], :, :]
    second = per_axis[..., items, order[:, 1], :, :]
    third = per_axis[..., items, order[:, 2], :, :]
    return third @ second @ first


def matrix_to_euler(rotation: np.ndarray, order: tuple[int, int, int]) -> np.ndarray:
    """Recover Euler angles from rotation matrices (inverse of :func:`euler_to_matrix`).

    Parameters
    ----------
    rotation : array_like, shape (..., 3, 3)
    order : tuple of 3 int
        Axis indices in the order they are applied.

    Returns
    -------
    angles : ndarray, shape (..., 3)
        Angles about x, y, z (indexed by axis) in radians; the middle angle
        lies in [-pi/2, pi/2].

    Notes
    -----
    For ``R = R_k(c) R_j(b) R_i(a)`` with (i, j, k) a permutation, the element
    ``R[k, i] = -sign * sin(b)`` where sign is the parity of the permutation;
    see Shoemake, "Euler angle conversion", Graphics Gems IV (1994).
    """
    rotation = np.asarray(rotation, dtype=np.float64)
    i, j, k = order
    sign = 1.0 if (j - i) % 3 == 1 else -1.0
    middle = np.arcsin(np.clip(-sign * rotation[..., k, i], -1.0, 1.0))
    first = np.arctan2(sign * rotation[..., k, j], rotation[..., k, k])
    last = np.arctan2(sign * rotation[..., j, i], rotation[..., i, i])
    gimbal = np.abs(rotation[..., k, i]) > 1.0 - 1e-12
    first_g = np.arctan2(-sign * rotation[..., j, k], rotation[..., j, j])
    first = np.where(gimbal, first_g, first)
    last = np.where(gimbal, 0.0, last)
    angles = np.empty(rotation.shape[:-2] + (3,))
    angles[..., i] = first
    angles[..., j] = middle
    angles[..., k] = last
    return angles


def quaternion_to_matrix(quaternion) -> np.ndarray:
    """The rotation matrix, shape (3, 3), of a unit quaternion ``(w, x, y, z)``."""
    w, x, y, z = (float(v) for v in quaternion)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def matrix_to_quaternion(matrix) -> np.ndarray:
    """The unit quaternion ``(w, x, y, z)``, shape (4,), ``w >= 0``, of a rotation matrix."""
    m = np.asarray(matrix, dtype=np.float64)
    trace = m[0, 0] + m[1, 1] + m[2, 2]
    if trace > 0.0:
        s = 2.0 * math.sqrt(trace + 1.0)
        q = [0.25 * s, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s]
    else:
        i = int(np.argmax(np.diag(m)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * math.sqrt(max(1.0 + m[i, i] - m[j, j] - m[k, k], 0.0))
        q = [0.0] * 4
        q[0] = (m[k, j] - m[j, k]) / s
        q[1 + i] = 0.25 * s
        q[1 + j] = (m[j, i] + m[i, j]) / s
        q[1 + k] = (m[k, i] + m[i, k]) / s
    q = np.array(q)
    q /= np.linalg.norm(q)
    return -q if q[0] < 0.0 else q


def quaternions_to_matrices(quaternions: np.ndarray) -> np.ndarray:
    """Rotation matrices of unit quaternions ``(w, x, y, z)``, many at once.

    Parameters
    ----------
    quaternions : array_like, shape (..., 4)
        Scalar first; normalised here (so any non-zero length will do).

    Returns
    -------
    rotation : ndarray, shape (..., 3, 3)
    """
    q = np.asarray(quaternions, dtype=np.float64)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    rows = (
        (1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)),
        (2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)),
        (2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)),
    )
    return np.stack([np.stack(row, axis=-1) for row in rows], axis=-2)


def matrices_to_quaternions(rotation: np.ndarray) -> np.ndarray:
    """Unit quaternions ``(w, x, y, z)``, ``w >= 0``, of rotation matrices, many at once.

    Parameters
    ----------
    rotation : array_like, shape (..., 3, 3)

    Returns
    -------
    quaternions : ndarray, shape (..., 4)
        Each from the largest of ``w, x, y, z`` (the well-conditioned branch,
        as :func:`matrix_to_quaternion` takes it), normalised.

    Notes
    -----
    Shepperd, "Quaternion from rotation matrix", J. Guidance and Control 1
    (1978): ``4 w² = 1 + trace``, ``4 x² = 1 + m00 - m11 - m22`` and so on;
    the other components come from sums and differences of the off-diagonal
    elements divided by the largest.
    """
    m = np.asarray(rotation, dtype=np.float64)
    m00, m11, m22 = m[..., 0, 0], m[..., 1, 1], m[..., 2, 2]
    squares = np.stack(
        [1 + m00 + m11 + m22, 1 + m00 - m11 - m22, 1 - m00 + m11 - m22, 1 - m00 - m11 + m22],
        axis=-1,
    )
    largest = np.argmax(squares, axis=-1)
    big = np.sqrt(np.maximum(np.take_along_axis(squares, largest[..., None], -1)[..., 0], 0.0))
    sums = {
        (0, 1): m[..., 2, 1] - m[..., 1, 2],
        (0, 2): m[..., 0, 2] - m[..., 2, 0],
        (0, 3): m[..., 1, 0] - m[..., 0, 1],
        (1, 2): m[..., 0, 1] + m[..., 1, 0],
        (1, 3): m[..., 0, 2] + m[..., 2, 0],
        (2, 3): m[..., 1, 2] + m[..., 2, 1],
    }
    quaternions = np.zeros(m.shape[:-2] + (4,))
    for k in range(4):
        chosen = largest == k
        quaternions[..., k] = np.where(chosen, 0.5 * big, quaternions[..., k])
        for other in range(4):
            if other != k:
                pair = sums[(min(k, other), max(k, other))]
                value = np.divide(0.5 * pair, big, out=np.zeros_like(big), where=big > 0)
                quaternions[..., other] = np.where(chosen, value, quaternions[..., other])
    quaternions /= np.linalg.norm(quaternions, axis=-1, keepdims=True)
    return np.where(quaternions[..., :1] < 0.0, -quaternions, quaternions)


def euler_rotation(degrees) -> np.ndarray:
    """The world rotation ``Rz · Ry · Rx``, shape (3, 3), of angles ``(rx, ry, rz)`` in degrees.

    The ASF's ``rx ry rz`` order: x first applied, about the world axes.
    """
    angles = np.radians(np.asarray(degrees, dtype=np.float64).reshape(1, 3))
    return euler_to_matrix(angles, (0, 1, 2))[0]


def rotation_between(start: np.ndarray, end: np.ndarray) -> np.ndarray:
    """The smallest rotations turning directions ``start`` onto directions ``end``.

    Parameters
    ----------
    start, end : array_like, shape (..., 3)
        Directions (any non-zero length; broadcast against each other).

    Returns
    -------
    rotation : ndarray, shape (..., 3, 3)
        Rotations about ``start x end`` by the angle between them, so that
        ``rotation @ start`` points along ``end``; a half turn about an axis
        across ``start`` for opposite directions; the identity where either
        is zero.
    """
    start, end = np.broadcast_arrays(
        np.asarray(start, dtype=np.float64), np.asarray(end, dtype=np.float64)
    )
    a, b = _unit(start), _unit(end)
    cosine = np.einsum("...i,...i->...", a, b)
    axis = np.cross(a, b)
    cross = _cross_matrix(axis)
    factor = 1.0 / np.maximum(1.0 + cosine, 1e-300)
    rotation = np.eye(3) + cross + cross @ cross * factor[..., None, None]
    opposite = cosine < -1.0 + 1e-12
    if np.any(opposite):
        # Any axis across ``a`` will do: the coordinate axis least along it, made square to it.
        least = np.eye(3)[np.argmin(np.abs(a), axis=-1)]
        across = _unit(np.cross(a, least))
        half = 2.0 * across[..., :, None] * across[..., None, :] - np.eye(3)
        rotation = np.where(opposite[..., None, None], half, rotation)
    zero = ~(np.any(a != 0.0, axis=-1) & np.any(b != 0.0, axis=-1))
    return np.where(zero[..., None, None], np.eye(3), rotation)


def rotation_power(rotation: np.ndarray, fraction: float) -> np.ndarray:
    """Rotations by ``fraction`` of their angle about the same axes (``R^t``).

    Parameters
    ----------
    rotation : array_like, shape (..., 3, 3)
    fraction : float
        0 gives the identity, 1 the rotation itself; angles are taken in
        [0, pi], so a half turn's axis is either of its two.

    Returns
    -------
    rotation : ndarray, shape (..., 3, 3)
    """
    quaternion = matrices_to_quaternions(rotation)
    sine = np.linalg.norm(quaternion[..., 1:], axis=-1)
    angle = 2.0 * np.arctan2(sine, quaternion[..., 0])
    axis = quaternion[..., 1:] / np.maximum(sine, 1e-300)[..., None]
    half = 0.5 * fraction * angle
    scaled = np.concatenate([np.cos(half)[..., None], np.sin(half)[..., None] * axis], axis=-1)
    return quaternions_to_matrices(scaled)


def _unit(vectors: np.ndarray) -> np.ndarray:
    """``vectors`` (..., 3) scaled to unit length; zero vectors stay zero."""
    length = np.linalg.norm(vectors, axis=-1, keepdims=True)
    return np.divide(vectors, length, out=np.zeros_like(vectors), where=length > 0.0)


def _cross_matrix(vectors: np.ndarray) -> np.ndarray:
    """The matrices ``[v]x`` (..., 3, 3) with ``[v]x @ u = v x u``."""
    x, y, z = np.moveaxis(vectors, -1, 0)
    zero = np.zeros_like(x)
    return np.stack(
        [np.stack([zero, -z, y], -1), np.stack([z, zero, -x], -1), np.stack([-y, x, zero], -1)],
        axis=-2,
    )
