"""Forward kinematics: bone positions and orientations from dof values.

For bone b with parent p, local frame C_b (ASF ``axis``) and dof rotation M_b
(the AMC angles composed in the ``dof`` order)::

    G_root = C_root · M_root · C_root^-1
    G_b    = G_p · C_b · M_b · C_b^-1
    start_b = end_p  (+ G_p · C_b · t_b for translation dofs)
    end_b   = start_b + G_b · direction_b · (length_b + l_b)

The root's start and end are both the root position, ``translation[0]``
(for an AMC the ASF ``position`` plus the file's root translation, as
:func:`kinematics.read_amc` adds them).
See "Acclaim ASF/AMC" (Acclaim, 1994) and Lander, "Working with motion
capture file formats", Game Developer (1998).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .fk_kernel import PoseArrays, SkeletonArrays, pose_bones, pose_frames, pose_posture
from .motion import Motion, Posture
from .skeleton import Skeleton
from .validation import DofArrays, check_dof_arrays, check_dof_values


@dataclass(eq=False)
class Pose:
    """World-space bone geometry, file length units, bones in skeleton order.

    Attributes
    ----------
    start : ndarray, shape (..., B, 3)
        Where each bone starts (its parent's end; the root position for the root).
    end : ndarray, shape (..., B, 3)
        Where each bone ends.
    rotation : ndarray, shape (..., B, 3, 3)
        Each bone's world rotation G_b, mapping rest-pose global directions to
        the posed ones (``end - start = rotation @ direction * length``).

    The leading shape is (F,) for a motion and () for a posture.
    """

    start: np.ndarray
    end: np.ndarray
    rotation: np.ndarray


def forward_kinematics(skeleton: Skeleton, motion: Motion | Posture) -> Pose:
    """Pose every frame of a motion (or one posture) at once.

    Parameters
    ----------
    skeleton : Skeleton
    motion : Motion or Posture
        Angles of shape (F, B, 3) or (B, 3) in the unit the object says.

    Returns
    -------
    pose : Pose
        Arrays with leading shape (F,) for a motion, () for a posture.

    Raises
    ------
    ValueError
        When an array of ``motion`` does not have the skeleton's shape or
        holds something other than real numbers
        (:func:`kinematics.core.validation.check_dof_values`).
    """
    values = check_dof_values(skeleton, motion)
    return _pose(skeleton, values, np.pi / 180.0 if motion.degrees else 1.0)


def forward_kinematics_arrays(
    skeleton: Skeleton,
    angles: np.ndarray,
    translation: np.ndarray,
    stretch: np.ndarray,
    angle_scale: float = 1.0,
) -> Pose:
    """Forward kinematics on raw arrays.

    Parameters
    ----------
    skeleton : Skeleton
    angles : ndarray, shape (..., B, 3)
        Rotational dofs about x, y, z, in radians times ``1 / angle_scale``.
    translation : ndarray, shape (..., B, 3)
        Translational dofs, file length units; ``[..., 0, :]`` is the root
        position. Same leading shape as ``angles``.
    stretch : ndarray, shape (..., B)
        ``l`` dofs added to the bone lengths.
    angle_scale : float
        Factor turning ``angles`` into radians (``pi / 180`` for degrees).

    Returns
    -------
    pose : Pose

    Raises
    ------
    ValueError
        When an array does not have the skeleton's shape (with the leading
        shape of ``angles``) or holds something other than real numbers.
    """
    values = check_dof_arrays(skeleton, angles, translation, stretch)
    return _pose(skeleton, values, float(angle_scale))


def _pose(skeleton: Skeleton, values: DofArrays, scale: float) -> Pose:
    """Forward kinematics of checked dof arrays (angles in radians times ``1 / scale``)."""
    count = skeleton.num_bones
    lead = values.angles.shape[:-2]
    start = np.empty(lead + (count, 3))
    end = np.empty(lead + (count, 3))
    rotation = np.empty(lead + (count, 3, 3))
    if not lead:
        # One posture runs serially: waking the worker threads costs more than it saves.
        angles, translation, stretch = values.angles, values.translation, values.stretch
        arrays = skeleton.bone_arrays
        pose_posture(angles, scale, translation, stretch, arrays, start, end, rotation)
        return Pose(start, end, rotation)
    frames = values.angles.reshape(-1, count, 3)
    moves = values.translation.reshape(-1, count, 3)
    stretches = values.stretch.reshape(-1, count)
    arrays = SkeletonArrays(*skeleton.bone_arrays)
    outputs = PoseArrays(
        start.reshape(-1, count, 3),
        end.reshape(-1, count, 3),
        rotation.reshape(-1, count, 3, 3),
    )
    if frames.shape[0] == 1:
        # One frame runs serially: waking the worker threads costs more than it saves.
        every = np.arange(count)
        first = PoseArrays(*(o[0] for o in outputs))
        pose_bones(frames[0], scale, moves[0], stretches[0], arrays, every, first)
    else:
        pose_frames(frames, scale, moves, stretches, arrays, outputs)
    return Pose(start, end, rotation)
