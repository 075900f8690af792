"""Compiled forward kinematics kernels (numba), shared by FK and IK.

The module :mod:`kinematics.core.fk` states the maths. These kernels compute
``G_b = G_p · C_b · M_b · C_b^T`` with scalar loops: ``T = G_p · C_b`` is
formed once, each elementary rotation of ``M_b`` is applied to two of its
columns, and axes that are not dofs of the bone are skipped. They take the
skeleton's arrays as one :class:`SkeletonArrays` and the posed bones as one
:class:`PoseArrays`. Compiled code is cached on disk next to this module.
"""

from __future__ import annotations

from typing import NamedTuple

import numba
import numpy as np


class SkeletonArrays(NamedTuple):
    """The bone arrays of a skeleton as the kernels take them (B bones).

    ``SkeletonArrays(*skeleton.bone_arrays)``.

    Attributes
    ----------
    axis : ndarray, shape (B, 3, 3)
        Local frames C.
    order : ndarray of int, shape (B, 3)
        Rotation application order per bone.
    dof_mask : ndarray of bool, shape (B, 3)
        Which axes are rotational dofs (others are skipped).
    parent : ndarray of int, shape (B,)
        Parent indices (-1 for the root), parents before children.
    direction : ndarray, shape (B, 3)
        Rest directions, global, unit (or zero).
    length : ndarray, shape (B,)
        File length units.
    """

    axis: np.ndarray
    order: np.ndarray
    dof_mask: np.ndarray
    parent: np.ndarray
    direction: np.ndarray
    length: np.ndarray


class PoseArrays(NamedTuple):
    """Posed bones as the kernels write them, file length units.

    Attributes
    ----------
    start, end : ndarray, shape (..., B, 3)
        Where each bone starts and ends.
    rotation : ndarray, shape (..., B, 3, 3)
        World rotations G_b.
    """

    start: np.ndarray
    end: np.ndarray
    rotation: np.ndarray


@numba.njit(cache=True, fastmath=False, inline="always")
def rotate_columns(frames: np.ndarray, b: int, axis: int, angle: float) -> None:
    """``frames[b] = frames[b] @ R_axis(angle)`` in place, ``frames`` of shape (N, 3, 3)."""
    c, s = np.cos(angle), np.sin(angle)
    i, j = (axis + 1) % 3, (axis + 2) % 3
    for r in range(3):
        x, y = frames[b, r, i], frames[b, r, j]
        frames[b, r, i] = x * c + y * s
        frames[b, r, j] = y * c - x * s


@numba.njit(cache=True, inline="always")
def parent_frame(rotation, axis, b, p, frames) -> None:
    """``frames[b] = G_p · C_b`` for bone ``b`` with parent ``p`` (``C_b`` for the root).

    ``rotation`` (B, 3, 3) holds the world rotations posed so far, ``axis``
    (B, 3, 3) the local frames C; ``frames`` (B, 3, 3) is the output (it may
    be ``rotation`` itself, whose row ``b`` is then overwritten).
    """
    # Indexed in place, never through views of the rows: a view counts a reference in and
    # out, and the same product by :func:`multiply` of views took twice the time of the FK.
    for i in range(3):
        for j in range(3):
            if p < 0:
                frames[b, i, j] = axis[b, i, j]
            else:
                frames[b, i, j] = (
                    rotation[p, i, 0] * axis[b, 0, j]
                    + rotation[p, i, 1] * axis[b, 1, j]
                    + rotation[p, i, 2] * axis[b, 2, j]
                )


@numba.njit(cache=True, inline="always")
def bone_frame(rotation, axis, order, dof_mask, angles, angle_scale, b, p, frames) -> None:
    """``frames[b] = G_p · C_b · M_b`` (the bone's dof frame) for bone ``b``, parent ``p``.

    The arrays are those of :class:`SkeletonArrays`, ``angles`` (B, 3) times
    ``angle_scale`` radians; ``frames`` as :func:`parent_frame` takes it.
    """
    parent_frame(rotation, axis, b, p, frames)
    # M = R[o2] R[o1] R[o0]: multiply on the right, last applied first.
    for k in range(2, -1, -1):
        a = order[b, k]
        if dof_mask[b, a]:
            rotate_columns(frames, b, a, angles[b, a] * angle_scale)


@numba.njit(cache=True)
def pose_bones(angles, angle_scale, translation, stretch, skeleton, bones, pose) -> None:
    """Forward kinematics of one frame, written into ``pose``.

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
    skeleton : SkeletonArrays
    bones : ndarray of int, shape (K,)
        The bones to pose, ascending and closed under taking parents (all
        bones for a whole skeleton; a chain and its ancestors for IK).
    pose : PoseArrays
        Output, arrays of shape (B, ...), file length units; rows of other
        bones are left as they are.

    Each bone's dof frame is built in its row of ``pose.rotation`` and
    turned into ``G_b`` there, row by row: no work arrays, no views, so that
    the IK loop that inlines this counts no references for it.
    """
    start, end, rotation = pose
    axis, order, dof_mask, parent, direction, length = skeleton
    for b in bones:
        p = parent[b]
        bone_frame(rotation, axis, order, dof_mask, angles, angle_scale, b, p, rotation)
        for i in range(3):  # G_b = frame · C_b^T, row i from row i of the frame alone
            x, y, z = rotation[b, i, 0], rotation[b, i, 1], rotation[b, i, 2]
            for j in range(3):
                rotation[b, i, j] = x * axis[b, j, 0] + y * axis[b, j, 1] + z * axis[b, j, 2]
        if p < 0:
            for i in range(3):
                start[b, i] = translation[b, i]
                end[b, i] = translation[b, i]
            continue
        bone_length = length[b] + stretch[b]
        moved = translation[b, 0] != 0.0 or translation[b, 1] != 0.0 or translation[b, 2] != 0.0
        for i in range(3):
            shift = 0.0
            if moved:  # t_b placed by G_p · C_b
                for j in range(3):
                    placed = (
                        rotation[p, i, 0] * axis[b, 0, j]
                        + rotation[p, i, 1] * axis[b, 1, j]
                        + rotation[p, i, 2] * axis[b, 2, j]
                    )
                    shift += placed * translation[b, j]
            pointing = (
                rotation[b, i, 0] * direction[b, 0]
                + rotation[b, i, 1] * direction[b, 1]
                + rotation[b, i, 2] * direction[b, 2]
            )
            start[b, i] = end[p, i] + shift
            end[b, i] = start[b, i] + bone_length * pointing


pose_bones_inlined = numba.njit(cache=True, inline="always")(pose_bones.py_func)
""":func:`pose_bones` inlined where it is called: the IK loop calls it every
iteration, and an inlined call passes the bundles' arrays without counting
references in and out (inlined into :func:`pose_frames`' parallel loop it
trips numba's array analysis, so that one calls :func:`pose_bones`)."""


@numba.njit(cache=True)
def pose_posture(angles, angle_scale, translation, stretch, skeleton_arrays, start, end, rotation):
    """:func:`pose_bones` of all bones of one posture, from Python.

    ``skeleton_arrays`` is the plain tuple ``Skeleton.bone_arrays`` and the
    outputs are plain arrays: numba's dispatcher types plain arrays and
    tuples of them several microseconds faster than named tuples, a third of
    a one-posture FK. The bundles are made here, in compiled code.
    """
    bones = np.arange(angles.shape[0])
    pose_bones(
        angles,
        angle_scale,
        translation,
        stretch,
        SkeletonArrays(*skeleton_arrays),
        bones,
        PoseArrays(start, end, rotation),
    )


@numba.njit(cache=True, parallel=True)
def pose_frames(angles, angle_scale, translation, stretch, skeleton, poses) -> None:
    """:func:`pose_bones` of all bones for every frame, frames split over the cores.

    ``angles``, ``translation``, ``stretch`` and the arrays of ``poses`` (a
    :class:`PoseArrays`) gain a leading frame axis (F, ...).
    """
    bones = np.arange(angles.shape[1])
    for f in numba.prange(angles.shape[0]):
        pose = PoseArrays(poses.start[f], poses.end[f], poses.rotation[f])
        pose_bones(angles[f], angle_scale, translation[f], stretch[f], skeleton, bones, pose)
