"""The exact positional Jacobian of effector points with respect to Euler dofs.

For a bone b with parent p, dof frame ``G_p · C_b · M_b`` and ``M_b`` composed
from elementary rotations in the ``dof`` order (``M = Rz · Ry · Rx`` for
``rx ry rz``), the world axis of a dof is the axis *at the moment the rotation
is applied*::

    a_z = G_p · C_b · e_z,   a_y = G_p · C_b · Rz · e_y,   a_x = G_p · C_b · Rz · Ry · e_x

and the column of an effector point p is ``a_k x (p - r_b)`` with ``r_b`` the
start of bone b (Buss 2004, section 2: "Introduction to inverse kinematics
with Jacobian transpose, pseudoinverse and damped least squares methods").
Changing that dof by an angle is exactly a world rotation about ``a_k``
through ``r_b`` of everything below it, which cyclic coordinate descent uses.

For the same reason the angular velocity of every bone below the dof is
``a_k`` per radian: an oriented target adds three rows of these columns
(:func:`orientation_rows`), projected onto what its ``keep`` mode holds.

The kernels are compiled with numba and cached on disk.
"""

from __future__ import annotations

import numba
import numpy as np

from ..core.fk import forward_kinematics
from ..core.fk_kernel import PoseArrays, SkeletonArrays, parent_frame, rotate_columns
from ..core.motion import Posture
from ..core.skeleton import Skeleton
from ..core.validation import check_posture
from .chain import Chain
from .checks import check_chain
from .codes import FREE, KEEP_CODES, KEEP_DIRECTION, KEEP_TWIST, SLIDE


@numba.njit(cache=True, inline="always")
def dof_axes(angles, skeleton, pose, dof_bone, dof_axis, frames, axes, pivots) -> None:
    """World axis and pivot of every dof, from a posed skeleton.

    A translation dof of the root (``dof_axis`` ``SLIDE + i``) gets the
    world axis ``e_i`` and the pivot 0.

    Parameters
    ----------
    angles : ndarray, shape (B, 3)
        Radians, by axis.
    skeleton : kinematics.core.fk_kernel.SkeletonArrays
    pose : kinematics.core.fk_kernel.PoseArrays
        Forward kinematics of ``angles`` (its rotations and start points are read).
    dof_bone, dof_axis : ndarray of int, shape (D,)
        The dofs; the dofs of one bone must be adjacent.
    frames : ndarray, shape (B, 3, 3)
        Work space: the dof frames of the dofs' bones are built in their rows.
    axes : ndarray, shape (D, 3)
        Output unit world axes ``a_k``.
    pivots : ndarray, shape (D, 3)
        Output pivots ``r_b`` (start of the dof's bone).
    """
    axis, order, dof_mask, parent = (
        skeleton.axis,
        skeleton.order,
        skeleton.dof_mask,
        skeleton.parent,
    )
    start, rotation = pose.start, pose.rotation
    k = 0
    count = dof_bone.shape[0]
    while k < count and dof_axis[k] >= SLIDE:  # the root's translations come first
        for i in range(3):
            axes[k, i] = 1.0 if i == dof_axis[k] - SLIDE else 0.0
            pivots[k, i] = 0.0
        k += 1
    while k < count:
        b = dof_bone[k]
        # frame = G_p · C_b, then the elementary rotations last-applied first:
        # the axis of each is a column of the frame just before it is applied.
        parent_frame(rotation, axis, b, parent[b], frames)
        last = k
        while last < count and dof_bone[last] == b:
            last += 1
        for step in range(2, -1, -1):
            a = order[b, step]
            if not dof_mask[b, a]:
                continue
            for d in range(k, last):
                if dof_axis[d] == a:
                    for i in range(3):
                        axes[d, i] = frames[b, i, a]
                        pivots[d, i] = start[b, i]
            rotate_columns(frames, b, a, angles[b, a])
        k = last


@numba.njit(cache=True, inline="always")
def stack_jacobian(axes, pivots, points, reach, slides, jacobian) -> None:
    """The stacked positional Jacobian of several effector points.

    Parameters
    ----------
    axes, pivots : ndarray, shape (D, 3)
        From :func:`dof_axes`.
    points : ndarray, shape (T, 3)
        Effector points p_t.
    reach : ndarray of bool, shape (T, D)
        Whether dof k moves point t (its bone is the effector or above it).
    slides : int
        The first ``slides`` dofs are the root's translations (0 or 3).
    jacobian : ndarray, shape (3 T, D)
        Output; rows ``3t:3t+3`` are ``a_k x (p_t - r_k)`` where ``reach``
        (``a_k`` for a translation), else 0.
    """
    for t in range(points.shape[0]):
        for k in range(slides):
            for i in range(3):
                jacobian[3 * t + i, k] = axes[k, i] if reach[t, k] else 0.0
        for k in range(slides, axes.shape[0]):
            if reach[t, k]:
                dx = points[t, 0] - pivots[k, 0]
                dy = points[t, 1] - pivots[k, 1]
                dz = points[t, 2] - pivots[k, 2]
                jacobian[3 * t, k] = axes[k, 1] * dz - axes[k, 2] * dy
                jacobian[3 * t + 1, k] = axes[k, 2] * dx - axes[k, 0] * dz
                jacobian[3 * t + 2, k] = axes[k, 0] * dy - axes[k, 1] * dx
            else:
                jacobian[3 * t, k] = 0.0
                jacobian[3 * t + 1, k] = 0.0
                jacobian[3 * t + 2, k] = 0.0


@numba.njit(cache=True)
def orientation_rows(axes, reach, slides, keeps, pointing, row_weights, jacobian) -> None:
    """The orientation rows of the oriented targets, below the 3 T position rows.

    Parameters
    ----------
    axes : ndarray, shape (D, 3)
        From :func:`dof_axes`.
    reach : ndarray of bool, shape (T, D)
    slides : int
        The first ``slides`` dofs are translations: no angular velocity.
    keeps : ndarray of int, shape (T,)
        Each target's :data:`kinematics.ik.target.KEEP_CODES` code, or ``FREE``.
    pointing : ndarray, shape (T, 3)
        The effector bones' unit directions now, ``u_t = G_b · direction_b``.
    row_weights : ndarray, shape (T,)
        Factor of each target's orientation rows (length units per radian).
    jacobian : ndarray, shape (3 T + 3 O, D)
        Output rows ``3 T + 3 o : 3 T + 3 o + 3`` of the o-th oriented target:
        ``w a_k`` where ``reach`` (``"rotation"``), its part normal to
        ``u_t`` (``"direction"``) or along it (``"twist"``), else 0.
    """
    count = keeps.shape[0]
    row = 3 * count
    for t in range(count):
        keep = keeps[t]
        if keep == FREE:
            continue
        ux, uy, uz = pointing[t, 0], pointing[t, 1], pointing[t, 2]
        weight = row_weights[t]
        for k in range(axes.shape[0]):
            ax, ay, az = axes[k, 0], axes[k, 1], axes[k, 2]
            if not reach[t, k] or k < slides:
                ax = ay = az = 0.0
            elif keep == KEEP_DIRECTION:
                along = ax * ux + ay * uy + az * uz
                ax, ay, az = ax - along * ux, ay - along * uy, az - along * uz
            elif keep == KEEP_TWIST:
                along = ax * ux + ay * uy + az * uz
                ax, ay, az = along * ux, along * uy, along * uz
            jacobian[row, k] = weight * ax
            jacobian[row + 1, k] = weight * ay
            jacobian[row + 2, k] = weight * az
        row += 3


def chain_jacobian(
    skeleton: Skeleton, posture: Posture, chain: Chain, keep: str | None = None
) -> np.ndarray:
    """The exact Jacobian of a chain's effector point (and orientation) at a posture.

    Parameters
    ----------
    skeleton : Skeleton
    posture : Posture
    chain : Chain
    keep : {"rotation", "direction", "twist"}, optional
        Add the three orientation rows of a target keeping this part of the
        effector's rotation (:mod:`kinematics.ik.target`), unweighted.

    Returns
    -------
    jacobian : ndarray, shape (3, D), or (6, D) with ``keep``
        Derivative of the effector's end point (file length units) with
        respect to the chain's dofs in radians (and file length units for
        the root's translation), columns in ``chain.dof_bone``
        order; then the angular velocity of the effector bone per radian of
        each dof (world axes), projected as ``keep`` says.

    Raises
    ------
    ValueError
        For a chain of another skeleton or a posture whose arrays do not fit
        the skeleton (:func:`kinematics.core.validation.check_posture`).
    """
    check_chain(skeleton, chain)
    angles = check_posture(skeleton, posture, finite=False).angles
    pose = forward_kinematics(skeleton, posture)
    count = chain.num_dofs
    axes, pivots = np.empty((count, 3)), np.empty((count, 3))
    dof_axes(
        np.radians(angles) if posture.degrees else angles,
        SkeletonArrays(*skeleton.bone_arrays),
        PoseArrays(pose.start, pose.end, pose.rotation),
        chain.dof_bone,
        chain.dof_axis,
        np.empty((skeleton.num_bones, 3, 3)),
        axes,
        pivots,
    )
    reach = np.ones((1, count), dtype=np.bool_)
    jacobian = np.empty((3 if keep is None else 6, count))
    slides = 3 if chain.translate else 0
    stack_jacobian(axes, pivots, pose.end[chain.effector_index][None], reach, slides, jacobian)
    if keep is not None:
        bone = chain.effector_index
        pointing = (pose.rotation[bone] @ skeleton.direction[bone])[None]
        keeps = np.array([KEEP_CODES[keep]], dtype=np.int64)
        orientation_rows(axes, reach, slides, keeps, pointing, np.ones(1), jacobian)
    return jacobian
