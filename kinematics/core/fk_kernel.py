"""Compiled forward kinematics kernels (numba), shared by FK and IK.

The module :mod:`kinematics.core.fk` states the maths. These kernels compute
``G_b = G_p · C_b · M_b · C_b^T`` with scalar loops: ``T = G_p · C_b`` is
formed once, each elementary rotation of ``M_b`` is applied to two of its
columns, and axes that are not dofs of the bone are skipped. Compiled code is
cached on disk next to this module.
"""

from __future__ import annotations

import numba
import numpy as np

from .rotation_kernel import multiply, multiply_transposed, transform


@numba.njit(cache=True, fastmath=False, inline="always")
def rotate_columns(frame: np.ndarray, axis: int, angle: float) -> None:
    """``frame = frame @ R_axis(angle)`` in place, for a (3, 3) matrix."""
    c, s = np.cos(angle), np.sin(angle)
    i, j = (axis + 1) % 3, (axis + 2) % 3
    for r in range(3):
        a, b = frame[r, i], frame[r, j]
        frame[r, i] = a * c + b * s
        frame[r, j] = b * c - a * s


@numba.njit(cache=True, inline="always")
def parent_frame(rotation, axis, b, p, frame) -> None:
    """``frame = G_p · C_b`` for bone ``b`` with parent ``p`` (``C_b`` for the root)."""
    if p < 0:
        frame[:] = axis[b]
    else:
        multiply(rotation[p], axis[b], frame)


@numba.njit(cache=True, inline="always")
def bone_frame(rotation, axis, order, dof_mask, angles, angle_scale, b, p, frame) -> None:
    """``frame = G_p · C_b · M_b`` (the bone's dof frame) for bone ``b``, parent ``p``."""
    parent_frame(rotation, axis, b, p, frame)
    # M = R[o2] R[o1] R[o0]: multiply on the right, last applied first.
    for k in range(2, -1, -1):
        a = order[b, k]
        if dof_mask[b, a]:
            rotate_columns(frame, a, angles[b, a] * angle_scale)


@numba.njit(cache=True)
def pose_bones(
    angles,
    angle_scale,
    translation,
    stretch,
    axis,
    order,
    dof_mask,
    parent,
    direction,
    length,
    bones,
    start,
    end,
    rotation,
) -> None:
    """Forward kinematics of one frame, written into ``start``, ``end``, ``rotation``.

    Parameters
    ----------
    angles : ndarray, shape (B, 3)
        Rotational dofs about x, y, z.
    angle_scale : float
        Factor turning ``angles`` into radians (pi/180 for degrees, 1 for radians).
    translation : ndarray, shape (B, 3)
        Translational dofs; row 0 is the root position.
    stretch : ndarray, shape (B,)
        ``l`` dofs added to the lengths.
    axis : ndarray, shape (B, 3, 3)
        Local frames C.
    order : ndarray of int, shape (B, 3)
        Rotation application order per bone.
    dof_mask : ndarray of bool, shape (B, 3)
        Which axes are rotational dofs (others are skipped).
    parent : ndarray of int, shape (B,)
        Parent indices (-1 for the root), parents before children.
    direction : ndarray, shape (B, 3)
    length : ndarray, shape (B,)
    bones : ndarray of int, shape (K,)
        The bones to pose, ascending and closed under taking parents (all
        bones for a whole skeleton; a chain and its ancestors for IK).
    start, end : ndarray, shape (B, 3)
        Outputs, file length units; rows of other bones are left as they are.
    rotation : ndarray, shape (B, 3, 3)
        Output world rotations G_b.
    """
    frame = np.empty((3, 3))
    placed = np.empty((3, 3))
    for b in bones:
        p = parent[b]
        bone_frame(rotation, axis, order, dof_mask, angles, angle_scale, b, p, frame)
        multiply_transposed(frame, axis[b], rotation[b])
        if p < 0:
            for i in range(3):
                start[b, i] = translation[b, i]
                end[b, i] = translation[b, i]
            continue
        bone_length = length[b] + stretch[b]
        moved = translation[b, 0] != 0.0 or translation[b, 1] != 0.0 or translation[b, 2] != 0.0
        if moved:
            multiply(rotation[p], axis[b], placed)  # G_p · C_b, to place t_b
        pointing = transform(rotation[b], direction[b])
        for i in range(3):
            shift = 0.0
            if moved:
                for j in range(3):
                    shift += placed[i, j] * translation[b, j]
            start[b, i] = end[p, i] + shift
            end[b, i] = start[b, i] + bone_length * pointing[i]


@numba.njit(cache=True, parallel=True)
def pose_frames(
    angles,
    angle_scale,
    translation,
    stretch,
    axis,
    order,
    dof_mask,
    parent,
    direction,
    length,
    start,
    end,
    rotation,
) -> None:
    """:func:`pose_bones` of all bones for every frame, frames split over the cores.

    Arrays gain a leading frame axis (F, ...) except the skeleton's.
    """
    bones = np.arange(angles.shape[1])
    for f in numba.prange(angles.shape[0]):
        pose_bones(
            angles[f],
            angle_scale,
            translation[f],
            stretch[f],
            axis,
            order,
            dof_mask,
            parent,
            direction,
            length,
            bones,
            start[f],
            end[f],
            rotation[f],
        )
